/* An FMI 3.0 co-simulation FMU with direct feedthrough across types: a Float64 length a and an
 * Int32 count n give y = a n (m) and the Boolean big = |y| > 1, both computed when read, so they
 * follow every fmi3Set at once. No state, no Event Mode. Every function of fmi3Functions.h is
 * defined; the ones co-simulation without Event Mode does not need log an error and return fmi3Error. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi3Functions.h"

enum { VR_TIME, VR_A, VR_N, VR_Y, VR_BIG };
typedef enum { INSTANTIATED, INITIALIZATION, STEP, TERMINATED } Mode;

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback logMessage;
    Mode mode;
    double time, a;
    int n;
} Ports3;

static fmi3Status refuse(Ports3 *p, const char *message) {
    if (p && p->logMessage) p->logMessage(p->environment, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

static fmi3Status unsupported(fmi3Instance instance, const char *function) {
    char message[128];
    snprintf(message, sizeof message, "%s is not supported by this FMU", function);
    return refuse(instance, message);
}
#define UNSUPPORTED { return unsupported(instance, __func__); }
#define NO_SUCH_TYPE { return nvr ? unsupported(instance, __func__) : fmi3OK; }  /* no variables of this type */

static void set_defaults(Ports3 *p) {
    p->mode = INSTANTIATED;
    p->time = 0; p->a = 0; p->n = 2;
}

static double y_of(const Ports3 *p) { return p->a * p->n; }

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean on, size_t n, const fmi3String categories[]) { return fmi3OK; }

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                         fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference required[], size_t nRequired,
                                         fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    if (eventModeUsed) {
        if (logMessage) logMessage(environment, fmi3Error, "logStatusError", "this FMU has no Event Mode (hasEventMode=false)");
        return NULL;
    }
    Ports3 *p = calloc(1, sizeof(Ports3));
    p->environment = environment;
    p->logMessage = logMessage;
    set_defaults(p);
    return p;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                          fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage) {
    if (logMessage) logMessage(environment, fmi3Error, "logStatusError", "this FMU supports co-simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                               fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lock,
                                               fmi3UnlockPreemptionCallback unlock) {
    if (logMessage) logMessage(environment, fmi3Error, "logStatusError", "this FMU supports co-simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean tolDefined, fmi3Float64 tol, fmi3Float64 start,
                                       fmi3Boolean stopDefined, fmi3Float64 stop) {
    Ports3 *p = instance;
    if (p->mode != INSTANTIATED) return refuse(p, "fmi3EnterInitializationMode: not in Instantiated Mode");
    p->mode = INITIALIZATION;
    p->time = start;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Ports3 *p = instance;
    if (p->mode != INITIALIZATION) return refuse(p, "fmi3ExitInitializationMode: not in Initialization Mode");
    p->mode = STEP;  /* without Event Mode the FMU goes straight to Step Mode */
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return refuse(instance, "this FMU has no Event Mode (hasEventMode=false)"); }

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    Ports3 *p = instance;  /* there is no Event Mode to leave: accepted only where Step Mode holds already */
    return p->mode == STEP ? fmi3OK : refuse(p, "fmi3EnterStepMode: this FMU has no Event Mode");
}

fmi3Status fmi3Terminate(fmi3Instance instance) { ((Ports3 *)instance)->mode = TERMINATED; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance instance) { set_defaults(instance); return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nValues) {
    Ports3 *p = instance;
    if (nValues != nvr) return refuse(p, "fmi3GetFloat64: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
            case VR_TIME: values[i] = p->time; break;
            case VR_A: values[i] = p->a; break;
            case VR_Y: values[i] = y_of(p); break;
            default: return refuse(p, "no such Float64");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[], size_t nValues) {
    Ports3 *p = instance;
    if (nValues != nvr) return refuse(p, "fmi3SetFloat64: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_A) return refuse(p, "Float64 not settable");
        p->a = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[], size_t nValues) {
    Ports3 *p = instance;
    if (nValues != nvr) return refuse(p, "fmi3GetInt32: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_N) return refuse(p, "no such Int32");
        values[i] = p->n;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[], size_t nValues) {
    Ports3 *p = instance;
    if (nValues != nvr) return refuse(p, "fmi3SetInt32: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_N) return refuse(p, "Int32 not settable");
        p->n = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[], size_t nValues) {
    Ports3 *p = instance;
    if (nValues != nvr) return refuse(p, "fmi3GetBoolean: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_BIG) return refuse(p, "no such Boolean");
        values[i] = fabs(y_of(p)) > 1;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[], size_t nValues) {
    return nvr ? refuse(instance, "Boolean not settable: big is a calculated output") : fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Ports3 *p = instance;
    if (p->mode != STEP) return refuse(p, "fmi3DoStep: not in Step Mode");
    if (!(h > 0)) return refuse(p, "the step must be positive");
    p->time = t + h;  /* nothing to integrate: the outputs are functions of the inputs */
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = p->time;
    return fmi3OK;
}

/* not needed by co-simulation without Event Mode, or types this FMU has no variables of (String too) */
fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float32 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int8 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetUInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt8 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetInt16(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int16 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetUInt16(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt16 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetUInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt32 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int64 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String v[], size_t n) NO_SUCH_TYPE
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
fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[], const fmi3Binary v[], size_t n) NO_SUCH_TYPE
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock v[]) NO_SUCH_TYPE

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
