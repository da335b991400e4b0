/*
 * Lumped-mass pantograph core (see lumped.h for the equations).
 */
#include "lumped.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NA (2 * PL_MAX_MASSES + 3)   /* largest augmented system [x, f, w, s] */

typedef struct {
    double dt;                       /* 0: empty slot */
    double Phi[2 * PL_MAX_MASSES][2 * PL_MAX_MASSES];
    double Gf[2 * PL_MAX_MASSES], Gw[2 * PL_MAX_MASSES], Gs[2 * PL_MAX_MASSES];
} pl_disc;

struct pl_model {
    pl_params p;
    int n;
    double F_static, h_default, z_base_default;
    double A[2 * PL_MAX_MASSES][2 * PL_MAX_MASSES];   /* x' = A x + B u, u = [f, w, w'] */
    double B[2 * PL_MAX_MASSES][3];
    pl_disc cache[PL_CACHE];
    int next_slot;
    /* state */
    double x[2 * PL_MAX_MASSES];
    double w, t, z_head_eq, z_base0;
    /* the last step, for pl_step_jacobian (not state) */
    int jac;                          /* JAC_NONE, JAC_INSTANT, JAC_STEP, JAC_RESTORED */
    double jac_dt;
    pl_inputs jac_in;
};

enum { JAC_NONE, JAC_INSTANT, JAC_STEP, JAC_RESTORED };

static int failf(char *err, size_t n, const char *fmt, ...)
{
    if (err && n) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, n, fmt, ap);
        va_end(ap);
    }
    return PL_ERROR;
}

int pl_builtin_params(int which, pl_params *p)
{
    memset(p, 0, sizeof *p);
    if (which == 0) {
        /* EN 50318:2002 reference pantograph, models/pantograph_lumped/data/en50318_two_mass.toml */
        p->n = 2;
        p->mass[0] = 7.2;  p->mass[1] = 15.0;   /* [CODE] m1 head, m2 frame */
        p->k[0] = 4200.0;  p->k[1] = 50.0;      /* [CODE] k1 head-frame, k2 frame-base */
        p->c[0] = 10.0;    p->c[1] = 90.0;      /* [CODE] c1 head-frame, c2 frame-base */
        p->static_force = 120.0;                /* [INF] constant uplift */
        return PL_OK;
    }
    if (which == 1) {
        /* three-mass, models/pantograph_lumped/data/three_mass.toml (DSA380-type values recalled
         * from Zhou & Zhang, Finite Elem. Anal. Des. 47 (2011); NOT checked against the paper) */
        p->n = 3;
        p->mass[0] = 7.12; p->mass[1] = 6.0;   p->mass[2] = 5.8;   /* [LIT?] */
        p->k[0] = 9430.0;  p->k[1] = 14100.0;  p->k[2] = 0.1;      /* [LIT?] */
        p->c[0] = 0.0;     p->c[1] = 0.0;      p->c[2] = 70.0;     /* [LIT?] */
        p->static_force = 120.0;                                   /* [TYP] */
        return PL_OK;
    }
    return PL_ERROR;
}

/* ---- small dense linear algebra (row major, n <= NA) ----------------------------------- */

static void matmul(int n, double (*a)[NA], double (*b)[NA], double (*out)[NA])
{
    double tmp[NA][NA];
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            double s = 0.0;
            for (int k = 0; k < n; ++k) s += a[i][k] * b[k][j];
            tmp[i][j] = s;
        }
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) out[i][j] = tmp[i][j];
}

