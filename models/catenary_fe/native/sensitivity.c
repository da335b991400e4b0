/* The step Jacobian of the linear catenary (README.md "Step Jacobian"; catenary.h).
 *
 * A step (step.c) maps the state at t and the inputs to the state at t + dt through nsub
 * sub-steps of (2) and (3). With the active set of every sub-step frozen (the slack droppers S_i
 * and the contacts A_i it ended with) that map is smooth in the inputs, and its derivative is
 * the same recurrence run on a perturbation (tangent-linear) state, zero at t:
 *     K_eff ddu_r = -2 K du_n + (4/h) M dv_n + sum_k [dF_k,n N_k,n + F_k,n N'_k,n dx_k,n]
 *                   + B_S(n) ds_n + sum_{A_i} F_k,i N'_k,i dx_k,i                         (2')
 *     (D_SS - I/k_d) ds_S + G_SA dF_A = -B_S^T (du_n + ddu_r)
 *     G_SA^T ds_S + (N^T Z + I/k_c)_AA dF_A = dz_k,i - N_k^T (du_n + ddu_r) - w'_k,i dx_k,i   (3')
 *     ddu = ddu_r + Z_A dF_A + K_eff^-1 B_S ds_S,  du_n+1 = du_n + ddu,
 *     M dv_n+1 = (2/h) M ddu - M dv_n
 * (N' = dN/dx the shape functions' slope, w' = N'^T u_i the wire's slope at the contact at the
 * end of sub-step i); dx_k,i = (i/nsub) dx_k and dz_k,i = (i/nsub) dz_head_k as the step
 * interpolates them. One band solve per sub-step and direction (x_pantograph_k, z_head_k) with
 * the step's factor, one LU of the bordered matrix (3) per sub-step for all directions. The
 * outputs: F_contact_k = F_k; z_wire_k = N(x_k)^T u; y_contact_k = stagger(x_k) - y_head_k;
 * uplifts = w_c at the monitored supports (minus the static state).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cat_internal.h"

#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

#define TANGENT_CUT 1e-30   /* relative size below which a tangent increment is dropped */

#define JALLOC(ptr, count) do { (ptr) = calloc((size_t)(count) > 0 ? (size_t)(count) : 1, \
    sizeof(*(ptr))); if (!(ptr)) return -1; } while (0)

int cat_jac_alloc(pc_catenary *c)
{
    jac_work *j = &c->jac;
    int n = c->n, m = c->m, nd = c->nd, nsys = nd + m < MAX_SYSTEM ? nd + m : MAX_SYSTEM;
    JALLOC(j->J, (size_t)PC_JAC_ROWS(m) * PC_JAC_COLS(m));
    JALLOC(j->tu, (size_t)2 * m * n);
    JALLOC(j->tMv, (size_t)2 * m * n);
    JALLOC(j->tR, (size_t)2 * m * n);
    JALLOC(j->tF, (size_t)2 * m * m);
    JALLOC(j->ts, (size_t)2 * m * nd);
    JALLOC(j->rhs, n);
    JALLOC(j->ddu, n);
    JALLOC(j->Mdd, n);
    JALLOC(j->A, (size_t)nsys * nsys);
    JALLOC(j->r, (size_t)nsys * 2 * m);
    JALLOC(j->piv, nsys);
    JALLOC(j->S, nd);
    JALLOC(j->Ac, m);
    j->status = JAC_NONE;
    return cat_jac_reserve(c, 8);
}

void cat_jac_free(pc_catenary *c)
{
    jac_work *j = &c->jac;
    void *ptrs[] = {j->x, j->F, j->slope, j->con, j->slack, j->J, j->tu, j->tMv, j->tR, j->tF,
                    j->ts,
                    j->rhs, j->ddu, j->Mdd, j->A, j->r, j->piv, j->S, j->Ac};
    size_t i;
    for (i = 0; i < sizeof ptrs / sizeof ptrs[0]; ++i)
        free(ptrs[i]);
    memset(j, 0, sizeof *j);
}

