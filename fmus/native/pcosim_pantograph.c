/* A lumped pantograph (a chain of PC_N_MASSES masses, head first) in penalty contact with
 * the wire, behind pcosim_model.h: the C port of pantograph_model.PantographDynamics with
 * the stepping contract of pantograph_model.stepping.TimeStepper.
 *
 * Coordinates y are the mass displacements from the static equilibrium in contact with the
 * first wire height z_w0 under the static uplift F_s (so the start carries exactly F_s). The
 * would-be contact force is g = F_s + k_h (y_head - (z_w - z_w0)) and the contact force
 * F = max(0, g). Between contact switches the motion is linear, so each step is integrated
 * exactly (one matrix exponential of Van Loan's augmented matrix, the input held, ramped or
 * on a parabola); a switch inside a step is located by bisection on the gap and the step is
 * split there.
 *
 * Variables (pcosim_export.h): input z_wire; outputs F_contact, z_head and the step
 * derivatives dF_contact_dz_wire, dz_head_dz_wire; parameters m[i], c[i], k[i] (i = 1..n,
 * contiguous), k_h, F_static and the integer input_interpolation (0 zoh, 1 foh, 2 quadratic).
 *
 * Every instance keeps all it needs in one block from the host's PcAlloc: no global or
 * static mutable state, so instances are independent (and may run on different threads).
 */
#include "pcosim_model.h"
#include "pcosim_export.h"
#include "pcosim_linalg.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#if PC_N_MASSES < 1
#error "PC_N_MASSES must be at least 1"
#endif

#define NM PC_N_MASSES          /* masses */
#define NS (2 * NM)             /* first-order state: displacements, velocities */
#define NA (2 * NM + 4)         /* augmented: state, dz_(n-1), dz_n, dz_(n+1), 1 */
#define NF (NS + 4)             /* columns of a whole-step matrix [Phi, W-1, W0, W1, Gc] */
#define NPAR (3 * NM + 2)       /* m[1..n], c[1..n], k[1..n], k_h, F_static */

/* the whole-step matrices kept (per contact, h and rho; at least 1) */
#ifndef PC_PANTOGRAPH_CACHE
#define PC_PANTOGRAPH_CACHE 8
#endif
#if PC_PANTOGRAPH_CACHE < 1
#error "PC_PANTOGRAPH_CACHE must be at least 1"
#endif

#define SWITCH_TOL 1e-9         /* relative position of a contact switch inside a step */
#define MAX_SWITCHES 8          /* per step */

#define HOLD_ZOH 0
#define HOLD_FOH 1
#define HOLD_QUADRATIC 2

#define STATE_MAGIC 0x50435041u /* "PCPA" */
#define STATE_VERSION 1u

/* Everything that changes during stepping (and what identifies the model it fits), saved and
 * restored as a flat byte copy. 4 x 4 bytes, then 8-byte members, then 2 x 4 bytes: no
 * padding on any usual ABI (and the block is zeroed at allocation anyway). */
typedef struct {
    unsigned int magic, version, n_masses, hold;
    double params[NPAR];   /* must match the model's on restore */
    double z_wire0;        /* the first wire height: the origin of y and of dz */
    double X[NA];          /* [x, dz_(n-1), dz_n, dz_(n+1), 1] of the last step */
    double ratio;          /* the step before the last over the last (1 before 2 steps) */
    double last_step;      /* the size of the last step [s] (0 before the first) */
    double prev, prev2;    /* the input samples of the last two steps [m] */
    double time;           /* the sum of the steps taken [s] (TimeStepper.time; not in messages) */
    double n_steps;        /* the steps taken (exact up to 2^53) */
    int contact;           /* the contact regime the last step ended in */
    int stepped;           /* a step has been taken */
} PantoState;

typedef struct {
    int used, contact;
    double h, rho;
    double F[NS * NF];     /* [Phi, W_(n-1), W_n, W_(n+1), Gc], NS x NF */
} FullStep;

