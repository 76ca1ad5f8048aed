/* The ASM2 string under N moving contact forces, stepped exactly in time (native model).
 *
 * The receptances fitted at export are a set of modes: a complex pole a, a residue c (its
 * output weight included), the contact point whose force drives it, the point it acts at
 * and a transport delay tau (pcosim_export.c). In time each mode is one complex state,
 * x' = a x + u(t - tau); a step integrates it exactly for the input held over the step
 * (zoh), ramped between samples (foh) or following the parabola through the newest three
 * (quadratic), the delayed input being a sum of at most four past samples. The wire
 * displacement at point i is the sum of Re(c x) over the modes acting at i; the wire height
 * is z0(x_i) + w_i with z0 the exported table of the initial height over one span.
 * This is catenary_model.realization.ASM2Realization, operation for operation.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "pcosim_export.h"
#include "pcosim_model.h"

#define MAX_PORTS PC_MAX_PANTOGRAPHS
#define STATE_MAGIC 0x61736d32u /* "asm2" */
#define MAX_HISTORY (1u << 27)  /* samples of all delay lines together */

typedef struct {
    double re, im;
} cplx;

static cplx cx(double re, double im) {
    cplx z;
    z.re = re;
    z.im = im;
    return z;
}
static cplx cadd(cplx a, cplx b) { return cx(a.re + b.re, a.im + b.im); }
static cplx csub(cplx a, cplx b) { return cx(a.re - b.re, a.im - b.im); }
static cplx cmul(cplx a, cplx b) { return cx(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re); }
static cplx cscale(cplx a, double s) { return cx(a.re * s, a.im * s); }
static double cabs_(cplx a) { return hypot(a.re, a.im); }
static cplx cdiv(cplx a, cplx b) { /* Smith's algorithm */
    double r, d;
    if (fabs(b.re) >= fabs(b.im)) {
        r = b.im / b.re;
        d = b.re + b.im * r;
        return cx((a.re + a.im * r) / d, (a.im - a.re * r) / d);
    }
    r = b.re / b.im;
    d = b.re * r + b.im;
    return cx((a.re * r + a.im) / d, (a.im * r - a.re) / d);
}
static cplx cexp_(cplx a) {
    double e = exp(a.re);
    return cx(e * cos(a.im), e * sin(a.im));
}
static cplx cexpm1_(cplx a) { /* exp(a) - 1 without cancellation for small a */
    double s = sin(a.im / 2);
    return cx(expm1(a.re) * cos(a.im) - 2 * s * s, exp(a.re) * sin(a.im));
}

/* phi_k(x) = sum_j x^j / (j + k)! : the integrals of exp over a step against 1, q, q^2 / 2 */
static cplx phi1(cplx x) {
    if (cabs_(x) < 1e-8) return cadd(cx(1.0, 0.0), cscale(x, 0.5));
    return cdiv(cexpm1_(x), x);
}
static cplx phi2(cplx x) {
    if (cabs_(x) < 1e-2) {
        cplx x2 = cmul(x, x), x3 = cmul(x2, x), x4 = cmul(x3, x);
        return cadd(cadd(cadd(cadd(cx(0.5, 0.0), cscale(x, 1.0 / 6)), cscale(x2, 1.0 / 24)), cscale(x3, 1.0 / 120)),
                    cscale(x4, 1.0 / 720));
    }
    return cdiv(csub(cexpm1_(x), x), cmul(x, x));
}
static cplx phi3(cplx x) {
    cplx x2 = cmul(x, x);
    if (cabs_(x) < 5e-2) {
        cplx x3 = cmul(x2, x), x4 = cmul(x3, x), x5 = cmul(x4, x);
        return cadd(cadd(cadd(cadd(cadd(cx(1.0 / 6, 0.0), cscale(x, 1.0 / 24)), cscale(x2, 1.0 / 120)),
                              cscale(x3, 1.0 / 720)),
                         cscale(x4, 1.0 / 5040)),
                    cscale(x5, 1.0 / 40320));
    }
    return cdiv(csub(csub(cexpm1_(x), x), cscale(x2, 0.5)), cmul(x2, x));
}

