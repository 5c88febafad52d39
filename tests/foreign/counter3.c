/* An FMI 3.0 co-simulation FMU (no Event Mode) with Float64, Int32, Boolean and String ports
 * that asks the master to stop, like the Reference-FMUs' Stair:
 *     x' = sign u  unless hold   (exact for inputs held over the step),  positive = x > 0,
 *     steps = number of doSteps,  label_out = label + "/3"
 * A step that would pass the parameter stop_at integrates only up to stop_at and returns fmi3OK
 * with *terminateSimulation = fmi3True and *lastSuccessfulTime = stop_at; later doSteps are
 * errors. fmi3_common.h defines the functions of fmi3Functions.h it does not: the ones co-simulation
 * without Event Mode does not need log an error and return fmi3Error. */
#define HAS_STRING
#include "fmi3_common.h"

enum { VR_TIME, VR_U, VR_X, VR_STEPS, VR_POSITIVE, VR_LABEL, VR_LABEL_OUT, VR_SIGN, VR_HOLD, VR_STOP_AT };
#define LABEL_SIZE 256

typedef struct {
    Fmi3Base base;
    int stopped;  /* stop_at was reached */
    double u, x, stop_at;
    int steps, sign, hold;
    char label[LABEL_SIZE], label_out[LABEL_SIZE + 2];  /* owned by the FMU: label + "/3" */
} Counter;

static fmi3Instance new_instance(void) { return calloc(1, sizeof(Counter)); }

static void set_defaults(fmi3Instance instance) {
    Counter *c = instance;
    c->stopped = 0;
    c->u = 0; c->x = 0; c->stop_at = 0.35;
    c->steps = 0; c->sign = 1; c->hold = 0;
    strcpy(c->label, "counter");
    snprintf(c->label_out, sizeof c->label_out, "%s/3", c->label);
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nValues) {
    Counter *c = instance;
    if (nValues != nvr) return not_scalars(c, __func__);
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
            case VR_TIME: values[i] = c->base.time; break;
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
    if (nValues != nvr) return not_scalars(c, __func__);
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
    if (nValues != nvr) return not_scalars(c, __func__);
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
    if (nValues != nvr) return not_scalars(c, __func__);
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
    if (nValues != nvr) return not_scalars(c, __func__);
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
    if (nValues != nvr) return not_scalars(c, __func__);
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
    if (nValues != nvr) return not_scalars(c, __func__);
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
    if (nValues != nvr) return not_scalars(c, __func__);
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
    if (c->base.mode != STEP) return refuse(c, "fmi3DoStep: not in Step Mode");
    if (c->stopped) return refuse(c, "doStep after stop_at: the simulation was terminated");
    if (!(h > 0)) return refuse(c, "the step must be positive");
    double end = t + h;
    int stopping = end > c->stop_at + 1e-12;
    if (stopping) end = c->stop_at > t ? c->stop_at : t;
    if (!c->hold) c->x += c->sign * c->u * (end - t);
    c->steps++;
    c->base.time = end;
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
