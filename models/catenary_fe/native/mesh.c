/* Parameters, mesh, Hermite beam elements and banded assembly of the two-wire catenary
 * (models/catenary_fe/fe.py and system.py describe the same equations). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cat_internal.h"

#if defined(__clang__)            /* no fused multiply-add: the same bits on every path */
#pragma STDC FP_CONTRACT OFF
#endif

const int M_OFFSETS[2][6] = {{-4, -3, 0, 1, 4, 5}, {-5, -4, -1, 0, 3, 4}};

void cat_msg(char *err, size_t es, const char *fmt, ...)
{
    va_list ap;
    if (!err || !es)
        return;
    va_start(ap, fmt);
    vsnprintf(err, es, fmt, ap);
    va_end(ap);
}

pc_catenary_params pc_catenary_default_params(void)
{
    static const double drop[9] = {5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0};
    pc_catenary_params p;
    int i;
    memset(&p, 0, sizeof p);
    p.n_spans = 10;                          /* [SEED] */
    p.span_length = 60.0;                    /* [SEED] */
    p.encumbrance = 1.2;                     /* [SEED] system height at supports */
    p.stagger = 0.2;                         /* [SEED] +/- alternating at successive supports */
    p.contact_wire_height = 5.3;             /* [TYP] */
    p.presag = 0.0;                          /* [INF] no pre-sag (0.055 is [ALT]) */
    p.n_droppers_per_span = 9;               /* [SEED] 9 per span */
    for (i = 0; i < 9; ++i)
        p.dropper_positions[i] = drop[i];    /* [CODE] from each span's first support */
    p.dropper_stiffness = 1.0e5;             /* [CODE]; zero in compression [SEED] */
    p.dropper_clamp_mass_messenger = 0.0;    /* [INF] massless droppers; 0.195 is [ALT] */
    p.dropper_clamp_mass_contact = 0.0;      /* [INF] massless droppers; 0.165 is [ALT] */
    p.dropper_linear_mass = 0.0;             /* [INF]; 0.117 is [ALT] */
    p.steady_arm_mass = 1.0;                 /* [TYP] */
    p.steady_arm_stiffness = 300.0;          /* [CODE] */
    p.messenger_support = PC_MESSENGER_RIGID; /* [SEED] fixed to the poles */
    p.messenger_support_stiffness = 5.0e4;   /* [CODE] only used with a spring support */
    p.contact_stiffness = 5.0e4;             /* [CODE] penalty */
    p.rayleigh_alpha = 0.0125;               /* [TYP] C = alpha M + beta K */
    p.rayleigh_beta = 1.0e-4;                /* [TYP] */
    p.gravity = 9.81;                        /* [TYP] */
    p.cw_tension = 20000.0;                  /* [SEED] */
    p.cw_linear_mass = 1.35;                 /* [CODE] */
    p.cw_bending_stiffness = 195.0;          /* [CODE] */
    p.mw_tension = 16000.0;                  /* [SEED] */
    p.mw_linear_mass = 1.07;                 /* [CODE] */
    p.mw_bending_stiffness = 131.7;          /* [CODE] */
    p.element_length = 0.5;                  /* [NUM] */
    p.time_step = 0.0;                       /* [NUM] one step per call */
    return p;
}

static int bad(char *err, size_t es, const char *key, double v, const char *rule)
{
    cat_msg(err, es, "parameter '%s' = %.10g %s", key, v, rule);
    return -1;
}

#define POS(key, v) if (!(isfinite(v) && (v) > 0.0)) return bad(err, es, key, v, "must be > 0")
#define NONNEG(key, v) if (!(isfinite(v) && (v) >= 0.0)) return bad(err, es, key, v, "must be >= 0")