/* Solve P X = Q in place (X -> Q) by Gaussian elimination with partial pivoting. */
static int solve(int n, double (*P)[NA], double (*Q)[NA])
{
    for (int c = 0; c < n; ++c) {
        int piv = c;
        for (int r = c + 1; r < n; ++r)
            if (fabs(P[r][c]) > fabs(P[piv][c])) piv = r;
        if (P[piv][c] == 0.0) return PL_ERROR;
        if (piv != c)
            for (int j = 0; j < n; ++j) {
                double t = P[c][j]; P[c][j] = P[piv][j]; P[piv][j] = t;
                t = Q[c][j]; Q[c][j] = Q[piv][j]; Q[piv][j] = t;
            }
        for (int r = c + 1; r < n; ++r) {
            double f = P[r][c] / P[c][c];
            if (f == 0.0) continue;
            for (int j = c; j < n; ++j) P[r][j] -= f * P[c][j];
            for (int j = 0; j < n; ++j) Q[r][j] -= f * Q[c][j];
        }
    }
    for (int c = n - 1; c >= 0; --c)
        for (int j = 0; j < n; ++j) {
            double s = Q[c][j];
            for (int k = c + 1; k < n; ++k) s -= P[c][k] * Q[k][j];
            Q[c][j] = s / P[c][c];
        }
    return PL_OK;
}

/* E = exp(Z): scaling and squaring with the [13/13] Pade approximant (Higham, SIAM J. Matrix
 * Anal. Appl. 26 (2005), algorithm 2.3, theta_13 = 5.37). */
static int expm(int n, double (*Z)[NA], double (*E)[NA])
{
    static const double b[14] = {64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                                 1187353796428800.0, 129060195264000.0, 10559470521600.0,
                                 670442572800.0, 33522128640.0, 1323241920.0, 40840800.0,
                                 960960.0, 16380.0, 182.0, 1.0};
    double A[NA][NA], A2[NA][NA], A4[NA][NA], A6[NA][NA], U[NA][NA], V[NA][NA], T[NA][NA];
    double norm = 0.0;
    for (int j = 0; j < n; ++j) {
        double s = 0.0;
        for (int i = 0; i < n; ++i) s += fabs(Z[i][j]);
        if (s > norm) norm = s;
    }
    int sq = norm > 5.371920351148152 ? (int)ceil(log2(norm / 5.371920351148152)) : 0;
    double scale = ldexp(1.0, -sq);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) A[i][j] = Z[i][j] * scale;
    matmul(n, A, A, A2);
    matmul(n, A2, A2, A4);
    matmul(n, A4, A2, A6);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            double I = i == j ? 1.0 : 0.0;
            T[i][j] = b[13] * A6[i][j] + b[11] * A4[i][j] + b[9] * A2[i][j];
            U[i][j] = b[7] * A6[i][j] + b[5] * A4[i][j] + b[3] * A2[i][j] + b[1] * I;
            V[i][j] = b[12] * A6[i][j] + b[10] * A4[i][j] + b[8] * A2[i][j];
        }
    matmul(n, A6, T, T);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) T[i][j] += U[i][j];
    matmul(n, A, T, U);                                      /* U = A (A6 (...) + ...) */
    matmul(n, A6, V, V);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            double I = i == j ? 1.0 : 0.0;
            V[i][j] += b[6] * A6[i][j] + b[4] * A4[i][j] + b[2] * A2[i][j] + b[0] * I;
        }
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            T[i][j] = V[i][j] - U[i][j];                     /* (V - U) E = V + U */
            E[i][j] = V[i][j] + U[i][j];
        }
    if (solve(n, T, E) != PL_OK) return PL_ERROR;
    for (int k = 0; k < sq; ++k) matmul(n, E, E, E);
    return PL_OK;
}

/* ---- model ------------------------------------------------------------------------------- */

