/* Time integration, statics and the dropper/contact active set (README "Linear formulation").
 *
 * Newmark average acceleration in trapezoidal form (sum of the equilibria at t_n and t_n+1):
 *     K_eff du = f_n + f_n+1 - 2 K u_n + (4/h) M v_n,   v_n+1 = (2/h) du - v_n          (2)
 *     K_eff = (1 + 2 beta/h) K_s + (4/h^2 + 2 alpha/h) M
 * The unknown forces at t_n+1 are the contact forces F_k of the active contacts A and the
 * corrections s_j = k_d e_j of the slack droppers S; with du_r = K_eff^-1 r_n, z_k = K_eff^-1 N_k,
 * g_k = B^T z_k, D = B^T K_eff^-1 B they solve the bordered system
 *     (D_SS - I/k_d) s_S + G_SA F_A = -c_S
 *     G_SA^T s_S + (N^T Z + I/k_c)_AA F_A = delta0_A                                  (3)
 * (c: dropper elongations of u_n + du_r; delta0_k: penetration of contact k for du_r); the
 * active set (S, A) is iterated from the previous step's until it repeats. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cat_internal.h"
#include "band.h"

#if defined(__clang__)            /* no fused multiply-add: the same bits on every path */
#pragma STDC FP_CONTRACT OFF
#endif

void cat_slot_free(step_slot *s)
{
    band_factor_free(&s->f);
    free(s->cols);
    free(s->pool);
    free(s->d_lo);
    free(s->d_hi);
    free(s->d_off);
    free(s->dpool);
    memset(s, 0, sizeof *s);
}

/* [lo, hi) of the entries of col above COLUMN_CUT of its peak. */
static void cut_range(const double *col, int n, int *lo, int *hi)
{
    double peak = 0.0, cut;
    int i;
    for (i = 0; i < n; ++i)
        if (fabs(col[i]) > peak)
            peak = fabs(col[i]);
    cut = COLUMN_CUT * peak;
    *lo = 0;
    *hi = 0;
    for (i = 0; i < n; ++i)
        if (fabs(col[i]) > cut) {
            *lo = i;
            break;
        }
    for (i = n - 1; i >= 0; --i)
        if (fabs(col[i]) > cut) {
            *hi = i + 1;
            break;
        }
}

static double seg_at(const step_slot *sl, int j, int i)
{
    const seg *s = &sl->cols[j];
    return (i >= s->lo && i < s->lo + s->len) ? sl->pool[s->off + (size_t)(i - s->lo)] : 0.0;
}

/* D_ij from column j (0 outside its cut range). */
static double d_at(const step_slot *sl, int i, int j)
{
    return (i >= sl->d_lo[j] && i < sl->d_hi[j]) ? sl->dpool[sl->d_off[j] + (size_t)(i - sl->d_lo[j])]
                                                  : 0.0;
}

/* K_eff(h), its factor, the droppers' columns K_eff^-1 B_j and D = B^T K_eff^-1 B. */
static int slot_build(pc_catenary *c, step_slot *sl, double h, char *err, size_t es)
{
    const int n = c->n, nd = c->nd;
    double cK = 1.0 + 2.0 * c->p.rayleigh_beta / h;
    double cM = 4.0 / (h * h) + 2.0 * c->p.rayleigh_alpha / h;
    double *col = c->tmp;
    size_t i, used = 0, dused = 0;
    int j, k, info;
    sl->ready = 0;
    if (!sl->f.L && band_factor_alloc(&sl->f, n))
        goto oom;
    for (i = 0; i < (size_t)n * BS; ++i)
        c->Kwork[i] = cK * c->K[i] + cM * c->M[i];
    info = band_factorise(&sl->f, c->Kwork);
    if (info) {
        cat_msg(err, es, "K_eff for the step %.6g s is not positive definite (DOF %d)", h,
                info - 1);
        return PC_DISCARD;
    }
    if (nd > 0) {
        if (!sl->cols) {
            sl->cols = calloc((size_t)nd, sizeof(seg));
            sl->d_lo = calloc((size_t)nd, sizeof(int));
            sl->d_hi = calloc((size_t)nd, sizeof(int));
            sl->d_off = calloc((size_t)nd, sizeof(size_t));
            if (!sl->cols || !sl->d_lo || !sl->d_hi || !sl->d_off)
                goto oom;
        }
        memset(col, 0, sizeof(double) * (size_t)n);
        for (j = 0; j < nd; ++j) {
            int lo, hi, slo, shi, first = c->dc[j] < c->dm[j] ? c->dc[j] : c->dm[j];
            col[c->dm[j]] = 1.0;                       /* B_j = e_wm - e_wc */
            col[c->dc[j]] = -1.0;
            band_solve_local(&sl->f, col, first, SWEEP_CUT, &slo, &shi);
            cut_range(col + slo, shi - slo, &lo, &hi);
            lo += slo;
            hi += slo;
            if (used + (size_t)(hi - lo) > sl->pool_cap) {
                size_t cap = 2 * (used + (size_t)(hi - lo)) + 1024;
                double *np = realloc(sl->pool, cap * sizeof(double));
                if (!np)
                    goto oom;
                sl->pool = np;
                sl->pool_cap = cap;
            }
            sl->cols[j].lo = lo;
            sl->cols[j].len = hi - lo;
            sl->cols[j].off = used;
            memcpy(sl->pool + used, col + lo, sizeof(double) * (size_t)(hi - lo));
            used += (size_t)(hi - lo);
            memset(col + slo, 0, sizeof(double) * (size_t)(shi - slo));
        }
        for (j = 0; j < nd; ++j) {                     /* droppers inside column j's range */
            const seg *s = &sl->cols[j];
            int ilo = c->first_dropper[s->lo / NDOF];
            int ihi = c->first_dropper[(s->lo + s->len - 1) / NDOF + 1];
            sl->d_lo[j] = ilo;
            sl->d_hi[j] = ihi;
            sl->d_off[j] = dused;
            dused += (size_t)(ihi - ilo);
        }
        if (dused > sl->dpool_cap) {
            double *np = realloc(sl->dpool, (dused + 1) * sizeof(double));
            if (!np)
                goto oom;
            sl->dpool = np;
            sl->dpool_cap = dused;
        }
        for (j = 0; j < nd; ++j)
            for (k = sl->d_lo[j]; k < sl->d_hi[j]; ++k)
                sl->dpool[sl->d_off[j] + (size_t)(k - sl->d_lo[j])] =
                    seg_at(sl, j, c->dm[k]) - seg_at(sl, j, c->dc[k]);
        for (j = 0; j < nd; ++j)                       /* symmetrise: D = (D + D^T) / 2 */
            for (k = sl->d_lo[j]; k < sl->d_hi[j]; ++k)
                if (k > j && j >= sl->d_lo[k] && j < sl->d_hi[k]) {
                    double *a = &sl->dpool[sl->d_off[j] + (size_t)(k - sl->d_lo[j])];
                    double *b = &sl->dpool[sl->d_off[k] + (size_t)(j - sl->d_lo[k])];
                    double avg = 0.5 * (*a + *b);
                    *a = avg;
                    *b = avg;
                }
    }
    sl->h = h;
    sl->cK = cK;
    sl->cM = cM;
    sl->c4h = 4.0 / h;
    sl->c2h = 2.0 / h;
    sl->neg_cM = -cM;
    sl->inv_cK = 1.0 / cK;
    sl->aR = -2.0 / cK;                                /* R += -2 K du = aR K_eff du + aM M du */
    sl->aM = 2.0 * cM / cK;
    sl->ready = 1;
    return PC_OK;
oom:
    cat_msg(err, es, "out of memory factorising K_eff for the step %.6g s", h);
    return PC_ERROR;
}

