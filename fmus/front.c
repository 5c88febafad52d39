/* The binary of each of our FMUs on Linux, in front of pythonfmu's (CORE, beside it, which does
 * the work). A host loads this library alone; at the first instantiation it makes sure of a
 * Python runtime, then loads the core and hands every FMI function on to it.
 *
 * - The runtime: the host process's own Python if it has one (fmpy, a Python program), which
 *   must be PYTHON_VERSION; else libpython PYTHON_VERSION, looked for beside this library, on the
 *   system's library path, where the builder's Python keeps it (BUILDER_LIBDIR) and in the usual
 *   folders, and loaded with global symbols (the core and the extension modules Python loads
 *   need them). An interpreter started here takes its home from where that libpython lives
 *   (PyConfig, isolated: the host's PATH, PYTHONHOME and PYTHONPATH are not read), so it finds
 *   its standard library from any shell, and it installs no signal handlers in the host.
 * - Every failure on the way (no libpython, another Python in the host, no standard library, no
 *   core) makes fmi2Instantiate return NULL with the reason logged to the host, never a crash;
 *   a call on a NULL instance is fmi2Error. A host that did not ask for the log (loggingOn
 *   false) gets the errors on stderr too: some show no message of an FMU (ecos).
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
#define PY_SSIZE_T_CLEAN
#include <Python.h> /* for its types only: every Python function is looked up at run time */
#include <dlfcn.h>
#include <libgen.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"

#define LIBPYTHON "libpython" PYTHON_VERSION ".so.1.0"
static const char *const usual_folders[] = {BUILDER_LIBDIR, "/usr/local/lib", "/usr/lib/x86_64-linux-gnu",
                                            "/usr/lib64", "/usr/lib"};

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

/* --- the core's functions, each handed on as it is unless defined further down --------------- */

#define PASSED_ON(X)                                                                                        \
    X(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean a, fmi2Real b, fmi2Real d, fmi2Boolean e, fmi2Real f), \
      (c, a, b, d, e, f))                                                                                   \
    X(fmi2EnterInitializationMode, (fmi2Component c), (c))                                                  \
    X(fmi2Terminate, (fmi2Component c), (c))                                                                \
    X(fmi2Reset, (fmi2Component c), (c))                                                                    \
    X(fmi2GetReal, (fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2Real v[]), (c, r, n, v))   \
    X(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2Integer v[]), (c, r, n, v)) \
    X(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2Boolean v[]), (c, r, n, v)) \
    X(fmi2GetString, (fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2String v[]), (c, r, n, v)) \
    X(fmi2SetReal, (fmi2Component c, const fmi2ValueReference r[], size_t n, const fmi2Real v[]), (c, r, n, v)) \
    X(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference r[], size_t n, const fmi2Integer v[]),     \
      (c, r, n, v))                                                                                         \
    X(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference r[], size_t n, const fmi2Boolean v[]),     \
      (c, r, n, v))                                                                                         \
    X(fmi2SetString, (fmi2Component c, const fmi2ValueReference r[], size_t n, const fmi2String v[]), (c, r, n, v)) \
    X(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))                                          \
    X(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s))                                           \
    X(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))                                         \
    X(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *n), (c, s, n))                  \
    X(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n), (c, s, b, n))       \
    X(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s), (c, b, n, s)) \
    X(fmi2GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu,              \
      const fmi2ValueReference z[], size_t nz, const fmi2Real du[], fmi2Real dz[]), (c, u, nu, z, nz, du, dz)) \
    X(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference r[], size_t n,                \
      const fmi2Integer o[], const fmi2Real v[]), (c, r, n, o, v))                                          \
    X(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference r[], size_t n,               \
      const fmi2Integer o[], fmi2Real v[]), (c, r, n, o, v))                                                \
    X(fmi2CancelStep, (fmi2Component c), (c))                                                               \
    X(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status *v), (c, k, v))                   \
    X(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Real *v), (c, k, v))                 \
    X(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v), (c, k, v))           \
    X(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v), (c, k, v))           \
    X(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String *v), (c, k, v))

#define OURS(X)                                                                                             \
    X(fmi2Instantiate) X(fmi2FreeInstance) X(fmi2SetDebugLogging) X(fmi2ExitInitializationMode) X(fmi2DoStep)

#define POINTER(name, ...) static name##TYPE *core_##name;
PASSED_ON(POINTER)
OURS(POINTER)

