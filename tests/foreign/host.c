/* A small FMI 2.0 co-simulation host of ours, as a C program embeds an FMU: no Python in it.
 *
 *     host BINARY RESOURCES_URI GUID STOP STEP [VR=VALUE ...] -- VR [VR ...]
 *
 * sets the Real start values, initialises, steps from 0 to STOP and prints a CSV row per step:
 * the time and the Real outputs asked for. Exit 0; 2 the binary does not load, 3 instantiation
 * failed, 4 initialisation failed, 5 a step failed; the FMU's messages on stderr.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment environment, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list arguments;
    va_start(arguments, message);
    fprintf(stderr, "logger: [%s] status %d: ", name, status);
    vfprintf(stderr, message, arguments);
    fputc('\n', stderr);
    va_end(arguments);
}

#define FUNCTION(name) name##TYPE *name = (name##TYPE *) dlsym(library, #name)

int main(int argc, char **argv) {
    if (argc < 7) {
        fprintf(stderr, "usage: host BINARY RESOURCES_URI GUID STOP STEP [VR=VALUE ...] -- VR [VR ...]\n");
        return 1;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "cannot load %s: %s\n", argv[1], dlerror());
        return 2;
    }
    FUNCTION(fmi2Instantiate);
    FUNCTION(fmi2SetReal);
    FUNCTION(fmi2SetupExperiment);
    FUNCTION(fmi2EnterInitializationMode);
    FUNCTION(fmi2ExitInitializationMode);
    FUNCTION(fmi2DoStep);
    FUNCTION(fmi2GetReal);
    FUNCTION(fmi2Terminate);
    FUNCTION(fmi2FreeInstance);
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component instance = fmi2Instantiate("instance", fmi2CoSimulation, argv[3], argv[2], &callbacks,
                                             fmi2False, fmi2False);
    if (!instance)
        return 3;
    double stop = atof(argv[4]), step = atof(argv[5]);
    int at = 6;
    for (; at < argc && strcmp(argv[at], "--") != 0; at++) {
        fmi2ValueReference reference = (fmi2ValueReference) atoi(argv[at]);
        fmi2Real value = atof(strchr(argv[at], '=') + 1);
        if (fmi2SetReal(instance, &reference, 1, &value) > fmi2Warning)
            return 4;
    }
    int outputs = argc - at - 1;
    fmi2ValueReference references[64];
    fmi2Real values[64];
    for (int i = 0; i < outputs && i < 64; i++)
        references[i] = (fmi2ValueReference) atoi(argv[at + 1 + i]);
    if (fmi2SetupExperiment(instance, fmi2False, 0.0, 0.0, fmi2True, stop) > fmi2Warning ||
        fmi2EnterInitializationMode(instance) > fmi2Warning || fmi2ExitInitializationMode(instance) > fmi2Warning)
        return 4;
    long steps = (long) (stop / step + 0.5);
    for (long k = 0; k < steps; k++) {
        if (fmi2DoStep(instance, k * step, step, fmi2True) > fmi2Warning)
            return 5;
        fmi2GetReal(instance, references, (size_t) outputs, values);
        printf("%.17g", (k + 1) * step);
        for (int i = 0; i < outputs; i++)
            printf(",%.17g", values[i]);
        putchar('\n');
    }
    fmi2Terminate(instance);
    fmi2FreeInstance(instance);
    return 0;
}
