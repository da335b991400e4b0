/* fixedstep2: canHandleVariableCommunicationStepSize = false. Every fmi2DoStep must be exactly
 * the fixed step of 0.01 s (relative tolerance 1e-9 for the host's rounding of t + h); any other
 * step size is answered with fmi2Error (checked by the frame against model_info.fixed_step).
 *
 *   y(t+h) = y(t) + u * h        Real integrator of the held input (y = 0 at start)
 *   steps  = number of steps     Integer output
 */
#include <string.h>

#include "../fmi2_frame.h"

enum { R_U, R_Y, N_R };
enum { I_STEPS, N_I };

const ModelInfo model_info = {
    "{8a3f1c20-5b7e-4f0d-9c2a-1e6b4d7f0a02}", N_R, N_I, 0, 0,
    1,     /* canGetAndSetFMUstate */
    0,     /* canBeInstantiatedOnlyOncePerProcess */
    0.01,  /* the only communication step size [s] */
    NULL, /* no directional derivatives */
};

void model_start_values(Values *v)
{
    memset(v, 0, sizeof *v);
    v->r[R_U] = 1.0;
}

void model_outputs(Values *v) { v->i[I_STEPS] = (int)v->steps; }

fmi2Status model_do_step(Instance *inst, Values *v, double h)
{
    (void)inst;
    v->r[R_Y] += v->r[R_U] * h;
    return fmi2OK;
}
