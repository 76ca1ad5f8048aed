/* Small dense real linear algebra for the native pcosim models: see pcosim_linalg.h. */
#include "pcosim_linalg.h"

#include <math.h>
#include <string.h>

void pc_matmul(int m, int k, int n, const double *A, const double *B, double *C)
{
    int i, j, l;
    for (i = 0; i < m; ++i) {
        double *c = C + (size_t)i * n;
        const double *a = A + (size_t)i * k;
        for (j = 0; j < n; ++j)
            c[j] = 0.0;
        for (l = 0; l < k; ++l) {
            const double ail = a[l];
            const double *b = B + (size_t)l * n;
            if (ail == 0.0)
                continue;
            for (j = 0; j < n; ++j)
                c[j] += ail * b[j];
        }
    }
}

void pc_matvec(int m, int n, const double *A, const double *x, double *y)
{
    int i, j;
    for (i = 0; i < m; ++i) {
        const double *a = A + (size_t)i * n;
        double s = 0.0;
        for (j = 0; j < n; ++j)
            s += a[j] * x[j];
        y[i] = s;
    }
}

double pc_norm1(int m, int n, const double *A)
{
    double best = 0.0;
    int i, j;
    for (j = 0; j < n; ++j) {
        double s = 0.0;
        for (i = 0; i < m; ++i)
            s += fabs(A[(size_t)i * n + j]);
        if (s != s)
            return s;
        if (s > best)
            best = s;
    }
    return best;
}

int pc_lu_factor(int n, double *A, int *piv)
{
    int i, j, k;
    for (k = 0; k < n; ++k) {
        int p = k;
        double big = fabs(A[(size_t)k * n + k]);
        double d;
        for (i = k + 1; i < n; ++i) {
            double v = fabs(A[(size_t)i * n + k]);
            if (v > big) {
                big = v;
                p = i;
            }
        }
        piv[k] = p;
        if (p != k) {
            double *rk = A + (size_t)k * n, *rp = A + (size_t)p * n;
            for (j = 0; j < n; ++j) {
                double t = rk[j];
                rk[j] = rp[j];
                rp[j] = t;
            }
        }
        d = A[(size_t)k * n + k];
        if (d == 0.0 || !isfinite(d))
            return k + 1;
        for (i = k + 1; i < n; ++i) {
            double *ri = A + (size_t)i * n;
            const double *rk = A + (size_t)k * n;
            double l = ri[k] / d;
            ri[k] = l;
            if (l == 0.0)
                continue;
            for (j = k + 1; j < n; ++j)
                ri[j] -= l * rk[j];
        }
    }
    return 0;
}

void pc_lu_solve(int n, const double *LU, const int *piv, int nrhs, double *B)
{
    int i, j, k;
    for (k = 0; k < n; ++k) { /* the row swaps, in order */
        int p = piv[k];
        if (p != k) {
            double *bk = B + (size_t)k * nrhs, *bp = B + (size_t)p * nrhs;
            for (j = 0; j < nrhs; ++j) {
                double t = bk[j];
                bk[j] = bp[j];
                bp[j] = t;
            }
        }
    }
    for (i = 1; i < n; ++i) { /* L y = P b, unit diagonal */
        double *bi = B + (size_t)i * nrhs;
        for (k = 0; k < i; ++k) {
            const double l = LU[(size_t)i * n + k];
            const double *bk = B + (size_t)k * nrhs;
            if (l == 0.0)
                continue;
            for (j = 0; j < nrhs; ++j)
                bi[j] -= l * bk[j];
        }
    }
    for (i = n - 1; i >= 0; --i) { /* U x = y */
        double *bi = B + (size_t)i * nrhs;
        const double d = LU[(size_t)i * n + i];
        for (k = i + 1; k < n; ++k) {
            const double u = LU[(size_t)i * n + k];
            const double *bk = B + (size_t)k * nrhs;
            if (u == 0.0)
                continue;
            for (j = 0; j < nrhs; ++j)
                bi[j] -= u * bk[j];
        }
        for (j = 0; j < nrhs; ++j)
            bi[j] /= d;
    }
}

