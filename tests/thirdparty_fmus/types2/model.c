/* types2: one variable of every FMI 2.0 type as input, output and parameter, with exact
 * discrete semantics (inputs held over a step, outputs at the end of the step):
 *
 *   x(t+h)      = x(t) + gain * sgn(direction) * u * h     Real integrator (x = x0 before step 1)
 *   motion      = forward / stopped / backward             sign of the last change of x
 *   counter     = counter + (count_down ? -1 : 1) * increment   if enable (counter0 at start)
 *   counter_even = counter is even                         Boolean output
 *   echo        = prefix + text (at most 255 characters)   String output (feedthrough)
 *   text_length = strlen(text)                             Integer output (feedthrough)
 *
 * with sgn(forward = 1) = +1, sgn(stopped = 2) = 0, sgn(backward = 3) = -1.
 */
#include <string.h>

#include "../fmi2_frame.h"

enum { R_U, R_X, R_GAIN, R_X0, N_R };
enum { I_INCREMENT, I_COUNTER, I_COUNTER0, I_TEXT_LENGTH, I_DIRECTION, I_MOTION, N_I };
enum { B_ENABLE, B_COUNTER_EVEN, B_COUNT_DOWN, N_B };
enum { S_TEXT, S_ECHO, S_PREFIX, N_S };
enum { FORWARD = 1, STOPPED = 2, BACKWARD = 3 };

const ModelInfo model_info = {
    "{3c1f7a52-9d1e-4d7b-a7a4-7d2a61f0b201}", N_R, N_I, N_B, N_S,
    1,    /* canGetAndSetFMUstate */
    0,    /* canBeInstantiatedOnlyOncePerProcess */
    0.0,  /* variable communication step */
    NULL, /* no directional derivatives */
};

void model_start_values(Values *v)
{
    memset(v, 0, sizeof *v);
    v->r[R_U] = 0.0;
    v->r[R_GAIN] = 1.0;
    v->r[R_X0] = 0.0;
    v->i[I_INCREMENT] = 1;
    v->i[I_COUNTER0] = 0;
    v->i[I_DIRECTION] = FORWARD;
    v->i[I_MOTION] = STOPPED;
    v->b[B_ENABLE] = 1;
    v->b[B_COUNT_DOWN] = 0;
    strcpy(v->s[S_TEXT], "hello");
    strcpy(v->s[S_PREFIX], "> ");
}

/* out = prefix + text, cut at FRAME_STRING_LEN - 1 characters */
static void echo(char *out, const char *prefix, const char *text)
{
    size_t np = strlen(prefix), nt = strlen(text), room = FRAME_STRING_LEN - 1;
    if (np > room) np = room;
    if (nt > room - np) nt = room - np;
    memcpy(out, prefix, np);
    memcpy(out + np, text, nt);
    out[np + nt] = '\0';
}

void model_outputs(Values *v)
{
    if (v->steps == 0) {  /* before the first step the states follow their parameters */
        v->r[R_X] = v->r[R_X0];
        v->i[I_COUNTER] = v->i[I_COUNTER0];
        v->i[I_MOTION] = STOPPED;
    }
    v->b[B_COUNTER_EVEN] = (v->i[I_COUNTER] % 2) == 0;
    v->i[I_TEXT_LENGTH] = (int)strlen(v->s[S_TEXT]);
    echo(v->s[S_ECHO], v->s[S_PREFIX], v->s[S_TEXT]);
}

fmi2Status model_do_step(Instance *inst, Values *v, double h)
{
    int dir = v->i[I_DIRECTION];
    double sgn, dx;
    if (dir != FORWARD && dir != STOPPED && dir != BACKWARD) {
        frame_log(inst, fmi2Error, "logStatusError", "fmi2DoStep at t=%.9g s: direction = %d is "
                  "not an item of Direction (1 forward, 2 stopped, 3 backward)", v->time, dir);
        return fmi2Error;
    }
    sgn = dir == FORWARD ? 1.0 : dir == BACKWARD ? -1.0 : 0.0;
    dx = v->r[R_GAIN] * sgn * v->r[R_U] * h;
    v->r[R_X] += dx;
    v->i[I_MOTION] = dx > 0.0 ? FORWARD : dx < 0.0 ? BACKWARD : STOPPED;
    if (v->b[B_ENABLE])
        v->i[I_COUNTER] += v->b[B_COUNT_DOWN] ? -v->i[I_INCREMENT] : v->i[I_INCREMENT];
    return fmi2OK;
}
