/* crash2: fails in the fmi2DoStep that reaches crash_time (t + h >= crash_time), in the way
 * chosen by crash_mode: 0 never, 1 segmentation fault (write through a null pointer), 2 abort(),
 * 3 infinite loop (never returns) — each after a logged warning, its last words —, 4 fmi2Error
 * with a log message. Before that step:
 *
 *   y(t) = t        the communication point reached
 */
#include <stdlib.h>
#include <string.h>

#include "../fmi2_frame.h"

enum { R_Y, R_CRASH_TIME, N_R };
enum { I_CRASH_MODE, N_I };
enum { CRASH_NONE, CRASH_SEGFAULT, CRASH_ABORT, CRASH_HANG, CRASH_ERROR };

const ModelInfo model_info = {
    "{d6f8b0c2-3c5e-4a7b-8c1d-2e3f4a5b6c05}", N_R, N_I, 0, 0,
    1,    /* canGetAndSetFMUstate */
    0,    /* canBeInstantiatedOnlyOncePerProcess */
    0.0,  /* variable communication step */
    NULL, /* no directional derivatives */
};

void model_start_values(Values *v)
{
    memset(v, 0, sizeof *v);
    v->r[R_CRASH_TIME] = 0.5;
    v->i[I_CRASH_MODE] = CRASH_NONE;
}

void model_outputs(Values *v) { v->r[R_Y] = v->time; }

fmi2Status model_do_step(Instance *inst, Values *v, double h)
{
    volatile int *volatile nowhere = NULL;  /* both volatile: the store is neither elided nor
                                               turned into a trap by the compiler */
    volatile unsigned long spin = 0;
    if (v->i[I_CRASH_MODE] == CRASH_NONE || v->time + h < v->r[R_CRASH_TIME] * (1.0 - 1e-12))
        return fmi2OK;
    if (v->i[I_CRASH_MODE] != CRASH_ERROR)   /* last words, as a failing FMU often has */
        frame_log(inst, fmi2Warning, "logStatusWarning", "crash2: failing now in the step from "
                  "t=%.9g s (crash_mode=%d)", v->time, v->i[I_CRASH_MODE]);
    switch (v->i[I_CRASH_MODE]) {
    case CRASH_SEGFAULT:
        *nowhere = 1;
        break;
    case CRASH_ABORT:
        abort();
    case CRASH_HANG:
        for (;;) spin += 1;
    case CRASH_ERROR:
        frame_log(inst, fmi2Error, "logStatusError", "fmi2DoStep: crash2 fails at t=%.9g s as "
                  "asked (crash_mode = 4)", v->time + h);
        return fmi2Error;
    default:
        frame_log(inst, fmi2Error, "logStatusError", "fmi2DoStep: crash_mode = %d is not 0..4",
                  v->i[I_CRASH_MODE]);
        return fmi2Error;
    }
    return fmi2Error;
}