int pc_solve(int n, double *A, int *piv, int nrhs, double *B)
{
    int bad = pc_lu_factor(n, A, piv);
    if (bad)
        return bad;
    pc_lu_solve(n, A, piv, nrhs, B);
    return 0;
}

/* --- the matrix exponential ------------------------------------------------------------- */

/* Coefficients b_0..b_m of the [m/m] Pade approximant of exp, p_m(x) = sum b_j x^j with
 * b_j proportional to (2m - j)! m! / ((2m)! j! (m - j)!), scaled so that b_m = 1; the
 * denominator is p_m(-x). */
static const double pade3[4] = {120.0, 60.0, 12.0, 1.0};
static const double pade5[6] = {30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0};
static const double pade7[8] = {17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0};
static const double pade9[10] = {17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0,
                                 2162160.0, 110880.0, 3960.0, 90.0, 1.0};
static const double pade13[14] = {64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                                  1187353796428800.0, 129060195264000.0, 10559470521600.0,
                                  670442572800.0, 33522128640.0, 1323241920.0, 40840800.0,
                                  960960.0, 16380.0, 182.0, 1.0};

/* The largest 1-norm for which the [m/m] approximant has a backward error below the unit
 * roundoff of IEEE double (Higham 2005, Table 2.3), m = 3, 5, 7, 9, 13. */
#define PC_THETA3 1.495585217958292e-2
#define PC_THETA5 2.539398330063230e-1
#define PC_THETA7 9.504178996162932e-1
#define PC_THETA9 2.097847961257068e0
#define PC_THETA13 5.371920351148152e0

size_t pc_expm_work_size(int n)
{
    return n > 0 ? (size_t)PC_EXPM_WORK((size_t)n) : 0;
}

/* A diagonal similarity by powers of 2, exact in binary floating point (the Parlett-Reinsch
 * iteration, without permutations): B = D^-1 A D with the off-diagonal 1-norms of row and
 * column i brought within a factor 2 of each other; d[i] = D_ii, whose exponent stays within
 * +-PC_BAL_MAX. */
#define PC_BAL_MAX 128
static void balance(int n, const double *A, double *B, double *d)
{
    int i, j, sweep, changed = 1;
    memcpy(B, A, (size_t)n * n * sizeof(double));
    for (i = 0; i < n; ++i)
        d[i] = 1.0;
    for (sweep = 0; changed && sweep < 64; ++sweep) {
        changed = 0;
        for (i = 0; i < n; ++i) {
            double c = 0.0, r = 0.0, f = 1.0, s;
            int e, k = 0;
            for (j = 0; j < n; ++j) {
                if (j != i) {
                    c += fabs(B[(size_t)j * n + i]);
                    r += fabs(B[(size_t)i * n + j]);
                }
            }
            if (c == 0.0 || r == 0.0)
                continue;
            s = c + r;
            (void)frexp(d[i], &e);
            /* f = 2^k with c f^2 in [r / 2, 2 r): after scaling the column sum is c f and the
             * row sum r / f */
            while (c * f * f < 0.5 * r && e + k < PC_BAL_MAX) {
                f *= 2.0;
                ++k;
            }
            while (c * f * f >= 2.0 * r && e + k > -PC_BAL_MAX) {
                f *= 0.5;
                --k;
            }
            if (k != 0 && c * f + r / f < 0.95 * s) {
                d[i] *= f;
                for (j = 0; j < n; ++j) {
                    B[(size_t)i * n + j] /= f;
                    B[(size_t)j * n + i] *= f;
                }
                changed = 1;
            }
        }
    }
}