/* Room for a step of nsub sub-steps in the record (0, or -1 out of memory: record unchanged). */
int cat_jac_reserve(pc_catenary *c, int nsub)
{
    jac_work *j = &c->jac;
    size_t m = (size_t)c->m, nd = (size_t)(c->nd > 0 ? c->nd : 1), cap = (size_t)nsub;
    double *x, *F, *slope;
    unsigned char *con, *slack;
    if (nsub <= j->cap)
        return 0;
    x = realloc(j->x, cap * m * sizeof(double));
    if (x)
        j->x = x;
    F = realloc(j->F, cap * m * sizeof(double));
    if (F)
        j->F = F;
    slope = realloc(j->slope, cap * m * sizeof(double));
    if (slope)
        j->slope = slope;
    con = realloc(j->con, cap * m);
    if (con)
        j->con = con;
    slack = realloc(j->slack, cap * nd);
    if (slack)
        j->slack = slack;
    if (!x || !F || !slope || !con || !slack)
        return -1;
    j->cap = nsub;
    return 0;
}

/* dN/dx at x: the slopes of the Hermite shape functions of cat_hermite (same DOFs, the anchored
 * ones zero). */
void cat_hermite_slope(const pc_catenary *c, double xq, int idx[4], double dw[4])
{
    int e = cat_element_index(c, xq), k;
    double he = c->h[e], xi = (xq - c->x[e]) / he, xi2 = xi * xi;
    dw[0] = (6.0 * xi2 - 6.0 * xi) / he;          /* d/dx (1 - 3 xi^2 + 2 xi^3) */
    dw[1] = 1.0 - 4.0 * xi + 3.0 * xi2;            /* d/dx he (xi - 2 xi^2 + xi^3) */
    dw[2] = (6.0 * xi - 6.0 * xi2) / he;           /* d/dx (3 xi^2 - 2 xi^3) */
    dw[3] = 3.0 * xi2 - 2.0 * xi;                  /* d/dx he (xi^3 - xi^2) */
    idx[0] = NDOF * e;
    idx[1] = NDOF * e + 1;
    idx[2] = NDOF * (e + 1);
    idx[3] = NDOF * (e + 1) + 1;
    if (c->elem_fixed[e])
        for (k = 0; k < 4; ++k)
            if (!c->freedof[idx[k]])
                dw[k] = 0.0;
}

/* w' = N'(x)^T v: the slope of the contact wire of displacement v at x. */
static double wire_slope(const pc_catenary *c, double xq, const double *v)
{
    int idx[4], a;
    double dw[4], s = 0.0;
    cat_hermite_slope(c, xq, idx, dw);
    for (a = 0; a < 4; ++a)
        s += dw[a] * v[idx[a]];
    return s;
}

/* N(x)^T v */
static double wire_value(const pc_catenary *c, double xq, const double *v)
{
    int e, idx[4], a;
    double w[4], s = 0.0;
    cat_hermite(c, xq, &e, idx, w);
    for (a = 0; a < 4; ++a)
        s += w[a] * v[idx[a]];
    return s;
}

/* d stagger / dx (pc_catenary_stagger: +-s (1 - 2 xi) over each span). */
static double stagger_slope(const pc_catenary *c, double xq)
{
    double Ls = c->p.span_length;
    int k = (int)floor(xq / Ls);
    if (k > c->p.n_spans - 1)
        k = c->p.n_spans - 1;
    return ((k % 2 == 0) ? -2.0 : 2.0) * c->p.stagger / Ls;
}

/* The end of sub-step i of the step being advanced (step.c, after its commit). */
void cat_jac_record(pc_catenary *c, int i, const double *xs)
{
    jac_work *j = &c->jac;
    int k, m = c->m;
    if (i < 0 || i >= j->cap)
        return;
    for (k = 0; k < m; ++k) {
        j->x[i * m + k] = xs[k];
        j->F[i * m + k] = c->F[k];
        j->con[i * m + k] = c->contact[k];
        j->slope[i * m + k] = c->contact[k] ? wire_slope(c, xs[k], c->u) : 0.0;
    }
    if (c->nd > 0)
        memcpy(j->slack + (size_t)i * c->nd, c->slack, (size_t)c->nd);
}

