/* What the FMI 3.0 co-simulation test FMUs of this folder (no Event Mode) share; each one's .c
 * includes it. Every FMU's instance struct starts with an Fmi3Base (the host's logger, the mode
 * and the time), so that log_message() and refuse() work for any fmi3Instance and the mode
 * changes are written once; fmi3_log() logs before there is an instance. Defined here: the FMI
 * functions the FMUs define alike (fmi3GetVersion, fmi3SetDebugLogging, instantiating, for
 * co-simulation without Event Mode only, and freeing, the mode changes, fmi3Reset),
 * fmi3Get/Set<Type> of a type without variables (an empty call is fine), and the functions
 * co-simulation without Event Mode does not need: they log "<function> is not supported by
 * this FMU" and return fmi3Error.
 * Each FMU defines new_instance() and set_defaults() (declared below), fmi3Get/Set of Float64,
 * Int32 and Boolean, and fmi3DoStep; one with String variables says #define HAS_STRING before
 * the #include and defines fmi3GetString and fmi3SetString. */
#ifndef FMI3_COMMON_H
#define FMI3_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

typedef enum { INSTANTIATED, INITIALIZATION, STEP, TERMINATED } Mode;

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback logMessage;
    Mode mode;
    double time;  /* the start time, then where the last step ended */
} Fmi3Base;

static fmi3Instance new_instance(void);  /* each FMU's: calloc of its instance struct */
static void set_defaults(fmi3Instance instance);  /* each FMU's: its values after instantiation and Reset */

static inline void fmi3_log(fmi3LogMessageCallback logMessage, fmi3InstanceEnvironment environment,
                            fmi3Status status, const char *category, const char *message) {
    if (logMessage) logMessage(environment, status, category, message);
}

static inline void log_message(fmi3Instance instance, fmi3Status status, const char *category, const char *message) {
    Fmi3Base *base = instance;
    if (base) fmi3_log(base->logMessage, base->environment, status, category, message);
}

static inline fmi3Status refuse(fmi3Instance instance, const char *message) {
    log_message(instance, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

static inline fmi3Status unsupported(fmi3Instance instance, const char *function) {
    char message[128];
    snprintf(message, sizeof message, "%s is not supported by this FMU", function);
    return refuse(instance, message);
}
#define UNSUPPORTED { return unsupported(instance, __func__); }
#define NO_SUCH_TYPE { return nvr ? unsupported(instance, __func__) : fmi3OK; }

/* every variable of these FMUs is a scalar: fmi3Get/Set<Type> refuse nValues != nvr with this */
static inline fmi3Status not_scalars(fmi3Instance instance, const char *function) {
    char message[128];
    snprintf(message, sizeof message, "%s: all variables are scalars", function);
    return refuse(instance, message);
}

static inline int before_step_mode(fmi3Instance instance) {
    Mode mode = ((Fmi3Base *)instance)->mode;
    return mode == INSTANTIATED || mode == INITIALIZATION;
}

static inline void reset(fmi3Instance instance) {
    Fmi3Base *base = instance;
    base->mode = INSTANTIATED;
    base->time = 0;
    set_defaults(instance);
}

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean on, size_t n, const fmi3String categories[]) { return fmi3OK; }

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                         fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference required[], size_t nRequired,
                                         fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    if (eventModeUsed) {
        fmi3_log(logMessage, environment, fmi3Error, "logStatusError", "this FMU has no Event Mode (hasEventMode=false)");
        return NULL;
    }
    Fmi3Base *base = new_instance();
    base->environment = environment;
    base->logMessage = logMessage;
    reset(base);
    return base;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                          fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage) {
    fmi3_log(logMessage, environment, fmi3Error, "logStatusError", "this FMU supports co-simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                               fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lock,
                                               fmi3UnlockPreemptionCallback unlock) {
    fmi3_log(logMessage, environment, fmi3Error, "logStatusError", "this FMU supports co-simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean tolDefined, fmi3Float64 tol, fmi3Float64 start,
                                       fmi3Boolean stopDefined, fmi3Float64 stop) {
    Fmi3Base *base = instance;
    if (base->mode != INSTANTIATED) return refuse(base, "fmi3EnterInitializationMode: not in Instantiated Mode");
    base->mode = INITIALIZATION;
    base->time = start;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Fmi3Base *base = instance;
    if (base->mode != INITIALIZATION) return refuse(base, "fmi3ExitInitializationMode: not in Initialization Mode");
    base->mode = STEP;  /* without Event Mode the FMU goes straight to Step Mode */
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return refuse(instance, "this FMU has no Event Mode (hasEventMode=false)"); }

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    Fmi3Base *base = instance;  /* there is no Event Mode to leave: accepted only where Step Mode holds already */
    return base->mode == STEP ? fmi3OK : refuse(base, "fmi3EnterStepMode: this FMU has no Event Mode");
}

fmi3Status fmi3Terminate(fmi3Instance instance) { ((Fmi3Base *)instance)->mode = TERMINATED; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance instance) { reset(instance); return fmi3OK; }

/* types the FMUs have no variables of */
fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float32 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int8 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetUInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt8 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetInt16(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int16 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetUInt16(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt16 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetUInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt32 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int64 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t sizes[], fmi3Binary v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock v[]) NO_SUCH_TYPE
fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float32 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int8 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetUInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt8 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetInt16(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int16 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetUInt16(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt16 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetUInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt32 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int64 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[], const fmi3Binary v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock v[]) NO_SUCH_TYPE
#ifndef HAS_STRING
fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String v[], size_t n) NO_SUCH_TYPE
#endif

/* not needed by co-simulation without Event Mode */
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference vr, size_t *n) UNSUPPORTED
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t elementsOfDependent[],
                                       fmi3ValueReference independents[], size_t elementsOfIndependents[],
                                       fmi3DependencyKind kinds[], size_t n) UNSUPPORTED
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state) UNSUPPORTED
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state) UNSUPPORTED
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state) UNSUPPORTED
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size) UNSUPPORTED
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte bytes[], size_t size) UNSUPPORTED
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte bytes[], size_t size, fmi3FMUState *state) UNSUPPORTED
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) UNSUPPORTED
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) UNSUPPORTED
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) UNSUPPORTED
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) UNSUPPORTED
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) UNSUPPORTED
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) UNSUPPORTED
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[]) UNSUPPORTED
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) UNSUPPORTED
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 intervals[]) UNSUPPORTED
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) UNSUPPORTED
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 shifts[]) UNSUPPORTED
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) UNSUPPORTED
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) UNSUPPORTED
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *needUpdate, fmi3Boolean *terminate,
                                    fmi3Boolean *nominalsChanged, fmi3Boolean *valuesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) UNSUPPORTED
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) UNSUPPORTED
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetPrior, fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminate) UNSUPPORTED
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) UNSUPPORTED
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 states[], size_t n) UNSUPPORTED
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t n) UNSUPPORTED
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 indicators[], size_t n) UNSUPPORTED
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 states[], size_t n) UNSUPPORTED
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t n) UNSUPPORTED
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) UNSUPPORTED
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) UNSUPPORTED
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t n) UNSUPPORTED
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clock, fmi3Float64 time) UNSUPPORTED

#endif
