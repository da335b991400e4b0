/* Internal layout of the native catenary core (not part of the API). */
#ifndef PCOSIM_CAT_INTERNAL_H
#define PCOSIM_CAT_INTERNAL_H

#include <stddef.h>
#include "catenary.h"

#define NDOF 4            /* DOFs per station: w_c, theta_c, w_m, theta_m */
#define W_C 0
#define TH_C 1
#define W_M 2
#define TH_M 3
#define BW 5              /* half-bandwidth of every assembled matrix */
#define BS (BW + 1)       /* row band storage: ab[i*BS + k] = A(i, i+k) */
#define MAX_ACTIVE_SET_ITERATIONS 50
#define MAX_SYSTEM 160    /* largest bordered system: slack droppers + active contacts */
#define COLUMN_CUT 1e-18  /* K_eff^-1 columns are cut where they fall below this of their peak */
#define SWEEP_CUT 1e-22   /* the local solves of those columns stop below this of their peak */

/* LDL^T factor of a symmetric band matrix (half-bandwidth BW), unit lower L. */
typedef struct {
    int n;
    double *L;     /* L[i*BW + k-1] = L(i, i-k), k = 1..BW (row i, forward sweep) */
    double *dinv;  /* 1 / D(i) */
} band_factor;

/* A truncated column of K_eff^-1: values v[0 .. len-1] at DOFs lo .. lo+len-1. */
typedef struct {
    int lo, len;
    size_t off;    /* offset in the slot's column pool */
} seg;

/* Everything fixed for one step length h. */
typedef struct {
    double h, cK, cM, c4h, c2h, neg_cM, inv_cK, aR, aM;
    band_factor f;
    seg *cols;             /* K_eff^-1 B_j per dropper */
    double *pool;
    size_t pool_cap;
    int *d_lo, *d_hi;      /* D = B^T K_eff^-1 B: column j holds droppers d_lo[j] .. d_hi[j]-1 */
    size_t *d_off;
    double *dpool;
    size_t dpool_cap;
    unsigned long stamp;   /* last use (slot replacement) */
    int ready;
} step_slot;

/* Columns K_eff^-1 [e_w, e_theta] of one contact-wire station (per contact, two slots). */
typedef struct {
    int node;              /* -1: empty */
    const step_slot *slot;
    double h;
    double *col[2];        /* full-length buffers, meaningful on [lo, hi) */
    int lo, hi;
    int slo, shi;          /* range the last solve touched (zeroed before the next) */
} node_cols;

/* One contact point's work data (caches, not state). */
typedef struct {
    node_cols nc[2];
    double *z;             /* K_eff^-1 N on [zlo, zhi) */
    int zlo, zhi;
    double *g;             /* B^T z (n_droppers), nonzero on droppers [glo, ghi) */
    int glo, ghi;
    int e, idx[4];
    double w[4];
    double delta0;
} contact_work;

/* The step Jacobian (sensitivity.c): the record of the last step, the cached Jacobian and the
 * tangent pass's work arrays (all sized at pc_catenary_new, the record grown by a step with more
 * sub-steps than any before). */
enum { JAC_NONE, JAC_INSTANT, JAC_STEP, JAC_RESTORED, JAC_DISCARDED };
typedef struct {
    int status;            /* JAC_*: what pc_catenary_step_jacobian can answer */
    int nsub, cap;         /* sub-steps of the last step; capacity of the record */
    double h;              /* their length */
    double *x, *F, *slope; /* sub-step i, contact k at [i*m + k]: position, force, wire slope */
    unsigned char *con;    /* contact flags [i*m + k] */
    unsigned char *slack;  /* slack flags [i*nd + j] */
    int have_J;            /* J holds the answer for the current record */
    double *J;             /* PC_JAC_ROWS(m) x PC_JAC_COLS(m) */
    double *tu, *tMv, *tR; /* tangent state per direction d (2m: x_k, z_head_k): [d*n + i] */
    double *tF, *ts;       /* tangent forces and slack corrections: [d*m + k], [d*nd + j] */
    double *rhs, *ddu, *Mdd;
    double *A, *r;         /* bordered system (LU) and its right-hand sides [d*size + i] */
    int *piv, *S, *Ac;
} jac_work;