int cat_check_params(const pc_catenary_params *p, int m, char *err, size_t es)
{
    int i;
    if (!p) {
        cat_msg(err, es, "parameters: NULL pointer");
        return -1;
    }
    if (m < 1) {
        cat_msg(err, es, "n_contacts = %d must be >= 1", m);
        return -1;
    }
    if (p->n_spans < 1) {
        cat_msg(err, es, "parameter 'n_spans' = %d must be >= 1", p->n_spans);
        return -1;
    }
    POS("span_length_m", p->span_length);
    POS("encumbrance_m", p->encumbrance);
    NONNEG("stagger_m", p->stagger);
    POS("contact_wire_height_m", p->contact_wire_height);
    if (!isfinite(p->presag))
        return bad(err, es, "presag_m", p->presag, "must be finite");
    if (!(p->presag < p->encumbrance))
        return bad(err, es, "presag_m", p->presag, "must be below the encumbrance");
    if (p->n_droppers_per_span < 0 || p->n_droppers_per_span > PC_MAX_DROPPERS_PER_SPAN) {
        cat_msg(err, es, "parameter 'dropper_positions_m': %d droppers per span, at most %d",
                p->n_droppers_per_span, PC_MAX_DROPPERS_PER_SPAN);
        return -1;
    }
    for (i = 0; i < p->n_droppers_per_span; ++i) {
        double x = p->dropper_positions[i];
        if (!(x > 0.0 && x < p->span_length)) {
            cat_msg(err, es, "parameter 'dropper_positions_m[%d]' = %.10g m is outside its span "
                    "(0, %.10g) m", i, x, p->span_length);
            return -1;
        }
        if (i > 0 && !(x > p->dropper_positions[i - 1])) {
            cat_msg(err, es, "parameter 'dropper_positions_m' must be strictly increasing "
                    "(entry %d = %.10g m)", i, x);
            return -1;
        }
    }
    POS("dropper_stiffness_tension_N_per_m", p->dropper_stiffness);
    NONNEG("dropper_clamp_mass_messenger_kg", p->dropper_clamp_mass_messenger);
    NONNEG("dropper_clamp_mass_contact_kg", p->dropper_clamp_mass_contact);
    NONNEG("dropper_linear_mass_kg_per_m", p->dropper_linear_mass);
    NONNEG("steady_arm_mass_kg", p->steady_arm_mass);
    NONNEG("steady_arm_vertical_stiffness_N_per_m", p->steady_arm_stiffness);
    if (p->messenger_support != PC_MESSENGER_RIGID && p->messenger_support != PC_MESSENGER_SPRING) {
        cat_msg(err, es, "parameter 'messenger_support' = %d must be %d (rigid) or %d (spring)",
                p->messenger_support, PC_MESSENGER_RIGID, PC_MESSENGER_SPRING);
        return -1;
    }
    POS("messenger_support_stiffness_N_per_m", p->messenger_support_stiffness);
    POS("contact_stiffness_N_per_m", p->contact_stiffness);
    NONNEG("rayleigh_alpha_per_s", p->rayleigh_alpha);
    NONNEG("rayleigh_beta_s", p->rayleigh_beta);
    NONNEG("gravity_m_per_s2", p->gravity);
    POS("contact_wire.tension_N", p->cw_tension);
    POS("contact_wire.linear_mass_kg_per_m", p->cw_linear_mass);
    NONNEG("contact_wire.bending_stiffness_Nm2", p->cw_bending_stiffness);
    POS("messenger_wire.tension_N", p->mw_tension);
    POS("messenger_wire.linear_mass_kg_per_m", p->mw_linear_mass);
    NONNEG("messenger_wire.bending_stiffness_Nm2", p->mw_bending_stiffness);
    POS("numerics.element_length_m", p->element_length);
    NONNEG("numerics.time_step_s", p->time_step);
    {                                   /* stations: the mesh must fit an int index */
        double stations = p->n_spans * (p->span_length / p->element_length
                                        + p->n_droppers_per_span + 1.0) + 1.0;
        if (!(stations <= 1.0e7)) {
            cat_msg(err, es, "parameter 'numerics.element_length_m' = %.10g m gives about %.3g "
                    "stations on %d spans of %.10g m, more than 1e7", p->element_length,
                    stations, p->n_spans, p->span_length);
            return -1;
        }
    }
    return 0;
}

