/* An FMI 2.0 co-simulation FMU whose units are declared by their definitions: a motor
 * constant turns a current (A) into a torque tau = k_t current (N*m, direct feedthrough), and
 * angle (deg, BaseUnit rad with a factor) integrates tau read as a rate, angle' = tau numerically
 * (exact for an input held over the step). It declares canHandleVariableCommunicationStepSize=
 * "false": a doStep whose h differs from the first step's h (relative 1e-9) is an error. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

enum { VR_CURRENT, VR_K_T, VR_TAU, VR_ANGLE };

typedef struct {
    fmi2CallbackFunctions callbacks;
    char *name;
    double current, k_t, angle;
    double h;  /* the communication step size, fixed by the first doStep; 0 before it */
} Torque;

static fmi2Status refuse(Torque *q, const char *message) {
    q->callbacks.logger(q->callbacks.componentEnvironment, q->name, fmi2Error, "logStatusError", message);
    return fmi2Error;
}

static void set_defaults(Torque *q) {
    q->current = 0; q->k_t = 0.5; q->angle = 0;
    q->h = 0;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != fmi2CoSimulation) return NULL;
    Torque *q = calloc(1, sizeof(Torque));
    q->callbacks = *callbacks;
    q->name = strdup(name ? name : "torque");
    set_defaults(q);
    return q;
}

void fmi2FreeInstance(fmi2Component c) {
    Torque *q = c;
    if (q) free(q->name);
    free(q);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) { return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { set_defaults(c); return fmi2OK; }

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

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { return n ? refuse(c, "no Integer variables") : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? refuse(c, "no Integer variables") : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? refuse(c, "no Boolean variables") : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? refuse(c, "no Boolean variables") : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? refuse(c, "no String variables") : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? refuse(c, "no String variables") : fmi2OK; }

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Torque *q = c;
    if (!(h > 0)) return refuse(q, "the step must be positive");
    if (q->h == 0) q->h = h;
    if (fabs(h - q->h) > 1e-9 * q->h) return refuse(q, "the communication step size must not change");
    q->angle += q->k_t * q->current * h;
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