/* y = M x from M's six nonzeros per row (M_OFFSETS). */
static void mass_times(const pc_catenary *c, const double *x, double *y)
{
    int i, k;
    for (i = 0; i < c->n; ++i) {
        double s = 0.0;
        for (k = 0; k < 6; ++k) {
            int jj = i + M_OFFSETS[i % 2][k];
            if (jj >= 0 && jj < c->n)
                s += M6_VAL(c, i, k) * x[jj];
        }
        y[i] = s;
    }
}

/* LU factorisation with partial pivoting of A (size q, row major) in place; -1 if singular. */
static int lu_factor(int q, double *A, int *piv)
{
    int i, k, l;
    for (k = 0; k < q; ++k) {
        int p = k;
        for (i = k + 1; i < q; ++i)
            if (fabs(A[i * q + k]) > fabs(A[p * q + k]))
                p = i;
        if (!(fabs(A[p * q + k]) > 0.0))
            return -1;
        piv[k] = p;
        if (p != k)
            for (l = 0; l < q; ++l) {
                double t = A[k * q + l];
                A[k * q + l] = A[p * q + l];
                A[p * q + l] = t;
            }
        for (i = k + 1; i < q; ++i) {
            double f = A[i * q + k] /= A[k * q + k];
            for (l = k + 1; l < q; ++l)
                A[i * q + l] -= f * A[k * q + l];
        }
    }
    return 0;
}

static void lu_solve(int q, const double *A, const int *piv, double *b)
{
    int i, l;
    for (i = 0; i < q; ++i) {
        double t;
        if (piv[i] != i) {
            t = b[i];
            b[i] = b[piv[i]];
            b[piv[i]] = t;
        }
        for (l = 0; l < i; ++l)
            b[i] -= A[i * q + l] * b[l];
    }
    for (i = q - 1; i >= 0; --i) {
        for (l = i + 1; l < q; ++l)
            b[i] -= A[i * q + l] * b[l];
        b[i] /= A[i * q + i];
    }
}

/* The tangent-linear pass (2'), (3') over the recorded sub-steps, for the 2m directions
 * d = 2k (x_pantograph_k) and d = 2k + 1 (z_head_k). */