/* Integral over s in [s0, s1] of exp(a (h - s)) (c0 + c1 q + c2 q^2), q = (s - s0)/(s1 - s0). */
static cplx piece(cplx a, double h, double s0, double s1, double c0, double c1, double c2) {
    double d = s1 - s0;
    cplx x, sum;
    if (d <= 0) return cx(0.0, 0.0);
    x = cscale(a, d);
    sum = cadd(cadd(cscale(phi1(x), c0), cscale(phi2(x), c1)), cscale(phi3(x), 2.0 * c2));
    return cscale(cmul(cexp_(cscale(a, h - s1)), sum), d);
}

/* Weights of the samples at positions nodes[0..n-1] [s] for the interpolant through them,
 * integrated against exp(a (h - s)) over [s0, s1]. */
static void lagrange_piece(cplx a, double h, double s0, double s1, const double *nodes, int n, cplx *out) {
    int k, o, p;
    double at[3];
    at[0] = s0;
    at[1] = 0.5 * (s0 + s1);
    at[2] = s1;
    for (k = 0; k < n; ++k) {
        double v[3], c0, c1, c2;
        for (p = 0; p < 3; ++p) {
            double b = 1.0;
            for (o = 0; o < n; ++o)
                if (o != k) b *= (at[p] - nodes[o]) / (nodes[k] - nodes[o]);
            v[p] = b;
        }
        /* the quadratic c0 + c1 q + c2 q^2 through the values at q = 0, 1/2, 1 */
        c0 = v[0];
        c1 = -3.0 * v[0] + 4.0 * v[1] - v[2];
        c2 = 2.0 * v[0] - 4.0 * v[1] + 2.0 * v[2];
        out[k] = piece(a, h, s0, s1, c0, c1, c2);
    }
}

/* Weights G[0..3] of the input samples m, m+1, m+2, m+3 back for a delay (m + theta) h. */
static void input_weights(cplx a, double h, double theta, int hold, cplx *G) {
    double t = theta * h;
    int j, pass;
    for (j = 0; j < 4; ++j) G[j] = cx(0.0, 0.0);
    if (hold == 0) {
        G[0] = piece(a, h, t, h, 1.0, 0.0, 0.0);
        G[1] = piece(a, h, 0.0, t, 1.0, 0.0, 0.0);
        return;
    }
    for (pass = 0; pass < 2; ++pass) {
        /* piece [t, h] lies between samples 1 (at t) and 0 (at h + t); [0, t] between 2 and 1 */
        double lo = pass == 0 ? t : 0.0, hi = pass == 0 ? h : t;
        int newest = pass, deg = hold == 1 ? 1 : 2, lags[3], nl = 0;
        double nodes[3];
        cplx w[3];
        if (hi - lo <= 0) continue;
        for (j = newest + deg; j >= newest; --j) {
            lags[nl] = j;
            nodes[nl] = (1.0 - j + theta) * h;
            ++nl;
        }
        lagrange_piece(a, h, lo, hi, nodes, nl, w);
        for (j = 0; j < nl; ++j) G[lags[j]] = cadd(G[lags[j]], w[j]);
    }
}

/* Weights of an undelayed mode for a step h whose previous one was rho h long. */
static void undelayed_weights(cplx a, double h, double rho, int hold, cplx *G) {
    double nodes[3];
    int j;
    for (j = 0; j < 4; ++j) G[j] = cx(0.0, 0.0);
    nodes[0] = h;
    nodes[1] = 0.0;
    nodes[2] = -rho * h;
    if (hold == 0)
        G[0] = piece(a, h, 0.0, h, 1.0, 0.0, 0.0);
    else
        lagrange_piece(a, h, 0.0, h, nodes, hold == 1 ? 2 : 3, G);
}

/* The changing part of the model, saved and restored as one block (with the history). */
typedef struct {
    unsigned magic, n_modes, n_points, nbuf;
    unsigned pos, n_steps;
    double h, h0;         /* the step now and the one the delay lines were set up for; 0: none yet */
    double last_step;     /* 0 before the first step */
    double last_ratio;    /* the last step's step_ratio */
    double t;             /* time of the outputs (positions) */
} Header;