int cat_slot_for(pc_catenary *c, double h, step_slot **out, char *err, size_t es)
{
    int k, pick = 0, rc;
    for (k = 0; k < PC_MAX_STEP_LENGTHS; ++k)
        if (c->slots[k].ready && c->slots[k].h == h) {
            c->slots[k].stamp = ++c->clock;
            *out = &c->slots[k];
            return PC_OK;
        }
    for (k = 0; k < PC_MAX_STEP_LENGTHS; ++k) {       /* an empty slot, else the oldest */
        if (!c->slots[k].ready) {
            pick = k;
            break;
        }
        if (c->slots[k].stamp < c->slots[pick].stamp)
            pick = k;
    }
    for (k = 0; k < c->m; ++k) {                       /* columns of the replaced factor */
        c->cw[k].nc[0].node = -1;
        c->cw[k].nc[1].node = -1;
    }
    rc = slot_build(c, &c->slots[pick], h, err, es);
    if (rc)
        return rc;
    c->slots[pick].stamp = ++c->clock;
    *out = &c->slots[pick];
    return PC_OK;
}

/* Columns K_eff^-1 [e_w, e_theta] of CW station ``node`` (cached per contact, two stations). */
static const node_cols *node_columns(pc_catenary *c, contact_work *w, const step_slot *sl,
                                     int node, int keep)
{
    int k, q, lo, hi, tlo, thi;
    node_cols *nc;
    for (k = 0; k < 2; ++k)
        if (w->nc[k].node == node && w->nc[k].slot == sl && w->nc[k].h == sl->h)
            return &w->nc[k];
    k = (keep == 0) ? 1 : 0;
    nc = &w->nc[k];
    nc->lo = c->n;
    nc->hi = 0;
    tlo = c->n;
    thi = 0;
    for (q = 0; q < 2; ++q) {
        double *col = nc->col[q];
        int slo, shi;
        if (nc->shi > nc->slo)                         /* zero what the last solve touched */
            memset(col + nc->slo, 0, sizeof(double) * (size_t)(nc->shi - nc->slo));
        col[NDOF * node + q] = 1.0;
        band_solve_local(&sl->f, col, NDOF * node + q, SWEEP_CUT, &slo, &shi);
        cut_range(col + slo, shi - slo, &lo, &hi);
        if (lo + slo < nc->lo)
            nc->lo = lo + slo;
        if (hi + slo > nc->hi)
            nc->hi = hi + slo;
        if (slo < tlo)
            tlo = slo;
        if (shi > thi)
            thi = shi;
    }
    nc->slo = tlo;
    nc->shi = thi;
    nc->node = node;
    nc->slot = sl;
    nc->h = sl->h;
    return nc;
}

static double z_at(const contact_work *w, int i)
{
    return (i >= w->zlo && i < w->zhi) ? w->z[i] : 0.0;
}

