/* Construction, state (save / restore = serialisation) and read-only queries. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "cat_internal.h"

#if defined(__clang__)            /* no fused multiply-add: the same bits on every path */
#pragma STDC FP_CONTRACT OFF
#endif

#define STATE_MAGIC "PCCATST"
#define STATE_VERSION 1u
#define STATE_HEADER 32

static uint64_t fnv_bytes(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    size_t i;
    for (i = 0; i < n; ++i) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

static uint64_t fnv_f64(uint64_t h, double v)
{
    unsigned char b[8];
    uint64_t u;
    int i;
    memcpy(&u, &v, 8);
    for (i = 0; i < 8; ++i)
        b[i] = (unsigned char)(u >> (8 * i));
    return fnv_bytes(h, b, 8);
}

static uint64_t fnv_i32(uint64_t h, int v)
{
    unsigned char b[4];
    uint32_t u = (uint32_t)v;
    int i;
    for (i = 0; i < 4; ++i)
        b[i] = (unsigned char)(u >> (8 * i));
    return fnv_bytes(h, b, 4);
}

/* Digest of every parameter value (field by field: padding bytes do not count). */
static uint64_t params_digest(const pc_catenary_params *p, int m)
{
    uint64_t h = 14695981039346656037ULL;
    int i;
    h = fnv_i32(h, m);
    h = fnv_i32(h, p->n_spans);
    h = fnv_f64(h, p->span_length);
    h = fnv_f64(h, p->encumbrance);
    h = fnv_f64(h, p->stagger);
    h = fnv_f64(h, p->contact_wire_height);
    h = fnv_f64(h, p->presag);
    h = fnv_i32(h, p->n_droppers_per_span);
    for (i = 0; i < p->n_droppers_per_span; ++i)
        h = fnv_f64(h, p->dropper_positions[i]);
    h = fnv_f64(h, p->dropper_stiffness);
    h = fnv_f64(h, p->dropper_clamp_mass_messenger);
    h = fnv_f64(h, p->dropper_clamp_mass_contact);
    h = fnv_f64(h, p->dropper_linear_mass);
    h = fnv_f64(h, p->steady_arm_mass);
    h = fnv_f64(h, p->steady_arm_stiffness);
    h = fnv_i32(h, p->messenger_support);
    h = fnv_f64(h, p->messenger_support_stiffness);
    h = fnv_f64(h, p->contact_stiffness);
    h = fnv_f64(h, p->rayleigh_alpha);
    h = fnv_f64(h, p->rayleigh_beta);
    h = fnv_f64(h, p->gravity);
    h = fnv_f64(h, p->cw_tension);
    h = fnv_f64(h, p->cw_linear_mass);
    h = fnv_f64(h, p->cw_bending_stiffness);
    h = fnv_f64(h, p->mw_tension);
    h = fnv_f64(h, p->mw_linear_mass);
    h = fnv_f64(h, p->mw_bending_stiffness);
    h = fnv_f64(h, p->element_length);
    h = fnv_f64(h, p->time_step);
    return h;
}

#define ALLOC(ptr, count) do { (ptr) = calloc((size_t)(count) > 0 ? (size_t)(count) : 1, \
    sizeof(*(ptr))); if (!(ptr)) goto oom; } while (0)

