/* What the FMI 2.0 co-simulation test FMUs of this folder share; each one's .c includes it.
 * Every FMU's instance struct starts with an Fmi2Base (the host's callbacks and the instance
 * name), so that log_message() and refuse() work for any fmi2Component; fmi2_log() logs before
 * there is an instance. Defined here: the FMI functions the FMUs define alike (fmi2GetTypesPlatform,
 * fmi2GetVersion, fmi2SetDebugLogging, instantiating and freeing, the lifecycle calls with
 * nothing to do), fmi2Get/Set<Type> of a type without variables (an empty call is fine, any
 * other logs "no <Type> variables"), and the functions the FMUs do not support: they log
 * "<function> is not supported by this FMU" and return fmi2Error.
 * Each FMU defines new_instance() and set_defaults() (declared below), fmi2GetReal, fmi2SetReal
 * and fmi2DoStep. Before the #include, one that defines a switchable function of this header
 * itself says #define OWN_<function> (e.g. OWN_fmi2GetRealStatus), and one with variables of
 * a type #define HAS_INTEGER (HAS_BOOLEAN, HAS_STRING), defining fmi2Get/Set<Type>. */
#ifndef FMI2_COMMON_H
#define FMI2_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

typedef struct {
    fmi2CallbackFunctions callbacks;
    char *name;  /* a copy of the instance name */
} Fmi2Base;

static fmi2Component new_instance(void);  /* each FMU's: calloc of its instance struct */
static void set_defaults(fmi2Component c);  /* each FMU's: its values after instantiation and Reset */

static inline void fmi2_log(const fmi2CallbackFunctions *callbacks, fmi2String name, fmi2Status status,
                            const char *category, const char *message) {
    if (callbacks->logger) callbacks->logger(callbacks->componentEnvironment, name, status, category, message);
}

static inline void log_message(fmi2Component c, fmi2Status status, const char *category, const char *message) {
    Fmi2Base *base = c;
    fmi2_log(&base->callbacks, base->name, status, category, message);
}

static inline fmi2Status refuse(fmi2Component c, const char *message) {
    log_message(c, fmi2Error, "logStatusError", message);
    return fmi2Error;
}

static inline fmi2Status unsupported(fmi2Component c, const char *function) {
    char message[128];
    snprintf(message, sizeof message, "%s is not supported by this FMU", function);
    return refuse(c, message);
}
#define UNSUPPORTED { return unsupported(c, __func__); }
#define NO_VARIABLES(type) { return n ? refuse(c, "no " type " variables") : fmi2OK; }

/* A co-simulation instance with its defaults (NULL for any other type), and its end */
static inline fmi2Component fmi2_new(fmi2Type type, fmi2String name, const fmi2CallbackFunctions *callbacks) {
    if (type != fmi2CoSimulation) return NULL;
    Fmi2Base *base = new_instance();
    base->callbacks = *callbacks;
    base->name = strdup(name ? name : "");
    set_defaults(base);
    return base;
}

static inline void fmi2_free(fmi2Component c) {
    Fmi2Base *base = c;
    if (base) free(base->name);
    free(base);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

#ifndef OWN_fmi2Instantiate
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    return fmi2_new(type, name, callbacks);
}
#endif
#ifndef OWN_fmi2FreeInstance
void fmi2FreeInstance(fmi2Component c) { fmi2_free(c); }
#endif

#ifndef OWN_fmi2SetupExperiment
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) { return fmi2OK; }
#endif
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
#ifndef OWN_fmi2ExitInitializationMode
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
#endif
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
#ifndef OWN_fmi2Reset
fmi2Status fmi2Reset(fmi2Component c) { set_defaults(c); return fmi2OK; }
#endif

#ifndef HAS_INTEGER
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) NO_VARIABLES("Integer")
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) NO_VARIABLES("Integer")
#endif
#ifndef HAS_BOOLEAN
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) NO_VARIABLES("Boolean")
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) NO_VARIABLES("Boolean")
#endif
#ifndef HAS_STRING
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) NO_VARIABLES("String")
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) NO_VARIABLES("String")
#endif

/* doStep is synchronous, and the FMUs can neither roll back nor interpolate */
fmi2Status fmi2CancelStep(fmi2Component c) UNSUPPORTED
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) UNSUPPORTED
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) UNSUPPORTED
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) UNSUPPORTED
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *n) UNSUPPORTED
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte b[], size_t n) UNSUPPORTED
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *st) UNSUPPORTED
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) UNSUPPORTED
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) UNSUPPORTED
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) UNSUPPORTED
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) UNSUPPORTED
#ifndef OWN_fmi2GetRealStatus
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) UNSUPPORTED
#endif
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) UNSUPPORTED
#ifndef OWN_fmi2GetBooleanStatus
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) UNSUPPORTED
#endif
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) UNSUPPORTED

#endif
