/* stateless2: canGetAndSetFMUstate = false (fmi2Get/Set/FreeFMUstate answer fmi2Error).
 *
 * First-order lag tau y' + y = u, integrated exactly for an input held over the step:
 *   y(t+h) = u + (y(t) - u) exp(-h / tau)          (y = y0 at start)
 * so for a constant u: y(t) = u + (y0 - u) exp(-t / tau).
 */
#include <math.h>
#include <string.h>

#include "../fmi2_frame.h"

enum { R_U, R_Y, R_TAU, R_Y0, N_R };

const ModelInfo model_info = {
    "{b2d4e6f8-1a3c-4e5f-8a9b-0c1d2e3f4a03}", N_R, 0, 0, 0,
    0,    /* canGetAndSetFMUstate */
    0,    /* canBeInstantiatedOnlyOncePerProcess */
    0.0,  /* variable communication step */
    NULL, /* no directional derivatives */
};

void model_start_values(Values *v)
{
    memset(v, 0, sizeof *v);
    v->r[R_U] = 1.0;
    v->r[R_TAU] = 0.1;
    v->r[R_Y0] = 0.0;
}

void model_outputs(Values *v)
{
    if (v->steps == 0) v->r[R_Y] = v->r[R_Y0];
}

fmi2Status model_do_step(Instance *inst, Values *v, double h)
{
    if (!(v->r[R_TAU] > 0.0)) {
        frame_log(inst, fmi2Error, "logStatusError", "fmi2DoStep: parameter tau = %g s must be "
                  "positive", v->r[R_TAU]);
        return fmi2Error;
    }
    v->r[R_Y] = v->r[R_U] + (v->r[R_Y] - v->r[R_U]) * exp(-h / v->r[R_TAU]);
    return fmi2OK;
}
