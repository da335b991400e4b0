/*
 * pcosim linear catenary core in C (C99, libc + libm only): the linear formulation of
 * models/catenary_fe (README.md there documents every equation).
 *
 * Two tensioned Euler-Bernoulli wires (contact wire CW, messenger MW) on cubic Hermite elements,
 * DOFs [w_c, theta_c, w_m, theta_m] per station (symmetric band, half-width 5); steady arms
 * (mass on a vertical spring on the CW at intermediate supports); messenger rigid or on springs
 * at the supports; tension-only droppers whose lengths are found for the pre-sag profile;
 * Rayleigh damping C = alpha M + beta K_s; Newmark average acceleration in trapezoidal form on a
 * once-factorised K_eff; penalty contact at n_contacts moving points; the droppers' slack
 * corrections and the contact forces from a bordered system solved by an active-set loop.
 *
 * Units SI, heights absolute above top of rail, x from the first support. The API knows nothing
 * of FMI. No global state: every function works on its own pc_catenary object. Nothing prints,
 * exits or aborts. pc_catenary_step allocates nothing, except in the first step of a step
 * length h not seen before: that one factorises K_eff(h) and computes the droppers' columns
 * into one of PC_MAX_STEP_LENGTHS slots (allocated on first use; a slot reused for another
 * length keeps its memory and grows only if it needs more), and in the first step split into
 * more sub-steps than any before (the record the step Jacobian reads grows to hold them).
 *
 * Build: C99, libc + libm. Floating-point contraction must stay off (no fused multiply-add) so
 * that a restored state repeats a step bit for bit whichever code path forms the step's
 * right-hand side: gcc -std=c99 does so; the sources turn it off for clang / zig cc (#pragma
 * STDC FP_CONTRACT OFF); other compilers: -ffp-contract=off or equivalent.
 *
 * Pointers: pc_catenary_free accepts NULL; initialize, step and state restore answer PC_ERROR
 * for a NULL argument; the queries take a valid object (from pc_catenary_new).
 *
 * Error reporting: functions taking (char *err, size_t err_size) write a NUL-terminated message
 * (naming the parameter, or the input, the contact index and the time) when they fail; err may
 * be NULL.
 */
#ifndef PCOSIM_CATENARY_H
#define PCOSIM_CATENARY_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define PC_CATENARY_API_VERSION 1
#define PC_MAX_DROPPERS_PER_SPAN 64   /* capacity of pc_catenary_params.dropper_positions */
#define PC_MAX_STEP_LENGTHS 4         /* distinct step lengths with a cached K_eff factor */
#define PC_MAX_CONTACTS 64            /* largest n_contacts */

/* Status codes */
#define PC_OK 0
#define PC_DISCARD 1   /* the step could not be completed; state unchanged (fmi2Discard) */
#define PC_ERROR 2     /* bad input or bad call; state unchanged (fmi2Error) */

/* messenger_support */
#define PC_MESSENGER_RIGID 0
#define PC_MESSENGER_SPRING 1

/* Every value of the [catenary] section of a data file (TOML key in the comment). */
typedef struct {
    int n_spans;                           /* n_spans [1] */
    double span_length;                    /* span_length_m [m] */
    double encumbrance;                    /* encumbrance_m [m]: MW above CW at the supports */
    double stagger;                        /* stagger_m [m]: +s at even, -s at odd supports */
    double contact_wire_height;            /* contact_wire_height_m [m] at the supports */
    double presag;                         /* presag_m [m]: mid-span pre-sag of the CW */
    int n_droppers_per_span;               /* length of dropper_positions_m */
    double dropper_positions[PC_MAX_DROPPERS_PER_SPAN]; /* dropper_positions_m [m] from each
                                              span's first support, strictly increasing */
    double dropper_stiffness;              /* dropper_stiffness_tension_N_per_m [N/m] */
    double dropper_clamp_mass_messenger;   /* dropper_clamp_mass_messenger_kg [kg] */
    double dropper_clamp_mass_contact;     /* dropper_clamp_mass_contact_kg [kg] */
    double dropper_linear_mass;            /* dropper_linear_mass_kg_per_m [kg/m] */
    double steady_arm_mass;                /* steady_arm_mass_kg [kg] */
    double steady_arm_stiffness;           /* steady_arm_vertical_stiffness_N_per_m [N/m] */
    int messenger_support;                 /* messenger_support: PC_MESSENGER_RIGID / _SPRING */
    double messenger_support_stiffness;    /* messenger_support_stiffness_N_per_m [N/m] */
    double contact_stiffness;              /* contact_stiffness_N_per_m [N/m] (penalty) */
    double rayleigh_alpha;                 /* rayleigh_alpha_per_s [1/s] */
    double rayleigh_beta;                  /* rayleigh_beta_s [s] */
    double gravity;                        /* gravity_m_per_s2 [m/s2] */
    double cw_tension;                     /* contact_wire.tension_N [N] */
    double cw_linear_mass;                 /* contact_wire.linear_mass_kg_per_m [kg/m] */
    double cw_bending_stiffness;           /* contact_wire.bending_stiffness_Nm2 [N.m2] */
    double mw_tension;                     /* messenger_wire.tension_N [N] */
    double mw_linear_mass;                 /* messenger_wire.linear_mass_kg_per_m [kg/m] */
    double mw_bending_stiffness;           /* messenger_wire.bending_stiffness_Nm2 [N.m2] */
    double element_length;                 /* numerics.element_length_m [m] (target) */
    double time_step;                      /* numerics.time_step_s [s]: largest internal step,
                                              0 = one step per call of pc_catenary_step */
} pc_catenary_params;