/* X = sum_t c[t] P[t] (+ d I), P[t] n x n */
static void lincomb(int n, double *X, int terms, const double *const *P, const double *c, double d)
{
    size_t i, nn = (size_t)n * n;
    int t;
    for (i = 0; i < nn; ++i) {
        double s = 0.0;
        for (t = 0; t < terms; ++t)
            s += c[t] * P[t][i];
        X[i] = s;
    }
    for (i = 0; i < (size_t)n; ++i)
        X[i * n + i] += d;
}

/* out = X^6 (c12 X^6 + c10 X^4 + c8 X^2) + c6 X^6 + c4 X^4 + c2 X^2 + c0 I, with c = the
 * coefficients from c[0] by twos (c[0], c[2], ..., c[12]), P = (X^6, X^4, X^2); tmp scratch. */
static void pade13_half(int n, const double *const *P, const double *c, double *tmp, double *out)
{
    size_t k, nn = (size_t)n * n;
    double c3[3];
    c3[0] = c[12];
    c3[1] = c[10];
    c3[2] = c[8];
    lincomb(n, tmp, 3, P, c3, 0.0);
    pc_matmul(n, n, n, P[0], tmp, out);
    c3[0] = c[6];
    c3[1] = c[4];
    c3[2] = c[2];
    lincomb(n, tmp, 3, P, c3, c[0]);
    for (k = 0; k < nn; ++k)
        out[k] += tmp[k];
}

static void fill_nan(int n, double *E)
{
    size_t i, nn = (size_t)n * n;
    for (i = 0; i < nn; ++i)
        E[i] = NAN;
}

/* exp(A) by Higham's Algorithm 2.3; work holds 7 n^2 doubles */
static int expm_core(int n, const double *A, double *E, double *work, int *piv)
{
    const size_t nn = (size_t)n * n;
    double *W0 = work, *W1 = work + nn, *W2 = work + 2 * nn, *W3 = work + 3 * nn;
    double *T = work + 4 * nn, *U = work + 5 * nn, *V = work + 6 * nn;
    double nrm;
    int s = 0, i;
    size_t k;

    nrm = pc_norm1(n, n, A);
    /* W0 = X^2, W1 = X^4, W2 = X^6 and W3 = X^8 (degree 9) or X = A / 2^s (degree 13) */
    if (nrm <= PC_THETA9) {
        const double *b;
        const double *Pe[5], *Po[5];
        double ce[5], co[5];
        int deg, terms, t;
        if (nrm <= PC_THETA3) {
            deg = 3;
            b = pade3;
        } else if (nrm <= PC_THETA5) {
            deg = 5;
            b = pade5;
        } else if (nrm <= PC_THETA7) {
            deg = 7;
            b = pade7;
        } else {
            deg = 9;
            b = pade9;
        }
        pc_matmul(n, n, n, A, A, W0);
        if (deg >= 5)
            pc_matmul(n, n, n, W0, W0, W1);
        if (deg >= 7)
            pc_matmul(n, n, n, W1, W0, W2);
        if (deg >= 9)
            pc_matmul(n, n, n, W1, W1, W3);
        terms = (deg - 1) / 2; /* powers X^2 .. X^(deg-1) */
        Pe[0] = W0;
        Pe[1] = W1;
        Pe[2] = W2;
        Pe[3] = W3;
        for (t = 0; t < terms; ++t) {
            Po[t] = Pe[t];
            co[t] = b[2 * t + 3]; /* odd: b_3 X^2 + b_5 X^4 + ... (times X later) */
            ce[t] = b[2 * t + 2]; /* even: b_2 X^2 + b_4 X^4 + ... */
        }
        lincomb(n, T, terms, Po, co, b[1]);
        pc_matmul(n, n, n, A, T, U);
        lincomb(n, V, terms, Pe, ce, b[0]);
    } else {
        /* scale by 2^-s so that the norm is at most theta_13: s = ceil(log2(nrm / theta13)) */
        int e;
        double f = frexp(nrm / PC_THETA13, &e); /* nrm / theta13 = f 2^e, f in [0.5, 1) */
        const double *b = pade13;
        const double *P3[3];
        s = (f == 0.5) ? e - 1 : e;
        if (s < 0)
            s = 0;
        for (k = 0; k < nn; ++k) /* W3 = A / 2^s, exactly */
            W3[k] = ldexp(A[k], -s);
        pc_matmul(n, n, n, W3, W3, W0);
        pc_matmul(n, n, n, W0, W0, W1);
        pc_matmul(n, n, n, W1, W0, W2);
        P3[0] = W2;
        P3[1] = W1;
        P3[2] = W0;
        /* U = X [X^6 (b13 X^6 + b11 X^4 + b9 X^2) + b7 X^6 + b5 X^4 + b3 X^2 + b1 I] */
        pade13_half(n, P3, b + 1, V, U);
        pc_matmul(n, n, n, W3, U, T);
        memcpy(U, T, nn * sizeof(double));
        /* V = X^6 (b12 X^6 + b10 X^4 + b8 X^2) + b6 X^6 + b4 X^4 + b2 X^2 + b0 I */
        pade13_half(n, P3, b, T, V);
    }
    /* r = (V - U)^-1 (V + U) */
    for (k = 0; k < nn; ++k) {
        W0[k] = V[k] - U[k];
        E[k] = V[k] + U[k];
    }
    if (pc_solve(n, W0, piv, n, E)) {
        fill_nan(n, E);
        return 2;
    }
    /* undo the scaling: exp(A) = r(A / 2^s)^(2^s) */
    for (i = 0; i < s; ++i) {
        pc_matmul(n, n, n, E, E, T);
        memcpy(E, T, nn * sizeof(double));
    }
    return 0;
}