struct pc_catenary {
    pc_catenary_params p;
    int m;                 /* contact points */
    int n, nn, ne, nd;     /* DOFs, stations, elements, droppers */
    int n_fixed;
    double L;              /* line length */
    double zc0, kc, kd;
    double *x, *h;         /* stations, element lengths */
    int *sup;              /* support stations (n_spans+1) */
    int *dnode, *dspan;    /* dropper stations and spans */
    int *dc, *dm;          /* dropper DOFs */
    int *first_dropper;    /* first dropper at or after each station (nn+1) */
    int mon[3];            /* monitored support stations */
    unsigned char *freedof;
    unsigned char *elem_fixed;  /* element has an anchored CW DOF */
    double *Ks;            /* K_struct band (no droppers, unconstrained) */
    double *K;             /* K_s of eq. (1): droppers taut, constrained */
    double *M;             /* constrained mass, row band */
    double *Mrow;          /* M in full rows: Mrow[i*(2BW+1) + (j-i+BW)] */
    /* M's 6 nonzeros per row at the offsets M_OFFSETS[i % 2], rows i, i+1 (i even) interleaved
     * (M6_VAL): the distinct row pairs once (mtab, 12 values each: 12 pairs in the EN 50318
     * line) and each pair's index into them (mcls, one per row pair), so that the step's pass
     * over M reads 4 bytes per two rows instead of 96 */
    double *mtab;
    int *mcls;
    double *fg, *fpre, *f0, *f0x2, *u0;
    double *length, *tension0, *e0, *target;
    band_factor fK;        /* static factor (all droppers taut) */
    band_factor fS;        /* static factor with slack droppers removed (work) */
    double *Kwork;
    band_factor fM;        /* mass factor, for v */
    step_slot slots[PC_MAX_STEP_LENGTHS];
    unsigned long clock;
    contact_work *cw;
    /* state */
    double *u, *R, *Mv, *s;  /* state: u, R = 2 f0 - 2 K u, M v, slack corrections */
    unsigned char *slack, *contact;
    int nslack;
    double *xc, *F, *x_last, *zh_last, *zh_eq;
    double t;
    int initialized;
    /* backup of the state for sub-stepping */
    double *bu, *bR, *bMv, *bs, *bxc, *bF;
    unsigned char *bslack, *bcontact;
    unsigned char *wslack;      /* active-set work mask */
    /* hot-path work arrays */
    double *b, *du, *Mdu, *tmp, *c, *e, *v;
    double *extra;         /* sparse known forces of a step (zero between steps) */
    double *bn, *yn;       /* the other pair of (b, du) buffers */
    int pre_valid;         /* b, du hold the next step's r_n and L^-1 r_n (cache, not state) */
    const step_slot *pre_slot;
    double pre_h;
    int v_valid;
    int *S, *A, *Sprev;
    double *sys_A, *sys_r, *sys_x;
    double *sub_x, *sub_z, *Fn;
    unsigned char *con;
    unsigned long long digest;
    jac_work jac;
    int rec_i;             /* sub-step being advanced (index into the Jacobian record) */
};

/* The nonzeros of row i of M (a wire couples only to itself): offsets j - i for a w DOF
 * (i % 2 == 0) and a theta DOF (i % 2 == 1). */
extern const int M_OFFSETS[2][6];
#define M6_PAIR(c, i) ((c)->mtab + (size_t)(c)->mcls[(i) >> 1] * 12)
/* Within a pair, the nonzeros k = 2q, 2q+1 of the w row (lane 0) and the theta row (lane 1),
 * both multiplying du[i + M_OFFSETS[0][2q]] and du[i + M_OFFSETS[0][2q+1]] (the same two DOFs),
 * are stored as two two-double vectors: A = (M_w,2q, M_theta,2q+1) and A' = (M_w,2q+1,
 * M_theta,2q), so that A d + A' swap(d) of d = (du_2q, du_2q+1) gives both rows' two terms. */
#define M6_POS(k, lane) (4 * ((k) >> 1) + (((k) & 1) ? ((lane) ? 1 : 2) : ((lane) ? 3 : 0)))
#define M6_VAL(c, i, k) (M6_PAIR(c, i)[M6_POS(k, (i) & 1)])

/* band.c */
int band_factor_alloc(band_factor *f, int n);
void band_factor_free(band_factor *f);
int band_factorise(band_factor *f, const double *ab);   /* 0 or (1 + row) if not pos. def. */
void band_solve(const band_factor *f, double *x);
void band_forward(const band_factor *f, double *x, int first);
void band_backward(const band_factor *f, double *x);
void band_solve_from(const band_factor *f, double *x, int first);
void band_solve_local(const band_factor *f, double *x, int i0, double cut, int *lo, int *hi);
void band_matvec_rows(int n, const double *Arow, const double *x, double *y);
void band_matvec_sym(int n, const double *ab, const double *x, double *y);
void band_to_rows(int n, const double *ab, double *Arow);

/* mesh.c */
int cat_check_params(const pc_catenary_params *p, int n_contacts, char *err, size_t es);
int cat_build(pc_catenary *c, char *err, size_t es);
void cat_hermite(const pc_catenary *c, double x, int *e, int idx[4], double w[4]);
int cat_element_index(const pc_catenary *c, double x);

/* shape.c */
int cat_shape_find(pc_catenary *c, const double *lump, double *fgl, char *err, size_t es);

/* step.c */
void cat_set_R(pc_catenary *c);
int cat_slot_for(pc_catenary *c, double h, step_slot **out, char *err, size_t es);
void cat_slot_free(step_slot *s);

void cat_contact_columns(pc_catenary *c, int k, const step_slot *sl, double xq);
double cat_nz(const pc_catenary *c, int k, int l);
void cat_contact_combination(pc_catenary *c, int k, const step_slot *sl, const double dw[4],
                             double *out, int *lo, int *hi);
double cat_d(const step_slot *sl, int i, int j);

/* sensitivity.c */
int cat_jac_alloc(pc_catenary *c);
void cat_jac_free(pc_catenary *c);
int cat_jac_reserve(pc_catenary *c, int nsub);
void cat_jac_record(pc_catenary *c, int i, const double *xs);
void cat_hermite_slope(const pc_catenary *c, double x, int idx[4], double dw[4]);

/* util */
void cat_msg(char *err, size_t es, const char *fmt, ...);

#endif
