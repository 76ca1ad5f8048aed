/* FMI 2.0 co-simulation interface of a native pcosim FMU.
 *
 * One file for every native FMU: the variables, their metadata and the values fixed at
 * export come from the generated pcosim_export.h / pcosim_export.c, the physics from a
 * model behind pcosim_model.h. This layer owns the FMI state machine, the value arrays, the
 * input checks and the FMU state (one byte image serves fmi2GetFMUstate and serialisation).
 *
 * Statuses: fmi2DoStep outside the stepping state or with a step size that is not finite and
 * > 0 returns fmi2Error (a call the calling sequence does not allow), nothing changed; a
 * refused fmi2DoStep (a communication point that does not continue, an input not finite or
 * beyond PC_INPUT_LIMIT, a step the model cannot take as given) returns fmi2Discard with
 * nothing changed; a model failing part-way returns fmi2Discard and every
 * later step is refused until a saved FMU state is restored or the instance is reset; every
 * other refused call returns fmi2Error with nothing changed. Each refusal is logged first,
 * naming the call and the variable. The getters answer in every state; fmi2Terminate is
 * accepted in every state.
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "pcosim_export.h"
#include "pcosim_model.h"

typedef enum { ST_INSTANTIATED, ST_INITIALIZATION, ST_STEPPING, ST_TERMINATED, ST_ERROR } FmiState;

#define N_REALS PC_NR
#define N_INTS (PC_NI > 0 ? PC_NI : 1)
#define N_STRS (PC_NS > 0 ? PC_NS : 1)

typedef struct {
    fmi2CallbackFunctions cb;
    PcAlloc mem;
    char *name;
    int logging;
    FmiState state;
    double next_t;       /* the communication point the next step starts from */
    int stepped;         /* a step was taken since initialisation */
    int dirty;           /* an input was set since the outputs were written */
    double r[N_REALS];
    int iv[N_INTS];
    char *s[N_STRS];
    PcModel *model;
    char failure[PC_MSG_LEN + 64];
} Instance;

/* An FMU state: a header and the byte image of the instance's changing values. An image
 * (from fmi2DeSerializeFMUstate, or a state whose memory was overwritten) is validated whole
 * before anything of the instance changes: its format and version, the FMU's GUID, its size
 * and a checksum of every byte, then the model's own checks of its part. */
#define STATE_MAGIC 0x70637332u /* "pcs2" */
#define STATE_VERSION 2u
#define GUID_BYTES 64
typedef struct {
    unsigned magic, version;
    unsigned long long size;     /* bytes of the whole image */
    unsigned long long checksum; /* FNV-1a (64 bit) of the image, this field taken as 0 */
    char guid[GUID_BYTES];
    unsigned fmi_state;
    unsigned stepped;
    double next_t;
    double r[N_REALS];
    int has_model;
    char failure[PC_MSG_LEN + 64];
} StateHeader;

typedef struct {
    size_t size; /* bytes of data */
    unsigned char *data;
} FmuState;