/* z = K_eff^-1 N of contact k at x (on its cut range), g = B^T z, and its weights. */
static void contact_columns(pc_catenary *c, int k, const step_slot *sl, double xq)
{
    contact_work *w = &c->cw[k];
    const node_cols *a, *b;
    int i, j, e, slot_a;
    for (j = w->glo; j < w->ghi; ++j)
        w->g[j] = 0.0;
    for (i = w->zlo; i < w->zhi; ++i)
        w->z[i] = 0.0;
    cat_hermite(c, xq, &e, w->idx, w->w);
    w->e = e;
    a = node_columns(c, w, sl, e, -1);
    slot_a = (a == &w->nc[0]) ? 0 : 1;
    b = node_columns(c, w, sl, e + 1, slot_a);
    w->zlo = a->lo < b->lo ? a->lo : b->lo;
    w->zhi = a->hi > b->hi ? a->hi : b->hi;
    for (i = a->lo; i < a->hi; ++i)
        w->z[i] = w->w[0] * a->col[0][i] + w->w[1] * a->col[1][i];
    for (i = b->lo; i < b->hi; ++i)
        w->z[i] += w->w[2] * b->col[0][i] + w->w[3] * b->col[1][i];
    w->glo = c->first_dropper[w->zlo / NDOF];
    w->ghi = c->first_dropper[(w->zhi - 1) / NDOF + 1];
    for (j = w->glo; j < w->ghi; ++j)
        w->g[j] = z_at(w, c->dm[j]) - z_at(w, c->dc[j]);
}

/* N_k^T z_l */
static double nz_kl(const pc_catenary *c, int k, int l)
{
    const contact_work *wk = &c->cw[k], *wl = &c->cw[l];
    int a;
    double s = 0.0;
    for (a = 0; a < 4; ++a)
        s += wk->w[a] * z_at(wl, wk->idx[a]);
    return s;
}

/* The same, for the step Jacobian's tangent pass (sensitivity.c). */
void cat_contact_columns(pc_catenary *c, int k, const step_slot *sl, double xq)
{
    contact_columns(c, k, sl, xq);
}

/* out += sum_a dw[a] K_eff^-1 e_idx[a] over the DOFs of contact k's element (dw: weights on the
 * DOFs cat_hermite gives at xq, e.g. the shape functions' slopes) from the contact's cached
 * columns (contact_columns at xq ran before); [lo, hi) the range written. */
void cat_contact_combination(pc_catenary *c, int k, const step_slot *sl, const double dw[4],
                             double *out, int *lo, int *hi)
{
    contact_work *w = &c->cw[k];
    const node_cols *a = node_columns(c, w, sl, w->e, -1), *b;
    int i;
    b = node_columns(c, w, sl, w->e + 1, a == &w->nc[0] ? 0 : 1);
    for (i = a->lo; i < a->hi; ++i)
        out[i] += dw[0] * a->col[0][i] + dw[1] * a->col[1][i];
    for (i = b->lo; i < b->hi; ++i)
        out[i] += dw[2] * b->col[0][i] + dw[3] * b->col[1][i];
    *lo = a->lo < b->lo ? a->lo : b->lo;
    *hi = a->hi > b->hi ? a->hi : b->hi;
}

double cat_nz(const pc_catenary *c, int k, int l)
{
    return nz_kl(c, k, l);
}

double cat_d(const step_slot *sl, int i, int j)
{
    return d_at(sl, i, j);
}

/* Dense solve of A x = r (size m, row major) by Gaussian elimination with partial pivoting;
 * A and r are overwritten; -1 if singular. */
static int dense_solve(int m, double *A, double *r, double *x)
{
    int i, j, k;
    for (k = 0; k < m; ++k) {
        int piv = k;
        double big = fabs(A[k * m + k]);
        for (i = k + 1; i < m; ++i)
            if (fabs(A[i * m + k]) > big) {
                big = fabs(A[i * m + k]);
                piv = i;
            }
        if (!(big > 0.0))
            return -1;
        if (piv != k) {
            double t;
            for (j = 0; j < m; ++j) {
                t = A[k * m + j];
                A[k * m + j] = A[piv * m + j];
                A[piv * m + j] = t;
            }
            t = r[k];
            r[k] = r[piv];
            r[piv] = t;
        }
        for (i = k + 1; i < m; ++i) {
            double f = A[i * m + k] / A[k * m + k];
            if (f == 0.0)
                continue;
            for (j = k + 1; j < m; ++j)
                A[i * m + j] -= f * A[k * m + j];
            r[i] -= f * r[k];
        }
    }
    for (i = m - 1; i >= 0; --i) {
        double s = r[i];
        for (j = i + 1; j < m; ++j)
            s -= A[i * m + j] * x[j];
        x[i] = s / A[i * m + i];
    }
    return 0;
}

/* Active set of (3), from the state's slack set and contact flags. On success the new slack
 * mask is in c->e's sign convention: writes sS (into c->sys_x), the slack list c->S (ns), the
 * forces F_new[k] and contact flags con[k]. */
