/* A minimal fixed-step Jacobi master in C for the native FMUs of a catenary with N lumped
 * pantographs (benchmarks/cosim_speed.py compiles and runs it): what the FMUs cost per
 * communication step with no master overhead to speak of.
 *
 *   native_loop STEP STOP CATENARY_LIB CATENARY_GUID VR_F_1 VR_Z_1 ... -- PANTO_LIB GUID VR_ZWIRE VR_F ...
 *
 * Prints one JSON object: steps, wall time [s], us per step, real-time factor, the last
 * contact forces.
 */
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#define MAX_P 8

typedef struct {
    void *lib;
    fmi2Component c;
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_;
    fmi2GetRealTYPE *get;
    fmi2SetRealTYPE *set;
    fmi2DoStepTYPE *step;
    fmi2FreeInstanceTYPE *free_;
} Fmu;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    (void)category;
    fprintf(stderr, "%s [%d]: %s\n", name, (int)status, message);
}

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "missing %s\n", name);
        exit(3);
    }
    return p;
}

static void open_fmu(Fmu *f, const char *path, const char *guid, const char *name) {
    static fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) {
        fprintf(stderr, "%s\n", dlerror());
        exit(3);
    }
    *(void **)&f->instantiate = sym(f->lib, "fmi2Instantiate");
    *(void **)&f->setup = sym(f->lib, "fmi2SetupExperiment");
    *(void **)&f->enter = sym(f->lib, "fmi2EnterInitializationMode");
    *(void **)&f->exit_ = sym(f->lib, "fmi2ExitInitializationMode");
    *(void **)&f->get = sym(f->lib, "fmi2GetReal");
    *(void **)&f->set = sym(f->lib, "fmi2SetReal");
    *(void **)&f->step = sym(f->lib, "fmi2DoStep");
    *(void **)&f->free_ = sym(f->lib, "fmi2FreeInstance");
    f->c = f->instantiate(name, fmi2CoSimulation, guid, "", &cb, fmi2False, fmi2False);
    if (!f->c || f->setup(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK || f->enter(f->c) != fmi2OK) {
        fprintf(stderr, "%s: instantiation failed\n", name);
        exit(3);
    }
}

int main(int argc, char **argv) {
    Fmu cat, pan[MAX_P];
    fmi2ValueReference vf[MAX_P], vz[MAX_P], pz[MAX_P], pf[MAX_P];
    double h, stop, z[MAX_P], F[MAX_P], wall;
    int n = 0, i, a, k, steps;
    struct timespec t0, t1;
    if (argc < 8) {
        fprintf(stderr, "usage: native_loop STEP STOP CAT_LIB CAT_GUID VR_F VR_Z ... -- LIB GUID VR_Z VR_F ...\n");
        return 2;
    }
    h = atof(argv[1]);
    stop = atof(argv[2]);
    open_fmu(&cat, argv[3], argv[4], "catenary");
    for (a = 5; a + 1 < argc && strcmp(argv[a], "--") != 0 && n < MAX_P; a += 2, ++n) {
        vf[n] = (fmi2ValueReference)atoi(argv[a]);
        vz[n] = (fmi2ValueReference)atoi(argv[a + 1]);
    }
    for (i = 0, ++a; i < n; ++i, a += 4) {
        char name[32];
        if (a + 3 >= argc) {
            fprintf(stderr, "one pantograph per contact point\n");
            return 2;
        }
        snprintf(name, sizeof name, "pantograph%d", i + 1);
        open_fmu(&pan[i], argv[a], argv[a + 1], name);
        pz[i] = (fmi2ValueReference)atoi(argv[a + 2]);
        pf[i] = (fmi2ValueReference)atoi(argv[a + 3]);
    }
    /* initialisation: the wire heights to the pantographs, their forces to the catenary */
    cat.get(cat.c, vz, (size_t)n, z);
    for (i = 0; i < n; ++i) pan[i].set(pan[i].c, &pz[i], 1, &z[i]);
    for (i = 0; i < n; ++i) pan[i].get(pan[i].c, &pf[i], 1, &F[i]);
    cat.set(cat.c, vf, (size_t)n, F);
    if (cat.exit_(cat.c) != fmi2OK) return 4;
    for (i = 0; i < n; ++i)
        if (pan[i].exit_(pan[i].c) != fmi2OK) return 4;
    steps = (int)(stop / h + 0.5);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (k = 0; k < steps; ++k) { /* Jacobi: exchange, then step every FMU */
        double t = k * h;
        cat.get(cat.c, vz, (size_t)n, z);
        for (i = 0; i < n; ++i) {
            pan[i].get(pan[i].c, &pf[i], 1, &F[i]);
            pan[i].set(pan[i].c, &pz[i], 1, &z[i]);
        }
        cat.set(cat.c, vf, (size_t)n, F);
        if (cat.step(cat.c, t, h, fmi2True) != fmi2OK) return 5;
        for (i = 0; i < n; ++i)
            if (pan[i].step(pan[i].c, t, h, fmi2True) != fmi2OK) return 5;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    for (i = 0; i < n; ++i) pan[i].get(pan[i].c, &pf[i], 1, &F[i]);
    printf("{\"steps\": %d, \"wall_s\": %.6f, \"us_per_step\": %.3f, \"real_time_factor\": %.1f, \"last_forces_N\": [",
           steps, wall, 1e6 * wall / steps, steps * h / wall);
    for (i = 0; i < n; ++i) printf("%s%.17g", i ? ", " : "", F[i]);
    printf("]}\n");
    for (i = 0; i < n; ++i) pan[i].free_(pan[i].c);
    cat.free_(cat.c);
    return 0;
}