static int tangent_pass(pc_catenary *c, char *err, size_t es)
{
    jac_work *j = &c->jac;
    const int n = c->n, m = c->m, nd = c->nd, ndir = 2 * m, nsub = j->nsub;
    const double inv_kd = 1.0 / c->kd, inv_kc = 1.0 / c->kc;
    step_slot *sl;
    int i, d, k, l, a, q, rc;
    rc = cat_slot_for(c, j->h, &sl, err, es);
    if (rc)
        return rc;
    memset(j->tu, 0, sizeof(double) * (size_t)ndir * n);
    memset(j->tMv, 0, sizeof(double) * (size_t)ndir * n);
    memset(j->tR, 0, sizeof(double) * (size_t)ndir * n);
    memset(j->tF, 0, sizeof(double) * (size_t)ndir * m);
    if (nd > 0)
        memset(j->ts, 0, sizeof(double) * (size_t)ndir * nd);
    for (i = 0; i < nsub; ++i) {
        const double f = (double)(i + 1) / nsub, fp = (double)i / nsub;
        const double *xi = j->x + i * m, *Fi = j->F + i * m, *wi = j->slope + i * m;
        const unsigned char *coni = j->con + i * m, *sli = j->slack + (size_t)i * nd;
        const int ip = i > 0 ? i - 1 : 0;                /* the previous sub-step (i > 0) */
        const double *xp = j->x + ip * m, *Fp = j->F + ip * m;
        const unsigned char *slp = j->slack + (size_t)ip * nd;
        int ns = 0, na = 0, size;
        double *A = j->A;
        for (l = 0; l < nd; ++l)
            if (sli[l])
                j->S[ns++] = l;
        for (k = 0; k < m; ++k)
            if (coni[k]) {
                j->Ac[na++] = k;
                cat_contact_columns(c, k, sl, xi[k]);    /* z_k, g_k, N_k at x_k,i */
            }
        size = ns + na;
        if (size > MAX_SYSTEM) {
            cat_msg(err, es, "catenary: step Jacobian: %d slack droppers and contacts in "
                    "sub-step %d, more than %d", size, i + 1, MAX_SYSTEM);
            return PC_ERROR;
        }
        for (a = 0; a < ns; ++a) {                       /* the bordered matrix of (3) */
            for (l = 0; l < ns; ++l)
                A[a * size + l] = cat_d(sl, j->S[a], j->S[l]);
            A[a * size + a] -= inv_kd;
            for (l = 0; l < na; ++l) {
                double gv = c->cw[j->Ac[l]].g[j->S[a]];
                A[a * size + ns + l] = gv;
                A[(ns + l) * size + a] = gv;
            }
        }
        for (l = 0; l < na; ++l) {
            for (k = 0; k < na; ++k)
                A[(ns + l) * size + ns + k] = cat_nz(c, j->Ac[l], j->Ac[k]);
            A[(ns + l) * size + ns + l] = inv_kc + A[(ns + l) * size + ns + l];
        }
        if (size && lu_factor(size, A, j->piv)) {
            cat_msg(err, es, "catenary: step Jacobian: the dropper/contact system of sub-step "
                    "%d is singular", i + 1);
            return PC_ERROR;
        }
        for (d = 0; d < ndir; ++d) {
            const int kd = d / 2, isx = d % 2 == 0, last = i == nsub - 1;
            double *tu = j->tu + (size_t)d * n, *tMv = j->tMv + (size_t)d * n;
            double *tR = j->tR + (size_t)d * n;
            double *tF = j->tF + (size_t)d * m, *ts = j->ts + (size_t)d * nd;
            double *rhs = j->rhs, *ddu = j->ddu, *r = j->r + (size_t)d * size;
            int e, idx[4], lo, hi;
            double w[4], dw[4];
            if (i == 0) {
                /* the tangent state is zero at t: ddu_r = K_eff^-1 N' F dx (x_k of an active
                 * contact) from the contact's cached columns, else 0; no band solve */
                memset(ddu, 0, sizeof(double) * (size_t)n);
                if (isx && coni[kd]) {
                    cat_hermite_slope(c, xi[kd], idx, dw);
                    for (a = 0; a < 4; ++a)
                        dw[a] *= Fi[kd] * f;
                    cat_contact_combination(c, kd, sl, dw, ddu, &lo, &hi);
                    if (!last) {                          /* b = K_eff ddu below */
                        memset(rhs, 0, sizeof(double) * (size_t)n);
                        for (a = 0; a < 4; ++a)
                            rhs[idx[a]] += dw[a];
                    }
                } else if (!last) {
                    memset(rhs, 0, sizeof(double) * (size_t)n);
                }
            } else {
                /* right-hand side of (2'): dR + (4/h) M dv + the sparse forces of sub-step
                 * i - 1 (dR = -2 K du, kept like R) and the load moved with the contact */
                for (q = 0; q < n; ++q)
                    rhs[q] = tR[q] + sl->c4h * tMv[q];
                for (k = 0; k < m; ++k) {
                    double dxp = (isx && k == kd) ? fp : 0.0;
                    if (tF[k] != 0.0) {
                        cat_hermite(c, xp[k], &e, idx, w);
                        for (a = 0; a < 4; ++a)
                            rhs[idx[a]] += tF[k] * w[a];
                    }
                    if (dxp != 0.0 && Fp[k] != 0.0) {
                        cat_hermite_slope(c, xp[k], idx, dw);
                        for (a = 0; a < 4; ++a)
                            rhs[idx[a]] += Fp[k] * dxp * dw[a];
                    }
                }
                for (l = 0; l < nd; ++l)
                    if (slp[l]) {
                        rhs[c->dm[l]] += ts[l];
                        rhs[c->dc[l]] -= ts[l];
                    }
                if (isx && coni[kd]) {
                    cat_hermite_slope(c, xi[kd], idx, dw);
                    for (a = 0; a < 4; ++a)
                        rhs[idx[a]] += Fi[kd] * f * dw[a];
                }
                memcpy(ddu, rhs, sizeof(double) * (size_t)n);
                band_solve(&sl->f, ddu);                 /* ddu_r */
            }
            /* right-hand side of (3') */
            for (a = 0; a < ns; ++a) {
                int jj = j->S[a];
                r[a] = -((tu[c->dm[jj]] + ddu[c->dm[jj]]) - (tu[c->dc[jj]] + ddu[c->dc[jj]]));
            }
            for (l = 0; l < na; ++l) {
                const contact_work *cwk = &c->cw[j->Ac[l]];
                int kk = j->Ac[l];
                double pen = (!isx && kk == kd) ? f : 0.0;
                for (a = 0; a < 4; ++a)
                    pen -= cwk->w[a] * (tu[cwk->idx[a]] + ddu[cwk->idx[a]]);
                if (isx && kk == kd)
                    pen -= wi[kk] * f;
                r[ns + l] = pen;
            }
            if (size)
                lu_solve(size, A, j->piv, r);
            /* ddu = ddu_r + Z_A dF_A + K_eff^-1 B_S ds_S, b = K_eff ddu (in rhs) */
            for (k = 0; k < m; ++k)
                tF[k] = 0.0;
            for (l = 0; l < na; ++l) {
                const contact_work *cwk = &c->cw[j->Ac[l]];
                double dF = r[ns + l];
                for (q = cwk->zlo; q < cwk->zhi; ++q)
                    ddu[q] += dF * cwk->z[q];
                if (!last)
                    for (a = 0; a < 4; ++a)
                        rhs[cwk->idx[a]] += dF * cwk->w[a];
                tF[j->Ac[l]] = dF;
            }
            for (l = 0; l < nd; ++l)
                ts[l] = 0.0;
            for (a = 0; a < ns; ++a) {
                int jj = j->S[a];
                const seg *sg = &sl->cols[jj];
                const double *v = sl->pool + sg->off;
                for (q = 0; q < sg->len; ++q)
                    ddu[sg->lo + q] += r[a] * v[q];
                if (!last) {
                    rhs[c->dm[jj]] += r[a];
                    rhs[c->dc[jj]] -= r[a];
                }
                ts[jj] = r[a];
            }
            /* entries below TANGENT_CUT of the peak are dropped: the perturbation decays
             * exponentially along the wires, and its far tail would reach subnormal numbers
             * (slow arithmetic) in a few sub-steps */
            {
                double peak = 0.0, cut;
                for (q = 0; q < n; ++q)
                    if (fabs(ddu[q]) > peak)
                        peak = fabs(ddu[q]);
                cut = TANGENT_CUT * peak;
                for (q = 0; q < n; ++q)
                    if (fabs(ddu[q]) < cut)
                        ddu[q] = 0.0;
            }
            if (last) {                                  /* the outputs need du only */
                for (q = 0; q < n; ++q)
                    tu[q] += ddu[q];
                continue;
            }
            /* du_n+1 = du_n + ddu, M dv_n+1 = (2/h) M ddu - M dv_n, dR += -2 K ddu
             * = aR K_eff ddu + aM M ddu (as the step updates R) */
            mass_times(c, ddu, j->Mdd);
            for (q = 0; q < n; ++q) {
                tR[q] += sl->aR * rhs[q] + sl->aM * j->Mdd[q];
                tMv[q] = sl->c2h * j->Mdd[q] - tMv[q];
                tu[q] += ddu[q];
            }
        }
    }
    return PC_OK;
}