struct PcModel {
    PcAlloc mem;
    PantoState st;
    int hold;
    double kh, Fs;
    double A[2][NS * NS];  /* [free, contact] first-order matrices */
    double B[2][NS * 2];   /* their input columns: [dz_w, 1] */
    FullStep cache[PC_PANTOGRAPH_CACHE];
    int cache_next;
    /* scratch of the discretisation */
    double big[NA * NA], E[NA * NA], work[PC_EXPM_WORK(NA)];
    int piv[NA];
};

/* --- messages ------------------------------------------------------------------------------ */

static void put_msg(char *msg, const char *text)
{
    if (msg != NULL) {
        strncpy(msg, text, PC_MSG_LEN - 1);
        msg[PC_MSG_LEN - 1] = '\0';
    }
}

/* a double as Python's format(x, "g") writes it */
static void fmt_g(char *buf, size_t len, double x)
{
    if (x != x)
        snprintf(buf, len, "nan");
    else if (isinf(x))
        snprintf(buf, len, x > 0 ? "inf" : "-inf");
    else
        snprintf(buf, len, "%g", x);
}

/* --- parameters --------------------------------------------------------------------------- */

static void par_name(char *buf, size_t len, int j)
{
    static const char *const kinds[3] = {"m", "c", "k"};
    if (j < 3 * NM)
        snprintf(buf, len, "%s[%d]", kinds[j / NM], j % NM + 1);
    else
        snprintf(buf, len, "%s", j == 3 * NM ? "k_h" : "F_static");
}

/* the parameters from r[] in the order of PantoState.params */
static void read_params(const double *r, double *p)
{
    int i;
    for (i = 0; i < NM; ++i) {
        p[i] = r[PC_R_m_1 + i];
        p[NM + i] = r[PC_R_c_1 + i];
        p[2 * NM + i] = r[PC_R_k_1 + i];
    }
    p[3 * NM] = r[PC_R_k_h];
    p[3 * NM + 1] = r[PC_R_F_static];
}

/* The checks of the Python FMU, in its order: every Real parameter finite (m[1..n], c[1..n],
 * k[1..n], k_h, F_static), then PantographParameters (per mass m > 0, c >= 0, k >= 0; k_h > 0;
 * F_static in [0, PC_MAX_STATIC_UPLIFT]), then input_interpolation. */
static int check_params(const double *p, int interp, char *msg)
{
    char name[32], got[64], text[PC_MSG_LEN];
    int i, j;
    for (j = 0; j < NPAR; ++j) {
        if (!isfinite(p[j])) {
            par_name(name, sizeof name, j);
            fmt_g(got, sizeof got, p[j]);
            snprintf(text, sizeof text, "parameter '%s' must be a finite number (got %s)", name, got);
            put_msg(msg, text);
            return 0;
        }
    }
    for (i = 0; i < NM; ++i) {
        for (j = i; j < 3 * NM; j += NM) { /* m[i], c[i], k[i] */
            int positive = j < NM;
            if (positive ? !(p[j] > 0.0) : !(p[j] >= 0.0)) {
                par_name(name, sizeof name, j);
                fmt_g(got, sizeof got, p[j]);
                snprintf(text, sizeof text, "parameter '%s' must be %s (got %s)", name,
                         positive ? "> 0" : ">= 0", got);
                put_msg(msg, text);
                return 0;
            }
        }
    }
    if (!(p[3 * NM] > 0.0)) {
        fmt_g(got, sizeof got, p[3 * NM]);
        snprintf(text, sizeof text, "parameter 'k_h' must be > 0 (got %s)", got);
        put_msg(msg, text);
        return 0;
    }
    if (!(p[3 * NM + 1] >= 0.0 && p[3 * NM + 1] <= PC_MAX_STATIC_UPLIFT)) {
        char hi[64];
        fmt_g(got, sizeof got, p[3 * NM + 1]);
        fmt_g(hi, sizeof hi, PC_MAX_STATIC_UPLIFT);
        snprintf(text, sizeof text, "parameter 'F_static' must be in [0, %s] N (got %s)", hi, got);
        put_msg(msg, text);
        return 0;
    }
    if (interp < 0 || interp > 2) {
        snprintf(text, sizeof text, "parameter 'input_interpolation' must be 0, 1 or 2 (got %d)", interp);
        put_msg(msg, text);
        return 0;
    }
    return 1;
}