/* Stations at every support and dropper, each interval split into equal elements no longer
 * than element_length (fe.build_mesh). With x == NULL only counts the stations. */
static int mesh_stations(const pc_catenary_params *p, double *x, int *sup, int *dnode, int *dspan)
{
    int s, i, k, count = 1, nd = 0;
    double a = 0.0;
    if (x)
        x[0] = 0.0;
    if (sup)
        sup[0] = 0;
    for (s = 0; s < p->n_spans; ++s) {
        double x0 = s * p->span_length;
        for (i = 0; i <= p->n_droppers_per_span; ++i) {
            double xl = i < p->n_droppers_per_span ? p->dropper_positions[i] : p->span_length;
            double b = x0 + xl;
            int ne = (int)ceil((b - a) / p->element_length - 1e-9);
            if (ne < 1)
                ne = 1;
            for (k = 1; k <= ne; ++k) {
                if (x)
                    x[count] = a + ((b - a) * k) / ne;
                ++count;
            }
            a = b;
            if (i < p->n_droppers_per_span) {
                if (dnode) {
                    dnode[nd] = count - 1;
                    dspan[nd] = s;
                }
                ++nd;
            } else if (sup) {
                sup[s + 1] = count - 1;
            }
        }
    }
    if (x && sup)
        for (s = 0; s <= p->n_spans; ++s)
            x[sup[s]] = s * p->span_length;      /* exact support positions */
    return count;
}

int cat_element_index(const pc_catenary *c, double xq)
{
    /* bisect_right(x, xq) - 1, clipped to the elements */
    int lo = 0, hi = c->nn;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (xq < c->x[mid])
            hi = mid;
        else
            lo = mid + 1;
    }
    lo -= 1;
    if (lo < 0)
        lo = 0;
    if (lo > c->ne - 1)
        lo = c->ne - 1;
    return lo;
}

/* Element, CW DOFs and Hermite weights N (0 on an anchored DOF) of the CW point at x. */
void cat_hermite(const pc_catenary *c, double xq, int *e_out, int idx[4], double w[4])
{
    int e = cat_element_index(c, xq), k;
    double he = c->h[e], xi = (xq - c->x[e]) / he;
    double xi2 = xi * xi, xi3 = xi2 * xi;
    w[0] = 1.0 - 3.0 * xi2 + 2.0 * xi3;
    w[1] = he * (xi - 2.0 * xi2 + xi3);
    w[2] = 3.0 * xi2 - 2.0 * xi3;
    w[3] = he * (xi3 - xi2);
    idx[0] = NDOF * e;
    idx[1] = NDOF * e + 1;
    idx[2] = NDOF * (e + 1);
    idx[3] = NDOF * (e + 1) + 1;
    if (c->elem_fixed[e])
        for (k = 0; k < 4; ++k)
            if (!c->freedof[idx[k]])
                w[k] = 0.0;
    *e_out = e;
}

/* Add a symmetric entry A(i, j) += a to row band storage. */
static void band_add(double *ab, int i, int j, double a)
{
    if (j < i) {
        int t = i;
        i = j;
        j = t;
    }
    ab[(size_t)i * BS + (j - i)] += a;
}

