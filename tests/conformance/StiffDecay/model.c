/* StiffDecay: a stiff linear ODE, x1' = −k_fast·(x1 − x2), x2' = −k_slow·x2, with eigenvalues
 * −k_fast and −k_slow (1000 and 1 by default, so a step of 4 ms is 4 time constants of the
 * fast mode: explicit Euler would diverge). Integrated with `substeps` backward-Euler steps per
 * communication step, solved in closed form (the matrix is triangular), stable for any h. The
 * output `tolerance` shows the one fmi2SetupExperiment passed (0 when none was defined). */
#include <math.h>

#include "../model.h"

enum { R_X1, R_X2, R_K_FAST, R_K_SLOW, R_TOLERANCE, N_REAL };
enum { I_SUBSTEPS, N_INTEGER };

static const Settable REAL_SET[N_REAL] = {SET_FIXED, SET_FIXED, SET_FIXED, SET_FIXED, SET_NEVER};
static const Settable INTEGER_SET[N_INTEGER] = {SET_FIXED};

static void start(Instance *m) {
    m->r[R_X1] = 0.0;
    m->r[R_X2] = 1.0;
    m->r[R_K_FAST] = 1000.0;
    m->r[R_K_SLOW] = 1.0;
    m->i[I_SUBSTEPS] = 2;
}

static fmi2Status initialize(Instance *m) {
    if (!(m->r[R_K_FAST] > 0.0) || !(m->r[R_K_SLOW] > 0.0) || m->i[I_SUBSTEPS] < 1) {
        model_log(m, fmi2Error, "logStatusError",
                  "need k_fast > 0, k_slow > 0 and substeps >= 1 (%g, %g, %d)", m->r[R_K_FAST],
                  m->r[R_K_SLOW], m->i[I_SUBSTEPS]);
        return fmi2Error;
    }
    m->r[R_TOLERANCE] = m->tolerance;
    return fmi2OK;
}

static fmi2Status step(Instance *m, double t, double h) {
    (void)t;
    double *r = m->r;
    double dt = h / m->i[I_SUBSTEPS];
    for (int k = 0; k < m->i[I_SUBSTEPS]; k++) {
        /* (I − dt·A)·x⁺ = x with A = [[−kf, kf], [0, −ks]]: x2 first, then x1. */
        r[R_X2] = r[R_X2] / (1.0 + dt * r[R_K_SLOW]);
        r[R_X1] = (r[R_X1] + dt * r[R_K_FAST] * r[R_X2]) / (1.0 + dt * r[R_K_FAST]);
    }
    return fmi2OK;
}

const ModelSpec MODEL = {
    .model_identifier = "StiffDecay",
    .guid = "{c0a1e2d3-0005-4d1c-9a11-a11765e50005}",
    .n_real = N_REAL, .n_integer = N_INTEGER,
    .real_set = REAL_SET, .integer_set = INTEGER_SET,
    .can_handle_variable_step = 1,
    .can_get_set_state = 1,
    .start = start,
    .initialize = initialize,
    .step = step,
};