static int active_set(pc_catenary *c, const step_slot *sl, double *F_new, unsigned char *con,
                      unsigned char *sl_mask, int *ns_out, double t, char *err, size_t es)
{
    const int nd = c->nd, m = c->m;
    int it, i, j, k, l;
    double inv_kd = 1.0 / c->kd, inv_kc = 1.0 / c->kc;
    memcpy(sl_mask, c->slack, (size_t)(nd > 0 ? nd : 1));
    for (k = 0; k < m; ++k)
        con[k] = c->contact[k];
    for (it = 1; it <= MAX_ACTIVE_SET_ITERATIONS; ++it) {
        int ns = 0, na = 0, size, changed = 0;
        double *A = c->sys_A, *r = c->sys_r, *xs = c->sys_x;
        for (j = 0; j < nd; ++j)
            if (sl_mask[j])
                c->S[ns++] = j;
        for (k = 0; k < m; ++k)
            if (con[k])
                c->A[na++] = k;
        size = ns + na;
        if (size > MAX_SYSTEM) {
            cat_msg(err, es, "at t = %.6g s: %d droppers slack at once, more than the %d the "
                    "active-set system holds", t, ns, MAX_SYSTEM - m);
            return PC_DISCARD;
        }
        for (i = 0; i < ns; ++i) {                     /* D_SS - I/k_d, G_SA; rhs -c_S */
            for (j = 0; j < ns; ++j)
                A[i * size + j] = d_at(sl, c->S[i], c->S[j]);
            A[i * size + i] -= inv_kd;
            for (l = 0; l < na; ++l) {
                double gv = c->cw[c->A[l]].g[c->S[i]];
                A[i * size + ns + l] = gv;
                A[(ns + l) * size + i] = gv;
            }
            r[i] = -c->c[c->S[i]];
        }
        for (l = 0; l < na; ++l) {                     /* N^T Z + I/k_c; rhs delta0 */
            for (k = 0; k < na; ++k)
                A[(ns + l) * size + ns + k] = nz_kl(c, c->A[l], c->A[k]);
            A[(ns + l) * size + ns + l] = inv_kc + A[(ns + l) * size + ns + l];
            r[ns + l] = c->cw[c->A[l]].delta0;
        }
        if (size && dense_solve(size, A, r, xs)) {
            cat_msg(err, es, "at t = %.6g s: the dropper/contact system is singular", t);
            return PC_DISCARD;
        }
        for (k = 0; k < m; ++k)
            F_new[k] = 0.0;
        for (l = 0; l < na; ++l)
            F_new[c->A[l]] = xs[ns + l];
        /* e = c + D s + G F */
        for (j = 0; j < nd; ++j)
            c->e[j] = c->c[j];
        for (i = 0; i < ns; ++i) {
            int jj = c->S[i];
            double sv = xs[i];
            const double *dcol = sl->dpool + sl->d_off[jj];
            for (j = sl->d_lo[jj]; j < sl->d_hi[jj]; ++j)
                c->e[j] += dcol[j - sl->d_lo[jj]] * sv;
        }
        for (l = 0; l < na; ++l) {
            const contact_work *w = &c->cw[c->A[l]];
            double F = xs[ns + l];
            for (j = w->glo; j < w->ghi; ++j)
                c->e[j] += w->g[j] * F;
        }
        for (j = 0; j < nd; ++j) {
            unsigned char sj = c->e[j] <= 0.0;
            if (sj != sl_mask[j]) {
                sl_mask[j] = sj;
                changed = 1;
            }
        }
        for (k = 0; k < m; ++k) {
            unsigned char nk;
            if (con[k]) {
                nk = F_new[k] > 0.0;
            } else {                                   /* penetration with s and F */
                double pen = c->cw[k].delta0;
                for (i = 0; i < ns; ++i)
                    pen -= c->cw[k].g[c->S[i]] * xs[i];
                for (l = 0; l < na; ++l)
                    pen -= nz_kl(c, k, c->A[l]) * xs[ns + l];
                nk = pen > 0.0;
            }
            if (nk != con[k]) {
                con[k] = nk;
                changed = 1;
            }
        }
        if (!changed) {
            *ns_out = ns;
            return PC_OK;
        }
    }
    cat_msg(err, es, "at t = %.6g s: dropper/contact active set did not settle in %d iterations",
            t, MAX_ACTIVE_SET_ITERATIONS);
    return PC_DISCARD;
}

/* (M x)_i from the six nonzeros of row i (rows near the ends). */
static double mass_row(const pc_catenary *c, int i, const double *x)
{
    double s = 0.0;
    int k;
    for (k = 0; k < 6; ++k) {
        int j = i + M_OFFSETS[i % 2][k];
        if (j >= 0 && j < c->n)
            s += M6_VAL(c, i, k) * x[j];
    }
    return s;
}

/* The rows of the sparse known forces of r_n (F_k N_k(x_k) and B_S s of the state): b = NULL
 * sums each row's forces into ``extra``; else adds ``extra`` to b at those rows and zeroes it
 * (a row visited twice then adds 0: the same value). */
static void sparse_force_rows(pc_catenary *c, double *b)
{
    double *ex = c->extra;
    int i, j, k, e, idx[4];
    double w[4];
#define SPARSE_ROW(r, f) do { if (b) { b[r] += ex[r]; ex[r] = 0.0; } else ex[r] += (f); } while (0)
    for (k = 0; k < c->m; ++k)
        if (c->F[k] != 0.0) {
            cat_hermite(c, c->xc[k], &e, idx, w);
            for (i = 0; i < 4; ++i)
                SPARSE_ROW(idx[i], c->F[k] * w[i]);
        }
    for (j = 0; j < c->nd; ++j)
        if (c->slack[j]) {
            SPARSE_ROW(c->dm[j], c->s[j]);
            SPARSE_ROW(c->dc[j], -c->s[j]);
        }
#undef SPARSE_ROW
}

/* The sparse known forces added to b at their rows: each row's forces summed first, then added
 * once: the same operations as adding the vector ``extra`` to every row, without the pass. */
static void add_sparse_forces(pc_catenary *c, double *b)
{
    sparse_force_rows(c, NULL);
    sparse_force_rows(c, b);
}