pl_model *pl_new(const pl_params *p, double F_static, double working_height_default,
                 char *err, size_t err_size)
{
    if (!p || p->n < 1 || p->n > PL_MAX_MASSES) {
        failf(err, err_size, "number of masses must be 1..%d, got %d", PL_MAX_MASSES,
              p ? p->n : 0);
        return NULL;
    }
    int n = p->n;
    for (int i = 0; i < n; ++i) {
        if (!(isfinite(p->mass[i]) && p->mass[i] > 0.0)) {
            failf(err, err_size, "parameter 'mass_%d' = %g kg must be finite and > 0", i + 1,
                  p->mass[i]);
            return NULL;
        }
        if (!(isfinite(p->k[i]) && p->k[i] >= 0.0)) {
            failf(err, err_size, "parameter 'stiffness_%d' = %g N/m must be finite and >= 0",
                  i + 1, p->k[i]);
            return NULL;
        }
        if (!(isfinite(p->c[i]) && p->c[i] >= 0.0)) {
            failf(err, err_size, "parameter 'damping_%d' = %g N s/m must be finite and >= 0",
                  i + 1, p->c[i]);
            return NULL;
        }
    }
    double F = F_static < 0.0 ? p->static_force : F_static;
    if (!(isfinite(F) && F > 0.0)) {
        failf(err, err_size, "parameter 'static_force' = %g N must be finite and > 0", F);
        return NULL;
    }
    if (!isfinite(working_height_default)) {
        failf(err, err_size, "parameter 'working_height_default' = %g m is not finite",
              working_height_default);
        return NULL;
    }
    pl_model *m = calloc(1, sizeof *m);
    if (!m) {
        failf(err, err_size, "out of memory");
        return NULL;
    }
    m->p = *p;
    m->n = n;
    m->F_static = F;
    m->h_default = working_height_default;
    m->z_base_default = 3.9;
    /* chain matrices: element i joins mass i to mass i+1 (the last one to the base) */
    double K[PL_MAX_MASSES][PL_MAX_MASSES] = {{0}}, C[PL_MAX_MASSES][PL_MAX_MASSES] = {{0}};
    for (int i = 0; i < n; ++i) {
        K[i][i] += p->k[i];
        C[i][i] += p->c[i];
        if (i + 1 < n) {
            K[i + 1][i + 1] += p->k[i];  K[i][i + 1] -= p->k[i];  K[i + 1][i] -= p->k[i];
            C[i + 1][i + 1] += p->c[i];  C[i][i + 1] -= p->c[i];  C[i + 1][i] -= p->c[i];
        }
    }
    for (int i = 0; i < n; ++i) {
        m->A[i][n + i] = 1.0;                                   /* y' = v */
        for (int j = 0; j < n; ++j) {
            m->A[n + i][j] = -K[i][j] / p->mass[i];             /* v' = -M^-1 (K y + C v) */
            m->A[n + i][n + j] = -C[i][j] / p->mass[i];
        }
    }
    m->B[n][0] = 1.0 / p->mass[0];                             /* head force */
    m->B[2 * n - 1][1] = p->k[n - 1] / p->mass[n - 1];         /* base spring k_N w */
    m->B[2 * n - 1][2] = p->c[n - 1] / p->mass[n - 1];         /* base damper c_N w' */
    m->z_base0 = m->z_base_default;
    return m;
}

void pl_free(pl_model *m) { free(m); }

int pl_n(const pl_model *m) { return m->n; }

/* Phi, G_f, G_w, G_s of a step dt from exp(Z dt), Z the augmented system [x, f, w, s] with
 * f' = 0, w' = s, s' = 0 (Van Loan, IEEE Trans. Autom. Control 23 (1978)). */
static const pl_disc *discrete(pl_model *m, double dt)
{
    for (int k = 0; k < PL_CACHE; ++k)
        if (m->cache[k].dt == dt) return &m->cache[k];
    int n2 = 2 * m->n, na = n2 + 3;
    double Z[NA][NA] = {{0}}, E[NA][NA];
    for (int i = 0; i < n2; ++i) {
        for (int j = 0; j < n2; ++j) Z[i][j] = m->A[i][j] * dt;
        Z[i][n2] = m->B[i][0] * dt;
        Z[i][n2 + 1] = m->B[i][1] * dt;
        Z[i][n2 + 2] = m->B[i][2] * dt;
    }
    Z[n2 + 1][n2 + 2] = dt;
    if (expm(na, Z, E) != PL_OK) return NULL;
    pl_disc *d = &m->cache[m->next_slot];
    m->next_slot = (m->next_slot + 1) % PL_CACHE;
    d->dt = dt;
    for (int i = 0; i < n2; ++i) {
        for (int j = 0; j < n2; ++j) d->Phi[i][j] = E[i][j];
        d->Gf[i] = E[i][n2];
        d->Gw[i] = E[i][n2 + 1];
        d->Gs[i] = E[i][n2 + 2];
    }
    return d;
}