/* Hermite element matrices (Przemieniecki 1968): K_b + K_g and consistent mass. */
static void beam_element(double h, double EI, double T, double rhoA, double K[4][4], double M[4][4])
{
    static const double kb[4][4] = {{12, 6, -12, 6}, {6, 4, -6, 2}, {-12, -6, 12, -6},
                                    {6, 2, -6, 4}};
    static const double kg[4][4] = {{36, 3, -36, 3}, {3, 4, -3, -1}, {-36, -3, 36, -3},
                                    {3, -1, -3, 4}};
    static const double mm[4][4] = {{156, 22, 54, -13}, {22, 4, 13, -3}, {54, 13, 156, -22},
                                    {-13, -3, -22, 4}};
    static const int pw[4] = {0, 1, 0, 1};     /* rotation DOFs carry one h each */
    double cb = EI / (h * h * h), cg = T / (30.0 * h), cm = rhoA * h / 420.0;
    int i, j;
    for (i = 0; i < 4; ++i)
        for (j = 0; j < 4; ++j) {
            int q = pw[i] + pw[j];
            double hp = q == 0 ? 1.0 : (q == 1 ? h : h * h);
            K[i][j] = cb * kb[i][j] * hp + cg * kg[i][j] * hp;
            M[i][j] = cm * mm[i][j] * hp;
        }
}

static void assemble_wire(pc_catenary *c, int comp, double EI, double T, double rhoA, double q,
                          double *Kab, double *Mab, double *f)
{
    int e, i, j;
    for (e = 0; e < c->ne; ++e) {
        double K[4][4], M[4][4], h = c->h[e];
        int d[4];
        double fe[4];
        beam_element(h, EI, T, rhoA, K, M);
        d[0] = NDOF * e + comp;
        d[1] = d[0] + 1;
        d[2] = NDOF * (e + 1) + comp;
        d[3] = d[2] + 1;
        fe[0] = q * (h / 2);                   /* f_q = q h [1/2, h/12, 1/2, -h/12] */
        fe[1] = q * (h * h / 12);
        fe[2] = q * (h / 2);
        fe[3] = q * (-h * h / 12);
        for (i = 0; i < 4; ++i) {
            f[d[i]] += fe[i];
            for (j = i; j < 4; ++j) {
                band_add(Kab, d[i], d[j], K[i][j]);
                band_add(Mab, d[i], d[j], M[i][j]);
            }
        }
    }
}

/* The distinct row pairs of M's six-nonzero rows m6 (12 values per pair of rows i, i+1, i even,
 * at M6_POS)
 * into c->mtab, and each pair's index into c->mcls: a hash of the values' bits (open
 * addressing), equal pairs found by memcmp, so each pair keeps its exact values. */
static int mass_row_pairs(pc_catenary *c, const double *m6)
{
    const int np = (c->n + 1) / 2;
    size_t cap = 16, q;
    int p, nc = 0, *slot;
    while (cap < 2 * (size_t)np)
        cap *= 2;
    slot = malloc(cap * sizeof(int));
    c->mtab = malloc((size_t)np * 12 * sizeof(double));
    c->mcls = malloc((size_t)np * sizeof(int));
    if (!slot || !c->mtab || !c->mcls) {
        free(slot);
        return -1;
    }
    for (q = 0; q < cap; ++q)
        slot[q] = -1;
    for (p = 0; p < np; ++p) {
        const double *v = m6 + (size_t)p * 12;
        unsigned long long hsh = 1469598103934665603ULL, bits;
        int k;
        for (k = 0; k < 12; ++k) {
            memcpy(&bits, v + k, sizeof bits);
            hsh = (hsh ^ bits) * 1099511628211ULL;
        }
        q = (size_t)(hsh ^ (hsh >> 29)) & (cap - 1);
        while (slot[q] >= 0 && memcmp(c->mtab + (size_t)slot[q] * 12, v, 12 * sizeof(double)))
            q = (q + 1) & (cap - 1);
        if (slot[q] < 0) {
            memcpy(c->mtab + (size_t)nc * 12, v, 12 * sizeof(double));
            slot[q] = nc++;
        }
        c->mcls[p] = slot[q];
    }
    free(slot);
    {
        double *t = realloc(c->mtab, (size_t)(nc > 0 ? nc : 1) * 12 * sizeof(double));
        if (t)
            c->mtab = t;
    }
    return 0;
}

#define ALLOC(ptr, count) do { (ptr) = calloc((size_t)(count) > 0 ? (size_t)(count) : 1, \
    sizeof(*(ptr))); if (!(ptr)) goto oom; } while (0)