/* A host that calls on after a failed instantiation gets fmi2Error, not a crash. */
#define PASS_ON(name, parameters, arguments) \
    fmi2Status name parameters { return c ? core_##name arguments : fmi2Error; }
PASSED_ON(PASS_ON)

/* --- the runtime, made sure of once --------------------------------------------------------- */

static pthread_once_t once = PTHREAD_ONCE_INIT;
static char failure[2048]; /* why there is no runtime or core; empty when there is */

static void fail(const char *format, ...) {
    va_list arguments;
    va_start(arguments, format);
    vsnprintf(failure, sizeof failure, format, arguments);
    va_end(arguments);
}

/* The folder this library was loaded from (its own, static storage). */
static const char *own_folder(void) {
    static char folder[4096];
    Dl_info info;
    if (!dladdr((void *) own_folder, &info) || !info.dli_fname)
        return ".";
    snprintf(folder, sizeof folder, "%s", info.dli_fname);
    return dirname(folder);
}

/* libpython loaded with global symbols (NULL if found nowhere); ``looked`` lists where it looked. */
static void *load_libpython(char *looked, size_t size) {
    void *found = dlopen(LIBPYTHON, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD); /* loaded locally: made global */
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", own_folder(), LIBPYTHON);
    if (!found)
        found = dlopen(path, RTLD_NOW | RTLD_GLOBAL);
    snprintf(looked, size, "%s, the system's library path", own_folder());
    if (!found)
        found = dlopen(LIBPYTHON, RTLD_NOW | RTLD_GLOBAL);
    for (size_t i = 0; !found && i < sizeof usual_folders / sizeof *usual_folders; i++) {
        if (!usual_folders[i][0])
            continue;
        snprintf(path, sizeof path, "%s/%s", usual_folders[i], LIBPYTHON);
        found = dlopen(path, RTLD_NOW | RTLD_GLOBAL);
        size_t used = strlen(looked);
        snprintf(looked + used, size - used, ", %s", usual_folders[i]);
    }
    return found;
}

/* The prefix above the library at ``library`` that holds Python's standard library (as a
 * folder lib/pythonX.Y or an archive lib/pythonXY.zip): the interpreter's home; "" if none. */
static const char *home_of(const char *library) {
    static char home[4096];
    char candidate[PATH_MAX], probe[PATH_MAX + 64];
    if (!realpath(library, candidate)) /* /lib/x86_64-linux-gnu/... is /usr/lib/... on Debian */
        return "";
    for (int up = 0; up < 4 && strcmp(candidate, "/") != 0; up++) {
        char *parent = dirname(candidate); /* in place, or a static "." or "/" */
        memmove(candidate, parent, strlen(parent) + 1);
        snprintf(probe, sizeof probe, "%s/lib/python" PYTHON_VERSION "/os.py", candidate);
        int found = access(probe, R_OK) == 0;
        snprintf(probe, sizeof probe, "%s/lib/python%s.zip", candidate, PYTHON_VERSION_NODOT);
        if (found || access(probe, R_OK) == 0)
            return strcpy(home, candidate);
    }
    return "";
}

/* Start an interpreter in the libpython that defines ``Py_InitializeFromConfig``, its home
 * where that library lives, then release the GIL for pythonfmu, which takes it per call. */
static void start_interpreter(void) {
    __typeof__(&PyConfig_InitIsolatedConfig) init_config = dlsym(RTLD_DEFAULT, "PyConfig_InitIsolatedConfig");
    __typeof__(&PyConfig_SetBytesString) set_string = dlsym(RTLD_DEFAULT, "PyConfig_SetBytesString");
    __typeof__(&PyConfig_Clear) clear_config = dlsym(RTLD_DEFAULT, "PyConfig_Clear");
    __typeof__(&Py_InitializeFromConfig) initialize = dlsym(RTLD_DEFAULT, "Py_InitializeFromConfig");
    __typeof__(&PyStatus_Exception) exception = dlsym(RTLD_DEFAULT, "PyStatus_Exception");
    __typeof__(&PyEval_SaveThread) release_gil = dlsym(RTLD_DEFAULT, "PyEval_SaveThread");
    Dl_info info;
    if (!init_config || !set_string || !clear_config || !initialize || !exception || !release_gil ||
        !dladdr((void *) initialize, &info)) {
        fail("%s has no PyConfig API: not a Python " PYTHON_VERSION " library", LIBPYTHON);
        return;
    }
    const char *home = home_of(info.dli_fname);
    if (!home[0]) {
        fail("no Python " PYTHON_VERSION " standard library above %s (looked for lib/python" PYTHON_VERSION
             "/os.py); install Python " PYTHON_VERSION "'s standard library beside its shared library",
             info.dli_fname);
        return;
    }
    PyConfig config;
    init_config(&config);
    config.install_signal_handlers = 0; /* the host's Ctrl-C stays the host's */
    PyStatus status = set_string(&config, &config.home, home);
    if (!exception(status))
        status = initialize(&config);
    clear_config(&config);
    if (exception(status)) {
        fail("Python " PYTHON_VERSION " (home %s) did not start: %s%s%s", home, status.func ? status.func : "",
             status.func ? ": " : "", status.err_msg ? status.err_msg : "unknown error");
        return;
    }
    release_gil();
}

/* A Python runtime for the core, then the core: on failure, ``failure`` says why. */
static void make_ready(void) {
    const char *(*version)(void) = dlsym(RTLD_DEFAULT, "Py_GetVersion");
    if (version && strncmp(version(), PYTHON_VERSION ".", strlen(PYTHON_VERSION ".")) != 0) {
        fail("this FMU runs in Python " PYTHON_VERSION ", and a Python %.10s is loaded in this process already (the "
             "host's, or another FMU's): run it in a Python " PYTHON_VERSION " process or beside FMUs of that "
             "Python only", version());
        return;
    }
    if (!version) {
        char looked[4096];
        if (!load_libpython(looked, sizeof looked)) {
            fail("no %s (Python " PYTHON_VERSION "'s shared library) in %s; install Python " PYTHON_VERSION
                 " with its shared library (Debian, Ubuntu: libpython" PYTHON_VERSION ")", LIBPYTHON, looked);
            return;
        }
    }
    int (*initialized)(void) = dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (!initialized || !initialized()) {
        start_interpreter();
        if (failure[0])
            return;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", own_folder(), CORE);
    void *core = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!core) {
        fail("cannot load the FMU's core: %s", dlerror());
        return;
    }
#define LOOK_UP(name, ...)                                    \
    if (!(core_##name = (name##TYPE *) dlsym(core, #name))) { \
        fail("the FMU's core %s lacks %s", path, #name);      \
        return;                                               \
    }
    PASSED_ON(LOOK_UP)
    OURS(LOOK_UP)
}

/* --- what the front does itself --------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

/* An error for a host that did not ask for the FMU's log, which may not show it (ecos drops every
 * message): on stderr too, so that the reason reaches its user; the same message once in a row
 * (a host that steps on after an error gets it at every step). */
static void told_on_stderr(const char *name, const char *message) {
    static char last[8192];
    pthread_mutex_lock(&lock);
    if (strcmp(message, last) != 0) {
        snprintf(last, sizeof last, "%s", message);
        if (message[0] == '[') /* ours name their instance already */
            fprintf(stderr, "%s\n", message);
        else
            fprintf(stderr, "[%s] %s\n", name ? name : "FMU", message);
    }
    pthread_mutex_unlock(&lock);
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
    if (status >= fmi2Error && !self->logging)
        told_on_stderr(name, text);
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
    if (!callbacks)
        return NULL;
    pthread_once(&once, make_ready);
    if (failure[0]) {
        if (callbacks->logger)
            callbacks->logger(callbacks->componentEnvironment, name, fmi2Error, "logStatusError", "%s", failure);
        if (!logging)
            told_on_stderr(name, failure);
        return NULL;
    }
    Instance *self = calloc(1, sizeof *self);
    if (!self)
        return NULL;
    self->host = self->ours = *callbacks;
    self->ours.logger = logger;
    self->ours.componentEnvironment = self;
    if (!self->ours.allocateMemory || !self->ours.freeMemory) { /* pythonfmu allocates through them */
        self->ours.allocateMemory = calloc;
        self->ours.freeMemory = free;
    }
    self->name = strdup(name ? name : "");
    if (!self->name)
        return free(self), NULL;
    self->logging = logging;
    self->core = core_fmi2Instantiate(name, type, guid, resources, &self->ours, visible, fmi2True);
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
    if (!core)
        return;
    core_fmi2FreeInstance(core);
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
    if (!core)
        return fmi2Error;
    pthread_mutex_lock(&lock);
    Instance *self = find(core, NULL);
    if (self)
        self->logging = on;
    pthread_mutex_unlock(&lock);
    return core_fmi2SetDebugLogging(core, fmi2True, count, categories);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component core) {
    if (!core)
        return fmi2Error;
    int before = errors_of(core);
    fmi2Status status = core_fmi2ExitInitializationMode(core);
    return status < fmi2Error && errors_of(core) > before ? fmi2Error : status;
}

fmi2Status fmi2DoStep(fmi2Component core, fmi2Real t, fmi2Real h, fmi2Boolean no_set_prior) {
    if (!core)
        return fmi2Error;
    fmi2Status status = core_fmi2DoStep(core, t, h, no_set_prior);
    return status == fmi2Discard ? fmi2Error : status;
}
