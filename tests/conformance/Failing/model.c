/* Failing: a clock (y = the time a step reached, steps = how many steps completed) that fails
 * on purpose in the step that reaches `fail_time`, the way `mode` says:
 *   1  carries the step out, then asks to end the simulation there: fmi2Discard with
 *      fmi2Terminated true and fmi2LastSuccessfulTime at the step's end (FMI 2.0 §4.2.3);
 *   2  refuses the step: fmi2Discard, fmi2Terminated false, no progress;
 *   3  fmi2Error.
 * Every later fmi2DoStep is refused by the FMI layer (the instance is no longer stepComplete). */
#include <math.h>

#include "../model.h"

enum { R_FAIL_TIME, R_Y, N_REAL };
enum { I_MODE, I_STEPS, N_INTEGER };

static const Settable REAL_SET[N_REAL] = {SET_FIXED, SET_NEVER};
static const Settable INTEGER_SET[N_INTEGER] = {SET_FIXED, SET_NEVER};

enum { REQUEST_TERMINATION = 1, DISCARD = 2, ERROR = 3 };

static void start(Instance *m) {
    m->r[R_FAIL_TIME] = 0.5;
    m->i[I_MODE] = REQUEST_TERMINATION;
}

static fmi2Status initialize(Instance *m) {
    if (m->i[I_MODE] < REQUEST_TERMINATION || m->i[I_MODE] > ERROR) {
        model_log(m, fmi2Error, "logStatusError", "mode = %d: expected 1, 2 or 3", m->i[I_MODE]);
        return fmi2Error;
    }
    m->r[R_Y] = m->time;
    return fmi2OK;
}

static fmi2Status step(Instance *m, double t, double h) {
    /* "Reaches" with the same slack as the FMI layer's step checks: a master's t + h may land
     * an ulp short of fail_time. */
    int reaches = t + h >= m->r[R_FAIL_TIME] - 1e-6 * h;
    if (!reaches) {
        m->r[R_Y] = t + h;
        m->i[I_STEPS] += 1;
        return fmi2OK;
    }
    switch (m->i[I_MODE]) {
    case REQUEST_TERMINATION:
        m->r[R_Y] = t + h;
        m->i[I_STEPS] += 1;
        m->time = t + h;
        m->terminate_requested = 1;
        model_log(m, fmi2Discard, "logEvents", "fail_time reached at t = %.17g: end of simulation",
                  t + h);
        return fmi2Discard;
    case DISCARD:
        model_log(m, fmi2Discard, "logStatusError",
                  "the step from t = %.17g would reach fail_time: discarded", t);
        return fmi2Discard;
    default:
        model_log(m, fmi2Error, "logStatusError",
                  "the step from t = %.17g would reach fail_time: error", t);
        return fmi2Error;
    }
}

const ModelSpec MODEL = {
    .model_identifier = "Failing",
    .guid = "{c0a1e2d3-0002-4d1c-9a11-a11765e50002}",
    .n_real = N_REAL, .n_integer = N_INTEGER,
    .real_set = REAL_SET, .integer_set = INTEGER_SET,
    .can_handle_variable_step = 1,
    .can_get_set_state = 1,
    .start = start,
    .initialize = initialize,
    .step = step,
};