int pc_expm(int n, const double *A, double *E, double *work, int *piv)
{
    const size_t nn = (size_t)n * n;
    double *Bal = work + 7 * nn, *d = work + 8 * nn;
    double nrm;
    int rc, i, j;
    if (n <= 0)
        return 0;
    nrm = pc_norm1(n, n, A);
    if (!isfinite(nrm)) {
        fill_nan(n, E);
        return 1;
    }
    /* Balancing first (exp(A) = D exp(D^-1 A D) D^-1; a preprocessing outside Algorithm 2.3),
     * kept only if it lowers the 1-norm, which sets the degree and the scaling: for the poorly
     * scaled matrices of mechanical systems (stiffness over mass beside unit velocity
     * couplings) it avoids most of the overscaling and the accuracy it costs in the squarings
     * (for the pantograph's step matrices at h = 0.01 s the error drops from 6e-14 to 2e-16
     * of the largest element). */
    balance(n, A, Bal, d);
    if (!(pc_norm1(n, n, Bal) < nrm))
        return expm_core(n, A, E, work, piv);
    rc = expm_core(n, Bal, E, work, piv);
    if (rc)
        return rc;
    for (i = 0; i < n; ++i) /* exp(A) = D exp(D^-1 A D) D^-1, exact */
        for (j = 0; j < n; ++j)
            E[(size_t)i * n + j] *= d[i] / d[j];
    return 0;
}

int pc_expm_a(const PcAlloc *mem, int n, const double *A, double *E)
{
    double *work;
    int *piv;
    int rc;
    if (n <= 0)
        return 0;
    work = (double *)mem->calloc(pc_expm_work_size(n), sizeof(double));
    piv = (int *)mem->calloc((size_t)n, sizeof(int));
    if (work == NULL || piv == NULL) {
        if (work)
            mem->free(work);
        if (piv)
            mem->free(piv);
        fill_nan(n, E);
        return 3;
    }
    rc = pc_expm(n, A, E, work, piv);
    mem->free(work);
    mem->free(piv);
    return rc;
}
