/* VanDerPol: the Van der Pol oscillator x0'' − mu·(1 − x0²)·x0' + x0 = 0 as x0' = x1,
 * x1' = mu·(1 − x0²)·x1 − x0, integrated with `substeps` classical Runge–Kutta steps per
 * communication step. Its FMU states cannot be saved (canGetAndSetFMUstate="false"): the FMI
 * layer refuses fmi2GetFMUstate with a message. */
#include "../model.h"

enum { R_X0, R_X1, R_MU, N_REAL };
enum { I_SUBSTEPS, N_INTEGER };

static const Settable REAL_SET[N_REAL] = {SET_FIXED, SET_FIXED, SET_FIXED};
static const Settable INTEGER_SET[N_INTEGER] = {SET_FIXED};

static void start(Instance *m) {
    m->r[R_X0] = 2.0;
    m->r[R_X1] = 0.0;
    m->r[R_MU] = 1.0;
    m->i[I_SUBSTEPS] = 4;
}

static fmi2Status initialize(Instance *m) {
    if (m->i[I_SUBSTEPS] < 1) {
        model_log(m, fmi2Error, "logStatusError", "substeps = %d: must be >= 1",
                  m->i[I_SUBSTEPS]);
        return fmi2Error;
    }
    return fmi2OK;
}

static void rhs(double mu, const double x[2], double dx[2]) {
    dx[0] = x[1];
    dx[1] = mu * (1.0 - x[0] * x[0]) * x[1] - x[0];
}

static fmi2Status step(Instance *m, double t, double h) {
    (void)t;
    double mu = m->r[R_MU], x[2] = {m->r[R_X0], m->r[R_X1]};
    double dt = h / m->i[I_SUBSTEPS];
    for (int n = 0; n < m->i[I_SUBSTEPS]; n++) {
        double k1[2], k2[2], k3[2], k4[2], y[2];
        rhs(mu, x, k1);
        for (int j = 0; j < 2; j++) y[j] = x[j] + 0.5 * dt * k1[j];
        rhs(mu, y, k2);
        for (int j = 0; j < 2; j++) y[j] = x[j] + 0.5 * dt * k2[j];
        rhs(mu, y, k3);
        for (int j = 0; j < 2; j++) y[j] = x[j] + dt * k3[j];
        rhs(mu, y, k4);
        for (int j = 0; j < 2; j++) x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
    m->r[R_X0] = x[0];
    m->r[R_X1] = x[1];
    return fmi2OK;
}

const ModelSpec MODEL = {
    .model_identifier = "VanDerPol",
    .guid = "{c0a1e2d3-0006-4d1c-9a11-a11765e50006}",
    .n_real = N_REAL, .n_integer = N_INTEGER,
    .real_set = REAL_SET, .integer_set = INTEGER_SET,
    .can_handle_variable_step = 1,
    .can_get_set_state = 0,
    .start = start,
    .initialize = initialize,
    .step = step,
};
