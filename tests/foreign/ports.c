/* An FMI 2.0 co-simulation FMU with one port of every FMI 2.0 type, all direct feedthrough:
 *     n_out = 2 n_in,  on_out = !on_in,  mode_out = mode_in (Enumeration Mode: off, slow, fast),
 *     label_out = label_in + "!",  speed = scale * (on_in ? mode_in * n_in : 0)
 * The outputs are recomputed whenever an input is set and at every doStep. It declares
 * canBeInstantiatedOnlyOncePerProcess="true": a second fmi2Instantiate while one instance
 * lives logs "only one instance per process" and returns NULL. */
#define OWN_fmi2Instantiate
#define OWN_fmi2FreeInstance
#define OWN_fmi2ExitInitializationMode
#define HAS_INTEGER
#define HAS_BOOLEAN
#define HAS_STRING
#include "fmi2_common.h"

enum { VR_N_IN, VR_N_OUT, VR_ON_IN, VR_ON_OUT, VR_MODE_IN, VR_MODE_OUT, VR_LABEL_IN, VR_LABEL_OUT, VR_SPEED, VR_SCALE };
enum { MODE_OFF = 1, MODE_SLOW, MODE_FAST };
#define LABEL_SIZE 256

typedef struct {
    Fmi2Base base;
    int initialized;
    int n_in, n_out, on_in, on_out, mode_in, mode_out;
    char label_in[LABEL_SIZE], label_out[LABEL_SIZE + 1];  /* owned by the FMU: label_out + "!" */
    double speed, scale;
} Ports;

static Ports *the_instance;  /* the one instance this process may have */

static void compute(Ports *p) {
    p->n_out = 2 * p->n_in;
    p->on_out = !p->on_in;
    p->mode_out = p->mode_in;
    snprintf(p->label_out, sizeof p->label_out, "%s!", p->label_in);
    p->speed = p->scale * (p->on_in ? p->mode_in * p->n_in : 0);
}

static fmi2Component new_instance(void) { return calloc(1, sizeof(Ports)); }

static void set_defaults(fmi2Component c) {
    Ports *p = c;
    p->initialized = 0;
    p->n_in = 1; p->on_in = 1; p->mode_in = MODE_SLOW; strcpy(p->label_in, "a");
    p->scale = 1;
    compute(p);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != fmi2CoSimulation) return NULL;
    if (the_instance) {
        fmi2_log(callbacks, name, fmi2Error, "logStatusError", "only one instance per process");
        return NULL;
    }
    the_instance = fmi2_new(type, name, callbacks);
    return the_instance;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c == the_instance) the_instance = NULL;
    fmi2_free(c);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) { ((Ports *)c)->initialized = 1; return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Ports *p = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_SPEED: value[i] = p->speed; break;
            case VR_SCALE: value[i] = p->scale; break;
            default: return refuse(p, "no such Real");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Ports *p = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_SPEED) continue;  /* an output with initial="exact": recomputed below */
        if (vr[i] != VR_SCALE) return refuse(p, "no such Real");
        if (p->initialized) return refuse(p, "scale is a fixed parameter");
        if (!(value[i] >= 0 && value[i] <= 10)) return refuse(p, "scale must be in [0, 10]");
        p->scale = value[i];
    }
    compute(p);
    return fmi2OK;
}

/* Integer and Enumeration variables share fmi2Get/SetInteger */
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    Ports *p = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_N_IN: value[i] = p->n_in; break;
            case VR_N_OUT: value[i] = p->n_out; break;
            case VR_MODE_IN: value[i] = p->mode_in; break;
            case VR_MODE_OUT: value[i] = p->mode_out; break;
            default: return refuse(p, "no such Integer or Enumeration");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    Ports *p = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_N_IN: p->n_in = value[i]; break;
            case VR_MODE_IN:
                if (value[i] < MODE_OFF || value[i] > MODE_FAST) return refuse(p, "mode_in must be 1 (off), 2 (slow) or 3 (fast)");
                p->mode_in = value[i];
                break;
            case VR_N_OUT: case VR_MODE_OUT: break;  /* outputs with initial="exact": recomputed below */
            default: return refuse(p, "no such Integer or Enumeration");
        }
    }
    compute(p);
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    Ports *p = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_ON_IN: value[i] = p->on_in; break;
            case VR_ON_OUT: value[i] = p->on_out; break;
            default: return refuse(p, "no such Boolean");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    Ports *p = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_ON_OUT) continue;
        if (vr[i] != VR_ON_IN) return refuse(p, "no such Boolean");
        p->on_in = value[i] != fmi2False;
    }
    compute(p);
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    Ports *p = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case VR_LABEL_IN: value[i] = p->label_in; break;
            case VR_LABEL_OUT: value[i] = p->label_out; break;
            default: return refuse(p, "no such String");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    Ports *p = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_LABEL_OUT) continue;
        if (vr[i] != VR_LABEL_IN) return refuse(p, "no such String");
        if (!value[i] || strlen(value[i]) >= LABEL_SIZE) return refuse(p, "label_in must be a string of at most 255 bytes");
        strcpy(p->label_in, value[i]);
    }
    compute(p);
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Ports *p = c;
    if (!(h > 0)) return refuse(p, "the step must be positive");
    compute(p);
    return fmi2OK;
}