/* One row of the known right-hand side of (2) before its sparse forces: "+ 0.0" is the value
 * of a row without any (it turns a -0.0 into +0.0, as adding a zero force does). */
#define RHS_ROW(i) ((R[i] + c4h * Mv[i]) + 0.0)

/* b = r_n (known part of (2)) and the forward sweep du = P^-1 b (band.c, twisted factor). */
static void known_rhs_forward(pc_catenary *c, const step_slot *sl, double *b, double *du)
{
    const int n = c->n;
    const double c4h = sl->c4h, *R = c->R, *Mv = c->Mv;
    int i;
    for (i = 0; i < n; ++i)
        b[i] = RHS_ROW(i);
    add_sparse_forces(c, b);
    band_forward_from(&sl->f, b, du);
}

/* The end of a step: u, R = 2 f0 - 2 K u, M v at t_n+1 (K du = (K_eff du - c_M M du) / c_K,
 * M v_n+1 = (2/h) M du - M v_n, M du row by row from M's six nonzeros), the next step's known
 * right-hand side bn in the same pass, then its forward sweep yn = P^-1 bn for the same h (used
 * if the next step has this length; the same expressions as known_rhs_forward, so the same
 * bits). */
static void update_and_forward(pc_catenary *c, const step_slot *sl, const double *restrict b,
                               const double *restrict du, double *restrict bn, double *yn)
{
    const int n = c->n;
    const double aR = sl->aR, aM = sl->aM, c2h = sl->c2h, c4h = sl->c4h;
    const double *restrict mtab = c->mtab;
    const int *restrict mcls = c->mcls;
    double *restrict R = c->R, *restrict Mv = c->Mv, *restrict u = c->u;   /* distinct arrays */
    const pd2 vaR = pd2_set(aR, aR), vaM = pd2_set(aM, aM), vc2h = pd2_set(c2h, c2h);
    const pd2 vc4h = pd2_set(c4h, c4h), vzero = pd2_set(0.0, 0.0);
    int i, lo = 6 < n ? 6 : n, hi = n - 6 > lo ? n - 6 : lo;     /* even: w rows */
    for (i = 0; i < lo; ++i) {
        double md = mass_row(c, i, du);
        R[i] += aR * b[i] + aM * md;
        Mv[i] = c2h * md - Mv[i];
        u[i] += du[i];
        bn[i] = RHS_ROW(i);
    }
    for (i = lo; i < hi; i += 2) {      /* a w row and a theta row at once (the same du) */
        const double *mp = mtab + (size_t)mcls[i >> 1] * 12, *d0 = du + i;
        /* (M du) of both rows: per DOF pair d = (du_2q, du_2q+1), A d + A' swap(d) (M6_POS);
         * each lane sums the same two products as the row's scalar sum (a + b = b + a) */
        pd2 d1 = pd2_load(d0 - 4), d2 = pd2_load(d0), d3 = pd2_load(d0 + 4);
        pd2 md = PD2_ADD(PD2_ADD(PD2_ADD(PD2_MUL(pd2_load(mp), d1),
                                         PD2_MUL(pd2_load(mp + 2), PD2_SWAP(d1))),
                                 PD2_ADD(PD2_MUL(pd2_load(mp + 4), d2),
                                         PD2_MUL(pd2_load(mp + 6), PD2_SWAP(d2)))),
                         PD2_ADD(PD2_MUL(pd2_load(mp + 8), d3),
                                 PD2_MUL(pd2_load(mp + 10), PD2_SWAP(d3))));
        pd2 r = PD2_ADD(pd2_load(R + i), PD2_ADD(PD2_MUL(vaR, pd2_load(b + i)),
                                                 PD2_MUL(vaM, md)));
        pd2 mv = PD2_SUB(PD2_MUL(vc2h, md), pd2_load(Mv + i));
        pd2 rhs = PD2_ADD(PD2_ADD(r, PD2_MUL(vc4h, mv)), vzero);   /* RHS_ROW */
        pd2_store(R + i, r);
        pd2_store(Mv + i, mv);
        pd2_store(u + i, PD2_ADD(pd2_load(u + i), pd2_load(d0)));
        pd2_store(bn + i, rhs);
    }
    for (i = hi; i < n; ++i) {
        double md = mass_row(c, i, du);
        R[i] += aR * b[i] + aM * md;
        Mv[i] = c2h * md - Mv[i];
        u[i] += du[i];
        bn[i] = RHS_ROW(i);
    }
    add_sparse_forces(c, bn);
    band_forward_from(&sl->f, bn, yn);
}

/* One step of length h to the contact positions xs and head heights zs (end of the step).
 * The state changes only on success. */