static unsigned long long fnv1a(unsigned long long h, const unsigned char *p, size_t n) {
    size_t i;
    for (i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

/* The checksum of an image of n bytes (its checksum field taken as 0). */
static unsigned long long image_checksum(const unsigned char *data, size_t n) {
    const size_t at = offsetof(StateHeader, checksum), len = sizeof(unsigned long long);
    static const unsigned char zero[sizeof(unsigned long long)];
    unsigned long long h = 14695981039346656037ull;
    h = fnv1a(h, data, at);
    h = fnv1a(h, zero, len);
    return fnv1a(h, data + at + len, n - at - len);
}

static void logf_(Instance *c, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[2 * PC_MSG_LEN];
    va_list ap;
    if (!c->cb.logger || (status == fmi2OK && !c->logging)) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, "%s", buf);
}

#define REFUSE(c, call, ...) (logf_((c), fmi2Error, "logStatusError", call " refused: " __VA_ARGS__), fmi2Error)

static const char *where(const Instance *c) {
    switch (c->state) {
    case ST_INSTANTIATED:
        return "the instance is not initialised yet (fmi2EnterInitializationMode, then fmi2ExitInitializationMode)";
    case ST_INITIALIZATION:
        return "the instance is in initialisation mode (fmi2ExitInitializationMode first)";
    case ST_STEPPING:
        return "the instance is initialised already";
    case ST_TERMINATED:
        return "the instance is terminated";
    default:
        return "the instance failed: restore a saved FMU state (fmi2SetFMUstate), reset or free it";
    }
}

static char *dup_string(Instance *c, const char *text) {
    size_t n = strlen(text ? text : "") + 1;
    char *out = (char *)c->mem.calloc(n, 1);
    if (out) memcpy(out, text ? text : "", n);
    return out;
}

static void set_starts(Instance *c) {
    int k;
    for (k = 0; k < PC_NR; ++k) c->r[k] = pc_r_start[k];
    for (k = 0; k < PC_NI; ++k) c->iv[k] = pc_i_start[k];
    for (k = 0; k < PC_NS; ++k) {
        if (c->s[k]) c->mem.free(c->s[k]);
        c->s[k] = dup_string(c, pc_s_start[k]);
    }
    c->state = ST_INSTANTIATED;
    c->next_t = 0.0;
    c->stepped = 0;
    c->dirty = 0;
    c->failure[0] = '\0';
}

static void drop_model(Instance *c) {
    if (c->model) pc_model_free(c->model);
    c->model = NULL;
}

/* The first Real input not finite or beyond the limit, described into msg; 0 if none. */
static int bad_input(const Instance *c, char *msg) {
    int k;
    for (k = 0; k < PC_NR; ++k) {
        double x = c->r[k];
        if (pc_r_kind[k] != PC_INPUT || (x >= -PC_INPUT_LIMIT && x <= PC_INPUT_LIMIT)) continue;
        if (isfinite(x))
            snprintf(msg, PC_MSG_LEN, "input '%s' = %.17g %s is beyond \xc2\xb1%g %s", pc_r_names[k], x,
                     pc_r_units[k], PC_INPUT_LIMIT, pc_r_units[k]);
        else
            snprintf(msg, PC_MSG_LEN, "input '%s' = %g %s is not finite", pc_r_names[k], x, pc_r_units[k]);
        return 1;
    }
    return 0;
}

/* The first parameter set to another value than the one fixed at export, described into
 * msg; 0 if none. */
static int changed_fixed(const Instance *c, char *msg) {
    static const char *const again = "export the FMU again for another value";
    int k;
    for (k = 0; k < PC_NR; ++k) {
        double x = c->r[k], x0 = pc_r_start[k];
        if (pc_r_fixed[k] && !(fabs(x - x0) <= 1e-12 * fabs(x0))) {
            snprintf(msg, PC_MSG_LEN, "parameter '%s' was fixed at export to %.17g %s (got %.17g): %s", pc_r_names[k],
                     x0, pc_r_units[k], x, again);
            return 1;
        }
    }
    for (k = 0; k < PC_NI; ++k)
        if (pc_i_fixed[k] && c->iv[k] != pc_i_start[k]) {
            snprintf(msg, PC_MSG_LEN, "parameter '%s' was fixed at export to %d (got %d): %s", pc_i_names[k],
                     pc_i_start[k], c->iv[k], again);
            return 1;
        }
    for (k = 0; k < PC_NS; ++k)
        if (pc_s_fixed[k] && strcmp(c->s[k] ? c->s[k] : "", pc_s_start[k]) != 0) {
            snprintf(msg, PC_MSG_LEN, "parameter '%s' was fixed at export to '%s' (got '%s'): %s", pc_s_names[k],
                     pc_s_start[k], c->s[k] ? c->s[k] : "", again);
            return 1;
        }
    return 0;
}

/* Build the model from the current values (the initial inputs among them). */
static fmi2Status build(Instance *c, const char *call) {
    char msg[PC_MSG_LEN];
    msg[0] = '\0';
    if (changed_fixed(c, msg) || bad_input(c, msg)) {
        logf_(c, fmi2Error, "logStatusError", "%s refused: %s", call, msg);
        return fmi2Error;
    }
    drop_model(c);
    c->model = pc_model_new(&c->mem, c->r, c->iv, (const char *const *)c->s, msg);
    if (!c->model) {
        logf_(c, fmi2Error, "logStatusError", "%s refused: %s", call, msg[0] ? msg : "the model cannot be built");
        return fmi2Error;
    }
    c->dirty = 0;
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    Instance *c = (Instance *)comp;
    (void)n;
    (void)categories;
    if (!c) return fmi2Error;
    c->logging = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *c;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    if (fmuType != fmi2CoSimulation || !fmuGUID || strcmp(fmuGUID, PC_GUID) != 0) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName ? instanceName : "", fmi2Error,
                              "logStatusError",
                              fmuType != fmi2CoSimulation
                                  ? "fmi2Instantiate refused: " PC_MODEL_IDENTIFIER " is a co-simulation FMU"
                                  : "fmi2Instantiate refused: the GUID is not " PC_GUID);
        return NULL;
    }
    c = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (!c) return NULL;
    memset(c, 0, sizeof *c);
    c->cb = *functions;
    c->mem.calloc = functions->allocateMemory;
    c->mem.free = functions->freeMemory;
    c->logging = loggingOn ? 1 : 0;
    c->name = dup_string(c, instanceName ? instanceName : "");
    set_starts(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    int k;
    if (!c) return;
    drop_model(c);
    for (k = 0; k < PC_NS; ++k)
        if (c->s[k]) c->mem.free(c->s[k]);
    if (c->name) c->mem.free(c->name);
    c->mem.free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *c = (Instance *)comp;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!c) return fmi2Error;
    if (c->state != ST_INSTANTIATED) return REFUSE(c, "fmi2SetupExperiment", "%s", where(c));
    if (!isfinite(startTime)) return REFUSE(c, "fmi2SetupExperiment", "the start time must be finite (got %g)", startTime);
    c->next_t = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    if (c->state != ST_INSTANTIATED) return REFUSE(c, "fmi2EnterInitializationMode", "%s", where(c));
    c->state = ST_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    if (c->state != ST_INITIALIZATION) return REFUSE(c, "fmi2ExitInitializationMode", "%s", where(c));
    if (build(c, "fmi2ExitInitializationMode") != fmi2OK) {
        snprintf(c->failure, sizeof c->failure, "initialisation was refused");
        c->state = ST_ERROR;
        return fmi2Error;
    }
    c->state = ST_STEPPING;
    c->stepped = 0;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    c->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    drop_model(c);
    set_starts(c);
    return fmi2OK;
}

