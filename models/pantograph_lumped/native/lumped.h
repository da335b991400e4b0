/*
 * pcosim lumped-mass pantograph core in C (C99, libc + libm only): the EN 50318:2002 reference
 * pantograph (two masses) or any chain of up to PL_MAX_MASSES masses, the model of
 * models/pantograph_lumped/lumped.py (the numpy implementation, kept as the test oracle).
 *
 *     M y'' + C y' + K y = e_1 (F_static - F_contact + F_aero_z + F_em_z) + (k_N w + c_N w') e_N
 *
 * y: displacements of the masses (head first) from the static equilibrium, w = z_base -
 * z_base(t0) the base displacement, K and C the tridiagonal chain matrices. Exact discrete-time
 * update with the forces held and w ramped linearly over a step:
 *     x1 = Phi x0 + G_f f + G_w w0 + G_s s,   x = [y, y'],  s = (w1 - w0) / dt,
 * Phi, G_* from the matrix exponential of the augmented system (Van Loan 1978), computed once per
 * step length (PL_CACHE slots, no allocation in the step).
 *
 * The API knows nothing of FMI. No global state; nothing prints, exits or aborts. Functions
 * taking (char *err, size_t err_size) write a NUL-terminated message naming the parameter or
 * the input and the time when they fail (err may be NULL).
 */
#ifndef PCOSIM_LUMPED_H
#define PCOSIM_LUMPED_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define PL_MAX_MASSES 8
#define PL_CACHE 4

#define PL_OK 0
#define PL_ERROR 2

typedef struct {
    int n;                          /* number of masses, head first (1..PL_MAX_MASSES) */
    double mass[PL_MAX_MASSES];     /* masses_kg [kg] */
    double k[PL_MAX_MASSES];        /* stiffness_N_per_m [N/m]: k[i] joins mass i to i+1 (the
                                       last one to the base) */
    double c[PL_MAX_MASSES];        /* damping_Ns_per_m [N s/m], same layout */
    double static_force;            /* static_force_N [N] */
} pl_params;

typedef struct {
    double F_contact;   /* [N] >= 0, the wire pushes the head down */
    double z_base;      /* [m] mount height above rail */
    double phi_base;    /* [rad] roll of the car body */
    double y_base;      /* [m] lateral mount displacement */
    double F_aero_z;    /* [N] equivalent aerodynamic uplift at the head */
    double F_em_z;      /* [N] electromagnetic force on the strip, +z */
    double z_head_eq;   /* [m] initialization: head height of the static equilibrium (<= 0: none) */
} pl_inputs;

typedef struct {
    double z_head, v_head, y_head, F_static;
} pl_outputs;

typedef struct pl_model pl_model;

/* Built-in data sets: 0 = EN 50318 two-mass reference, 1 = three-mass (DSA380-type). */
int pl_builtin_params(int which, pl_params *p);

/* F_static < 0: p->static_force. NULL and a message naming the parameter on bad parameters. */
pl_model *pl_new(const pl_params *p, double F_static, double working_height_default,
                 char *err, size_t err_size);
void pl_free(pl_model *m);

int pl_initialize(pl_model *m, double t0, const pl_inputs *in, pl_outputs *out, char *err,
                  size_t err_size);
int pl_step(pl_model *m, double t, double dt, const pl_inputs *in, pl_outputs *out, char *err,
            size_t err_size);

/* Complete state: x[2n], w, t, z_head_eq, z_base0 (doubles); size in bytes. */
size_t pl_state_size(const pl_model *m);
void pl_state_save(const pl_model *m, void *buf);
void pl_state_load(pl_model *m, const void *buf);

/* Step Jacobian: J = d outputs(t+dt) / d inputs of the last pl_step, the state at t fixed (row
 * major PL_JAC_ROWS x PL_JAC_COLS; rows z_head, v_head, y_head, F_static; columns the pl_inputs
 * fields F_contact, z_base, phi_base, y_base, F_aero_z, F_em_z, z_head_eq). Exact: from the
 * step's G_f and G_s (the state is linear in f and w1):
 *     dx1/dF_contact = -G_f, dx1/dF_aero_z = dx1/dF_em_z = G_f, dx1/dz_base = G_s / dt,
 * and y_head = y_base - (z_head - z_base) sin(phi_base) differentiated. After initialize and
 * before the first step: the instantaneous derivative (state fixed: only y_head moves). PL_ERROR
 * with a message before initialize and after pl_state_load until the next step. */
#define PL_JAC_ROWS 4
#define PL_JAC_COLS 7
int pl_step_jacobian(pl_model *m, double *J, char *err, size_t err_size);

/* Discrete-time matrices for a step dt (tests): Phi (2n x 2n, row major), G_f, G_w, G_s (2n). */
int pl_discrete(pl_model *m, double dt, double *Phi, double *Gf, double *Gw, double *Gs);
int pl_n(const pl_model *m);

#ifdef __cplusplus
}
#endif
#endif