static int advance(pc_catenary *c, double h, const double *xs, const double *zs, double t,
                   char *err, size_t es)
{
    const int nd = c->nd, m = c->m;
    step_slot *sl;
    double *b, *du, *Fn = c->Fn;
    unsigned char *con = c->con;
    int i, j, k, ns = 0, rc;
    rc = cat_slot_for(c, h, &sl, err, es);
    if (rc)
        return rc;
    b = c->b;
    du = c->du;
    if (!(c->pre_valid && c->pre_slot == sl && c->pre_h == sl->h)) {
        /* r_n of (2): 2 f0 - 2 K u_n + (4/h) M v_n + sum F_k N_k(x_k,n) + B_S s_n (the sparse
         * forces added at their rows), before the forward sweep */
        known_rhs_forward(c, sl, b, du);               /* b = r_n, du = L^-1 r_n */
    }
    c->pre_valid = 0;                                  /* b, du are consumed below */
    band_backward(&sl->f, du);                         /* du_r = K_eff^-1 r_n */
    for (k = 0; k < m; ++k) {                          /* z_k, g_k, penetration delta0_k */
        contact_work *w = &c->cw[k];
        double wu = 0.0;
        contact_columns(c, k, sl, xs[k]);
        for (i = 0; i < 4; ++i)
            wu += w->w[i] * (c->u[w->idx[i]] + du[w->idx[i]]);
        w->delta0 = zs[k] - c->zc0 - wu;
    }
    for (j = 0; j < nd; ++j)                           /* c = e(u_n + du_r) */
        c->c[j] = c->e0[j] + (c->u[c->dm[j]] + du[c->dm[j]]) - (c->u[c->dc[j]] + du[c->dc[j]]);
    rc = active_set(c, sl, Fn, con, c->wslack, &ns, t, err, es);
    if (rc)
        return rc;
    /* commit: du = du_r + sum F_k z_k + sum_S s_j K_eff^-1 B_j; b = K_eff du */
    for (k = 0; k < m; ++k) {
        contact_work *w = &c->cw[k];
        double F = Fn[k];
        if (F != 0.0) {
            for (i = w->zlo; i < w->zhi; ++i)
                du[i] += F * w->z[i];
            for (i = 0; i < 4; ++i)
                b[w->idx[i]] += F * w->w[i];
        }
        c->F[k] = F;
        c->xc[k] = xs[k];
        c->contact[k] = con[k];
    }
    for (j = 0; j < nd; ++j)
        c->s[j] = 0.0;
    for (i = 0; i < ns; ++i) {
        int jj = c->S[i];
        double sv = c->sys_x[i];
        const seg *sg = &sl->cols[jj];
        const double *v = sl->pool + sg->off;
        int q;
        c->s[jj] = sv;
        b[c->dm[jj]] += sv;
        b[c->dc[jj]] -= sv;
        for (q = 0; q < sg->len; ++q)
            du[sg->lo + q] += sv * v[q];
    }
    memcpy(c->slack, c->wslack, (size_t)(nd > 0 ? nd : 1));
    c->nslack = ns;
    update_and_forward(c, sl, b, du, c->bn, c->yn);   /* with the next step's sparse forces */
    c->b = c->bn;                                      /* the next step's b and L^-1 b */
    c->du = c->yn;
    c->bn = b;
    c->yn = du;
    c->pre_valid = 1;
    c->pre_slot = sl;
    c->pre_h = sl->h;
    c->v_valid = 0;
    cat_jac_record(c, c->rec_i, xs);                  /* this sub-step's active set, forces */
    return PC_OK;
}

/* R = 2 f0 - 2 K u of the current u (static states). */
void cat_set_R(pc_catenary *c)
{
    int i;
    band_matvec_sym(c->n, c->K, c->u, c->tmp);
    for (i = 0; i < c->n; ++i)
        c->R[i] = -2.0 * c->tmp[i] + c->f0x2[i];
}

static int check_inputs(const pc_catenary *c, double t, const pc_contact_input *in, char *err,
                        size_t es)
{
    int k;
    for (k = 0; k < c->m; ++k) {
        const char *name = NULL;
        double v = 0.0;
        if (!isfinite(in[k].x_pantograph)) {
            name = "x_pantograph";
            v = in[k].x_pantograph;
        } else if (!isfinite(in[k].z_head)) {
            name = "z_head";
            v = in[k].z_head;
        } else if (!isfinite(in[k].v_head)) {
            name = "v_head";
            v = in[k].v_head;
        } else if (!isfinite(in[k].y_head)) {
            name = "y_head";
            v = in[k].y_head;
        }
        if (name) {
            cat_msg(err, es, "catenary: input '%s' = %g at t = %.6g s is not finite (contact %d)",
                    name, v, t, k);
            return PC_ERROR;
        }
        if (!(in[k].x_pantograph >= 0.0 && in[k].x_pantograph <= c->L)) {
            cat_msg(err, es, "catenary: input 'x_pantograph' = %.6g m at t = %.6g s is outside the "
                    "modelled line [0, %.6g] m (contact %d)", in[k].x_pantograph, t, c->L, k);
            return PC_ERROR;
        }
    }
    return PC_OK;
}

static double wire_height(const pc_catenary *c, double xq)
{
    int e, idx[4];
    double w[4];
    cat_hermite(c, xq, &e, idx, w);
    return c->zc0 + (((w[0] * c->u[idx[0]] + w[1] * c->u[idx[1]]) + w[2] * c->u[idx[2]])
                     + w[3] * c->u[idx[3]]);
}

double pc_catenary_wire_height(const pc_catenary *c, double x)
{
    return wire_height(c, x);
}

double pc_catenary_stagger(const pc_catenary *c, double x)
{
    double Ls = c->p.span_length, xi, sign;
    int k = (int)floor(x / Ls);
    if (k > c->p.n_spans - 1)
        k = c->p.n_spans - 1;
    xi = (x - k * Ls) / Ls;
    sign = (k % 2 == 0) ? 1.0 : -1.0;
    return sign * c->p.stagger * (1.0 - 2.0 * xi);
}