struct PcModel {
    PcAlloc mem;
    int n, hold, has_delay;
    double speed, x_start, F_mean[MAX_PORTS];
    Header hd;
    cplx *x;           /* n_modes */
    double *buf;       /* n * nbuf: each channel's ring of input samples */
    int *lag;          /* n_modes: m, whole steps of delay */
    unsigned char *und; /* n_modes: driven without delay (m = 0, theta = 0) */
    cplx *E, *G;       /* n_modes, 4 n_modes: for the set-up step h0 */
    cplx *Ev, *Gv;     /* for another step or ratio (modes without delay only) */
    double v_h, v_rho; /* the key of Ev, Gv; 0: none */
    double D[MAX_PORTS][MAX_PORTS];
};

static cplx mode_a(int k) { return cx(pc_mode_a[2 * k], pc_mode_a[2 * k + 1]); }
static cplx mode_c(int k) { return cx(pc_mode_c[2 * k], pc_mode_c[2 * k + 1]); }

static void steady(PcModel *m) {
    int k;
    unsigned j;
    for (k = 0; k < PC_N_MODES; ++k) /* x = -u / a under constant inputs */
        m->x[k] = cdiv(cx(-m->F_mean[pc_mode_in[k]], 0.0), mode_a(k));
    if (m->buf)
        for (k = 0; k < m->n; ++k)
            for (j = 0; j < m->hd.nbuf; ++j) m->buf[(size_t)k * m->hd.nbuf + j] = m->F_mean[k];
}

static void free_step(PcModel *m) {
    if (m->buf) m->mem.free(m->buf);
    if (m->lag) m->mem.free(m->lag);
    if (m->und) m->mem.free(m->und);
    if (m->E) m->mem.free(m->E);
    if (m->G) m->mem.free(m->G);
    m->buf = NULL;
    m->lag = NULL;
    m->und = NULL;
    m->E = m->G = NULL;
}

/* Mode k's delay in whole steps of h, and the fraction of a step beyond (theta). */
static int mode_lag(int k, double h, double *theta) {
    double steps = pc_mode_tau[k] / h, mk = floor(steps + 1e-12), th = steps - mk;
    if (mk > (double)MAX_HISTORY) mk = (double)MAX_HISTORY;
    th = th < 0.0 ? 0.0 : (th > 1.0 ? 1.0 : th);
    *theta = th < 1e-12 ? 0.0 : th;
    return (int)mk;
}

/* The samples of each delay line for steps of h: the longest delay in whole steps and 5. */
static size_t delay_length(double h) {
    int k, mmax = 0;
    double theta;
    for (k = 0; k < PC_N_MODES; ++k) {
        int lag = mode_lag(k, h, &theta);
        if (lag > mmax) mmax = lag;
    }
    return (size_t)mmax + 5;
}

/* Discretise for steps of h: delays, weights and a history of nbuf samples per channel. */
static int set_step(PcModel *m, double h, char *msg) {
    int k, mmax = 0;
    size_t nbuf;
    free_step(m);
    m->lag = (int *)m->mem.calloc(PC_N_MODES, sizeof(int));
    m->und = (unsigned char *)m->mem.calloc(PC_N_MODES, 1);
    m->E = (cplx *)m->mem.calloc(PC_N_MODES, sizeof(cplx));
    m->G = (cplx *)m->mem.calloc(4 * PC_N_MODES, sizeof(cplx));
    if (!m->lag || !m->und || !m->E || !m->G) {
        snprintf(msg, PC_MSG_LEN, "out of memory");
        return PC_FAILED;
    }
    for (k = 0; k < PC_N_MODES; ++k) {
        double theta;
        cplx a = mode_a(k);
        m->lag[k] = mode_lag(k, h, &theta);
        m->und[k] = m->lag[k] == 0 && theta == 0.0;
        if (m->lag[k] > mmax) mmax = m->lag[k];
        m->E[k] = cexp_(cscale(a, h));
        input_weights(a, h, theta, m->hold, m->G + 4 * k);
    }
    nbuf = delay_length(h);
    if (nbuf * (size_t)m->n > MAX_HISTORY) {
        snprintf(msg, PC_MSG_LEN,
                 "a step of %g s is too small for the delay lines (%lu samples of up to %g s delay)", h,
                 (unsigned long)(nbuf * (size_t)m->n), mmax * h);
        free_step(m);
        return PC_REFUSED;
    }
    m->buf = (double *)m->mem.calloc(nbuf * (size_t)m->n, sizeof(double));
    if (!m->buf) {
        snprintf(msg, PC_MSG_LEN, "out of memory for the delay lines");
        free_step(m);
        return PC_FAILED;
    }
    m->hd.nbuf = (unsigned)nbuf;
    m->hd.h = m->hd.h0 = h;
    m->hd.pos = 0;
    for (k = 0; k < m->n; ++k) {
        size_t j;
        for (j = 0; j < nbuf; ++j) m->buf[(size_t)k * nbuf + j] = m->F_mean[k]; /* history: the steady force */
    }
    m->v_h = 0.0;
    return PC_OK;
}

