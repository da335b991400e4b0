/* Rigid vehicle on a perfect track: the train's motion along the line (rigid.h). */
#include "rigid.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__clang__)            /* no fused multiply-add: the same bits as the Python profile */
#pragma STDC FP_CONTRACT OFF
#endif

struct rv_model {
    rv_params p;
    double t_a, t_b;       /* ramp start and end after t0 [s] (inf: no ramp) */
    double t0, t;
    int initialized;
};

static int failf(char *err, size_t es, const char *fmt, ...)
{
    if (err && es) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, es, fmt, ap);
        va_end(ap);
    }
    return RV_ERROR;
}

rv_params rv_default_params(void)
{
    rv_params p;
    p.speed = 160.0 / 3.6;
    p.acceleration = 0.0;
    p.speed_target = 160.0 / 3.6;
    p.accel_start = 0.0;
    p.x0 = 0.0;
    p.h_roof = 3.9;
    return p;
}

static int check(const rv_params *p, char *err, size_t es)
{
    const double v[] = {p->speed, p->acceleration, p->speed_target, p->accel_start, p->x0,
                        p->h_roof};
    static const char *const names[] = {"speed", "acceleration", "speed_target", "accel_start",
                                        "x0", "h_roof"};
    size_t i;
    for (i = 0; i < sizeof v / sizeof v[0]; ++i)
        if (!isfinite(v[i]))
            return failf(err, es, "parameter '%s' = %g is not finite", names[i], v[i]);
    if (p->speed < 0.0)
        return failf(err, es, "parameter 'speed' = %g m/s is negative: the train runs in +x "
                     "only (reverse the track instead)", p->speed);
    if (!(p->h_roof > 0.0))
        return failf(err, es, "parameter 'h_roof' = %g m must be > 0 (mount height above top "
                     "of rail)", p->h_roof);
    if (p->acceleration != 0.0) {
        if (p->speed_target < 0.0)
            return failf(err, es, "parameter 'speed_target' = %g m/s is negative",
                         p->speed_target);
        if ((p->speed_target - p->speed) * p->acceleration < 0.0)
            return failf(err, es, "parameter 'acceleration' = %g m/s2 does not lead from "
                         "'speed' = %g m/s to 'speed_target' = %g m/s", p->acceleration,
                         p->speed, p->speed_target);
    }
    return RV_OK;
}

rv_model *rv_new(const rv_params *p, char *err, size_t es)
{
    rv_model *m;
    if (!p) {
        failf(err, es, "rv_new called with a NULL parameter block");
        return NULL;
    }
    if (check(p, err, es) != RV_OK)
        return NULL;
    m = calloc(1, sizeof *m);
    if (!m) {
        failf(err, es, "out of memory");
        return NULL;
    }
    m->p = *p;
    if (p->acceleration == 0.0) {
        m->t_a = m->t_b = HUGE_VAL;
    } else {
        m->t_a = p->accel_start > 0.0 ? p->accel_start : 0.0;
        m->t_b = m->t_a + (p->speed_target - p->speed) / p->acceleration;
    }
    return m;
}

void rv_free(rv_model *m) { free(m); }

void rv_motion(const rv_model *m, double tau, double *X, double *v)
{
    const double x0 = m->p.x0, v0 = m->p.speed, a = m->p.acceleration;
    double xa, s, d;
    if (tau < m->t_a) {                                /* constant speed before the ramp */
        *X = x0 + v0 * tau;
        *v = v0;
        return;
    }
    xa = x0 + v0 * m->t_a;
    if (tau < m->t_b) {                                /* on the ramp */
        s = tau - m->t_a;
        *X = xa + v0 * s + 0.5 * a * s * s;
        *v = v0 + a * s;
        return;
    }
    d = m->t_b - m->t_a;                               /* at the target speed */
    *X = xa + v0 * d + 0.5 * a * d * d + m->p.speed_target * (tau - m->t_b);
    *v = m->p.speed_target;
}

static void outputs(const rv_model *m, double tau, rv_outputs *out)
{
    rv_motion(m, tau, &out->x_pantograph, &out->v_train);
    out->z_base = m->p.h_roof;
    out->phi_base = 0.0;
    out->y_base = 0.0;
    out->z_irr_left = 0.0;
    out->z_irr_right = 0.0;
}

int rv_initialize(rv_model *m, double t0, rv_outputs *out, char *err, size_t es)
{
    if (!m || !out)
        return failf(err, es, "rv_initialize called with a NULL pointer");
    if (!isfinite(t0))
        return failf(err, es, "start time t0 = %g is not finite", t0);
    m->t0 = t0;
    m->t = t0;
    m->initialized = 1;
    outputs(m, 0.0, out);
    return RV_OK;
}

int rv_step(rv_model *m, double t, double dt, rv_outputs *out, char *err, size_t es)
{
    if (!m || !out)
        return failf(err, es, "rv_step called with a NULL pointer");
    if (!m->initialized)
        return failf(err, es, "step called before initialize");
    if (!(dt > 0.0) || !isfinite(dt) || !isfinite(t))
        return failf(err, es, "step size dt = %g at t = %.9g s: must be finite and > 0", dt, t);
    outputs(m, (t - m->t0) + dt, out);
    m->t = t + dt;
    return RV_OK;
}

size_t rv_state_size(void) { return 2 * sizeof(double); }

void rv_state_save(const rv_model *m, void *buf)
{
    double s[2];
    s[0] = m->t0;
    s[1] = m->t;
    memcpy(buf, s, sizeof s);
}

void rv_state_load(rv_model *m, const void *buf)
{
    double s[2];
    memcpy(s, buf, sizeof s);
    m->t0 = s[0];
    m->t = s[1];
    m->initialized = 1;
}
