/* An FMI 2.0 co-simulation FMU that asks the master to stop, like the Reference-FMUs' Stair:
 * it integrates x' = u (exact for an input held over the step) and keeps its own time t.
 * A step that would pass the parameter stop_at integrates only up to stop_at and returns
 * fmi2Discard; fmi2GetBooleanStatus(fmi2Terminated) is then fmi2True and
 * fmi2GetRealStatus(fmi2LastSuccessfulTime) is stop_at. Any later doStep is an error. */
#define OWN_fmi2SetupExperiment
#define OWN_fmi2GetRealStatus
#define OWN_fmi2GetBooleanStatus
#include "fmi2_common.h"

enum { VR_U, VR_X, VR_T, VR_STOP_AT };

typedef struct {
    Fmi2Base base;
    double u, x, t, stop_at;
    int terminated;
} Stopper;

static fmi2Component new_instance(void) { return calloc(1, sizeof(Stopper)); }

static void set_defaults(fmi2Component c) {
    Stopper *s = c;
    s->u = 0; s->x = 0; s->t = 0; s->stop_at = 0.35;
    s->terminated = 0;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    ((Stopper *)c)->t = start;
    return fmi2OK;
}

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

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    Stopper *s = c;
    if (k != fmi2LastSuccessfulTime) return refuse(s, "fmi2GetRealStatus knows only fmi2LastSuccessfulTime");
    *v = s->t;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    Stopper *s = c;
    if (k != fmi2Terminated) return refuse(s, "fmi2GetBooleanStatus knows only fmi2Terminated");
    *v = s->terminated ? fmi2True : fmi2False;
    return fmi2OK;
}
