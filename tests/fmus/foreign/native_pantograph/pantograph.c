/* A native FMI 2.0 co-simulation FMU written in C, as a tool outside pcosim exports one:
 * a 2-mass pantograph in penalty contact with the wire, its wire height in millimetres
 * (declared in UnitDefinitions), state save and restore, parameters of every FMI 2.0 type.
 *
 * Deviations y1 (head), y2 (frame) from the static state in contact with the first wire
 * height; the wire's rise dz [m] since then:
 *   m1 y1'' = -k1 (y1 - y2) - c1 (y1' - y2') - (F - F_static)
 *   m2 y2'' =  k1 (y1 - y2) + c1 (y1' - y2') - k2 y2 - c2 y2'
 *   F = max(0, F_static + k_h (y1 - dz))            (the contact force, > 0 pushes down)
 * The input is held over a step, integrated in `substeps` sub-steps by RK4 or Heun
 * (`integrator`); F_contact follows the input at once (it is computed when read). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

enum { Z_WIRE, F_CONTACT, M1, M2, C1, C2, K1, K2, K_H, F_STATIC, N_REAL };
enum { RK4 = 1, HEUN = 2 };

typedef struct {
    double r[N_REAL];
    int substeps, integrator, clip;
    char label[64];
    double y[4], z0;
    int initialized;
    fmi2CallbackFunctions cb;
    char name[64];
} Component;

static void say(Component *c, fmi2Status status, const char *message) {
    if (c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, status, "logStatusError", message);
}

static double force(const Component *c) {
    double dz = c->r[Z_WIRE] * 1e-3 - c->z0;
    double F = c->r[F_STATIC] + c->r[K_H] * (c->y[0] - dz);
    return (c->clip && F < 0.0) ? 0.0 : F;
}

static void rates(const Component *c, const double *s, double dz, double *d) {
    const double *p = c->r;
    double spring = p[K1] * (s[0] - s[1]) + p[C1] * (s[2] - s[3]);
    double F = p[F_STATIC] + p[K_H] * (s[0] - dz);
    if (c->clip && F < 0.0) F = 0.0;
    d[0] = s[2];
    d[1] = s[3];
    d[2] = (-spring - (F - p[F_STATIC])) / p[M1];
    d[3] = (spring - p[K2] * s[1] - p[C2] * s[3]) / p[M2];
}

static void advance(Component *c, double h) {
    double dz = c->r[Z_WIRE] * 1e-3 - c->z0, k1[4], k2[4], k3[4], k4[4], t[4];
    int i;
    rates(c, c->y, dz, k1);
    if (c->integrator == HEUN) {
        for (i = 0; i < 4; i++) t[i] = c->y[i] + h * k1[i];
        rates(c, t, dz, k2);
        for (i = 0; i < 4; i++) c->y[i] += 0.5 * h * (k1[i] + k2[i]);
        return;
    }
    for (i = 0; i < 4; i++) t[i] = c->y[i] + 0.5 * h * k1[i];
    rates(c, t, dz, k2);
    for (i = 0; i < 4; i++) t[i] = c->y[i] + 0.5 * h * k2[i];
    rates(c, t, dz, k3);
    for (i = 0; i < 4; i++) t[i] = c->y[i] + h * k3[i];
    rates(c, t, dz, k4);
    for (i = 0; i < 4; i++) c->y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    Component *c;
    if (type != fmi2CoSimulation || strcmp(guid, "{8c4e810f-3df3-4a00-8276-176fa3c9f000}") != 0) return NULL;
    c = (Component *)calloc(1, sizeof(Component));
    if (!c) return NULL;
    c->cb = *functions;
    strncpy(c->name, name, sizeof(c->name) - 1);
    {
        const double start[N_REAL] = {5300.0, 0.0, 7.2, 15.0, 10.0, 90.0, 4200.0, 50.0, 50000.0, 120.0};
        memcpy(c->r, start, sizeof(start));
    }
    c->substeps = 10;
    c->integrator = RK4;
    c->clip = 1;
    strcpy(c->label, "native");
    return c;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd,
                               fmi2Real t1) { return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Component *c = (Component *)comp;
    if (c->r[M1] <= 0 || c->r[M2] <= 0 || c->r[K_H] <= 0 || c->substeps < 1) {
        say(c, fmi2Error, "m1, m2 and k_h must be > 0 and substeps >= 1");
        return fmi2Error;
    }
    c->z0 = c->r[Z_WIRE] * 1e-3;
    memset(c->y, 0, sizeof(c->y));
    c->initialized = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Component *c = (Component *)comp;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] >= N_REAL) return fmi2Error;
        value[i] = (vr[i] == F_CONTACT) ? (c->initialized ? force(c) : c->r[F_STATIC]) : c->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    Component *c = (Component *)comp;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] > 1) return fmi2Error;
        value[i] = vr[i] == 0 ? c->substeps : c->integrator;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != 0) return fmi2Error;
        value[i] = ((Component *)comp)->clip;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != 0) return fmi2Error;
        value[i] = ((Component *)comp)->label;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Component *c = (Component *)comp;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] >= N_REAL || vr[i] == F_CONTACT) return fmi2Error;
        c->r[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    Component *c = (Component *)comp;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 0) c->substeps = value[i];
        else if (vr[i] == 1 && (value[i] == RK4 || value[i] == HEUN)) c->integrator = value[i];
        else {
            say(c, fmi2Error, "integrator must be 1 (rk4) or 2 (heun)");
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != 0) return fmi2Error;
        ((Component *)comp)->clip = value[i] ? 1 : 0;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    Component *c = (Component *)comp;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != 0) return fmi2Error;
        strncpy(c->label, value[i], sizeof(c->label) - 1);
    }
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    Component *copy = (Component *)malloc(sizeof(Component));
    if (!copy) return fmi2Error;
    memcpy(copy, comp, sizeof(Component));
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    memcpy(comp, state, sizeof(Component));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    free(*state);
    *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) { return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk, const fmi2Real dk[],
                                        fmi2Real du[]) { return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) { return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) { return fmi2Error; }

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Component *c = (Component *)comp;
    int i;
    if (!c->initialized || !(h > 0)) return fmi2Error;
    for (i = 0; i < c->substeps; i++) advance(c, h / c->substeps);
    if (!isfinite(c->y[0])) {
        say(c, fmi2Error, "the pantograph diverged");
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Discard; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) { return fmi2Discard; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { return fmi2Discard; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Discard; }
