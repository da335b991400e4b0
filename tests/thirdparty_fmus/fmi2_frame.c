/* FMI 2.0 co-simulation frame shared by the third-party test FMUs (see fmi2_frame.h). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_frame.h"

enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEP, MODE_TERMINATED, MODE_ERROR };

struct Instance {
    fmi2CallbackFunctions cb;
    char name[128];
    int logging;
    int mode;
    Values v;
};

#define STATE_MAGIC 0x54465332u  /* "TFS2": serialised state of this frame */

static int g_instantiated = 0;  /* instances created in this process (once_per_process) */

void frame_log(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    if (inst == NULL || inst->cb.logger == NULL) return;
    if (!inst->logging && status == fmi2OK) return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    for (char *p = msg; *p; ++p)  /* the message is passed as a format: no conversions left */
        if (*p == '%') *p = ' ';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, msg);
}

static fmi2Status fail(Instance *inst, const char *call, const char *what)
{
    frame_log(inst, fmi2Error, "logStatusError", "%s: %s", call, what);
    return fmi2Error;
}

/* ---- inquiry, creation, destruction -------------------------------------------------------- */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[])
{
    (void)n; (void)cats;
    ((Instance *)c)->logging = on ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible,
                              fmi2Boolean logging)
{
    Instance *inst;
    (void)res; (void)visible;
    if (cb == NULL || cb->logger == NULL) return NULL;
    inst = calloc(1, sizeof *inst);
    if (inst == NULL) return NULL;
    inst->cb = *cb;
    snprintf(inst->name, sizeof inst->name, "%s", name ? name : "");
    inst->logging = logging ? 1 : 0;
    if (type != fmi2CoSimulation) {
        fail(inst, "fmi2Instantiate", "this FMU supports co-simulation only");
        free(inst);
        return NULL;
    }
    if (guid == NULL || strcmp(guid, model_info.guid) != 0) {
        fail(inst, "fmi2Instantiate", "GUID does not match the modelDescription.xml");
        free(inst);
        return NULL;
    }
    if (model_info.once_per_process && g_instantiated > 0) {
        fail(inst, "fmi2Instantiate", "canBeInstantiatedOnlyOncePerProcess: this FMU has already "
             "been instantiated in this process (load it in another process)");
        free(inst);
        return NULL;
    }
    g_instantiated += 1;
    model_start_values(&inst->v);
    inst->mode = MODE_INSTANTIATED;
    return inst;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop)
{
    Instance *inst = c;
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    if (inst->mode != MODE_INSTANTIATED) return fail(inst, "fmi2SetupExperiment", "wrong state");
    inst->v.time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *inst = c;
    if (inst->mode != MODE_INSTANTIATED)
        return fail(inst, "fmi2EnterInitializationMode", "wrong state");
    inst->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = c;
    if (inst->mode != MODE_INITIALIZATION)
        return fail(inst, "fmi2ExitInitializationMode", "wrong state");
    model_outputs(&inst->v);
    inst->mode = MODE_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { ((Instance *)c)->mode = MODE_TERMINATED; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *inst = c;
    model_start_values(&inst->v);
    inst->mode = MODE_INSTANTIATED;
    return fmi2OK;
}

/* ---- get/set by value reference ------------------------------------------------------------ */
static int check_refs(Instance *inst, const char *call, const fmi2ValueReference vr[], size_t n,
                      int count)
{
    for (size_t k = 0; k < n; ++k) {
        if (vr[k] >= (fmi2ValueReference)count) {
            frame_log(inst, fmi2Error, "logStatusError", "%s: no variable with value reference %u",
                      call, (unsigned)vr[k]);
            return 0;
        }
    }
    if (inst->mode == MODE_ERROR) {
        frame_log(inst, fmi2Error, "logStatusError", "%s: the instance is in an error state", call);
        return 0;
    }
    return 1;
}

static void refresh(Instance *inst)
{
    if (inst->mode == MODE_INITIALIZATION || inst->mode == MODE_STEP) model_outputs(&inst->v);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    Instance *inst = c;
    if (!check_refs(inst, "fmi2GetReal", vr, n, model_info.n_real)) return fmi2Error;
    refresh(inst);
    for (size_t k = 0; k < n; ++k) value[k] = inst->v.r[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[])
{
    Instance *inst = c;
    if (!check_refs(inst, "fmi2GetInteger", vr, n, model_info.n_integer)) return fmi2Error;
    refresh(inst);
    for (size_t k = 0; k < n; ++k) value[k] = inst->v.i[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean value[])
{
    Instance *inst = c;
    if (!check_refs(inst, "fmi2GetBoolean", vr, n, model_info.n_boolean)) return fmi2Error;
    refresh(inst);
    for (size_t k = 0; k < n; ++k) value[k] = inst->v.b[vr[k]] ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         fmi2String value[])
{
    Instance *inst = c;
    if (!check_refs(inst, "fmi2GetString", vr, n, model_info.n_string)) return fmi2Error;
    refresh(inst);
    for (size_t k = 0; k < n; ++k) value[k] = inst->v.s[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[])
{
    Instance *inst = c;
    if (!check_refs(inst, "fmi2SetReal", vr, n, model_info.n_real)) return fmi2Error;
    for (size_t k = 0; k < n; ++k) inst->v.r[vr[k]] = value[k];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[])
{
    Instance *inst = c;
    if (!check_refs(inst, "fmi2SetInteger", vr, n, model_info.n_integer)) return fmi2Error;
    for (size_t k = 0; k < n; ++k) inst->v.i[vr[k]] = value[k];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[])
{
    Instance *inst = c;
    if (!check_refs(inst, "fmi2SetBoolean", vr, n, model_info.n_boolean)) return fmi2Error;
    for (size_t k = 0; k < n; ++k) inst->v.b[vr[k]] = value[k] ? 1 : 0;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[])
{
    Instance *inst = c;
    if (!check_refs(inst, "fmi2SetString", vr, n, model_info.n_string)) return fmi2Error;
    for (size_t k = 0; k < n; ++k) {
        const char *text = value[k] ? value[k] : "";
        if (strlen(text) >= FRAME_STRING_LEN) {
            frame_log(inst, fmi2Error, "logStatusError", "fmi2SetString: value of reference %u "
                      "longer than %d characters", (unsigned)vr[k], FRAME_STRING_LEN - 1);
            return fmi2Error;
        }
        strcpy(inst->v.s[vr[k]], text);
    }
    return fmi2OK;
}

/* ---- FMU state ---------------------------------------------------------------------------- */
static fmi2Status no_state(Instance *inst, const char *call)
{
    return fail(inst, call, "canGetAndSetFMUstate is false: this FMU keeps no copy of its state");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    Instance *inst = c;
    Values *copy;
    if (!model_info.can_get_set_state) return no_state(inst, "fmi2GetFMUstate");
    copy = *state ? (Values *)*state : malloc(sizeof *copy);
    if (copy == NULL) return fail(inst, "fmi2GetFMUstate", "out of memory");
    *copy = inst->v;
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    Instance *inst = c;
    if (!model_info.can_get_set_state) return no_state(inst, "fmi2SetFMUstate");
    if (state == NULL) return fail(inst, "fmi2SetFMUstate", "null state");
    inst->v = *(const Values *)state;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    Instance *inst = c;
    if (!model_info.can_get_set_state) return no_state(inst, "fmi2FreeFMUstate");
    free(*state);
    *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    Instance *inst = c;
    (void)state;
    if (!model_info.can_get_set_state) return no_state(inst, "fmi2SerializedFMUstateSize");
    *size = sizeof(unsigned) + sizeof(Values);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte data[], size_t size)
{
    Instance *inst = c;
    unsigned magic = STATE_MAGIC;
    if (!model_info.can_get_set_state) return no_state(inst, "fmi2SerializeFMUstate");
    if (size < sizeof magic + sizeof(Values)) return fail(inst, "fmi2SerializeFMUstate", "buffer too small");
    memcpy(data, &magic, sizeof magic);
    memcpy(data + sizeof magic, state, sizeof(Values));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte data[], size_t size,
                                   fmi2FMUstate *state)
{
    Instance *inst = c;
    unsigned magic;
    Values *copy;
    if (!model_info.can_get_set_state) return no_state(inst, "fmi2DeSerializeFMUstate");
    if (size != sizeof magic + sizeof(Values))
        return fail(inst, "fmi2DeSerializeFMUstate", "serialised state has the wrong size");
    memcpy(&magic, data, sizeof magic);
    if (magic != STATE_MAGIC)
        return fail(inst, "fmi2DeSerializeFMUstate", "not a state of this FMU");
    copy = malloc(sizeof *copy);
    if (copy == NULL) return fail(inst, "fmi2DeSerializeFMUstate", "out of memory");
    memcpy(copy, data + sizeof magic, sizeof *copy);
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[])
{
    Instance *inst = c;
    if (model_info.directional_derivative == NULL)
        return fail(inst, "fmi2GetDirectionalDerivative", "not provided");
    if (inst->mode != MODE_INITIALIZATION && inst->mode != MODE_STEP)
        return fail(inst, "fmi2GetDirectionalDerivative", "only in initialization or step mode");
    if (!check_refs(inst, "fmi2GetDirectionalDerivative", u, nu, model_info.n_real) ||
        !check_refs(inst, "fmi2GetDirectionalDerivative", z, nz, model_info.n_real))
        return fmi2Error;
    refresh(inst);
    return model_info.directional_derivative(inst, &inst->v, u, nu, z, nz, dv, dz);
}

/* ---- co-simulation ------------------------------------------------------------------------- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)n; (void)order; (void)value;
    return fail(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)n; (void)order; (void)value;
    return fail(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior)
{
    Instance *inst = c;
    fmi2Status status;
    char what[160];
    (void)no_prior;
    if (inst->mode != MODE_STEP) return fail(inst, "fmi2DoStep", "not in step mode");
    if (h <= 0.0) return fail(inst, "fmi2DoStep", "communication step size must be positive");
    if (t != inst->v.time && (t - inst->v.time > 1e-9 * (1.0 + t) || inst->v.time - t > 1e-9 * (1.0 + t))) {
        snprintf(what, sizeof what, "currentCommunicationPoint %.17g differs from the FMU's time "
                 "%.17g", t, inst->v.time);
        return fail(inst, "fmi2DoStep", what);
    }
    if (model_info.fixed_step > 0.0 &&
        (h - model_info.fixed_step > 1e-9 * model_info.fixed_step ||
         model_info.fixed_step - h > 1e-9 * model_info.fixed_step)) {
        snprintf(what, sizeof what, "communication step %.17g s differs from the fixed step %.17g s "
                 "(canHandleVariableCommunicationStepSize is false)", h, model_info.fixed_step);
        return fail(inst, "fmi2DoStep", what);
    }
    model_outputs(&inst->v);
    status = model_do_step(inst, &inst->v, h);
    if (status > fmi2Warning) return status;
    inst->v.steps += 1;
    inst->v.time = t + h;
    model_outputs(&inst->v);
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return fail(c, "fmi2CancelStep", "no asynchronous steps"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s; (void)value;
    return fail(c, "fmi2GetStatus", "no asynchronous steps");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *inst = c;
    if (s == fmi2LastSuccessfulTime) { *value = inst->v.time; return fmi2OK; }
    return fail(inst, "fmi2GetRealStatus", "unsupported status kind");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s; (void)value;
    return fail(c, "fmi2GetIntegerStatus", "unsupported status kind");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    return fail(c, "fmi2GetBooleanStatus", "unsupported status kind");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s; (void)value;
    return fail(c, "fmi2GetStringStatus", "unsupported status kind");
}