/* -- values ---------------------------------------------------------------------------------- */

/* Whether a variable of this kind may be set in the instance's state. */
static int settable(const Instance *c, unsigned char kind) {
    switch (kind) {
    case PC_INPUT:
    case PC_TUNABLE:
        return c->state <= ST_STEPPING;
    case PC_FIXED:
        return c->state <= ST_INITIALIZATION;
    default:
        return 0;
    }
}

static fmi2Status not_settable(Instance *c, const char *call, const char *name, unsigned char kind) {
    if (kind == PC_OUTPUT)
        logf_(c, fmi2Error, "logStatusError", "%s refused: '%s' is an output: only inputs and parameters can be set",
              call, name);
    else if (c->state >= ST_TERMINATED)
        logf_(c, fmi2Error, "logStatusError", "%s refused: '%s' cannot be set: %s", call, name, where(c));
    else
        logf_(c, fmi2Error, "logStatusError",
              "%s refused: parameter '%s' is fixed: it can be set only before fmi2ExitInitializationMode", call, name);
    return fmi2Error;
}

/* Whether vr is one of the n variables of its type. */
static int known(fmi2ValueReference vr, unsigned long n) { return (unsigned long)vr < n; }

static fmi2Status unknown_vr(Instance *c, const char *call, const char *type, fmi2ValueReference vr) {
    logf_(c, fmi2Error, "logStatusError", "%s refused: value reference %u is not a %s variable of this FMU", call,
          (unsigned)vr, type);
    return fmi2Error;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    size_t k;
    char msg[PC_MSG_LEN];
    if (!c || (nvr && (!vr || !value))) return fmi2Error;
    for (k = 0; k < nvr; ++k)
        if (!known(vr[k], PC_NR)) return unknown_vr(c, "fmi2GetReal", "Real", vr[k]);
    if (c->state == ST_INITIALIZATION && (!c->model || c->dirty)) {
        /* outputs are valid in initialisation mode (masters read them to initialise others) */
        if (build(c, "fmi2GetReal") != fmi2OK) return fmi2Error;
    } else if (c->model && c->dirty && c->state == ST_STEPPING && !bad_input(c, msg)) {
        pc_model_outputs(c->model, c->r); /* outputs that follow an input at once */
        c->dirty = 0;
    }
    for (k = 0; k < nvr; ++k) value[k] = c->r[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance *c = (Instance *)comp;
    size_t k;
    if (!c || (nvr && (!vr || !value))) return fmi2Error;
    for (k = 0; k < nvr; ++k)
        if (!known(vr[k], PC_NI)) return unknown_vr(c, "fmi2GetInteger", "Integer", vr[k]);
    for (k = 0; k < nvr; ++k) value[k] = c->iv[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    Instance *c = (Instance *)comp;
    (void)value;
    if (!c) return fmi2Error;
    if (nvr) return unknown_vr(c, "fmi2GetBoolean", "Boolean", vr ? vr[0] : 0);
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    Instance *c = (Instance *)comp;
    size_t k;
    if (!c || (nvr && (!vr || !value))) return fmi2Error;
    for (k = 0; k < nvr; ++k)
        if (!known(vr[k], PC_NS)) return unknown_vr(c, "fmi2GetString", "String", vr[k]);
    for (k = 0; k < nvr; ++k) value[k] = c->s[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    size_t k;
    if (!c || (nvr && (!vr || !value))) return fmi2Error;
    for (k = 0; k < nvr; ++k) { /* all or none */
        if (!known(vr[k], PC_NR)) return unknown_vr(c, "fmi2SetReal", "Real", vr[k]);
        if (!settable(c, pc_r_kind[vr[k]])) return not_settable(c, "fmi2SetReal", pc_r_names[vr[k]], pc_r_kind[vr[k]]);
    }
    for (k = 0; k < nvr; ++k) c->r[vr[k]] = value[k];
    if (nvr) c->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    Instance *c = (Instance *)comp;
    size_t k;
    if (!c || (nvr && (!vr || !value))) return fmi2Error;
    for (k = 0; k < nvr; ++k) {
        if (!known(vr[k], PC_NI)) return unknown_vr(c, "fmi2SetInteger", "Integer", vr[k]);
        if (!settable(c, pc_i_kind[vr[k]]))
            return not_settable(c, "fmi2SetInteger", pc_i_names[vr[k]], pc_i_kind[vr[k]]);
    }
    for (k = 0; k < nvr; ++k) c->iv[vr[k]] = value[k];
    if (nvr) c->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    Instance *c = (Instance *)comp;
    (void)value;
    if (!c) return fmi2Error;
    if (nvr) return unknown_vr(c, "fmi2SetBoolean", "Boolean", vr ? vr[0] : 0);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    Instance *c = (Instance *)comp;
    size_t k;
    if (!c || (nvr && (!vr || !value))) return fmi2Error;
    for (k = 0; k < nvr; ++k) {
        if (!known(vr[k], PC_NS)) return unknown_vr(c, "fmi2SetString", "String", vr[k]);
        if (!settable(c, pc_s_kind[vr[k]]))
            return not_settable(c, "fmi2SetString", pc_s_names[vr[k]], pc_s_kind[vr[k]]);
    }
    for (k = 0; k < nvr; ++k) {
        char *copy = dup_string(c, value[k]);
        if (!copy) return REFUSE(c, "fmi2SetString", "out of memory");
        if (c->s[vr[k]]) c->mem.free(c->s[vr[k]]);
        c->s[vr[k]] = copy;
    }
    if (nvr) c->dirty = 1;
    return fmi2OK;
}

/* -- stepping ---------------------------------------------------------------------------------- */

static fmi2Status refuse_step(Instance *c, const char *reason) {
    logf_(c, fmi2Error, "logStatusError", "fmi2DoStep refused: %s", reason);
    return fmi2Discard;
}

/* A step the calling sequence does not allow (FMI 2.0: fmi2Error), the instance unchanged. */
static fmi2Status misused_step(Instance *c, const char *reason) {
    logf_(c, fmi2Error, "logStatusError", "fmi2DoStep refused: %s", reason);
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = (Instance *)comp;
    char msg[PC_MSG_LEN];
    int rc;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c) return fmi2Error;
    if (c->state != ST_STEPPING) return misused_step(c, where(c));
    if (!(isfinite(h) && h > 0.0)) {
        snprintf(msg, sizeof msg, "the communication step size must be finite and > 0 s (got %g)", h);
        return misused_step(c, msg);
    }
    if (!isfinite(t) || fabs(t - c->next_t) > 1e-9 * (fabs(c->next_t) > 1.0 ? fabs(c->next_t) : 1.0)) {
        snprintf(msg, sizeof msg, "the communication point t = %.17g s does not continue from %s, t = %.17g s", t,
                 c->stepped ? "the end of the last step" : "the start time", c->next_t);
        return refuse_step(c, msg);
    }
    if (bad_input(c, msg)) {
        char full[PC_MSG_LEN + 32];
        snprintf(full, sizeof full, "%s at t = %g s", msg, t);
        return refuse_step(c, full);
    }
    msg[0] = '\0';
    rc = pc_model_step(c->model, c->r, t, h, msg);
    if (rc == PC_REFUSED) return refuse_step(c, msg);
    if (rc != PC_OK) {
        snprintf(c->failure, sizeof c->failure, "the step from t = %g s failed: %s", t, msg);
        logf_(c, fmi2Error, "logStatusError", "fmi2DoStep failed: %s", c->failure);
        c->state = ST_ERROR;
        return fmi2Discard;
    }
    c->dirty = 0;
    c->next_t = t + h;
    c->stepped = 1;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    return REFUSE(c, "fmi2CancelStep", "steps are never asynchronous");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    Instance *c = (Instance *)comp;
    if (!c || !value) return fmi2Error;
    if (s != fmi2DoStepStatus) return fmi2Discard;
    *value = c->state == ST_ERROR ? fmi2Discard : fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Instance *c = (Instance *)comp;
    if (!c || !value) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = c->next_t;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    (void)comp;
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *c = (Instance *)comp;
    if (!c || !value) return fmi2Error;
    if (s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    (void)comp;
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    if (!c) return fmi2Error;
    return REFUSE(c, "fmi2SetRealInputDerivatives", "the FMU does not take input derivatives "
                                                     "(canInterpolateInputs = false; see input_interpolation)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    if (!c) return fmi2Error;
    return REFUSE(c, "fmi2GetRealOutputDerivatives", "the FMU gives no output derivatives (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    Instance *c = (Instance *)comp;
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    if (!c) return fmi2Error;
    return REFUSE(c, "fmi2GetDirectionalDerivative", "not provided (providesDirectionalDerivative = false): read "
                                                      "the step-derivative outputs d<output>_d<input>");
}

/* -- FMU state ------------------------------------------------------------------------------- */

static size_t state_bytes(const Instance *c) {
    return sizeof(StateHeader) + (c->model ? pc_model_state_size(c->model) : 0);
}

static void write_state(const Instance *c, unsigned char *out, size_t n) {
    StateHeader hd;
    memset(&hd, 0, sizeof hd);
    hd.magic = STATE_MAGIC;
    hd.version = STATE_VERSION;
    hd.size = (unsigned long long)n;
    strncpy(hd.guid, PC_GUID, sizeof hd.guid - 1);
    hd.fmi_state = (unsigned)c->state;
    hd.stepped = (unsigned)c->stepped;
    hd.next_t = c->next_t;
    memcpy(hd.r, c->r, sizeof hd.r);
    hd.has_model = c->model != NULL;
    memcpy(hd.failure, c->failure, sizeof hd.failure);
    memcpy(out, &hd, sizeof hd);
    if (c->model) pc_model_save(c->model, out + sizeof hd);
    hd.checksum = image_checksum(out, n);
    memcpy(out + offsetof(StateHeader, checksum), &hd.checksum, sizeof hd.checksum);
}

/* Check a state image whole: 0 and a logged reason if it is not an intact state of this FMU
 * (the model's part is checked by pc_model_load before it changes anything). */
static int check_state(Instance *c, const char *call, const unsigned char *data, size_t size) {
    StateHeader hd;
    const char *why = NULL;
    if (!data || size < sizeof hd) {
        logf_(c, fmi2Error, "logStatusError", "%s refused: the state has %lu bytes, not a state of %s", call,
              (unsigned long)size, PC_MODEL_IDENTIFIER);
        return 0;
    }
    memcpy(&hd, data, sizeof hd);
    if (hd.magic != STATE_MAGIC)
        why = "it is not a state image of a pcosim FMU";
    else if (hd.version != STATE_VERSION)
        why = "it is of another state format version";
    else if (memchr(hd.guid, '\0', sizeof hd.guid) == NULL || strcmp(hd.guid, PC_GUID) != 0)
        why = "it is a state of another FMU (GUID)";
    else if (hd.size != (unsigned long long)size)
        why = "its size is not the one it was saved with (truncated or extended)";
    else if (hd.checksum != image_checksum(data, size))
        why = "its checksum does not match: the image is damaged";
    else if (hd.fmi_state > ST_ERROR || hd.stepped > 1u || (hd.has_model != 0 && hd.has_model != 1) ||
             !isfinite(hd.next_t) || memchr(hd.failure, '\0', sizeof hd.failure) == NULL)
        why = "its header holds values this FMU never saves";
    else if (!hd.has_model && size != sizeof hd)
        why = "its size does not match its content";
    else {
        int k;
        for (k = 0; k < N_REALS && !why; ++k)
            if (!isfinite(hd.r[k])) why = "a value in it is not finite";
    }
    if (!why && c->model) { /* an initialised instance keeps its parameters */
        int k;
        for (k = 0; k < PC_NR; ++k)
            if ((pc_r_kind[k] == PC_FIXED || pc_r_kind[k] == PC_TUNABLE) &&
                memcmp(&hd.r[k], &c->r[k], sizeof(double)) != 0) {
                logf_(c, fmi2Error, "logStatusError", "%s refused: the state image is one of an instance with "
                      "parameter '%s' = %.17g; this one has %.17g", call, pc_r_names[k], hd.r[k], c->r[k]);
                return 0;
            }
    }
    if (why) {
        logf_(c, fmi2Error, "logStatusError", "%s refused: the state image (%lu bytes) is not one of %s (GUID %s): %s",
              call, (unsigned long)size, PC_MODEL_IDENTIFIER, PC_GUID, why);
        return 0;
    }
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    Instance *c = (Instance *)comp;
    FmuState *st;
    size_t n;
    if (!c || !FMUstate) return fmi2Error;
    n = state_bytes(c);
    st = (FmuState *)*FMUstate;
    if (!st) {
        st = (FmuState *)c->mem.calloc(1, sizeof(FmuState));
        if (!st) return REFUSE(c, "fmi2GetFMUstate", "out of memory");
    }
    if (!st->data || st->size != n) {
        unsigned char *data = (unsigned char *)c->mem.calloc(n, 1);
        if (!data) {
            if (!*FMUstate) c->mem.free(st);
            return REFUSE(c, "fmi2GetFMUstate", "out of memory");
        }
        if (st->data) c->mem.free(st->data);
        st->data = data;
        st->size = n;
    }
    write_state(c, st->data, n);
    *FMUstate = st;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate) {
    Instance *c = (Instance *)comp;
    const FmuState *st = (const FmuState *)FMUstate;
    StateHeader hd;
    char msg[PC_MSG_LEN];
    if (!c) return fmi2Error;
    if (!st) return REFUSE(c, "fmi2SetFMUstate", "no state given");
    if (!check_state(c, "fmi2SetFMUstate", st->data, st->size)) return fmi2Error;
    memcpy(&hd, st->data, sizeof hd);
    if (hd.has_model) {
        int built = 0;
        double saved[N_REALS];
        if (!c->model) { /* an instance not initialised yet takes the state of an initialised one */
            memcpy(saved, c->r, sizeof saved);
            memcpy(c->r, hd.r, sizeof hd.r);
            if (build(c, "fmi2SetFMUstate") != fmi2OK) {
                memcpy(c->r, saved, sizeof saved);
                return fmi2Error;
            }
            built = 1;
        }
        msg[0] = '\0';
        if (pc_model_load(c->model, st->data + sizeof hd, st->size - sizeof hd, msg) != PC_OK) {
            if (built) { /* as it was: not initialised */
                drop_model(c);
                memcpy(c->r, saved, sizeof saved);
            }
            return REFUSE(c, "fmi2SetFMUstate", "%s", msg);
        }
    } else {
        drop_model(c);
    }
    memcpy(c->r, hd.r, sizeof hd.r);
    c->state = (FmiState)hd.fmi_state;
    c->stepped = (int)hd.stepped;
    c->next_t = hd.next_t;
    c->dirty = 0;
    memcpy(c->failure, hd.failure, sizeof c->failure);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    Instance *c = (Instance *)comp;
    FmuState *st;
    if (!c || !FMUstate) return fmi2Error;
    st = (FmuState *)*FMUstate;
    if (st) {
        if (st->data) c->mem.free(st->data);
        c->mem.free(st);
    }
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size) {
    Instance *c = (Instance *)comp;
    const FmuState *st = (const FmuState *)FMUstate;
    if (!c || !size) return fmi2Error;
    if (!st) return REFUSE(c, "fmi2SerializedFMUstateSize", "no state given");
    *size = st->size;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    Instance *c = (Instance *)comp;
    const FmuState *st = (const FmuState *)FMUstate;
    if (!c) return fmi2Error;
    if (!st || !serializedState) return REFUSE(c, "fmi2SerializeFMUstate", "no state or buffer given");
    if (size < st->size)
        return REFUSE(c, "fmi2SerializeFMUstate", "the buffer has %lu bytes, the state %lu", (unsigned long)size,
                      (unsigned long)st->size);
    memcpy(serializedState, st->data, st->size);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    Instance *c = (Instance *)comp;
    FmuState *st;
    if (!c || !FMUstate) return fmi2Error;
    if (!check_state(c, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size)) return fmi2Error;
    st = (FmuState *)*FMUstate;
    if (!st) {
        st = (FmuState *)c->mem.calloc(1, sizeof(FmuState));
        if (!st) return REFUSE(c, "fmi2DeSerializeFMUstate", "out of memory");
    }
    if (st->data) c->mem.free(st->data);
    st->data = (unsigned char *)c->mem.calloc(size, 1);
    if (!st->data) {
        if (!*FMUstate) c->mem.free(st);
        return REFUSE(c, "fmi2DeSerializeFMUstate", "out of memory");
    }
    memcpy(st->data, serializedState, size);
    st->size = size;
    *FMUstate = st;
    return fmi2OK;
}