/* --- the two linear regimes ---------------------------------------------------------------
 * First-order form X' = A X + B [dz_w, 1] with the chain matrices of LumpedPantograph:
 *   contact: M y'' + C y' + (K + kh e0 e0^T) y = kh dz_w e0
 *   free:    M y'' + C y' + K y = F_s e0          (the contact force F_s is gone) */

/* element (i, j) of the tridiagonal chain matrix of v (element i joins dof i to i + 1, the
 * last to ground) */
static double chain(const double *v, int i, int j)
{
    if (i == j)
        return i > 0 ? v[i] + v[i - 1] : v[i];
    if (j == i + 1)
        return -v[i];
    if (i == j + 1)
        return -v[j];
    return 0.0;
}

static void build_regimes(PcModel *m)
{
    const double *p = m->st.params;
    int contact, i, j;
    for (contact = 0; contact < 2; ++contact) {
        double *A = m->A[contact], *B = m->B[contact];
        memset(A, 0, sizeof m->A[contact]);
        memset(B, 0, sizeof m->B[contact]);
        for (i = 0; i < NM; ++i) {
            const double minv = 1.0 / p[i];
            A[i * NS + NM + i] = 1.0;
            for (j = 0; j < NM; ++j) {
                double keff = chain(p + 2 * NM, i, j);
                if (contact && i == 0 && j == 0)
                    keff += m->kh;
                A[(NM + i) * NS + j] = -(minv * keff);
                A[(NM + i) * NS + NM + j] = -(minv * chain(p + NM, i, j));
            }
        }
        if (contact)
            B[NM * 2 + 0] = (1.0 / p[0]) * m->kh;
        else
            B[NM * 2 + 1] = (1.0 / p[0]) * m->Fs;
    }
}

/* --- discretisation ---------------------------------------------------------------------- */

/* m->E = expm of Van Loan's chain of integrators for a (sub)step h: Phi = E[:NS, :NS] and the
 * responses R0, R1, R2 / 2 to the inputs 1, tau, tau^2 (tau = s / h) in columns NS, NS + 1,
 * NS + 2, Gc to the constant load in column NS + 3. */
static void expm_blocks(PcModel *m, int contact, double h)
{
    const double *A = m->A[contact], *B = m->B[contact];
    double *big = m->big;
    int i, j;
    memset(big, 0, sizeof m->big);
    for (i = 0; i < NS; ++i) {
        for (j = 0; j < NS; ++j)
            big[i * NA + j] = A[i * NS + j] * h;
        big[i * NA + NS] = B[i * 2 + 0] * h;     /* w1 drives the input: w1 = 1, tau or tau^2 / 2 */
        big[i * NA + NS + 3] = B[i * 2 + 1] * h; /* the constant load */
    }
    big[NS * NA + NS + 1] = 1.0;                 /* w1' = w2 */
    big[(NS + 1) * NA + NS + 2] = 1.0;           /* w2' = w3 */
    pc_expm(NA, big, m->E, m->work, m->piv);
}

#define EL(i, j) (m->E[(i) * NA + (j)])

/* out = the state after a (sub)step h from x with the input ramping linearly u0 -> u1 */
static void advance(PcModel *m, const double *x, int contact, double h, double u0, double u1, double *out)
{
    int i, j;
    expm_blocks(m, contact, h);
    for (i = 0; i < NS; ++i) {
        const double R0 = EL(i, NS), R1 = EL(i, NS + 1), Gc = EL(i, NS + 3);
        double s = 0.0;
        for (j = 0; j < NS; ++j)
            s += EL(i, j) * x[j];
        s += (R0 - R1) * u0;
        s += R1 * u1;
        s += Gc;
        out[i] = s;
    }
}

/* [Phi, W_(n-1), W_n, W_(n+1), Gc] for a whole step h with the model's input hold (quadratic:
 * the sample before the step's start at tau = -rho), from the cache or computed into it */
