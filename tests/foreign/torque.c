/* An FMI 2.0 co-simulation FMU whose units are declared by their definitions: a motor
 * constant turns a current (A) into a torque tau = k_t current (N*m, direct feedthrough), and
 * angle (deg, BaseUnit rad with a factor) integrates tau read as a rate, angle' = tau numerically
 * (exact for an input held over the step). It declares canHandleVariableCommunicationStepSize=
 * "false": a doStep whose h differs from the first step's h (relative 1e-9) is an error. */
#include <math.h>
#include "fmi2_common.h"

enum { VR_CURRENT, VR_K_T, VR_TAU, VR_ANGLE };

typedef struct {
    Fmi2Base base;
    double current, k_t, angle;
    double h;  /* the communication step size, fixed by the first doStep; 0 before it */
} Torque;

static fmi2Component new_instance(void) { return calloc(1, sizeof(Torque)); }

static void set_defaults(fmi2Component c) {
    Torque *q = c;
    q->current = 0; q->k_t = 0.5; q->angle = 0;
    q->h = 0;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Torque *q = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_CURRENT: value[i] = q->current; break;
            case VR_K_T: value[i] = q->k_t; break;
            case VR_TAU: value[i] = q->k_t * q->current; break;
            case VR_ANGLE: value[i] = q->angle; break;
            default: return refuse(q, "no such Real");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Torque *q = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_CURRENT: q->current = value[i]; break;
            case VR_K_T:
                if (!(value[i] >= 0 && value[i] <= 2)) return refuse(q, "k_t must be in [0, 2] N*m/A");
                q->k_t = value[i];
                break;
            case VR_ANGLE: q->angle = value[i]; break;  /* initial="exact": a start value may be set */
            default: return refuse(q, "Real not settable");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Torque *q = c;
    if (!(h > 0)) return refuse(q, "the step must be positive");
    if (q->h == 0) q->h = h;
    if (fabs(h - q->h) > 1e-9 * q->h) return refuse(q, "the communication step size must not change");
    q->angle += q->k_t * q->current * h;
    return fmi2OK;
}