int pl_discrete(pl_model *m, double dt, double *Phi, double *Gf, double *Gw, double *Gs)
{
    if (!(dt > 0.0)) return PL_ERROR;
    const pl_disc *d = discrete(m, dt);
    if (!d) return PL_ERROR;
    int n2 = 2 * m->n;
    for (int i = 0; i < n2; ++i) {
        for (int j = 0; j < n2; ++j) Phi[i * n2 + j] = d->Phi[i][j];
        Gf[i] = d->Gf[i];
        Gw[i] = d->Gw[i];
        Gs[i] = d->Gs[i];
    }
    return PL_OK;
}

static int check_inputs(const pl_inputs *in, double t, char *err, size_t err_size)
{
    static const char *const names[] = {"F_contact", "z_base", "phi_base", "y_base", "F_aero_z",
                                        "F_em_z", "z_head_eq"};
    const double v[] = {in->F_contact, in->z_base, in->phi_base, in->y_base, in->F_aero_z,
                        in->F_em_z, in->z_head_eq};
    for (int i = 0; i < 7; ++i)
        if (!isfinite(v[i]))
            return failf(err, err_size, "input '%s' is not finite (%g) at t = %.9g s", names[i],
                         v[i], t);
    if (in->F_contact < 0.0)
        return failf(err, err_size, "input 'F_contact' must be >= 0 (magnitude), got %.17g at "
                     "t = %.9g s", in->F_contact, t);
    return PL_OK;
}

static void outputs(const pl_model *m, const pl_inputs *in, pl_outputs *out)
{
    double z_head = m->z_head_eq + m->x[0];
    double h = z_head - in->z_base;
    out->z_head = z_head;
    out->v_head = m->x[m->n];
    out->y_head = in->y_base - h * sin(in->phi_base);    /* mount rotated by phi_base */
    out->F_static = m->F_static;
}

/* Head at z_head_eq (if > 0, else z_base + working height) at rest, in static equilibrium. */
int pl_initialize(pl_model *m, double t0, const pl_inputs *in, pl_outputs *out, char *err,
                  size_t err_size)
{
    if (check_inputs(in, t0, err, err_size) != PL_OK) return PL_ERROR;
    double z_eq = in->z_head_eq > 0.0 ? in->z_head_eq : in->z_base + m->h_default;
    if (!(z_eq > in->z_base))
        return failf(err, err_size, "input 'z_head_eq' = %.4f m is not above the pantograph "
                     "base z_base = %.4f m at t = %.9g s", z_eq, in->z_base, t0);
    m->t = t0;
    m->z_base0 = in->z_base;
    m->z_head_eq = z_eq;
    memset(m->x, 0, sizeof m->x);
    m->w = 0.0;
    m->jac = JAC_INSTANT;
    m->jac_in = *in;
    outputs(m, in, out);
    return PL_OK;
}