/* (E, G) for a step of h after one rho h long: the set-up ones unless the step changed;
 * the modes with a delay keep the set-up ones (their step cannot change). */
static void weights_for(PcModel *m, double h, double rho, const cplx **E, const cplx **G) {
    int k;
    if (h == m->hd.h0 && (rho == 1.0 || m->hold != 2)) {
        *E = m->E;
        *G = m->G;
        return;
    }
    if (m->hold != 2) rho = 1.0;
    if (!(m->v_h == h && m->v_rho == rho)) {
        for (k = 0; k < PC_N_MODES; ++k) {
            cplx a = mode_a(k);
            if (!m->und[k]) {
                m->Ev[k] = m->E[k];
                memcpy(m->Gv + 4 * k, m->G + 4 * k, 4 * sizeof(cplx));
                continue;
            }
            m->Ev[k] = cexp_(cscale(a, h));
            undelayed_weights(a, h, rho, m->hold, m->Gv + 4 * k);
        }
        m->v_h = h;
        m->v_rho = rho;
    }
    *E = m->Ev;
    *G = m->Gv;
}

static double z0_at(double x) { /* linear interpolation in the periodic table of z0 */
    double s = fmod(x - pc_z0_x0, pc_z0_span);
    int i;
    if (s < 0) s += pc_z0_span;
    s /= pc_z0_dx;
    i = (int)s;
    if (i >= PC_Z0_N) i = PC_Z0_N - 1;
    return pc_z0[i] + (s - i) * (pc_z0[i + 1] - pc_z0[i]);
}

void pc_model_outputs(PcModel *m, double *r) {
    double w[MAX_PORTS];
    int i, j, k;
    for (i = 0; i < m->n; ++i) w[i] = 0.0;
    for (k = 0; k < PC_N_MODES; ++k) {
        cplx c = mode_c(k);
        w[pc_mode_out[k]] += c.re * m->x[k].re - c.im * m->x[k].im;
    }
    for (i = 0; i < MAX_PORTS; ++i) {
        int p = i < m->n ? i : m->n - 1; /* the ports beyond n repeat the trailing point */
        double x = m->x_start + m->speed * m->hd.t + pc_offsets[p];
        r[PC_R_x_1 + i] = x;
        r[PC_R_w_1 + i] = w[p];
        r[PC_R_z_wire_1 + i] = z0_at(x) + w[p];
        for (j = 0; j < MAX_PORTS; ++j)
            r[PC_R_dz_wire_1_dF_contact_1 + MAX_PORTS * i + j] = j < m->n ? m->D[p][j] : 0.0;
    }
}

