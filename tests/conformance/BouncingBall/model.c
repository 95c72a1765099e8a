/* BouncingBall: a ball dropped from h0 under gravity g, bouncing off the floor with the
 * coefficient of restitution e. The flight between impacts is integrated exactly (a parabola),
 * and every impact inside a step is an internal event: the step goes to the impact, reverses
 * and scales the velocity, and continues. Once a rebound is slower than v_min the ball rests.
 * Units (m, m/s, m/s2 with display units cm and km/h) are declared in the modelDescription. */
#include <math.h>

#include "../model.h"

enum { R_H, R_V, R_G, R_E, R_V_MIN, N_REAL };
enum { I_BOUNCES, N_INTEGER };
enum { B_RESTING, N_BOOLEAN };

static const Settable REAL_SET[N_REAL] = {SET_FIXED, SET_FIXED, SET_FIXED, SET_TUNABLE,
                                          SET_FIXED};
static const Settable INTEGER_SET[N_INTEGER] = {SET_NEVER};
static const Settable BOOLEAN_SET[N_BOOLEAN] = {SET_NEVER};

static void start(Instance *m) {
    m->r[R_H] = 1.0;
    m->r[R_V] = 0.0;
    m->r[R_G] = 9.81;
    m->r[R_E] = 0.7;
    m->r[R_V_MIN] = 0.1;
}

static fmi2Status initialize(Instance *m) {
    const double *r = m->r;
    /* v_min > 0: with 0 the bounces shorten without end (Zeno) and a step never finishes. */
    if (!(r[R_G] > 0.0) || !(r[R_E] >= 0.0 && r[R_E] <= 1.0) || !(r[R_H] >= 0.0) ||
        !(r[R_V_MIN] > 0.0)) {
        model_log(m, fmi2Error, "logStatusError",
                  "need g > 0, 0 <= e <= 1, h >= 0 and v_min > 0 (g = %g, e = %g, h = %g, "
                  "v_min = %g)", r[R_G], r[R_E], r[R_H], r[R_V_MIN]);
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status step(Instance *m, double t, double h) {
    double *r = m->r;
    double left = h, at = t;
    while (left > 0.0 && !m->b[B_RESTING]) {
        /* Time until the floor: h + v·τ − g·τ²/2 = 0, the positive root. */
        double tau = (r[R_V] + sqrt(r[R_V] * r[R_V] + 2.0 * r[R_G] * r[R_H])) / r[R_G];
        if (tau > left) {
            r[R_H] += r[R_V] * left - 0.5 * r[R_G] * left * left;
            r[R_V] -= r[R_G] * left;
            break;
        }
        double impact_speed = r[R_V] - r[R_G] * tau; /* negative: falling */
        at += tau;
        left -= tau;
        r[R_H] = 0.0;
        r[R_V] = -r[R_E] * impact_speed;
        m->i[I_BOUNCES] += 1;
        model_log(m, fmi2OK, "logEvents", "bounce %d at t = %.17g", m->i[I_BOUNCES], at);
        if (r[R_V] < r[R_V_MIN]) {
            r[R_V] = 0.0;
            m->b[B_RESTING] = 1;
        }
    }
    return fmi2OK;
}

const ModelSpec MODEL = {
    .model_identifier = "BouncingBall",
    .guid = "{c0a1e2d3-0004-4d1c-9a11-a11765e50004}",
    .n_real = N_REAL, .n_integer = N_INTEGER, .n_boolean = N_BOOLEAN,
    .real_set = REAL_SET, .integer_set = INTEGER_SET, .boolean_set = BOOLEAN_SET,
    .can_handle_variable_step = 1,
    .can_get_set_state = 1,
    .start = start,
    .initialize = initialize,
    .step = step,
};
