/* An FMI 3.0 co-simulation FMU (no Event Mode) with Float64, Int32, Boolean and String ports
 * that asks the master to stop, like the Reference-FMUs' Stair:
 *     x' = sign u  unless hold   (exact for inputs held over the step),  positive = x > 0,
 *     steps = number of doSteps,  label_out = label + "/3"
 * A step that would pass the parameter stop_at integrates only up to stop_at and returns fmi3OK
 * with *terminateSimulation = fmi3True and *lastSuccessfulTime = stop_at; later doSteps are
 * errors. Every function of fmi3Functions.h is defined; the ones co-simulation without Event
 * Mode does not need log an error and return fmi3Error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

enum { VR_TIME, VR_U, VR_X, VR_STEPS, VR_POSITIVE, VR_LABEL, VR_LABEL_OUT, VR_SIGN, VR_HOLD, VR_STOP_AT };
typedef enum { INSTANTIATED, INITIALIZATION, STEP, TERMINATED } Mode;
#define LABEL_SIZE 256

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback logMessage;
    Mode mode;
    int stopped;  /* stop_at was reached */
    double time, u, x, stop_at;
    int steps, sign, hold;
    char label[LABEL_SIZE], label_out[LABEL_SIZE + 2];  /* owned by the FMU: label + "/3" */
} Counter;

static void log_message(Counter *c, fmi3Status status, const char *category, const char *message) {
    if (c && c->logMessage) c->logMessage(c->environment, status, category, message);
}

static fmi3Status refuse(Counter *c, const char *message) {
    log_message(c, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

static fmi3Status unsupported(fmi3Instance instance, const char *function) {
    char message[128];
    snprintf(message, sizeof message, "%s is not supported by this FMU", function);
    return refuse(instance, message);
}
#define UNSUPPORTED { return unsupported(instance, __func__); }
#define NO_SUCH_TYPE { return nvr ? unsupported(instance, __func__) : fmi3OK; }  /* no variables of this type */

static void set_defaults(Counter *c) {
    c->mode = INSTANTIATED; c->stopped = 0;
    c->time = 0; c->u = 0; c->x = 0; c->stop_at = 0.35;
    c->steps = 0; c->sign = 1; c->hold = 0;
    strcpy(c->label, "counter");
    snprintf(c->label_out, sizeof c->label_out, "%s/3", c->label);
}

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
    Counter *c = calloc(1, sizeof(Counter));
    c->environment = environment;
    c->logMessage = logMessage;
    set_defaults(c);
    return c;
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
    Counter *c = instance;
    if (c->mode != INSTANTIATED) return refuse(c, "fmi3EnterInitializationMode: not in Instantiated Mode");
    c->mode = INITIALIZATION;
    c->time = start;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Counter *c = instance;
    if (c->mode != INITIALIZATION) return refuse(c, "fmi3ExitInitializationMode: not in Initialization Mode");
    c->mode = STEP;  /* without Event Mode the FMU goes straight to Step Mode */
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return refuse(instance, "this FMU has no Event Mode (hasEventMode=false)"); }

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    Counter *c = instance;  /* there is no Event Mode to leave: accepted only where Step Mode holds already */
    return c->mode == STEP ? fmi3OK : refuse(c, "fmi3EnterStepMode: this FMU has no Event Mode");
}

fmi3Status fmi3Terminate(fmi3Instance instance) { ((Counter *)instance)->mode = TERMINATED; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance instance) { set_defaults(instance); return fmi3OK; }

