/* once2: canBeInstantiatedOnlyOncePerProcess = true. The first fmi2Instantiate in a process
 * succeeds; every later one (even after fmi2FreeInstance) logs why and returns NULL (the frame
 * counts the instances of the loaded library).
 *
 *   y(t) = A sin(2 pi f t)      evaluated at every communication point
 */
#include <math.h>
#include <string.h>

#include "../fmi2_frame.h"

enum { R_Y, R_A, R_F, N_R };

const ModelInfo model_info = {
    "{c4e6a8b0-2b4d-4f6a-9b0c-1d2e3f4a5b04}", N_R, 0, 0, 0,
    1,    /* canGetAndSetFMUstate */
    1,    /* canBeInstantiatedOnlyOncePerProcess */
    0.0,  /* variable communication step */
    NULL, /* no directional derivatives */
};

static const double PI = 3.14159265358979323846;

void model_start_values(Values *v)
{
    memset(v, 0, sizeof *v);
    v->r[R_A] = 1.0;
    v->r[R_F] = 1.0;
}

void model_outputs(Values *v) { v->r[R_Y] = v->r[R_A] * sin(2.0 * PI * v->r[R_F] * v->time); }

fmi2Status model_do_step(Instance *inst, Values *v, double h)
{
    (void)inst; (void)v; (void)h;  /* y depends on the time only (the frame advances it) */
    return fmi2OK;
}