static void monitored_supports(int n_spans, int mon[3])
{
    int s0 = (n_spans - 2) / 2, k;
    if (n_spans - 2 < 0)
        s0 = 0;
    for (k = 0; k < 3; ++k)
        mon[k] = s0 + k < n_spans ? s0 + k : n_spans;
}

/* Mesh, matrices, shape-finding, static equilibrium and factors; allocates everything. */
int cat_build(pc_catenary *c, char *err, size_t es)
{
    const pc_catenary_params *p = &c->p;
    int n, i, j, k, s, rc, info;
    double *lump = NULL, *ks = NULL, *fgl = NULL, *M0 = NULL, *K0 = NULL, *fw = NULL;
    double *m6 = NULL;
    double hmin, kref, mref, g = p->gravity;

    c->nn = mesh_stations(p, NULL, NULL, NULL, NULL);
    c->ne = c->nn - 1;
    c->nd = p->n_spans * p->n_droppers_per_span;
    c->n = n = NDOF * c->nn;
    c->L = p->n_spans * p->span_length;
    c->zc0 = p->contact_wire_height;
    c->kc = p->contact_stiffness;
    c->kd = p->dropper_stiffness;
    ALLOC(c->x, c->nn);
    ALLOC(c->h, c->ne);
    ALLOC(c->sup, p->n_spans + 1);
    ALLOC(c->dnode, c->nd);
    ALLOC(c->dspan, c->nd);
    ALLOC(c->dc, c->nd);
    ALLOC(c->dm, c->nd);
    ALLOC(c->first_dropper, c->nn + 1);
    mesh_stations(p, c->x, c->sup, c->dnode, c->dspan);
    hmin = INFINITY;
    for (i = 0; i < c->ne; ++i) {
        c->h[i] = c->x[i + 1] - c->x[i];
        if (c->h[i] < hmin)
            hmin = c->h[i];
    }
    for (j = 0; j < c->nd; ++j) {
        c->dc[j] = NDOF * c->dnode[j] + W_C;
        c->dm[j] = NDOF * c->dnode[j] + W_M;
    }
    for (i = 0, j = 0; i <= c->nn; ++i) {
        while (j < c->nd && c->dnode[j] < i)
            ++j;
        c->first_dropper[i] = j;
    }
    monitored_supports(p->n_spans, c->mon);

    ALLOC(c->Ks, (size_t)n * BS);
    ALLOC(c->K, (size_t)n * BS);
    ALLOC(c->M, (size_t)n * BS);
    ALLOC(c->Mrow, (size_t)n * (2 * BW + 1));
    ALLOC(M0, (size_t)n * BS);
    ALLOC(K0, (size_t)n * BS);
    ALLOC(fw, n);
    ALLOC(c->fg, n);
    ALLOC(c->fpre, n);
    ALLOC(c->f0, n);
    ALLOC(c->f0x2, n);
    ALLOC(c->u0, n);
    ALLOC(c->freedof, n);
    ALLOC(c->elem_fixed, c->ne);
    ALLOC(c->length, c->nd);
    ALLOC(c->tension0, c->nd);
    ALLOC(c->e0, c->nd);
    ALLOC(c->target, c->nd);
    ALLOC(lump, n);
    ALLOC(ks, n);
    ALLOC(fgl, n);

    /* beams of both wires (fe.py), gravity as consistent loads */
    assemble_wire(c, W_C, p->cw_bending_stiffness, p->cw_tension, p->cw_linear_mass,
                  -p->cw_linear_mass * g, K0, M0, fw);
    assemble_wire(c, W_M, p->mw_bending_stiffness, p->mw_tension, p->mw_linear_mass,
                  -p->mw_linear_mass * g, K0, M0, fw);
    /* lumped masses, steady arms, messenger supports, constraints (system.build_system) */
    for (s = 1; s < p->n_spans; ++s) {
        lump[NDOF * c->sup[s] + W_C] += p->steady_arm_mass;
        ks[NDOF * c->sup[s] + W_C] = p->steady_arm_stiffness;
    }
    for (j = 0; j < c->nd; ++j) {
        lump[c->dc[j]] += p->dropper_clamp_mass_contact;
        lump[c->dm[j]] += p->dropper_clamp_mass_messenger;
    }
    for (i = 0; i < n; ++i)
        c->freedof[i] = 1;
    c->freedof[NDOF * c->sup[0] + W_C] = 0;           /* CW anchored at the line ends */
    c->freedof[NDOF * c->sup[p->n_spans] + W_C] = 0;
    for (s = 0; s <= p->n_spans; ++s) {
        if (p->messenger_support == PC_MESSENGER_RIGID)
            c->freedof[NDOF * c->sup[s] + W_M] = 0;
        else
            ks[NDOF * c->sup[s] + W_M] = p->messenger_support_stiffness;
    }
    c->n_fixed = 0;
    for (i = 0; i < n; ++i)
        c->n_fixed += !c->freedof[i];
    for (i = 0; i < c->ne; ++i)
        c->elem_fixed[i] = !c->freedof[NDOF * i] || !c->freedof[NDOF * (i + 1)];
    for (j = 0; j < c->nd; ++j) {                     /* pre-sag parabola at the droppers */
        double xi = (c->x[c->dnode[j]] - c->dspan[j] * p->span_length) / p->span_length;
        c->target[j] = -4.0 * p->presag * (xi * (1 - xi));
        c->length[j] = p->encumbrance;
    }
    memcpy(c->Ks, K0, sizeof(double) * (size_t)n * BS);
    for (i = 0; i < n; ++i)
        c->Ks[(size_t)i * BS] += ks[i];

    /* shape-finding: two passes when the droppers' own mass depends on their lengths */
    for (k = 0; k < (p->dropper_linear_mass > 0 ? 2 : 1); ++k) {
        double *lm = fgl;                             /* lumped mass of this pass */
        memcpy(lm, lump, sizeof(double) * (size_t)n);
        if (p->dropper_linear_mass > 0)
            for (j = 0; j < c->nd; ++j) {
                lm[c->dc[j]] += 0.5 * p->dropper_linear_mass * c->length[j];
                lm[c->dm[j]] += 0.5 * p->dropper_linear_mass * c->length[j];
            }
        for (i = 0; i < n; ++i)
            c->fg[i] = fw[i] - lm[i] * g;
        rc = cat_shape_find(c, lm, c->fg, err, es);
        if (rc)
            goto fail;
    }
    /* final lumped mass with the lengths found */
    memcpy(fgl, lump, sizeof(double) * (size_t)n);
    if (p->dropper_linear_mass > 0)
        for (j = 0; j < c->nd; ++j) {
            fgl[c->dc[j]] += 0.5 * p->dropper_linear_mass * c->length[j];
            fgl[c->dm[j]] += 0.5 * p->dropper_linear_mass * c->length[j];
        }
    for (i = 0; i < n; ++i) {
        c->fg[i] = fw[i] - fgl[i] * g;
        M0[(size_t)i * BS] += fgl[i];
    }
    /* K_s = K_struct + k_d B B^T, then the constraints (rows/columns zeroed, diagonal set) */
    memcpy(c->K, c->Ks, sizeof(double) * (size_t)n * BS);
    memcpy(c->M, M0, sizeof(double) * (size_t)n * BS);
    for (j = 0; j < c->nd; ++j) {
        c->e0[j] = p->encumbrance - c->length[j];
        band_add(c->K, c->dm[j], c->dm[j], c->kd);
        band_add(c->K, c->dc[j], c->dc[j], c->kd);
        band_add(c->K, c->dc[j], c->dm[j], -c->kd);
    }
    kref = (p->cw_tension > p->mw_tension ? p->cw_tension : p->mw_tension) / hmin;
    mref = (p->cw_linear_mass > p->mw_linear_mass ? p->cw_linear_mass : p->mw_linear_mass) * hmin;
    for (i = 0; i < n; ++i) {
        if (c->freedof[i])
            continue;
        for (k = 0; k <= BW; ++k) {
            if (i + k < n) {
                c->K[(size_t)i * BS + k] = 0.0;
                c->M[(size_t)i * BS + k] = 0.0;
            }
            if (i - k >= 0) {
                c->K[(size_t)(i - k) * BS + k] = 0.0;
                c->M[(size_t)(i - k) * BS + k] = 0.0;
            }
        }
        c->K[(size_t)i * BS] = kref;
        c->M[(size_t)i * BS] = mref;
    }
    band_to_rows(n, c->M, c->Mrow);
    ALLOC(m6, (size_t)(n + 1) * 6);             /* n + 1: the last pair complete if n is odd */
    for (i = 0; i < n; ++i) {                 /* M's nonzeros: each wire couples to itself */
        const double *row = c->Mrow + (size_t)i * (2 * BW + 1);
        double sum = 0.0, kept = 0.0;
        for (k = 0; k <= 2 * BW; ++k)
            sum += fabs(row[k]);
        for (k = 0; k < 6; ++k) {
            int off = M_OFFSETS[i % 2][k];
            double a = (i + off >= 0 && i + off < n) ? row[BW + off] : 0.0;
            m6[(size_t)(i & ~1) * 6 + M6_POS(k, i & 1)] = a;
            kept += fabs(a);
        }
        if (kept != sum) {
            cat_msg(err, es, "internal: mass matrix row %d outside the two-wire pattern", i);
            goto fail;
        }
    }
    if (mass_row_pairs(c, m6))
        goto oom;
    /* f0 = (f_g + f_pre - k_d B e0) * free: the constant right-hand side of eq. (1) */
    for (i = 0; i < n; ++i)
        c->f0[i] = c->fg[i] + c->fpre[i];
    for (j = 0; j < c->nd; ++j) {
        c->f0[c->dm[j]] -= c->kd * c->e0[j];
        c->f0[c->dc[j]] += c->kd * c->e0[j];
    }
    for (i = 0; i < n; ++i) {
        if (!c->freedof[i]) {
            c->f0[i] = 0.0;
            c->fg[i] = 0.0;
        }
        c->f0x2[i] = 2.0 * c->f0[i];
    }
    if (band_factor_alloc(&c->fK, n) || band_factor_alloc(&c->fS, n)
        || band_factor_alloc(&c->fM, n))
        goto oom;
    ALLOC(c->Kwork, (size_t)n * BS);
    info = band_factorise(&c->fK, c->K);
    if (info) {
        cat_msg(err, es, "the static stiffness matrix is not positive definite (DOF %d): check "
                "the tensions and 'steady_arm_vertical_stiffness_N_per_m'", info - 1);
        goto fail;
    }
    info = band_factorise(&c->fM, c->M);
    if (info) {
        cat_msg(err, es, "the mass matrix is not positive definite (DOF %d)", info - 1);
        goto fail;
    }
    memcpy(c->u0, c->f0, sizeof(double) * (size_t)n);
    band_solve(&c->fK, c->u0);
    for (j = 0; j < c->nd; ++j) {
        double e = c->e0[j] + c->u0[c->dm[j]] - c->u0[c->dc[j]];
        if (!(e > 0.0)) {
            cat_msg(err, es, "dropper %d is slack in the static equilibrium of the shape-found "
                    "catenary (check 'presag_m', 'encumbrance_m')", j);
            goto fail;
        }
        c->tension0[j] = c->kd * e;
    }
    free(lump);
    free(ks);
    free(fgl);
    free(M0);
    free(K0);
    free(fw);
    free(m6);
    return 0;
oom:
    cat_msg(err, es, "out of memory building the catenary (%d DOF)", c->n);
fail:
    free(lump);
    free(ks);
    free(fgl);
    free(M0);
    free(K0);
    free(fw);
    free(m6);
    return -1;
}
