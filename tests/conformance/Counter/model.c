/* Counter: an Integer that steps up by one at the fixed times k·period (k = 1, 2, …), events
 * inside fmi2DoStep wherever they fall in a step; `since` is the time since the last tick. The
 * FMU cannot change its communication step (canHandleVariableCommunicationStepSize="false"):
 * the FMI layer refuses a step size other than the first. */
#include <math.h>

#include "../model.h"

enum { R_PERIOD, R_SINCE, N_REAL };
enum { I_COUNT, N_INTEGER };

static const Settable REAL_SET[N_REAL] = {SET_FIXED, SET_NEVER};
static const Settable INTEGER_SET[N_INTEGER] = {SET_NEVER};

static void start(Instance *m) { m->r[R_PERIOD] = 0.25; }

static fmi2Status initialize(Instance *m) {
    if (!(m->r[R_PERIOD] > 0.0) || !isfinite(m->r[R_PERIOD])) {
        model_log(m, fmi2Error, "logStatusError", "period = %.17g: must be finite and > 0",
                  m->r[R_PERIOD]);
        return fmi2Error;
    }
    m->r[R_SINCE] = m->time;
    return fmi2OK;
}

static fmi2Status step(Instance *m, double t, double h) {
    double period = m->r[R_PERIOD];
    /* Every tick k·period ≤ t + h not yet counted, with a relative slack so that a tick that
     * coincides with a communication point counts at that point, not one step late. */
    double end = t + h;
    /* In doubles (an int product could overflow), and at most a million ticks per step. */
    for (int ticks = 0; ((double)m->i[I_COUNT] + 1.0) * period <= end + 1e-9 * period; ticks++) {
        if (ticks == 1000000 || m->i[I_COUNT] == 2147483647) {
            model_log(m, fmi2Error, "logStatusError",
                      "more than a million ticks in one step, or the count is full (period %g)",
                      period);
            return fmi2Error;
        }
        m->i[I_COUNT] += 1;
        model_log(m, fmi2OK, "logEvents", "tick %d at t = %.17g", m->i[I_COUNT],
                  m->i[I_COUNT] * period);
    }
    m->r[R_SINCE] = end - (double)m->i[I_COUNT] * period;
    return fmi2OK;
}

const ModelSpec MODEL = {
    .model_identifier = "Counter",
    .guid = "{c0a1e2d3-0003-4d1c-9a11-a11765e50003}",
    .n_real = N_REAL, .n_integer = N_INTEGER,
    .real_set = REAL_SET, .integer_set = INTEGER_SET,
    .can_handle_variable_step = 0,
    .can_get_set_state = 1,
    .start = start,
    .initialize = initialize,
    .step = step,
};
