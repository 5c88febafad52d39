/* The binary of each of our FMUs on Linux, in front of pythonfmu's (CORE, beside it, which does
 * the work; this library needs it, so a host finds every function not defined here in CORE).
 *
 * - Before anything else, it makes libpython's symbols global (LIBPYTHON, which CORE needs): a host
 *   loads the FMU with local symbols, and the extension modules Python loads later need them.
 * - It returns the statuses the FMI 2.0 standard asks for where pythonfmu 0.7 does not:
 *   - a step the FMU refuses is fmi2Error: pythonfmu answers fmi2Discard, then fmi2Terminated true,
 *     which tells a host the FMU asks to end the run; our FMUs refuse a step only when they fail;
 *   - an initialisation during which the FMU logged an error is fmi2Error (pythonfmu: fmi2OK).
 *   To know who logged an error, the host's logger is wrapped; our FMUs name their instance in
 *   front of every message ("[robot] ..."), which pythonfmu may hand to another instance's logger.
 *   pythonfmu logs nothing with logging off, so it always logs here, and the host gets the
 *   warnings and errors, and the rest when it asked for logging.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

typedef struct Instance {
    fmi2Component core;          /* pythonfmu's instance: what the host holds */
    fmi2CallbackFunctions host;  /* the host's callbacks */
    fmi2CallbackFunctions ours;  /* the same, with our logger */
    char *name;
    fmi2Boolean logging;         /* what the host asked for */
    int errors;                  /* error messages logged for it so far */
    struct Instance *next;
} Instance;

static Instance *instances;
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

static fmi2InstantiateTYPE *core_instantiate;
static fmi2FreeInstanceTYPE *core_free_instance;
static fmi2ExitInitializationModeTYPE *core_exit_initialization_mode;
static fmi2DoStepTYPE *core_do_step;
static fmi2SetDebugLoggingTYPE *core_set_debug_logging;

__attribute__((constructor)) static void load(void) {
    dlopen(LIBPYTHON, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL);
    void *core = dlopen(CORE, RTLD_NOW | RTLD_NOLOAD);
    core_instantiate = (fmi2InstantiateTYPE *) dlsym(core, "fmi2Instantiate");
    core_free_instance = (fmi2FreeInstanceTYPE *) dlsym(core, "fmi2FreeInstance");
    core_exit_initialization_mode = (fmi2ExitInitializationModeTYPE *) dlsym(core, "fmi2ExitInitializationMode");
    core_do_step = (fmi2DoStepTYPE *) dlsym(core, "fmi2DoStep");
    core_set_debug_logging = (fmi2SetDebugLoggingTYPE *) dlsym(core, "fmi2SetDebugLogging");
}

/* The instance of pythonfmu's ``core``, or the one whose name the message starts with as "[name] ". */
static Instance *find(fmi2Component core, const char *message) {
    for (Instance *i = instances; i; i = i->next) {
        size_t length = strlen(i->name);
        if (core ? i->core == core
                 : message[0] == '[' && strncmp(message + 1, i->name, length) == 0 && message[length + 1] == ']')
            return i;
    }
    return NULL;
}

static void logger(fmi2ComponentEnvironment environment, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    Instance *self = environment;
    char text[8192];  /* pythonfmu passes its text as the format, with no arguments: taken as it is */
    snprintf(text, sizeof text, "%s", message ? message : "");
    if (status >= fmi2Error) {
        pthread_mutex_lock(&lock);
        Instance *named = find(NULL, text);
        (named ? named : self)->errors++;
        pthread_mutex_unlock(&lock);
    }
    if (self->host.logger && (status >= fmi2Warning || self->logging))
        self->host.logger(self->host.componentEnvironment, name, status, category, "%s", text);
}

static int errors_of(fmi2Component core) {
    pthread_mutex_lock(&lock);
    Instance *self = find(core, NULL);
    int errors = self ? self->errors : 0;
    pthread_mutex_unlock(&lock);
    return errors;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    Instance *self = calloc(1, sizeof *self);
    if (!self || !callbacks)
        return free(self), NULL;
    self->host = self->ours = *callbacks;
    self->ours.logger = logger;
    self->ours.componentEnvironment = self;
    self->name = strdup(name ? name : "");
    self->logging = logging;
    self->core = core_instantiate(name, type, guid, resources, &self->ours, visible, fmi2True);
    if (!self->core) {
        free(self->name);
        free(self);
        return NULL;
    }
    pthread_mutex_lock(&lock);
    self->next = instances;
    instances = self;
    pthread_mutex_unlock(&lock);
    return self->core;
}

void fmi2FreeInstance(fmi2Component core) {
    core_free_instance(core);
    pthread_mutex_lock(&lock);
    for (Instance **at = &instances; *at; at = &(*at)->next) {
        if ((*at)->core == core) {
            Instance *gone = *at;
            *at = gone->next;
            free(gone->name);
            free(gone);
            break;
        }
    }
    pthread_mutex_unlock(&lock);
}

fmi2Status fmi2SetDebugLogging(fmi2Component core, fmi2Boolean on, size_t count, const fmi2String categories[]) {
    pthread_mutex_lock(&lock);
    Instance *self = find(core, NULL);
    if (self)
        self->logging = on;
    pthread_mutex_unlock(&lock);
    return core_set_debug_logging(core, fmi2True, count, categories);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component core) {
    int before = errors_of(core);
    fmi2Status status = core_exit_initialization_mode(core);
    return status < fmi2Error && errors_of(core) > before ? fmi2Error : status;
}

fmi2Status fmi2DoStep(fmi2Component core, fmi2Real t, fmi2Real h, fmi2Boolean no_set_prior) {
    fmi2Status status = core_do_step(core, t, h, no_set_prior);
    return status == fmi2Discard ? fmi2Error : status;
}