pc_catenary *pc_catenary_new(const pc_catenary_params *p, int n_contacts, char *err, size_t es)
{
    pc_catenary *c;
    int k, n, nd, m = n_contacts;
    if (cat_check_params(p, n_contacts, err, es))
        return NULL;
    if (m > PC_MAX_CONTACTS) {
        cat_msg(err, es, "n_contacts = %d: at most %d contact points", m, PC_MAX_CONTACTS);
        return NULL;
    }
    c = calloc(1, sizeof *c);
    if (!c) {
        cat_msg(err, es, "out of memory");
        return NULL;
    }
    c->p = *p;
    c->m = m;
    if (cat_build(c, err, es)) {
        pc_catenary_free(c);
        return NULL;
    }
    n = c->n;
    nd = c->nd;
    ALLOC(c->u, n);
    ALLOC(c->R, n);
    ALLOC(c->Mv, n);
    ALLOC(c->s, nd);
    ALLOC(c->slack, nd);
    ALLOC(c->contact, m);
    ALLOC(c->xc, m);
    ALLOC(c->F, m);
    ALLOC(c->x_last, m);
    ALLOC(c->zh_last, m);
    ALLOC(c->zh_eq, m);
    ALLOC(c->bu, n);
    ALLOC(c->bR, n);
    ALLOC(c->bMv, n);
    ALLOC(c->bs, nd);
    ALLOC(c->bxc, m);
    ALLOC(c->bF, m);
    ALLOC(c->bslack, nd);
    ALLOC(c->bcontact, m);
    ALLOC(c->wslack, nd);
    ALLOC(c->b, n);
    ALLOC(c->du, n);
    ALLOC(c->Mdu, n);
    ALLOC(c->extra, n);
    ALLOC(c->bn, n);
    ALLOC(c->yn, n);
    ALLOC(c->tmp, n);
    ALLOC(c->c, nd);
    ALLOC(c->e, nd);
    ALLOC(c->v, n);
    ALLOC(c->S, nd);
    ALLOC(c->A, m);
    ALLOC(c->Sprev, nd);
    ALLOC(c->sys_A, MAX_SYSTEM * MAX_SYSTEM);
    ALLOC(c->sys_r, MAX_SYSTEM);
    ALLOC(c->sys_x, MAX_SYSTEM);
    ALLOC(c->sub_x, m);
    ALLOC(c->sub_z, m);
    ALLOC(c->Fn, m);
    ALLOC(c->con, m);
    ALLOC(c->cw, m);
    for (k = 0; k < m; ++k) {
        contact_work *w = &c->cw[k];
        ALLOC(w->nc[0].col[0], n);
        ALLOC(w->nc[0].col[1], n);
        ALLOC(w->nc[1].col[0], n);
        ALLOC(w->nc[1].col[1], n);
        w->nc[0].node = w->nc[1].node = -1;
        ALLOC(w->z, n);
        ALLOC(w->g, nd);
    }
    if (cat_jac_alloc(c))
        goto oom;
    /* rest state before initialize: the static equilibrium without pantograph */
    memcpy(c->u, c->u0, sizeof(double) * (size_t)n);
    cat_set_R(c);
    c->digest = params_digest(p, m);
    return c;
oom:
    cat_msg(err, es, "out of memory allocating the catenary state (%d DOF)", c->n);
    pc_catenary_free(c);
    return NULL;
}

void pc_catenary_free(pc_catenary *c)
{
    int k;
    if (!c)
        return;
    for (k = 0; k < PC_MAX_STEP_LENGTHS; ++k)
        cat_slot_free(&c->slots[k]);
    if (c->cw)
        for (k = 0; k < c->m; ++k) {
            free(c->cw[k].nc[0].col[0]);
            free(c->cw[k].nc[0].col[1]);
            free(c->cw[k].nc[1].col[0]);
            free(c->cw[k].nc[1].col[1]);
            free(c->cw[k].z);
            free(c->cw[k].g);
        }
    cat_jac_free(c);
    band_factor_free(&c->fK);
    band_factor_free(&c->fS);
    band_factor_free(&c->fM);
    {
        void *ptrs[] = {c->x, c->h, c->sup, c->dnode, c->dspan, c->dc, c->dm, c->first_dropper,
                        c->freedof, c->elem_fixed, c->Ks, c->K, c->M, c->Mrow, c->mtab, c->mcls, c->fg, c->fpre,
                        c->f0, c->f0x2, c->u0, c->length, c->tension0, c->e0, c->target,
                        c->Kwork, c->cw, c->u, c->R, c->Mv, c->s, c->slack, c->contact, c->xc,
                        c->F, c->x_last, c->zh_last, c->zh_eq, c->bu, c->bR, c->bMv, c->bs,
                        c->bxc, c->bF, c->bslack, c->bcontact, c->wslack, c->b, c->du, c->Mdu,
                        c->tmp, c->extra, c->bn, c->yn, c->c, c->e, c->v, c->S, c->A, c->Sprev, c->sys_A, c->sys_r,
                        c->sys_x, c->sub_x, c->sub_z, c->Fn, c->con};
        size_t i;
        for (i = 0; i < sizeof ptrs / sizeof ptrs[0]; ++i)
            free(ptrs[i]);
    }
    free(c);
}

/* ---------------------------------------------------------------- state */
static unsigned char *put_u32(unsigned char *b, uint32_t v)
{
    int i;
    for (i = 0; i < 4; ++i)
        b[i] = (unsigned char)(v >> (8 * i));
    return b + 4;
}

static unsigned char *put_u64(unsigned char *b, uint64_t v)
{
    int i;
    for (i = 0; i < 8; ++i)
        b[i] = (unsigned char)(v >> (8 * i));
    return b + 8;
}

static unsigned char *put_f64s(unsigned char *b, const double *v, size_t n)
{
    size_t k;
    for (k = 0; k < n; ++k) {
        uint64_t u;
        memcpy(&u, &v[k], 8);
        b = put_u64(b, u);
    }
    return b;
}

