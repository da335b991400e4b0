/* jacobian2: one half of the split two-mass oscillator, with its exact step Jacobian.
 *
 * A mass m on a spring k and damper c to ground, driven by a force input F_ext and tied by a
 * coupling spring kc and damper cc to a point moved by the inputs x_in, v_in:
 *
 *   m x'' = -k x - c x' + F_ext + kc (x_in - x) + cc (v_in - x'),
 *   F_c   = kc (x - x_in) + cc (x' - v_in)      (the coupling force on the body at x_in;
 *                                                direct feedthrough of x_in, v_in)
 *
 * With kc = cc = 0 it is the mass half of the split oscillator (input F_ext <- F_c of the
 * other half), with F_ext = 0 the coupling half (inputs x_in, v_in <- x, v of the first).
 * The inputs are held over a communication step of n_sub trapezoidal (Crank-Nicolson) steps of
 * s = (x, v), s' = A s + B u, u = (F_ext, x_in, v_in):
 *
 *   s_(n+1) = P s_n + Q u,   P = (I - hA/2)^-1 (I + hA/2),   Q = (I - hA/2)^-1 h B,
 *
 * and the sensitivity S = ds/du follows the same recurrence from S = 0 at the start of the
 * step: S_(n+1) = P S_n + Q. fmi2GetDirectionalDerivative returns the step Jacobian of the
 * pcosim interface-Jacobian contract: d(x, v, F_c)(t+H)/d(F_ext, x_in, v_in) over the last
 * step with the state at t fixed (dF_c/du = kc S_x + cc S_v - (0, kc, cc)); before the first
 * step the instantaneous one (only F_c depends directly on x_in, v_in). S is part of the FMU
 * state, so after fmi2SetFMUstate the Jacobian of the restored state's last step is returned.
 */
#include <string.h>

#include "../fmi2_frame.h"

enum { R_F_EXT, R_X_IN, R_V_IN, R_X, R_V, R_F_C, R_M, R_K, R_C, R_KC, R_CC, R_X0, R_V0, N_R,
       R_S = N_R /* 6 hidden values: S (2 x 3, row-major), part of the state */ };
enum { I_N_SUB, N_I };

static int is_input(fmi2ValueReference vr) { return vr <= R_V_IN; }
static int is_output(fmi2ValueReference vr) { return vr >= R_X && vr <= R_F_C; }

static fmi2Status derivative(Instance *inst, const Values *v, const fmi2ValueReference unknown[],
                             size_t n_unknown, const fmi2ValueReference known[], size_t n_known,
                             const fmi2Real dv[], fmi2Real dz[])
{
    const double *S = &v->r[R_S];
    const double kc = v->r[R_KC], cc = v->r[R_CC];
    for (size_t j = 0; j < n_known; ++j) {
        if (!is_input(known[j])) {
            frame_log(inst, fmi2Error, "logStatusError", "fmi2GetDirectionalDerivative: value "
                      "reference %u is not a continuous input (known: F_ext, x_in, v_in)",
                      (unsigned)known[j]);
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < n_unknown; ++i) {
        if (!is_output(unknown[i])) {
            frame_log(inst, fmi2Error, "logStatusError", "fmi2GetDirectionalDerivative: value "
                      "reference %u is not an output (unknown: x, v, F_c)", (unsigned)unknown[i]);
            return fmi2Error;
        }
        dz[i] = 0.0;
        for (size_t j = 0; j < n_known; ++j) {
            const int q = (int)known[j];              /* column of S: F_ext, x_in, v_in */
            const double sx = v->steps ? S[q] : 0.0;  /* before the first step: state fixed */
            const double sv = v->steps ? S[3 + q] : 0.0;
            double d = 0.0;
            if (unknown[i] == R_X) d = sx;
            else if (unknown[i] == R_V) d = sv;
            else d = kc * sx + cc * sv - (q == R_X_IN ? kc : q == R_V_IN ? cc : 0.0);
            dz[i] += d * dv[j];
        }
    }
    return fmi2OK;
}

const ModelInfo model_info = {
    "{b2d4e6f8-1a3c-4e5f-8a9b-0c1d2e3f4a06}", N_R, N_I, 0, 0,
    1,    /* canGetAndSetFMUstate */
    0,    /* canBeInstantiatedOnlyOncePerProcess */
    0.0,  /* variable communication step */
    derivative,
};

void model_start_values(Values *v)
{
    memset(v, 0, sizeof *v);
    v->r[R_M] = 1.0;
    v->r[R_K] = 100.0;
    v->i[I_N_SUB] = 4;
}

void model_outputs(Values *v)
{
    if (v->steps == 0) {
        v->r[R_X] = v->r[R_X0];
        v->r[R_V] = v->r[R_V0];
    }
    v->r[R_F_C] = v->r[R_KC] * (v->r[R_X] - v->r[R_X_IN]) + v->r[R_CC] * (v->r[R_V] - v->r[R_V_IN]);
}

fmi2Status model_do_step(Instance *inst, Values *v, double H)
{
    const double m = v->r[R_M], k = v->r[R_K] + v->r[R_KC], c = v->r[R_C] + v->r[R_CC];
    const int n = v->i[I_N_SUB];
    const double u[3] = {v->r[R_F_EXT], v->r[R_X_IN], v->r[R_V_IN]};
    const double b[3] = {1.0 / m, v->r[R_KC] / m, v->r[R_CC] / m};   /* B = [0; b] */
    double h, a21, a22, det, P[2][2], Q[2][3], *S = &v->r[R_S];
    if (!(m > 0.0) || n < 1) {
        frame_log(inst, fmi2Error, "logStatusError", "fmi2DoStep: m = %g kg must be positive "
                  "and n_sub = %d at least 1", m, n);
        return fmi2Error;
    }
    h = H / n;
    a21 = -k / m;
    a22 = -c / m;
    /* I - hA/2 = [[1, -h/2], [-h a21/2, 1 - h a22/2]]; its inverse times (I + hA/2) and h B */
    det = (1.0 - 0.5 * h * a22) - 0.25 * h * h * a21;
    {
        const double inv[2][2] = {{(1.0 - 0.5 * h * a22) / det, 0.5 * h / det},
                                  {0.5 * h * a21 / det, 1.0 / det}};
        const double plus[2][2] = {{1.0, 0.5 * h}, {0.5 * h * a21, 1.0 + 0.5 * h * a22}};
        for (int r = 0; r < 2; ++r) {
            for (int q = 0; q < 2; ++q) P[r][q] = inv[r][0] * plus[0][q] + inv[r][1] * plus[1][q];
            for (int q = 0; q < 3; ++q) Q[r][q] = inv[r][1] * h * b[q];
        }
    }
    memset(S, 0, 6 * sizeof *S);
    for (int s = 0; s < n; ++s) {
        const double x = v->r[R_X], vel = v->r[R_V];
        double Sn[6];
        v->r[R_X] = P[0][0] * x + P[0][1] * vel + Q[0][0] * u[0] + Q[0][1] * u[1] + Q[0][2] * u[2];
        v->r[R_V] = P[1][0] * x + P[1][1] * vel + Q[1][0] * u[0] + Q[1][1] * u[1] + Q[1][2] * u[2];
        for (int q = 0; q < 3; ++q) {
            Sn[q] = P[0][0] * S[q] + P[0][1] * S[3 + q] + Q[0][q];
            Sn[3 + q] = P[1][0] * S[q] + P[1][1] * S[3 + q] + Q[1][q];
        }
        memcpy(S, Sn, sizeof Sn);
    }
    return fmi2OK;
}