static const double *full_step(PcModel *m, int contact, double h, double rho)
{
    FullStep *e;
    int k, i, j;
    if (m->hold != HOLD_QUADRATIC)
        rho = 1.0;
    for (k = 0; k < PC_PANTOGRAPH_CACHE; ++k) {
        e = &m->cache[k];
        if (e->used && e->contact == contact && e->h == h && e->rho == rho)
            return e->F;
    }
    e = &m->cache[m->cache_next];
    m->cache_next = (m->cache_next + 1) % PC_PANTOGRAPH_CACHE;
    expm_blocks(m, contact, h);
    for (i = 0; i < NS; ++i) {
        const double R0 = EL(i, NS), R1 = EL(i, NS + 1), R2 = 2.0 * EL(i, NS + 2), Gc = EL(i, NS + 3);
        double *row = e->F + i * NF;
        for (j = 0; j < NS; ++j)
            row[j] = EL(i, j);
        if (m->hold == HOLD_ZOH) {        /* the sample set at the start is held */
            row[NS] = 0.0;
            row[NS + 1] = 0.0;
            row[NS + 2] = R0;
        } else if (m->hold == HOLD_FOH) { /* u_n + (u_(n+1) - u_n) tau */
            row[NS] = 0.0;
            row[NS + 1] = R0 - R1;
            row[NS + 2] = R1;
        } else {                          /* the parabola through tau = -rho, 0, 1 */
            row[NS] = (R2 - R1) / (rho * (1.0 + rho));
            row[NS + 1] = R0 + (1.0 / rho - 1.0) * R1 - R2 / rho;
            row[NS + 2] = (rho * R1 + R2) / (1.0 + rho);
        }
        row[NS + 3] = Gc;
    }
    e->used = 1;
    e->contact = contact;
    e->h = h;
    e->rho = rho;
    return e->F;
}

#undef EL

static double gap(const PcModel *m, const double *x, double dz)
{
    return m->Fs + m->kh * (x[0] - dz);
}

/* the wire-height input over the step at tau in [0, 1] (quadratic: the parabola through dzm
 * at tau = -rho, dz0 at 0 and dz1 at 1) */
typedef struct {
    int hold;
    double dz0, dz1, c1, c2;
} InputCurve;

static InputCurve input_curve(int hold, double dzm, double dz0, double dz1, double rho)
{
    InputCurve u;
    u.hold = hold;
    u.dz0 = dz0;
    u.dz1 = dz1;
    u.c2 = (dzm - dz0 + rho * (dz1 - dz0)) / (rho * (1.0 + rho));
    u.c1 = dz1 - dz0 - u.c2;
    return u;
}

static double input_at(const InputCurve *u, double tau)
{
    if (u->hold == HOLD_ZOH)
        return u->dz1;
    if (u->hold == HOLD_FOH)
        return u->dz0 + (u->dz1 - u->dz0) * tau;
    return u->dz0 + (u->c1 + u->c2 * tau) * tau;
}

/* --- the interface ------------------------------------------------------------------------- */

PcModel *pc_model_new(const PcAlloc *mem, double *r, const int *iv, const char *const *s, char *msg)
{
    double p[NPAR];
    PcModel *m;
    const int interp = iv[PC_I_input_interpolation];
    const double z0 = r[PC_R_z_wire];
    (void)s;
    read_params(r, p);
    if (!check_params(p, interp, msg))
        return NULL;
    if (!isfinite(z0)) {
        char got[64], text[PC_MSG_LEN];
        fmt_g(got, sizeof got, z0);
        snprintf(text, sizeof text, "input 'z_wire' must be a finite number (got %s)", got);
        put_msg(msg, text);
        return NULL;
    }
    m = (PcModel *)mem->calloc(1, sizeof(PcModel));
    if (m == NULL) {
        put_msg(msg, "out of memory: the pantograph model cannot be allocated");
        return NULL;
    }
    m->mem = *mem;
    m->hold = interp;
    m->kh = p[3 * NM];
    m->Fs = p[3 * NM + 1];
    m->st.magic = STATE_MAGIC;
    m->st.version = STATE_VERSION;
    m->st.n_masses = (unsigned int)NM;
    m->st.hold = (unsigned int)interp;
    memcpy(m->st.params, p, sizeof p);
    m->st.z_wire0 = z0;
    /* X = [0, ..., 0, 1]: the static equilibrium */
    m->st.X[NA - 1] = 1.0;
    m->st.ratio = 1.0;
    m->st.last_step = 0.0;
    m->st.prev = z0;
    m->st.prev2 = z0;
    m->st.time = 0.0;
    m->st.n_steps = 0.0;
    m->st.contact = m->Fs > 0.0;
    m->st.stepped = 0;
    build_regimes(m);
    m->cache_next = 0;
    pc_model_outputs(m, r);
    return m;
}