/* Per contact point, inputs of a step (values at the end of the step). */
typedef struct {
    double x_pantograph;   /* [m] position along the line, in [0, line length] */
    double z_head;         /* [m] head height */
    double v_head;         /* [m/s] head velocity (checked, not used: spring-only contact) */
    double y_head;         /* [m] lateral position of the strip centre */
} pc_contact_input;

/* Per contact point, outputs. */
typedef struct {
    double F_contact;      /* [N] >= 0, the wire pushes the head down */
    double z_wire;         /* [m] contact-wire height at x_pantograph */
    double y_contact;      /* [m] stagger position of the wire at x minus y_head */
    double z_head_eq;      /* [m] head height of the static equilibrium (initialize) */
} pc_contact_output;

typedef struct pc_catenary pc_catenary;

/* The EN 50318:2002 reference catenary of models/catenary_fe/data/en50318_2002.toml. */
pc_catenary_params pc_catenary_default_params(void);

/* Mesh, assembly, shape-finding of the dropper lengths, factorisations. NULL and a message
 * naming the parameter on bad parameters (or when out of memory). n_contacts >= 1. */
pc_catenary *pc_catenary_new(const pc_catenary_params *p, int n_contacts,
                             char *err, size_t err_size);
void pc_catenary_free(pc_catenary *c);

/* Static equilibrium under the upward point forces F_static[k] >= 0 at in[k].x_pantograph
 * (droppers may slacken), velocity 0. Writes out[k] for every contact: z_head_eq = z_wire +
 * F_static / k_c; F_contact = k_c max(z_head - z_wire, 0) with z_head = in[k].z_head if
 * use_z_head, else z_head_eq. These head heights are the start of the sub-step interpolation.
 * May be called several times (the last call defines the initial state). */
int pc_catenary_initialize(pc_catenary *c, double t0, const pc_contact_input *in,
                           const double *F_static, int use_z_head, pc_contact_output *out,
                           char *err, size_t err_size);

/* Advance from t to t + dt with the inputs at t + dt; with time_step > 0 and dt longer, dt is
 * split into equal sub-steps with x_pantograph and z_head interpolated linearly from the
 * previous call's inputs. On PC_DISCARD / PC_ERROR the state is unchanged and out untouched.
 * z_head_eq is passed through from initialize. */
int pc_catenary_step(pc_catenary *c, double t, double dt, const pc_contact_input *in,
                     pc_contact_output *out, char *err, size_t err_size);

/* uplift[0..2]: CW displacement from the static state (no pantograph) at the three monitored
 * supports (s0, s0+1, s0+2, s0 = (n_spans-2)/2, clipped to the line); uplift[3] their max. */
void pc_catenary_uplift(const pc_catenary *c, double uplift[4]);

/* ---- state: complete (a restored core repeats a step bit for bit) and serialisable.
 * Byte layout (version 1, little-endian whatever the host):
 *   0  char[8]  magic "PCCATST\0"
 *   8  uint32   layout version (1)
 *  12  uint32   n_dof
 *  16  uint32   n_droppers
 *  20  uint32   n_contacts
 *  24  uint64   digest (FNV-1a) of the parameters: a state restores only into an equal model
 *  32  float64  u[n_dof], R[n_dof] (= 2 f0 - 2 K u), Mv[n_dof] (= M v), s[n_droppers]
 *      float64  per contact: x, F, x_last, z_head_last, z_head_eq
 *      float64  t
 *      uint8    slack[n_droppers], contact[n_contacts], initialized
 * Size: pc_catenary_state_size. Restore checks magic, version, sizes and digest. */
size_t pc_catenary_state_size(const pc_catenary *c);
int pc_catenary_state_save(const pc_catenary *c, void *buf, size_t size);
int pc_catenary_state_restore(pc_catenary *c, const void *buf, size_t size,
                              char *err, size_t err_size);

