/* An FMI 3.0 co-simulation FMU with direct feedthrough across types: a Float64 length a and an
 * Int32 count n give y = a n (m) and the Boolean big = |y| > 1, both computed when read, so they
 * follow every fmi3Set at once. No state, no Event Mode. fmi3_common.h defines the functions of
 * fmi3Functions.h it does not: the ones co-simulation without Event Mode does not need log an error
 * and return fmi3Error. */
#include <math.h>
#include "fmi3_common.h"

enum { VR_TIME, VR_A, VR_N, VR_Y, VR_BIG };

typedef struct {
    Fmi3Base base;
    double a;
    int n;
} Ports3;

static fmi3Instance new_instance(void) { return calloc(1, sizeof(Ports3)); }

static void set_defaults(fmi3Instance instance) {
    Ports3 *p = instance;
    p->a = 0; p->n = 2;
}

static double y_of(const Ports3 *p) { return p->a * p->n; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nValues) {
    Ports3 *p = instance;
    if (nValues != nvr) return not_scalars(p, __func__);
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
            case VR_TIME: values[i] = p->base.time; break;
            case VR_A: values[i] = p->a; break;
            case VR_Y: values[i] = y_of(p); break;
            default: return refuse(p, "no such Float64");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[], size_t nValues) {
    Ports3 *p = instance;
    if (nValues != nvr) return not_scalars(p, __func__);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_A) return refuse(p, "Float64 not settable");
        p->a = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[], size_t nValues) {
    Ports3 *p = instance;
    if (nValues != nvr) return not_scalars(p, __func__);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_N) return refuse(p, "no such Int32");
        values[i] = p->n;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[], size_t nValues) {
    Ports3 *p = instance;
    if (nValues != nvr) return not_scalars(p, __func__);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_N) return refuse(p, "Int32 not settable");
        p->n = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[], size_t nValues) {
    Ports3 *p = instance;
    if (nValues != nvr) return not_scalars(p, __func__);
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
    if (p->base.mode != STEP) return refuse(p, "fmi3DoStep: not in Step Mode");
    if (!(h > 0)) return refuse(p, "the step must be positive");
    p->base.time = t + h;  /* nothing to integrate: the outputs are functions of the inputs */
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = p->base.time;
    return fmi3OK;
}
