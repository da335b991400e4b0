/*
 * Native FMU `vehicle_rigid`: the rigid vehicle on a perfect track of
 * models/vehicle_rigid/native/rigid.c behind the FMI framework fmi2_cs.c (the carrier of the
 * EN 50318 reference case: the mount moves with the train, its height fixed).
 *
 * No physics here: the variable table (the modelDescription.xml is written from it; the outputs
 * are those of vehicle_track in fmus/ports.py, same names, order and units, and the table equals
 * the in-process wrapper fmus/vehicle_rigid.py, which tests/compliance/test_native_fmus.py
 * checks) and the calls into the core.
 */
#include <math.h>
#include <string.h>

#include "fmi2_cs.h"
#include "rigid.h"

enum {
    VR_X_PANTOGRAPH, VR_V_TRAIN, VR_Z_BASE, VR_PHI_BASE, VR_Y_BASE, VR_Z_IRR_LEFT, VR_Z_IRR_RIGHT,
    VR_SPEED, VR_ACCELERATION, VR_SPEED_TARGET, VR_ACCEL_START, VR_X0, VR_H_ROOF,
    N_VARS
};

#define OUTP(n, u, d) {n, PCFMU_REAL, PCFMU_OUTPUT, u, d, 0.0, NULL, -HUGE_VAL, HUGE_VAL, "", ""}
#define PREAL(n, u, st, d) {n, PCFMU_REAL, PCFMU_PARAMETER, u, d, st, NULL, -HUGE_VAL, HUGE_VAL, \
                            NULL, NULL}

static const pcfmu_var VARS[N_VARS] = {
    [VR_X_PANTOGRAPH] = OUTP("x_pantograph", "m", "Position of the pantograph along the track"),
    [VR_V_TRAIN] = OUTP("v_train", "m/s", "Train speed"),
    [VR_Z_BASE] = OUTP("z_base", "m", "Height of the pantograph frame mount above top of rail "
                       "(h_roof: rigid vehicle on a perfect track)"),
    [VR_PHI_BASE] = OUTP("phi_base", "rad", "Roll tilt of the car body at the mount (0: rigid "
                         "vehicle on a perfect track)"),
    [VR_Y_BASE] = OUTP("y_base", "m", "Lateral displacement of the mount (0: rigid vehicle on a "
                       "perfect track)"),
    [VR_Z_IRR_LEFT] = OUTP("z_irr_left", "m", "Left rail height under the leading wheelset (0: "
                           "perfect track)"),
    [VR_Z_IRR_RIGHT] = OUTP("z_irr_right", "m", "Right rail height under the leading wheelset "
                            "(0: perfect track)"),
    [VR_SPEED] = PREAL("speed", "m/s", 160.0 / 3.6, "Train speed at the start (>= 0)"),
    [VR_ACCELERATION] = PREAL("acceleration", "m/s2", 0.0, "Constant acceleration of the "
                              "optional speed ramp (0: constant speed)"),
    [VR_SPEED_TARGET] = PREAL("speed_target", "m/s", 160.0 / 3.6, "Speed at which the ramp ends"),
    [VR_ACCEL_START] = PREAL("accel_start", "s", 0.0, "Time after the start when the ramp "
                             "begins"),
    [VR_X0] = PREAL("x0", "m", 0.0, "Pantograph position along the track at the start time"),
    [VR_H_ROOF] = PREAL("h_roof", "m", 3.9, "Height of the mount above top of rail (> 0)"),
};

typedef struct {
    rv_model *core;
    rv_outputs out;
    char err[512];
} model;

static void *create(pcfmu_instance *fi)
{
    const double *r = fi->r;
    model *m;
    rv_params p;
    p.speed = r[VR_SPEED];
    p.acceleration = r[VR_ACCELERATION];
    p.speed_target = r[VR_SPEED_TARGET];
    p.accel_start = r[VR_ACCEL_START];
    p.x0 = r[VR_X0];
    p.h_roof = r[VR_H_ROOF];
    m = pcfmu_calloc(fi, 1, sizeof *m);
    if (!m) {
        pcfmu_log(fi, PCFMU_LOG_ERROR, "out of memory");
        return NULL;
    }
    m->core = rv_new(&p, m->err, sizeof m->err);
    if (!m->core) {
        pcfmu_log(fi, PCFMU_LOG_ERROR, "FMU 'vehicle_rigid' (instance '%s'): %s", fi->name,
                  m->err);
        pcfmu_free(fi, m);
        return NULL;
    }
    return m;
}

static void write_outputs(pcfmu_instance *fi, const rv_outputs *o)
{
    fi->r[VR_X_PANTOGRAPH] = o->x_pantograph;
    fi->r[VR_V_TRAIN] = o->v_train;
    fi->r[VR_Z_BASE] = o->z_base;
    fi->r[VR_PHI_BASE] = o->phi_base;
    fi->r[VR_Y_BASE] = o->y_base;
    fi->r[VR_Z_IRR_LEFT] = o->z_irr_left;
    fi->r[VR_Z_IRR_RIGHT] = o->z_irr_right;
}

static int initialize(void *mp, pcfmu_instance *fi)
{
    model *m = mp;
    if (rv_initialize(m->core, fi->t, &m->out, m->err, sizeof m->err) != RV_OK) {
        pcfmu_log(fi, PCFMU_LOG_ERROR, "FMU 'vehicle_rigid' (instance '%s'): %s", fi->name,
                  m->err);
        return PCFMU_ERROR;
    }
    write_outputs(fi, &m->out);
    return PCFMU_OK;
}

static int step(void *mp, pcfmu_instance *fi, double t, double dt)
{
    model *m = mp;
    if (rv_step(m->core, t, dt, &m->out, m->err, sizeof m->err) != RV_OK) {
        pcfmu_log(fi, PCFMU_LOG_ERROR, "FMU 'vehicle_rigid' (instance '%s'): %s", fi->name,
                  m->err);
        return PCFMU_ERROR;
    }
    write_outputs(fi, &m->out);
    return PCFMU_OK;
}

static size_t state_size(const void *mp) { (void)mp; return rv_state_size(); }
static void state_save(const void *mp, void *buf) { rv_state_save(((const model *)mp)->core, buf); }
static int state_load(void *mp, pcfmu_instance *fi, const void *buf)
{
    (void)fi;
    rv_state_load(((model *)mp)->core, buf);        /* size checked by the framework */
    return PCFMU_OK;
}

static void destroy(void *mp, pcfmu_instance *fi)
{
    model *m = mp;
    rv_free(m->core);
    pcfmu_free(fi, m);
}

const pcfmu_model PCFMU_MODEL = {
    "vehicle_rigid",
    "Rigid vehicle on a perfect track: the pantograph mount moves along the line with the train "
    "(constant speed or one constant-acceleration ramp) at a fixed height, without roll or "
    "lateral motion (the EN 50318 reference case's carrier); same outputs as vehicle_track. "
    "Native C (no Python)",
    "0.1.0", 1.0e-3, 0.0, VARS, N_VARS,
    create, initialize, step, state_size, state_save, state_load, destroy,
    NULL,
};