/* x1 = Phi x0 + G_f f + G_w w0 + G_s s (exact for f held, w ramped). */
int pl_step(pl_model *m, double t, double dt, const pl_inputs *in, pl_outputs *out, char *err,
            size_t err_size)
{
    if (check_inputs(in, t, err, err_size) != PL_OK) return PL_ERROR;
    if (!(dt > 0.0) || !isfinite(dt))
        return failf(err, err_size, "step size must be finite and > 0, got %g at t = %.9g s",
                     dt, t);
    const pl_disc *d = discrete(m, dt);
    if (!d) return failf(err, err_size, "matrix exponential failed for dt = %g s", dt);
    int n2 = 2 * m->n;
    double f = m->F_static - in->F_contact + in->F_aero_z + in->F_em_z;
    double w1 = in->z_base - m->z_base0;
    double s = (w1 - m->w) / dt;
    double x1[2 * PL_MAX_MASSES];
    for (int i = 0; i < n2; ++i) {
        double acc = 0.0;
        for (int j = 0; j < n2; ++j) acc += d->Phi[i][j] * m->x[j];
        x1[i] = acc + d->Gf[i] * f + d->Gw[i] * m->w + d->Gs[i] * s;
    }
    memcpy(m->x, x1, (size_t)n2 * sizeof(double));
    m->w = w1;
    m->t = t + dt;
    m->jac = JAC_STEP;
    m->jac_dt = dt;
    m->jac_in = *in;
    outputs(m, in, out);
    return PL_OK;
}

int pl_step_jacobian(pl_model *m, double *J, char *err, size_t err_size)
{
    enum { ZH, VH, YH };                                 /* rows */
    enum { FC, ZB, PHI, YB, FA, FE };                    /* columns */
    const pl_inputs *in = &m->jac_in;
    double s = sin(in->phi_base), h = m->z_head_eq + m->x[0] - in->z_base;
    int j;
    if (m->jac == JAC_NONE)
        return failf(err, err_size, "step Jacobian asked before initialization");
    if (m->jac == JAC_RESTORED)
        return failf(err, err_size, "step Jacobian: no step since the state was set (it belongs "
                     "to a step; do one first)");
    memset(J, 0, sizeof(double) * PL_JAC_ROWS * PL_JAC_COLS);
    if (m->jac == JAC_STEP) {
        const pl_disc *d = discrete(m, m->jac_dt);
        if (!d)
            return failf(err, err_size, "matrix exponential failed for dt = %g s", m->jac_dt);
        for (int r = ZH; r <= VH; ++r) {                 /* x1 = Phi x0 + G_f f + G_s s */
            int i = r == ZH ? 0 : m->n;                  /* head displacement, velocity */
            J[r * PL_JAC_COLS + FC] = -d->Gf[i];          /* f = F_static - F_contact + ... */
            J[r * PL_JAC_COLS + FA] = d->Gf[i];
            J[r * PL_JAC_COLS + FE] = d->Gf[i];
            J[r * PL_JAC_COLS + ZB] = d->Gs[i] / m->jac_dt;  /* s = (w1 - w0) / dt */
        }
    }
    /* y_head = y_base - (z_head - z_base) sin(phi_base) */
    for (j = 0; j < PL_JAC_COLS; ++j)
        J[YH * PL_JAC_COLS + j] = -J[ZH * PL_JAC_COLS + j] * s;
    J[YH * PL_JAC_COLS + ZB] += s;
    J[YH * PL_JAC_COLS + PHI] = -h * cos(in->phi_base);
    J[YH * PL_JAC_COLS + YB] = 1.0;
    return PL_OK;
}

size_t pl_state_size(const pl_model *m) { return (size_t)(2 * m->n + 4) * sizeof(double); }

void pl_state_save(const pl_model *m, void *buf)
{
    double *b = buf;
    int n2 = 2 * m->n;
    memcpy(b, m->x, (size_t)n2 * sizeof(double));
    b[n2] = m->w;
    b[n2 + 1] = m->t;
    b[n2 + 2] = m->z_head_eq;
    b[n2 + 3] = m->z_base0;
}

void pl_state_load(pl_model *m, const void *buf)
{
    const double *b = buf;
    int n2 = 2 * m->n;
    memcpy(m->x, b, (size_t)n2 * sizeof(double));
    m->w = b[n2];
    m->t = b[n2 + 1];
    m->z_head_eq = b[n2 + 2];
    m->z_base0 = b[n2 + 3];
    m->jac = m->jac == JAC_NONE ? JAC_NONE : JAC_RESTORED;   /* the last step is not state */
}