/* The uplift row that uplift[3] follows (the tie-break of pc_catenary_uplift). */
static int uplift_max_index(const pc_catenary *c)
{
    double up[4];
    int im;
    pc_catenary_uplift(c, up);
    im = up[0] > up[1] ? 0 : 1;
    if (up[2] > (im == 0 ? up[0] : up[1]))
        im = 2;
    return im;
}

static void assemble(pc_catenary *c, int instant)
{
    jac_work *j = &c->jac;
    const int m = c->m, n = c->n, cols = PC_JAC_COLS(m);
    double *J = j->J;
    int k, l, q, im;
    memset(J, 0, sizeof(double) * (size_t)PC_JAC_ROWS(m) * cols);
    for (k = 0; k < m; ++k) {
        double xk = c->x_last[k], slope = wire_slope(c, xk, c->u);
        double *rF = J + (size_t)(4 * k) * cols, *rz = rF + cols, *ry = rz + cols;
        ry[5 * k + 0] = stagger_slope(c, xk);           /* y_contact = stagger(x) - y_head */
        ry[5 * k + 3] = -1.0;
        rz[5 * k + 0] = slope;                           /* z_wire = zc0 + N(x)^T u */
        if (instant) {                                   /* F = k_c (z_head - z_wire(x)) */
            if (c->zh_last[k] - (c->zc0 + wire_value(c, xk, c->u)) > 0.0) {
                rF[5 * k + 0] = -c->kc * slope;
                rF[5 * k + 1] = c->kc;
            }
            continue;
        }
        for (l = 0; l < m; ++l) {
            rF[5 * l + 0] = j->tF[(size_t)(2 * l) * m + k];
            rF[5 * l + 1] = j->tF[(size_t)(2 * l + 1) * m + k];
            rz[5 * l + 0] += wire_value(c, xk, j->tu + (size_t)(2 * l) * n);
            rz[5 * l + 1] = wire_value(c, xk, j->tu + (size_t)(2 * l + 1) * n);
        }
    }
    if (instant)
        return;
    for (q = 0; q < 3; ++q) {                            /* uplift = w_c - w_c,static */
        int dof = NDOF * c->sup[c->mon[q]] + W_C;
        double *row = J + (size_t)(4 * m + q) * cols;
        for (l = 0; l < m; ++l) {
            row[5 * l + 0] = j->tu[(size_t)(2 * l) * n + dof];
            row[5 * l + 1] = j->tu[(size_t)(2 * l + 1) * n + dof];
        }
    }
    im = uplift_max_index(c);
    memcpy(J + (size_t)(4 * m + 3) * cols, J + (size_t)(4 * m + im) * cols,
           sizeof(double) * (size_t)cols);
}