void pc_model_free(PcModel *m)
{
    if (m != NULL) {
        void (*release)(void *) = m->mem.free;
        release(m);
    }
}

/* the outputs; returns whether F_contact + z_head is finite (TimeStepper.step's check) */
static int outputs(PcModel *m, double *r)
{
    const double w0 = m->st.z_wire0;
    const double y0 = m->st.X[0];
    const double g = m->Fs + m->kh * (y0 - (r[PC_R_z_wire] - w0));
    const double F = g > 0.0 ? g : 0.0;
    const double zh = (w0 + m->Fs / m->kh) + y0;
    double dF = 0.0, dy = 0.0;
    if (m->st.stepped) {
        /* the head's response to the newest input sample through the whole-step matrix of the
         * regime the last step ended in, and the penalty spring's direct -k_h */
        dy = full_step(m, m->st.contact, m->st.last_step, m->st.ratio)[NS + 2];
        dF = F > 0.0 ? m->kh * (dy - 1.0) : 0.0;
    }
    r[PC_R_F_contact] = F;
    r[PC_R_z_head] = zh;
    r[PC_R_dF_contact_dz_wire] = dF;
    r[PC_R_dz_head_dz_wire] = dy;
    return isfinite(F + zh);
}

void pc_model_outputs(PcModel *m, double *r)
{
    (void)outputs(m, r);
}

int pc_model_step(PcModel *m, double *r, double t, double h, char *msg)
{
    PantoState *st = &m->st;
    double *X = st->X;
    const double w0 = st->z_wire0;
    const double z_now = r[PC_R_z_wire];
    const double dz1 = z_now - w0, dz0 = st->prev - w0, dzm = st->prev2 - w0;
    const double rho = st->stepped ? st->last_step / h : 1.0;
    double xe[NS], x[NS], xm[NS], xhi[NS];
    const double *F;
    int contact, i, j, k, done;

    st->ratio = rho;
    contact = gap(m, X, m->hold == HOLD_ZOH ? dz1 : dz0) > 0.0;
    /* fast path: no contact switch within the step (the usual case) */
    X[NS] = dzm;
    X[NS + 1] = dz0;
    X[NS + 2] = dz1;
    F = full_step(m, contact, h, rho);
    for (i = 0; i < NS; ++i) {
        double sum = 0.0;
        for (j = 0; j < NF; ++j)
            sum += F[i * NF + j] * X[j];
        xe[i] = sum;
    }
    if ((gap(m, xe, dz1) > 0.0) == contact) {
        memcpy(X, xe, sizeof xe);
        st->contact = contact;
    } else {
        /* a switch inside the step: exact pieces for a ramp between points of the input curve */
        const InputCurve u = input_curve(m->hold, dzm, dz0, dz1, rho);
        double t_done = 0.0;
        memcpy(x, X, sizeof x);
        done = 0;
        for (k = 0; k < MAX_SWITCHES; ++k) {
            const double rem = h - t_done;
            const double ua = input_at(&u, t_done / h);
            double lo = 0.0, hi = rem;
            advance(m, x, contact, rem, ua, dz1, xe);
            if ((gap(m, xe, dz1) > 0.0) == contact) {
                memcpy(x, xe, sizeof x);
                done = 1;
                break;
            }
            memcpy(xhi, xe, sizeof xhi); /* the state at hi = rem */
            while (hi - lo > SWITCH_TOL * h) { /* bisection for the switch time in (0, rem) */
                const double mid = 0.5 * (lo + hi);
                const double um = input_at(&u, (t_done + mid) / h);
                advance(m, x, contact, mid, ua, um, xm);
                if ((gap(m, xm, um) > 0.0) == contact) {
                    lo = mid;
                } else {
                    hi = mid;
                    memcpy(xhi, xm, sizeof xhi); /* the state at hi (the same piece recomputed) */
                }
            }
            if (hi >= rem) { /* numerically at the end */
                memcpy(x, xe, sizeof x);
                done = 1;
                break;
            }
            memcpy(x, xhi, sizeof x);
            t_done += hi;
            contact = !contact;
        }
        if (!done) {
            char when[64], text[PC_MSG_LEN];
            fmt_g(when, sizeof when, t); /* the step's start, as TimeStepper's message */
            snprintf(text, sizeof text, "contact chatters: more than %d switches in one step at t = %s s",
                     MAX_SWITCHES, when);
            put_msg(msg, text);
            return PC_FAILED;
        }
        memcpy(X, x, sizeof x);
        st->contact = gap(m, x, dz1) > 0.0;
    }
    /* TimeStepper.step: the step taken, the input history shifted */
    st->last_step = h;
    st->stepped = 1;
    st->prev2 = st->prev;
    st->prev = z_now;
    st->n_steps += 1.0;
    st->time += h;
    if (!outputs(m, r)) {
        char when[64], text[PC_MSG_LEN];
        fmt_g(when, sizeof when, t + h); /* the step's end, as TimeStepper's message */
        snprintf(text, sizeof text, "non-finite output at t = %s s: the model diverged", when);
        put_msg(msg, text);
        return PC_FAILED;
    }
    return PC_OK;
}