PcModel *pc_model_new(const PcAlloc *mem, double *r, const int *iv, const char *const *s, char *msg) {
    PcModel *m;
    int i, hold = iv[PC_I_input_interpolation];
    double Fm = r[PC_R_F_mean], x0 = r[PC_R_x_start];
    (void)s;
    if (hold < 0 || hold > 2) {
        snprintf(msg, PC_MSG_LEN, "parameter 'input_interpolation' must be 0, 1 or 2 (got %d)", hold);
        return NULL;
    }
    if (!isfinite(Fm)) {
        snprintf(msg, PC_MSG_LEN, "parameter 'F_mean' must be a finite number (got %g)", Fm);
        return NULL;
    }
    if (!(Fm >= 0.0 && Fm <= PC_MAX_STATIC_UPLIFT)) {
        snprintf(msg, PC_MSG_LEN, "parameter 'F_mean' must be in [0, %g] N (got %g)", PC_MAX_STATIC_UPLIFT, Fm);
        return NULL;
    }
    if (!isfinite(x0)) {
        snprintf(msg, PC_MSG_LEN, "parameter 'x_start' must be a finite number (got %g)", x0);
        return NULL;
    }
    m = (PcModel *)mem->calloc(1, sizeof(PcModel));
    if (!m) return NULL;
    m->mem = *mem;
    m->n = PC_N_POINTS;
    m->hold = hold;
    m->speed = r[PC_R_speed];
    m->x_start = x0;
    for (i = 0; i < m->n; ++i) m->F_mean[i] = Fm;
    m->x = (cplx *)mem->calloc(PC_N_MODES, sizeof(cplx));
    m->Ev = (cplx *)mem->calloc(PC_N_MODES, sizeof(cplx));
    m->Gv = (cplx *)mem->calloc(4 * PC_N_MODES, sizeof(cplx));
    if (!m->x || !m->Ev || !m->Gv) {
        snprintf(msg, PC_MSG_LEN, "out of memory");
        pc_model_free(m);
        return NULL;
    }
    for (i = 0; i < PC_N_MODES; ++i) m->has_delay |= pc_mode_tau[i] > 0.0;
    m->hd.magic = STATE_MAGIC;
    m->hd.n_modes = PC_N_MODES;
    m->hd.n_points = (unsigned)m->n;
    m->hd.last_ratio = 1.0;
    steady(m);
    pc_model_outputs(m, r);
    return m;
}

void pc_model_free(PcModel *m) {
    if (!m) return;
    free_step(m);
    if (m->x) m->mem.free(m->x);
    if (m->Ev) m->mem.free(m->Ev);
    if (m->Gv) m->mem.free(m->Gv);
    m->mem.free(m);
}

static void jacobian(PcModel *m, const cplx *G) {
    int i, j, k;
    for (i = 0; i < m->n; ++i)
        for (j = 0; j < m->n; ++j) m->D[i][j] = 0.0;
    for (k = 0; k < PC_N_MODES; ++k) /* the newest sample's weight in the modes it drives at once */
        if (m->lag[k] == 0) {
            cplx cg = cmul(mode_c(k), G[4 * k]);
            m->D[pc_mode_out[k]][pc_mode_in[k]] += cg.re;
        }
}

int pc_model_step(PcModel *m, double *r, double t, double h, char *msg) {
    const cplx *E, *G;
    double rho;
    unsigned nbuf;
    int i, k, rc;
    if (m->hd.h == 0.0) {
        rc = set_step(m, h, msg);
        if (rc != PC_OK) return rc;
    }
    if (fabs(h - m->hd.h) > 1e-9 * m->hd.h) {
        if (m->has_delay) {
            snprintf(msg, PC_MSG_LEN,
                     "the ASM2 realisation with delayed responses (several pantographs) was set up for steps of %g s "
                     "(got %g s): its delay lines hold the inputs of equal steps, so the step cannot change",
                     m->hd.h, h);
            return PC_REFUSED;
        }
        m->hd.h = h;
    }
    rho = m->hd.last_step == 0.0 ? 1.0 : m->hd.last_step / h;
    weights_for(m, m->hd.h, rho, &E, &G);
    nbuf = m->hd.nbuf;
    m->hd.pos = (m->hd.pos + 1) % nbuf;
    for (i = 0; i < m->n; ++i) m->buf[(size_t)i * nbuf + m->hd.pos] = r[PC_R_F_contact_1 + i]; /* lag 0 */
    for (k = 0; k < PC_N_MODES; ++k) {
        const double *u = m->buf + (size_t)pc_mode_in[k] * nbuf;
        cplx acc = cmul(E[k], m->x[k]);
        int j;
        for (j = 0; j < 4; ++j) {
            const cplx g = G[4 * k + j];
            if (g.re != 0.0 || g.im != 0.0) {
                unsigned lag = (unsigned)(m->lag[k] + j) % nbuf;
                acc = cadd(acc, cscale(g, u[(m->hd.pos + nbuf - lag) % nbuf]));
            }
        }
        m->x[k] = acc;
    }
    m->hd.last_ratio = rho;
    m->hd.last_step = h;
    m->hd.n_steps += 1;
    m->hd.t = t + h;
    jacobian(m, G);
    pc_model_outputs(m, r);
    for (i = 0; i < MAX_PORTS; ++i)
        if (!isfinite(r[PC_R_w_1 + i])) {
            snprintf(msg, PC_MSG_LEN, "non-finite output at t = %g s: the model diverged", t + h);
            return PC_FAILED;
        }
    return PC_OK;
}