static void save_backup(pc_catenary *c)
{
    size_t n = (size_t)c->n, nd = (size_t)c->nd, m = (size_t)c->m;
    memcpy(c->bu, c->u, n * sizeof(double));
    memcpy(c->bR, c->R, n * sizeof(double));
    memcpy(c->bMv, c->Mv, n * sizeof(double));
    memcpy(c->bs, c->s, (nd ? nd : 1) * sizeof(double));
    memcpy(c->bxc, c->xc, m * sizeof(double));
    memcpy(c->bF, c->F, m * sizeof(double));
    memcpy(c->bcontact, c->contact, m);
    memcpy(c->bslack, c->slack, nd ? nd : 1);
}

static void load_backup(pc_catenary *c)
{
    size_t n = (size_t)c->n, nd = (size_t)c->nd, m = (size_t)c->m, j;
    memcpy(c->u, c->bu, n * sizeof(double));
    memcpy(c->R, c->bR, n * sizeof(double));
    memcpy(c->Mv, c->bMv, n * sizeof(double));
    memcpy(c->s, c->bs, (nd ? nd : 1) * sizeof(double));
    memcpy(c->xc, c->bxc, m * sizeof(double));
    memcpy(c->F, c->bF, m * sizeof(double));
    memcpy(c->contact, c->bcontact, m);
    memcpy(c->slack, c->bslack, nd ? nd : 1);
    c->nslack = 0;
    for (j = 0; j < nd; ++j)
        c->nslack += c->slack[j];
    c->v_valid = 0;
    c->pre_valid = 0;
}

int pc_catenary_step(pc_catenary *c, double t, double dt, const pc_contact_input *in,
                     pc_contact_output *out, char *err, size_t es)
{
    int k, i, nsub = 1, rc = PC_OK;
    double hmax, tend = t + dt;
    if (!c || !in || !out) {
        cat_msg(err, es, "catenary: pc_catenary_step called with a NULL pointer");
        return PC_ERROR;
    }
    if (!c->initialized) {
        cat_msg(err, es, "catenary: step called before initialize");
        return PC_ERROR;
    }
    if (!(dt > 0.0 && isfinite(dt) && isfinite(t))) {
        cat_msg(err, es, "catenary: step size dt = %g at t = %.6g s must be > 0", dt, t);
        return PC_ERROR;
    }
    rc = check_inputs(c, tend, in, err, es);
    if (rc)
        return rc;
    hmax = c->p.time_step;
    if (hmax > 0.0) {
        if (!(dt / hmax <= 1.0e7)) {
            cat_msg(err, es, "catenary: step size dt = %g at t = %.6g s needs more than 1e7 "
                    "internal steps of 'numerics.time_step_s' = %g s", dt, tend, hmax);
            return PC_ERROR;
        }
        nsub = (int)ceil(dt / hmax - 1e-9);
        if (nsub < 1)
            nsub = 1;
    }
    if (nsub > c->jac.cap && cat_jac_reserve(c, nsub)) {
        cat_msg(err, es, "catenary: out of memory recording %d sub-steps at t = %.6g s", nsub, t);
        return PC_ERROR;
    }
    c->jac.have_J = 0;
    c->jac.status = JAC_DISCARDED;                     /* until the step succeeds */
    if (nsub == 1) {
        c->rec_i = 0;
        for (k = 0; k < c->m; ++k) {
            c->sub_x[k] = in[k].x_pantograph;
            c->sub_z[k] = in[k].z_head;
        }
        rc = advance(c, dt, c->sub_x, c->sub_z, tend, err, es);
    } else {
        double h = dt / nsub;
        save_backup(c);
        for (i = 1; i <= nsub && rc == PC_OK; ++i) {
            double f = (double)i / nsub;
            for (k = 0; k < c->m; ++k) {
                double x0 = c->x_last[k], z0 = c->zh_last[k];
                c->sub_x[k] = x0 + f * (in[k].x_pantograph - x0);
                c->sub_z[k] = z0 + f * (in[k].z_head - z0);
            }
            c->rec_i = i - 1;
            rc = advance(c, h, c->sub_x, c->sub_z, t + i * h, err, es);
        }
        if (rc)
            load_backup(c);
    }
    if (rc)
        return rc;
    for (k = 0; k < c->m; ++k) {
        c->x_last[k] = in[k].x_pantograph;
        c->zh_last[k] = in[k].z_head;
        out[k].F_contact = c->F[k];
        out[k].z_wire = wire_height(c, in[k].x_pantograph);
        out[k].y_contact = pc_catenary_stagger(c, in[k].x_pantograph) - in[k].y_head;
        out[k].z_head_eq = c->zh_eq[k];
    }
    c->t = tend;
    c->jac.status = JAC_STEP;
    c->jac.nsub = nsub;
    c->jac.h = dt / nsub;
    return PC_OK;
}

/* Static equilibrium under F_static at the contact points (droppers may slacken): the slack
 * droppers are removed from K_s and the factor redone until the slack set repeats. */
