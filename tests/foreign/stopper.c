/* An FMI 2.0 co-simulation FMU that asks the master to stop, like the Reference-FMUs' Stair:
 * it integrates x' = u (exact for an input held over the step) and keeps its own time t.
 * A step that would pass the parameter stop_at integrates only up to stop_at and returns
 * fmi2Discard; fmi2GetBooleanStatus(fmi2Terminated) is then fmi2True and
 * fmi2GetRealStatus(fmi2LastSuccessfulTime) is stop_at. Any later doStep is an error. */
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

enum { VR_U, VR_X, VR_T, VR_STOP_AT };

typedef struct {
    fmi2CallbackFunctions callbacks;
    char *name;
    double u, x, t, stop_at;
    int terminated;
} Stopper;

static void log_message(Stopper *s, fmi2Status status, const char *category, const char *message) {
    if (s->callbacks.logger) s->callbacks.logger(s->callbacks.componentEnvironment, s->name, status, category, message);
}

static fmi2Status refuse(Stopper *s, const char *message) {
    log_message(s, fmi2Error, "logStatusError", message);
    return fmi2Error;
}

static void set_defaults(Stopper *s) {
    s->u = 0; s->x = 0; s->t = 0; s->stop_at = 0.35;
    s->terminated = 0;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != fmi2CoSimulation) return NULL;
    Stopper *s = calloc(1, sizeof(Stopper));
    s->callbacks = *callbacks;
    s->name = strdup(name ? name : "stopper");
    set_defaults(s);
    return s;
}

void fmi2FreeInstance(fmi2Component c) {
    Stopper *s = c;
    if (s) free(s->name);
    free(s);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    ((Stopper *)c)->t = start;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { set_defaults(c); return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Stopper *s = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_U: value[i] = s->u; break;
            case VR_X: value[i] = s->x; break;
            case VR_T: value[i] = s->t; break;
            case VR_STOP_AT: value[i] = s->stop_at; break;
            default: return refuse(s, "no such Real");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Stopper *s = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_U: s->u = value[i]; break;
            case VR_X: s->x = value[i]; break;  /* initial="exact": a start value may be set */
            case VR_T: s->t = value[i]; break;
            case VR_STOP_AT: s->stop_at = value[i]; break;
            default: return refuse(s, "no such Real");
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
    Stopper *s = c;
    if (s->terminated) return refuse(s, "doStep after stop_at: the simulation was terminated");
    if (!(h > 0)) return refuse(s, "the step must be positive");
    if (t + h > s->stop_at + 1e-12) {
        double reach = s->stop_at > t ? s->stop_at - t : 0;
        s->x += s->u * reach;
        s->t = s->stop_at;
        s->terminated = 1;
        log_message(s, fmi2OK, "logEvents", "stop_at reached");
        return fmi2Discard;
    }
    s->x += s->u * h;
    s->t = t + h;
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
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { return refuse(c, "fmi2GetStatus: doStep is synchronous"); }

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    Stopper *s = c;
    if (k != fmi2LastSuccessfulTime) return refuse(s, "fmi2GetRealStatus knows only fmi2LastSuccessfulTime");
    *v = s->t;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { return refuse(c, "no Integer status"); }

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    Stopper *s = c;
    if (k != fmi2Terminated) return refuse(s, "fmi2GetBooleanStatus knows only fmi2Terminated");
    *v = s->terminated ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { return refuse(c, "no String status"); }