int pc_catenary_step_jacobian(pc_catenary *c, double *J, char *err, size_t es)
{
    jac_work *j;
    if (!c || !J) {
        cat_msg(err, es, "catenary: pc_catenary_step_jacobian called with a NULL pointer");
        return PC_ERROR;
    }
    j = &c->jac;
    switch (j->status) {
    case JAC_NONE:
        cat_msg(err, es, "catenary: step Jacobian asked before initialize");
        return PC_ERROR;
    case JAC_RESTORED:
        cat_msg(err, es, "catenary: step Jacobian: no step since the state was set (it belongs "
                "to a step; do one first)");
        return PC_ERROR;
    case JAC_DISCARDED:
        cat_msg(err, es, "catenary: step Jacobian: the last step was discarded or failed (no "
                "step to differentiate)");
        return PC_ERROR;
    default:
        break;
    }
    if (!j->have_J) {
        if (j->status == JAC_STEP) {
            int rc = tangent_pass(c, err, es);
            if (rc)
                return PC_ERROR;
        }
        assemble(c, j->status == JAC_INSTANT);
        j->have_J = 1;
    }
    memcpy(J, j->J, sizeof(double) * (size_t)PC_JAC_ROWS(c->m) * PC_JAC_COLS(c->m));
    return PC_OK;
}