int pc_catenary_initialize(pc_catenary *c, double t0, const pc_contact_input *in,
                           const double *F_static, int use_z_head, pc_contact_output *out,
                           char *err, size_t es)
{
    int n, nd, m, i, j, k, it, ns = 0;
    double *b, *u;
    unsigned char *sl_mask;
    if (!c || !in || !F_static || !out) {
        cat_msg(err, es, "catenary: pc_catenary_initialize called with a NULL pointer");
        return PC_ERROR;
    }
    n = c->n;
    nd = c->nd;
    m = c->m;
    b = c->b;
    u = c->du;
    sl_mask = c->wslack;
    for (k = 0; k < m; ++k) {
        if (!isfinite(in[k].x_pantograph) || !(in[k].x_pantograph >= 0.0
                                                && in[k].x_pantograph <= c->L)) {
            cat_msg(err, es, "catenary: input 'x_pantograph' = %.6g m at t = %.6g s is outside the "
                    "modelled line [0, %.6g] m (contact %d)", in[k].x_pantograph, t0, c->L, k);
            return PC_ERROR;
        }
        if (!isfinite(F_static[k]) || F_static[k] < 0.0) {
            cat_msg(err, es, "catenary: input 'F_static' = %g N at t = %.6g s is negative or not "
                    "finite (contact %d)", F_static[k], t0, k);
            return PC_ERROR;
        }
        if (use_z_head && !(isfinite(in[k].z_head) && isfinite(in[k].y_head))) {
            cat_msg(err, es, "catenary: input '%s' at t = %.6g s is not finite (contact %d)",
                    isfinite(in[k].z_head) ? "y_head" : "z_head", t0, k);
            return PC_ERROR;
        }
        if (!use_z_head && !isfinite(in[k].y_head)) {
            cat_msg(err, es, "catenary: input 'y_head' at t = %.6g s is not finite (contact %d)",
                    t0, k);
            return PC_ERROR;
        }
    }
    c->pre_valid = 0;                                  /* b and du are work arrays here */
    memset(sl_mask, 0, (size_t)(nd > 0 ? nd : 1));
    for (it = 1;; ++it) {
        int changed = 0;
        const band_factor *f = &c->fK;
        memcpy(b, c->f0, sizeof(double) * (size_t)n);
        for (k = 0; k < m; ++k) {
            int e, idx[4];
            double w[4];
            cat_hermite(c, in[k].x_pantograph, &e, idx, w);
            for (i = 0; i < 4; ++i)
                b[idx[i]] += F_static[k] * w[i];
        }
        if (ns) {                                      /* K_s without the slack droppers */
            memcpy(c->Kwork, c->K, sizeof(double) * (size_t)n * BS);
            for (j = 0; j < nd; ++j)
                if (sl_mask[j]) {                      /* and its force k_d B_j e0_j moves */
                    b[c->dm[j]] += c->kd * c->e0[j];    /* to the right-hand side */
                    b[c->dc[j]] -= c->kd * c->e0[j];
                    c->Kwork[(size_t)c->dm[j] * BS] -= c->kd;
                    c->Kwork[(size_t)c->dc[j] * BS] -= c->kd;
                    c->Kwork[(size_t)c->dc[j] * BS + (c->dm[j] - c->dc[j])] += c->kd;
                }
            if (band_factorise(&c->fS, c->Kwork)) {
                cat_msg(err, es, "catenary: the static equilibrium with %d slack droppers is "
                        "singular at t = %.6g s", ns, t0);
                return PC_ERROR;
            }
            f = &c->fS;
        }
        memcpy(u, b, sizeof(double) * (size_t)n);
        band_solve(f, u);
        ns = 0;
        for (j = 0; j < nd; ++j) {
            double e = c->e0[j] + u[c->dm[j]] - u[c->dc[j]];
            unsigned char sj = e <= 0.0;
            c->e[j] = e;
            changed |= sj != sl_mask[j];
            sl_mask[j] = sj;
            ns += sj;
        }
        if (!changed)
            break;
        if (it >= MAX_ACTIVE_SET_ITERATIONS) {
            cat_msg(err, es, "catenary: the static dropper active set did not settle in %d "
                    "iterations at t = %.6g s", MAX_ACTIVE_SET_ITERATIONS, t0);
            return PC_ERROR;
        }
    }
    memcpy(c->u, u, sizeof(double) * (size_t)n);
    cat_set_R(c);
    memset(c->Mv, 0, sizeof(double) * (size_t)n);
    for (j = 0; j < nd; ++j) {
        c->slack[j] = sl_mask[j];
        c->s[j] = sl_mask[j] ? c->kd * c->e[j] : 0.0;   /* s_j = k_d e_j on slack droppers */
    }
    c->nslack = ns;
    for (k = 0; k < m; ++k) {
        double zw = wire_height(c, in[k].x_pantograph), zh;
        c->xc[k] = in[k].x_pantograph;
        c->F[k] = F_static[k];
        c->contact[k] = F_static[k] > 0.0;
        c->zh_eq[k] = zw + F_static[k] / c->kc;
        zh = use_z_head ? in[k].z_head : c->zh_eq[k];
        c->x_last[k] = in[k].x_pantograph;
        c->zh_last[k] = zh;
        out[k].F_contact = c->kc * (zh - zw > 0.0 ? zh - zw : 0.0);
        out[k].z_wire = zw;
        out[k].y_contact = pc_catenary_stagger(c, in[k].x_pantograph) - in[k].y_head;
        out[k].z_head_eq = c->zh_eq[k];
    }
    c->t = t0;
    c->initialized = 1;
    c->jac.status = JAC_INSTANT;
    c->jac.have_J = 0;
    c->v_valid = 0;
    c->pre_valid = 0;
    return PC_OK;
}

int pc_catenary_solve_effective(pc_catenary *c, double h, double *b)
{
    step_slot *sl;
    if (!(h > 0.0 && isfinite(h)))
        return PC_ERROR;
    if (cat_slot_for(c, h, &sl, NULL, 0))
        return PC_ERROR;
    band_solve(&sl->f, b);
    return PC_OK;
}