static uint32_t get_u32(const unsigned char *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static uint64_t get_u64(const unsigned char *b)
{
    uint64_t v = 0;
    int i;
    for (i = 7; i >= 0; --i)
        v = v << 8 | b[i];
    return v;
}

static const unsigned char *get_f64s(const unsigned char *b, double *v, size_t n)
{
    size_t k;
    for (k = 0; k < n; ++k) {
        uint64_t u = get_u64(b);
        memcpy(&v[k], &u, 8);
        b += 8;
    }
    return b;
}

size_t pc_catenary_state_size(const pc_catenary *c)
{
    return STATE_HEADER + 8 * (3 * (size_t)c->n + (size_t)c->nd + 5 * (size_t)c->m + 1)
           + (size_t)c->nd + (size_t)c->m + 1;
}

int pc_catenary_state_save(const pc_catenary *c, void *buf, size_t size)
{
    unsigned char *b = buf;
    int k;
    if (!c || !buf || size < pc_catenary_state_size(c))
        return PC_ERROR;
    memcpy(b, STATE_MAGIC, 8);
    b = put_u32(b + 8, STATE_VERSION);
    b = put_u32(b, (uint32_t)c->n);
    b = put_u32(b, (uint32_t)c->nd);
    b = put_u32(b, (uint32_t)c->m);
    b = put_u64(b, c->digest);
    b = put_f64s(b, c->u, (size_t)c->n);
    b = put_f64s(b, c->R, (size_t)c->n);
    b = put_f64s(b, c->Mv, (size_t)c->n);
    b = put_f64s(b, c->s, (size_t)c->nd);
    for (k = 0; k < c->m; ++k) {
        double v[5];
        v[0] = c->xc[k];
        v[1] = c->F[k];
        v[2] = c->x_last[k];
        v[3] = c->zh_last[k];
        v[4] = c->zh_eq[k];
        b = put_f64s(b, v, 5);
    }
    b = put_f64s(b, &c->t, 1);
    memcpy(b, c->slack, (size_t)c->nd);
    b += c->nd;
    memcpy(b, c->contact, (size_t)c->m);
    b += c->m;
    *b = (unsigned char)(c->initialized != 0);
    return PC_OK;
}

int pc_catenary_state_restore(pc_catenary *c, const void *buf, size_t size, char *err, size_t es)
{
    const unsigned char *b = buf;
    int j, k;
    size_t need;
    if (!c || !buf) {
        cat_msg(err, es, "catenary state: NULL pointer");
        return PC_ERROR;
    }
    need = pc_catenary_state_size(c);
    if (size < STATE_HEADER || memcmp(b, STATE_MAGIC, 8) != 0) {
        cat_msg(err, es, "catenary state: not a catenary state (bad header)");
        return PC_ERROR;
    }
    if (get_u32(b + 8) != STATE_VERSION) {
        cat_msg(err, es, "catenary state: layout version %u, this core reads version %u",
                (unsigned)get_u32(b + 8), STATE_VERSION);
        return PC_ERROR;
    }
    if (get_u32(b + 12) != (uint32_t)c->n || get_u32(b + 16) != (uint32_t)c->nd
        || get_u32(b + 20) != (uint32_t)c->m) {
        cat_msg(err, es, "catenary state: made for %u DOF, %u droppers, %u contacts; this model "
                "has %d, %d, %d", (unsigned)get_u32(b + 12), (unsigned)get_u32(b + 16),
                (unsigned)get_u32(b + 20), c->n, c->nd, c->m);
        return PC_ERROR;
    }
    if (get_u64(b + 24) != c->digest) {
        cat_msg(err, es, "catenary state: made for a model with other parameters");
        return PC_ERROR;
    }
    if (size != need) {
        cat_msg(err, es, "catenary state: %lu bytes, expected %lu", (unsigned long)size,
                (unsigned long)need);
        return PC_ERROR;
    }
    b += STATE_HEADER;
    b = get_f64s(b, c->u, (size_t)c->n);
    b = get_f64s(b, c->R, (size_t)c->n);
    b = get_f64s(b, c->Mv, (size_t)c->n);
    b = get_f64s(b, c->s, (size_t)c->nd);
    for (k = 0; k < c->m; ++k) {
        double v[5];
        b = get_f64s(b, v, 5);
        c->xc[k] = v[0];
        c->F[k] = v[1];
        c->x_last[k] = v[2];
        c->zh_last[k] = v[3];
        c->zh_eq[k] = v[4];
    }
    b = get_f64s(b, &c->t, 1);
    c->nslack = 0;
    for (j = 0; j < c->nd; ++j) {
        c->slack[j] = b[j] != 0;
        c->nslack += c->slack[j];
    }
    b += c->nd;
    for (k = 0; k < c->m; ++k)
        c->contact[k] = b[k] != 0;
    b += c->m;
    c->initialized = *b != 0;
    c->v_valid = 0;
    c->pre_valid = 0;
    c->jac.status = c->initialized ? JAC_RESTORED : JAC_NONE;  /* the record is not state */
    c->jac.have_J = 0;
    return PC_OK;
}

/* ---------------------------------------------------------------- queries */
int pc_catenary_n_contacts(const pc_catenary *c) { return c->m; }
int pc_catenary_n_dof(const pc_catenary *c) { return c->n; }
int pc_catenary_n_stations(const pc_catenary *c) { return c->nn; }
int pc_catenary_n_droppers(const pc_catenary *c) { return c->nd; }
double pc_catenary_line_length(const pc_catenary *c) { return c->L; }
const pc_catenary_params *pc_catenary_get_params(const pc_catenary *c) { return &c->p; }

void pc_catenary_dropper_lengths(const pc_catenary *c, double *lengths)
{
    memcpy(lengths, c->length, sizeof(double) * (size_t)c->nd);
}

void pc_catenary_dropper_tensions(const pc_catenary *c, double *tensions)
{
    memcpy(tensions, c->tension0, sizeof(double) * (size_t)c->nd);
}

void pc_catenary_analysis_supports(const pc_catenary *c, double support_x[3])
{
    int k;
    for (k = 0; k < 3; ++k)
        support_x[k] = c->x[c->sup[c->mon[k]]];
}

void pc_catenary_uplift(const pc_catenary *c, double up[4])
{
    int k;
    for (k = 0; k < 3; ++k) {
        int d = NDOF * c->sup[c->mon[k]] + W_C;
        up[k] = c->u[d] - c->u0[d];                  /* uplift = u - u_static */
    }
    up[3] = up[0] > up[1] ? up[0] : up[1];
    if (up[2] > up[3])
        up[3] = up[2];
}

void pc_catenary_stations(const pc_catenary *c, double *x)
{
    memcpy(x, c->x, sizeof(double) * (size_t)c->nn);
}

void pc_catenary_displacement(const pc_catenary *c, double *u)
{
    memcpy(u, c->u, sizeof(double) * (size_t)c->n);
}

void pc_catenary_static_displacement(const pc_catenary *c, double *u0)
{
    memcpy(u0, c->u0, sizeof(double) * (size_t)c->n);
}

static const double *velocity(pc_catenary *c)
{
    if (!c->v_valid) {                               /* v = M^-1 (M v) */
        memcpy(c->v, c->Mv, sizeof(double) * (size_t)c->n);
        band_solve(&c->fM, c->v);
        c->v_valid = 1;
    }
    return c->v;
}

void pc_catenary_velocity(pc_catenary *c, double *v)
{
    memcpy(v, velocity(c), sizeof(double) * (size_t)c->n);
}

void pc_catenary_slack(const pc_catenary *c, unsigned char *slack)
{
    memcpy(slack, c->slack, (size_t)c->nd);
}

void pc_catenary_dropper_elongations(const pc_catenary *c, double *e)
{
    int j;
    for (j = 0; j < c->nd; ++j)
        e[j] = c->e0[j] + c->u[c->dm[j]] - c->u[c->dc[j]];
}

void pc_catenary_band_matrices(const pc_catenary *c, double *K, double *M)
{
    if (K)
        memcpy(K, c->K, sizeof(double) * (size_t)c->n * BS);
    if (M)
        memcpy(M, c->M, sizeof(double) * (size_t)c->n * BS);
}

void pc_catenary_free_mask(const pc_catenary *c, unsigned char *free_dofs)
{
    memcpy(free_dofs, c->freedof, (size_t)c->n);
}

void pc_catenary_static_forces(const pc_catenary *c, double *f_pre)
{
    memcpy(f_pre, c->fpre, sizeof(double) * (size_t)c->n);
}

void pc_catenary_energy(pc_catenary *c, double *kinetic, double *potential)
{
    const int n = c->n;
    const double *v = velocity(c);
    double T = 0.0, V = 0.0, Vd = 0.0;
    int i, j;
    double *uf = c->tmp, *y = c->Mdu;
    band_matvec_rows(n, c->Mrow, v, y);
    for (i = 0; i < n; ++i)
        T += v[i] * y[i];
    for (i = 0; i < n; ++i)
        uf[i] = c->freedof[i] ? c->u[i] : 0.0;
    band_matvec_sym(n, c->Ks, uf, y);
    for (i = 0; i < n; ++i)
        V += 0.5 * uf[i] * y[i] - (c->fg[i] + c->fpre[i]) * uf[i];
    for (j = 0; j < c->nd; ++j) {
        double e = c->e0[j] + c->u[c->dm[j]] - c->u[c->dc[j]];
        if (e > 0.0)
            Vd += e * e;
    }
    *kinetic = 0.5 * T;
    *potential = V + 0.5 * c->kd * Vd;
}