size_t pc_model_state_size(const PcModel *m)
{
    (void)m;
    return sizeof(PantoState);
}

void pc_model_save(const PcModel *m, unsigned char *out)
{
    memcpy(out, &m->st, sizeof(PantoState));
}

int pc_model_load(PcModel *m, const unsigned char *in, size_t size, char *msg)
{
    PantoState st;
    char text[PC_MSG_LEN];
    int j;
    if (size != sizeof(PantoState)) {
        snprintf(text, sizeof text, "the state has %lu bytes; the state of this pantograph model has %lu",
                 (unsigned long)size, (unsigned long)sizeof(PantoState));
        put_msg(msg, text);
        return PC_REFUSED;
    }
    memcpy(&st, in, sizeof st);
    if (st.magic != STATE_MAGIC || st.version != STATE_VERSION) {
        put_msg(msg, "the state is not one of this pantograph model (other format or version)");
        return PC_REFUSED;
    }
    if (st.n_masses != (unsigned int)NM || st.hold != m->st.hold) {
        snprintf(text, sizeof text, "the state is one of a pantograph with %u masses and input_interpolation "
                 "%u; this one has %d and %u", st.n_masses, st.hold, NM, m->st.hold);
        put_msg(msg, text);
        return PC_REFUSED;
    }
    for (j = 0; j < NPAR; ++j) {
        if (!(st.params[j] == m->st.params[j])) {
            char name[32], a[64], b[64];
            par_name(name, sizeof name, j);
            fmt_g(a, sizeof a, st.params[j]);
            fmt_g(b, sizeof b, m->st.params[j]);
            snprintf(text, sizeof text, "the state is one of a pantograph with parameter '%s' = %s; this one "
                     "has %s", name, a, b);
            put_msg(msg, text);
            return PC_REFUSED;
        }
    }
    for (j = 0; j < NA; ++j) {
        if (!isfinite(st.X[j])) {
            put_msg(msg, "the state is damaged: a value in it is not finite");
            return PC_REFUSED;
        }
    }
    if ((st.contact != 0 && st.contact != 1) || (st.stepped != 0 && st.stepped != 1) || st.X[NA - 1] != 1.0
        || !isfinite(st.z_wire0) || !isfinite(st.prev) || !isfinite(st.prev2) || !isfinite(st.time)
        || !(st.ratio > 0.0 && isfinite(st.ratio)) || !(st.n_steps >= 0.0 && isfinite(st.n_steps))
        || (st.stepped ? !(st.last_step > 0.0 && isfinite(st.last_step)) : st.last_step != 0.0)) {
        put_msg(msg, "the state is damaged: it cannot be one this pantograph model saved");
        return PC_REFUSED;
    }
    m->st = st;
    return PC_OK;
}