/* ---- step Jacobian (sensitivity.c; README.md "Step Jacobian")
 * J = d outputs(t+dt) / d inputs of the last pc_catenary_step, the state at t fixed, the active
 * set of every sub-step (slack droppers, contacts) frozen, the inputs x_pantograph and z_head
 * interpolated over the sub-steps as the step does: a tangent-linear pass of the Newmark
 * recurrence (one band solve per sub-step and input direction with the step's factor). Row
 * major, PC_JAC_ROWS(m) x PC_JAC_COLS(m):
 *   row 4k + q, q = 0..3: F_contact, z_wire, y_contact, z_head_eq of contact k; rows 4m + 0..3:
 *   uplift[0..3] (pc_catenary_uplift; uplift[3] follows the largest one);
 *   column 5k + q, q = 0..4: x_pantograph, z_head, v_head, y_head, F_static of contact k
 *   (v_head, F_static: columns of zeros: not used by a step).
 * After initialize and before the first step: the instantaneous derivative of the outputs of
 * initialize (the limit dt -> 0: dF/dz_head = k_c in contact, the wire height's slope, the
 * stagger's slope). PC_ERROR with a message before initialize, after a state restore until the
 * next step ("no step since the state was restored"), after a discarded step. Computed on the
 * first call after a step and kept until the next one; allocates nothing. */
#define PC_JAC_ROWS(m) (4 * (m) + 4)
#define PC_JAC_COLS(m) (5 * (m))
int pc_catenary_step_jacobian(pc_catenary *c, double *J, char *err, size_t err_size);

/* ---- read-only queries */
int pc_catenary_n_contacts(const pc_catenary *c);
int pc_catenary_n_dof(const pc_catenary *c);
int pc_catenary_n_stations(const pc_catenary *c);
int pc_catenary_n_droppers(const pc_catenary *c);           /* all spans */
double pc_catenary_line_length(const pc_catenary *c);       /* n_spans * span_length [m] */
const pc_catenary_params *pc_catenary_get_params(const pc_catenary *c);
/* Shape-finding result: unstretched lengths [m] and static tensions [N] of all droppers
 * (span by span); n = pc_catenary_n_droppers. */
void pc_catenary_dropper_lengths(const pc_catenary *c, double *lengths);
void pc_catenary_dropper_tensions(const pc_catenary *c, double *tensions);
/* x [m] of the three monitored supports (analysis section: support_x[0] .. support_x[2]). */
void pc_catenary_analysis_supports(const pc_catenary *c, double support_x[3]);
/* Contact-wire height [m] at x (Hermite interpolation of the current state). */
double pc_catenary_wire_height(const pc_catenary *c, double x);
/* Stagger position y [m] of the contact wire at x. */
double pc_catenary_stagger(const pc_catenary *c, double x);
/* Station positions [m] (n_stations); current displacement u and velocity v [m, m/s]
 * (n_dof, from the straight reference at contact_wire_height / + encumbrance); slack mask
 * (n_droppers, 1 = slack); static equilibrium u0 (no pantograph). */
void pc_catenary_stations(const pc_catenary *c, double *x);
void pc_catenary_displacement(const pc_catenary *c, double *u);
void pc_catenary_velocity(pc_catenary *c, double *v);
void pc_catenary_static_displacement(const pc_catenary *c, double *u0);
void pc_catenary_slack(const pc_catenary *c, unsigned char *slack);
/* Kinetic and potential energy [J]: T = 1/2 v^T M v; V = 1/2 u^T K_struct u
 * - (f_g + f_pre)^T u + sum_j k_d/2 max(e_j, 0)^2 (relative to u = 0). */
void pc_catenary_energy(pc_catenary *c, double *kinetic, double *potential);
/* The assembled matrices in row band storage ab[i*6 + k] = A(i, i+k), k = 0..5 (n_dof rows):
 * K_s (beams, steady-arm and messenger springs, all droppers taut) and M (consistent + lumped),
 * both with the constrained DOFs' rows/columns replaced by a diagonal entry; free[i] = 0 on a
 * constrained DOF, 1 elsewhere. */
void pc_catenary_band_matrices(const pc_catenary *c, double *K, double *M);
void pc_catenary_free_mask(const pc_catenary *c, unsigned char *free_dofs);
/* Static forces of the steady arms and spring messenger supports (shape-finding) [N], n_dof. */
void pc_catenary_static_forces(const pc_catenary *c, double *f_pre);
/* Current dropper elongations e_j = z_m - z_c - l_j [m] (n_droppers). */
void pc_catenary_dropper_elongations(const pc_catenary *c, double *e);
/* b <- K_eff(h)^-1 b with the factor the step of length h uses (factorised if new): one band
 * solve, for benchmarks and tests. PC_ERROR if h is not > 0. */
int pc_catenary_solve_effective(pc_catenary *c, double h, double *b);

#ifdef __cplusplus
}
#endif
#endif /* PCOSIM_CATENARY_H */
