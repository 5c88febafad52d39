/* A small FMI 2.0 co-simulation FMU written against the standard's headers, to prove
 * that the singletrack master is generic. A first-order low-pass filter
 *     T y' = u - y     (exact for an input held over the step)
 * plus a direct-feedthrough gain y_gain = k u, and an Integer input that freezes the
 * filter. It cannot get or set its state (canGetAndSetFMUstate="false"). */
#include <math.h>
#define OWN_fmi2ExitInitializationMode
#define HAS_INTEGER
#include "fmi2_common.h"

enum { VR_U, VR_Y, VR_T, VR_K, VR_Y_GAIN, VR_ENABLE };

typedef struct {
    Fmi2Base base;
    double u, y, T, k;
    int enable;
} Filter;

static fmi2Component new_instance(void) { return calloc(1, sizeof(Filter)); }

static void set_defaults(fmi2Component c) {
    Filter *f = c;
    f->T = 0.05; f->k = 2.0; f->enable = 1;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Filter *f = c;
    return f->T > 0 ? fmi2OK : refuse(f, "T must be positive");
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Filter *f = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_U: value[i] = f->u; break;
            case VR_Y: value[i] = f->y; break;
            case VR_T: value[i] = f->T; break;
            case VR_K: value[i] = f->k; break;
            case VR_Y_GAIN: value[i] = f->k * f->u; break;
            default: return refuse(f, "no such Real");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Filter *f = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_U: f->u = value[i]; break;
            case VR_Y: f->y = value[i]; break;
            case VR_T: f->T = value[i]; break;
            case VR_K: f->k = value[i]; break;
            default: return refuse(f, "Real not settable");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    Filter *f = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_ENABLE) return refuse(f, "no such Integer");
        value[i] = f->enable;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    Filter *f = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_ENABLE) return refuse(f, "no such Integer");
        f->enable = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Filter *f = c;
    if (!(h > 0)) return refuse(f, "the step must be positive");
    if (f->enable) f->y = f->u + (f->y - f->u) * exp(-h / f->T);
    return fmi2OK;
}