static int before_step_mode(Counter *c) { return c->mode == INSTANTIATED || c->mode == INITIALIZATION; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nValues) {
    Counter *c = instance;
    if (nValues != nvr) return refuse(c, "fmi3GetFloat64: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
            case VR_TIME: values[i] = c->time; break;
            case VR_U: values[i] = c->u; break;
            case VR_X: values[i] = c->x; break;
            case VR_STOP_AT: values[i] = c->stop_at; break;
            default: return refuse(c, "no such Float64");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[], size_t nValues) {
    Counter *c = instance;
    if (nValues != nvr) return refuse(c, "fmi3SetFloat64: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
            case VR_U: c->u = values[i]; break;
            case VR_STOP_AT: c->stop_at = values[i]; break;
            case VR_X:  /* initial="exact": a start value may be set before Step Mode */
                if (!before_step_mode(c)) return refuse(c, "x is an output");
                c->x = values[i];
                break;
            default: return refuse(c, "Float64 not settable");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[], size_t nValues) {
    Counter *c = instance;
    if (nValues != nvr) return refuse(c, "fmi3GetInt32: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
            case VR_STEPS: values[i] = c->steps; break;
            case VR_SIGN: values[i] = c->sign; break;
            default: return refuse(c, "no such Int32");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[], size_t nValues) {
    Counter *c = instance;
    if (nValues != nvr) return refuse(c, "fmi3SetInt32: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
            case VR_SIGN: c->sign = values[i]; break;
            case VR_STEPS:
                if (!before_step_mode(c)) return refuse(c, "steps is an output");
                c->steps = values[i];
                break;
            default: return refuse(c, "Int32 not settable");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[], size_t nValues) {
    Counter *c = instance;
    if (nValues != nvr) return refuse(c, "fmi3GetBoolean: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
            case VR_POSITIVE: values[i] = c->x > 0; break;
            case VR_HOLD: values[i] = c->hold; break;
            default: return refuse(c, "no such Boolean");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[], size_t nValues) {
    Counter *c = instance;
    if (nValues != nvr) return refuse(c, "fmi3SetBoolean: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
            case VR_HOLD: c->hold = values[i]; break;
            case VR_POSITIVE:  /* initial="exact", but always x > 0: accepted before Step Mode, not stored */
                if (!before_step_mode(c)) return refuse(c, "positive is an output");
                break;
            default: return refuse(c, "Boolean not settable");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String values[], size_t nValues) {
    Counter *c = instance;
    if (nValues != nvr) return refuse(c, "fmi3GetString: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
            case VR_LABEL: values[i] = c->label; break;
            case VR_LABEL_OUT: values[i] = c->label_out; break;
            default: return refuse(c, "no such String");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[], size_t nValues) {
    Counter *c = instance;
    if (nValues != nvr) return refuse(c, "fmi3SetString: all variables are scalars");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_LABEL) return refuse(c, "String not settable");
        if (!before_step_mode(c)) return refuse(c, "label is a fixed parameter");
        if (!values[i] || strlen(values[i]) >= LABEL_SIZE) return refuse(c, "label must be a string of at most 255 bytes");
        strcpy(c->label, values[i]);
        snprintf(c->label_out, sizeof c->label_out, "%s/3", c->label);
    }
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Counter *c = instance;
    if (c->mode != STEP) return refuse(c, "fmi3DoStep: not in Step Mode");
    if (c->stopped) return refuse(c, "doStep after stop_at: the simulation was terminated");
    if (!(h > 0)) return refuse(c, "the step must be positive");
    double end = t + h;
    int stopping = end > c->stop_at + 1e-12;
    if (stopping) end = c->stop_at > t ? c->stop_at : t;
    if (!c->hold) c->x += c->sign * c->u * (end - t);
    c->steps++;
    c->time = end;
    *eventHandlingNeeded = fmi3False;
    *earlyReturn = fmi3False;
    *terminateSimulation = stopping ? fmi3True : fmi3False;
    *lastSuccessfulTime = stopping ? c->stop_at : end;
    if (stopping) {
        c->stopped = 1;
        log_message(c, fmi3OK, "logEvents", "stop_at reached");
    }
    return fmi3OK;
}

/* not needed by co-simulation without Event Mode, or types this FMU has no variables of */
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
