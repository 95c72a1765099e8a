/* OddNames: names as modelling tools export them — `der(x)` (OpenModelica), array elements and
 * dotted paths (`u.in[1]`, `y.out[2]`), a name with a space — on a first-order lag
 * x' = (k·u − x)/T, integrated exactly for the input held over each step. `der(x)` is a local
 * (the derivative at the end of the step), so only a pattern that takes every variable logs it. */
#include <math.h>

#include "../model.h"

enum { R_U, R_X, R_DER_X, R_Y, R_K, R_T, N_REAL };
enum { I_STEPS, N_INTEGER };

static const Settable REAL_SET[N_REAL] = {SET_INPUT, SET_FIXED, SET_NEVER, SET_NEVER,
                                          SET_TUNABLE, SET_FIXED};
static const Settable INTEGER_SET[N_INTEGER] = {SET_NEVER};

static void start(Instance *m) {
    m->r[R_U] = 1.0;
    m->r[R_X] = 0.0;
    m->r[R_K] = 2.0;
    m->r[R_T] = 0.5;
}

static void outputs(Instance *m) {
    double *r = m->r;
    r[R_DER_X] = (r[R_K] * r[R_U] - r[R_X]) / r[R_T];
    r[R_Y] = 3.0 * r[R_X];
}

static fmi2Status initialize(Instance *m) {
    if (!(m->r[R_T] > 0.0)) {
        model_log(m, fmi2Error, "logStatusError", "time constant T = %g must be > 0", m->r[R_T]);
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status step(Instance *m, double t, double h) {
    (void)t;
    double *r = m->r;
    double target = r[R_K] * r[R_U];
    r[R_X] = target + (r[R_X] - target) * exp(-h / r[R_T]);
    m->i[I_STEPS] += 1;
    return fmi2OK;
}

const ModelSpec MODEL = {
    .model_identifier = "OddNames",
    .guid = "{c0a1e2d3-0008-4d1c-9a11-a11765e50008}",
    .n_real = N_REAL, .n_integer = N_INTEGER,
    .real_set = REAL_SET, .integer_set = INTEGER_SET,
    .can_handle_variable_step = 1,
    .can_get_set_state = 1,
    .start = start,
    .initialize = initialize,
    .outputs = outputs,
    .step = step,
};
