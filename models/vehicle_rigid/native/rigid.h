/* Rigid vehicle on a perfect track (C core of the native FMU `vehicle_rigid`; no FMI here).
 *
 * The carrier of the EN 50318:2002 reference case: the pantograph mount moves along the line
 * with the train and its height, roll and lateral position stay fixed. Train motion as the
 * vehicle_track model's speed profile (models/vehicle_track/model.py SpeedProfile, the same
 * closed form in the same floating-point operations): constant speed v0, optionally one
 * constant-acceleration ramp from accel_start until speed_target, tau = t - t0:
 *   tau < t_a:        X = x0 + v0 tau
 *   t_a <= tau < t_b: X = X_a + v0 s + a s^2 / 2,  s = tau - t_a,  v = v0 + a s
 *   tau >= t_b:       X = X_b + v_target (tau - t_b)
 * with t_a = max(accel_start, 0), t_b = t_a + (v_target - v0) / a (no ramp: t_a = t_b = inf).
 * Outputs are those of vehicle_track (fmus/ports.py VEHICLE_TRACK), so a scenario swaps one for
 * the other: z_base = h_roof, phi_base = y_base = 0, rail heights 0.
 *
 * Every function returns RV_OK or RV_ERROR with a message in err (naming the parameter or the
 * time); nothing exits, aborts or allocates after rv_new. */
#ifndef PCOSIM_RIGID_H
#define PCOSIM_RIGID_H

#include <stddef.h>

enum { RV_OK = 0, RV_ERROR = 3 };

typedef struct {
    double speed;          /* [m/s] v0 >= 0 */
    double acceleration;   /* [m/s2] of the ramp, 0: constant speed */
    double speed_target;   /* [m/s] where the ramp ends (>= 0) */
    double accel_start;    /* [s] after t0, when the ramp begins */
    double x0;             /* [m] mount position along the track at t0 */
    double h_roof;         /* [m] > 0, mount height above top of rail */
} rv_params;

typedef struct {
    double x_pantograph, v_train, z_base, phi_base, y_base, z_irr_left, z_irr_right;
} rv_outputs;

typedef struct rv_model rv_model;

/* Default parameters: 160 km/h, no ramp, x0 = 0, h_roof = 3.9 m (vehicle_track's defaults). */
rv_params rv_default_params(void);
/* A model of checked parameters, or NULL with the reason in err. */
rv_model *rv_new(const rv_params *p, char *err, size_t err_size);
void rv_free(rv_model *m);
/* Start at t0: outputs at t0. */
int rv_initialize(rv_model *m, double t0, rv_outputs *out, char *err, size_t err_size);
/* From t to t + dt (dt > 0): outputs at t + dt. */
int rv_step(rv_model *m, double t, double dt, rv_outputs *out, char *err, size_t err_size);
/* (X, v) at tau = t - t0 (tests). */
void rv_motion(const rv_model *m, double tau, double *X, double *v);
/* The complete state (t0, t) as a flat block. */
size_t rv_state_size(void);
void rv_state_save(const rv_model *m, void *buf);
void rv_state_load(rv_model *m, const void *buf);

#endif
