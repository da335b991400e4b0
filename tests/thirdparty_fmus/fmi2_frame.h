/* A small FMI 2.0 co-simulation frame for the third-party test FMUs.
 *
 * The frame (fmi2_frame.c) implements every fmi2 function once: the state machine, typed
 * get/set by value reference, FMU state copy/serialisation and logging. Each test FMU
 * (<id>/model.c) only declares its variables' start values, its capability flags and its step.
 *
 * All values of an instance live in one plain struct without pointers (strings are fixed-size
 * buffers), so an FMU state is a copy of that struct and its serialised form is its bytes.
 */
#ifndef FMI2_FRAME_H
#define FMI2_FRAME_H

#include "fmi2Functions.h"

#define FRAME_MAX_VARS 32
#define FRAME_STRING_LEN 256   /* longer strings are refused with fmi2Error */

typedef struct {
    double time;                                  /* current communication point [s] */
    double r[FRAME_MAX_VARS];                     /* Real values, index = value reference */
    int i[FRAME_MAX_VARS];                        /* Integer and Enumeration values */
    int b[FRAME_MAX_VARS];                        /* Boolean values (0/1) */
    char s[FRAME_MAX_VARS][FRAME_STRING_LEN];     /* String values */
    long long steps;                              /* accepted doStep calls */
} Values;

typedef struct Instance Instance;

typedef struct {
    const char *guid;
    int n_real, n_integer, n_boolean, n_string;   /* value references 0 .. n-1 of each type */
    int can_get_set_state;                        /* canGetAndSetFMUstate */
    int once_per_process;                         /* canBeInstantiatedOnlyOncePerProcess */
    double fixed_step;                            /* > 0: canHandleVariableCommunicationStepSize
                                                     is false and every step must be this long */
    /* providesDirectionalDerivative: dz_i = sum_j d(unknown_i)/d(known_j) dv_j (NULL: not
       provided, fmi2GetDirectionalDerivative answers fmi2Error) */
    fmi2Status (*directional_derivative)(Instance *inst, const Values *v,
                                         const fmi2ValueReference unknown[], size_t n_unknown,
                                         const fmi2ValueReference known[], size_t n_known,
                                         const fmi2Real dv[], fmi2Real dz[]);
} ModelInfo;

/* what each model defines */
extern const ModelInfo model_info;
void model_start_values(Values *v);               /* start values of every variable */
void model_outputs(Values *v);                    /* feedthrough outputs from current inputs */
fmi2Status model_do_step(Instance *inst, Values *v, double h);  /* advance v from v->time by h */

/* what the frame offers a model */
void frame_log(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...);

#endif
