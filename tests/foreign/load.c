/* An FMI 2.0 co-simulation FMU that takes the same quantity in different units: a rotating
 * inertia J with viscous damping b driven by torque (N.m) plus torque_mNm (mN.m, factor 0.001),
 *     omega' = (torque + 0.001 torque_mNm) / J - b omega   (exact for inputs held over the step)
 * and a temperature in degC (offset 273.15) passed through in K: temperature_K = temperature + 273.15. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

enum { VR_TORQUE, VR_TORQUE_MNM, VR_TEMPERATURE, VR_OMEGA, VR_TEMPERATURE_K, VR_J, VR_B };

typedef struct {
    fmi2CallbackFunctions callbacks;
    char *name;
    double torque, torque_mNm, temperature, omega, J, b;
} Load;

static fmi2Status refuse(Load *l, const char *message) {
    l->callbacks.logger(l->callbacks.componentEnvironment, l->name, fmi2Error, "logStatusError", message);
    return fmi2Error;
}

static void set_defaults(Load *l) {
    l->torque = 0; l->torque_mNm = 0; l->temperature = 20;
    l->omega = 0; l->J = 0.01; l->b = 1;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != fmi2CoSimulation) return NULL;
    Load *l = calloc(1, sizeof(Load));
    l->callbacks = *callbacks;
    l->name = strdup(name ? name : "load");
    set_defaults(l);
    return l;
}

void fmi2FreeInstance(fmi2Component c) {
    Load *l = c;
    if (l) free(l->name);
    free(l);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) { return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { set_defaults(c); return fmi2OK; }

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

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { return n ? refuse(c, "no Integer variables") : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? refuse(c, "no Integer variables") : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? refuse(c, "no Boolean variables") : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? refuse(c, "no Boolean variables") : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? refuse(c, "no String variables") : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? refuse(c, "no String variables") : fmi2OK; }

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Load *l = c;
    if (!(h > 0)) return refuse(l, "the step must be positive");
    double accel = (l->torque + 0.001 * l->torque_mNm) / l->J;  /* rad/s2 */
    double gain = l->b > 0 ? -expm1(-l->b * h) / l->b : h;      /* integral of exp(-b s) over the step */
    l->omega = l->omega * exp(-l->b * h) + accel * gain;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return refuse(c, "fmi2CancelStep: doStep is synchronous"); }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) { return refuse(c, "canGetAndSetFMUstate is false"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) { return refuse(c, "canGetAndSetFMUstate is false"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) { return refuse(c, "canGetAndSetFMUstate is false"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *n) { return refuse(c, "canSerializeFMUstate is false"); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte b[], size_t n) { return refuse(c, "canSerializeFMUstate is false"); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *st) { return refuse(c, "canSerializeFMUstate is false"); }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) { return refuse(c, "no directional derivatives"); }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) { return refuse(c, "cannot interpolate inputs"); }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) { return refuse(c, "no output derivatives"); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { return refuse(c, "no status: doStep is synchronous"); }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) { return refuse(c, "no status: doStep is synchronous"); }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { return refuse(c, "no status: doStep is synchronous"); }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) { return refuse(c, "no status: doStep is synchronous"); }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { return refuse(c, "no status: doStep is synchronous"); }