size_t pc_model_state_size(const PcModel *m) {
    return sizeof(Header) + PC_N_MODES * sizeof(cplx) + (size_t)m->n * m->hd.nbuf * sizeof(double) +
           sizeof m->D;
}

void pc_model_save(const PcModel *m, unsigned char *out) {
    size_t nb = (size_t)m->n * m->hd.nbuf * sizeof(double);
    memcpy(out, &m->hd, sizeof(Header));
    out += sizeof(Header);
    memcpy(out, m->x, PC_N_MODES * sizeof(cplx));
    out += PC_N_MODES * sizeof(cplx);
    if (nb) memcpy(out, m->buf, nb);
    out += nb;
    memcpy(out, m->D, sizeof m->D);
}

/* Whether a state's header and its values (n bytes after it) are what this model saves: the
 * delay lines as long as their step makes them, the ring position within them, every
 * number finite. Checked before a state changes anything. */
static int state_sound(const Header *hd, const unsigned char *values, size_t n, size_t n_points) {
    size_t i;
    if (!(hd->h0 == 0.0 || (isfinite(hd->h0) && hd->h0 > 0.0))) return 0;
    if (hd->h0 == 0.0 ? hd->nbuf != 0 : (hd->nbuf != delay_length(hd->h0) ||
                                          (size_t)hd->nbuf * n_points > MAX_HISTORY))
        return 0;
    if (hd->nbuf && hd->pos >= hd->nbuf) return 0;
    if (!(isfinite(hd->h) && hd->h >= 0.0 && isfinite(hd->t) && isfinite(hd->last_step) && hd->last_step >= 0.0 &&
          isfinite(hd->last_ratio)))
        return 0;
    for (i = 0; i + sizeof(double) <= n; i += sizeof(double)) {
        double x;
        memcpy(&x, values + i, sizeof x);
        if (!isfinite(x)) return 0;
    }
    return 1;
}

int pc_model_load(PcModel *m, const unsigned char *in, size_t size, char *msg) {
    Header hd;
    size_t nb;
    if (size < sizeof hd) {
        snprintf(msg, PC_MSG_LEN, "the state is not one of this ASM2 catenary (%lu bytes)", (unsigned long)size);
        return PC_REFUSED;
    }
    memcpy(&hd, in, sizeof hd);
    nb = (size_t)hd.n_points * hd.nbuf * sizeof(double);
    if (hd.magic != STATE_MAGIC || hd.n_modes != PC_N_MODES || hd.n_points != (unsigned)m->n ||
        size != sizeof hd + PC_N_MODES * sizeof(cplx) + nb + sizeof m->D) {
        snprintf(msg, PC_MSG_LEN, "the state is not one of this ASM2 catenary (%u modes, %u points)", hd.n_modes,
                 hd.n_points);
        return PC_REFUSED;
    }
    if (!state_sound(&hd, in + sizeof hd, nb + PC_N_MODES * sizeof(cplx) + sizeof m->D, (size_t)m->n)) {
        snprintf(msg, PC_MSG_LEN, "the state is damaged: it cannot be one this ASM2 catenary saved");
        return PC_REFUSED;
    }
    if (hd.h0 != m->hd.h0 || hd.nbuf != m->hd.nbuf) { /* discretised for another step: set up again */
        if (hd.h0 == 0.0) {
            free_step(m);
        } else {
            int rc = set_step(m, hd.h0, msg);
            if (rc != PC_OK) return rc;
            if (m->hd.nbuf != hd.nbuf) {
                snprintf(msg, PC_MSG_LEN, "the state's delay lines do not fit this FMU");
                return PC_REFUSED;
            }
        }
    }
    m->hd = hd;
    in += sizeof hd;
    memcpy(m->x, in, PC_N_MODES * sizeof(cplx));
    in += PC_N_MODES * sizeof(cplx);
    if (nb) memcpy(m->buf, in, nb);
    in += nb;
    memcpy(m->D, in, sizeof m->D);
    m->v_h = 0.0;
    return PC_OK;
}
