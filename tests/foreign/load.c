/* An FMI 2.0 co-simulation FMU that takes the same quantity in different units: a rotating
 * inertia J with viscous damping b driven by torque (N.m) plus torque_mNm (mN.m, factor 0.001),
 *     omega' = (torque + 0.001 torque_mNm) / J - b omega   (exact for inputs held over the step)
 * and a temperature in degC (offset 273.15) passed through in K: temperature_K = temperature + 273.15. */
#include <math.h>
#include "fmi2_common.h"

enum { VR_TORQUE, VR_TORQUE_MNM, VR_TEMPERATURE, VR_OMEGA, VR_TEMPERATURE_K, VR_J, VR_B };

typedef struct {
    Fmi2Base base;
    double torque, torque_mNm, temperature, omega, J, b;
} Load;

static fmi2Component new_instance(void) { return calloc(1, sizeof(Load)); }

static void set_defaults(fmi2Component c) {
    Load *l = c;
    l->torque = 0; l->torque_mNm = 0; l->temperature = 20;
    l->omega = 0; l->J = 0.01; l->b = 1;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Load *l = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_TORQUE: value[i] = l->torque; break;
            case VR_TORQUE_MNM: value[i] = l->torque_mNm; break;
            case VR_TEMPERATURE: value[i] = l->temperature; break;
            case VR_OMEGA: value[i] = l->omega; break;
            case VR_TEMPERATURE_K: value[i] = l->temperature + 273.15; break;
            case VR_J: value[i] = l->J; break;
            case VR_B: value[i] = l->b; break;
            default: return refuse(l, "no such Real");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Load *l = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_TORQUE: l->torque = value[i]; break;
            case VR_TORQUE_MNM: l->torque_mNm = value[i]; break;
            case VR_TEMPERATURE: l->temperature = value[i]; break;
            case VR_OMEGA: l->omega = value[i]; break;  /* initial="exact": a start value may be set */
            case VR_J:
                if (!(value[i] > 0)) return refuse(l, "J must be positive");
                l->J = value[i];
                break;
            case VR_B:
                if (!(value[i] >= 0)) return refuse(l, "b must not be negative");
                l->b = value[i];
                break;
            default: return refuse(l, "Real not settable");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Load *l = c;
    if (!(h > 0)) return refuse(l, "the step must be positive");
    double accel = (l->torque + 0.001 * l->torque_mNm) / l->J;  /* rad/s2 */
    double gain = l->b > 0 ? -expm1(-l->b * h) / l->b : h;      /* integral of exp(-b s) over the step */
    l->omega = l->omega * exp(-l->b * h) + accel * gain;
    return fmi2OK;
}
