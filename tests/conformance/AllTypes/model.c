/* AllTypes: one input and one output of every FMI 2.0 base type — Real (continuous and
 * discrete), Integer, Boolean, String, Enumeration — each output equal to its input at once
 * (direct feedthrough, declared in ModelStructure). No DefaultExperiment: the importer must
 * choose the times. States can be saved and restored (not serialized). */
#include "../model.h"

enum { R_CONT_IN, R_DISC_IN, R_CONT_OUT, R_DISC_OUT, N_REAL };
enum { I_INT_IN, I_INT_OUT, I_ENUM_IN, I_ENUM_OUT, N_INTEGER };
enum { B_BOOL_IN, B_BOOL_OUT, N_BOOLEAN };
enum { S_STRING_IN, S_STRING_OUT, N_STRING };

static const Settable REAL_SET[N_REAL] = {SET_INPUT, SET_INPUT, SET_NEVER, SET_NEVER};
static const Settable INTEGER_SET[N_INTEGER] = {SET_INPUT, SET_NEVER, SET_INPUT, SET_NEVER};
static const Settable BOOLEAN_SET[N_BOOLEAN] = {SET_INPUT, SET_NEVER};
static const Settable STRING_SET[N_STRING] = {SET_INPUT, SET_NEVER};

static void start(Instance *m) {
    m->r[R_CONT_IN] = 0.0;
    m->r[R_DISC_IN] = 0.0;
    m->i[I_INT_IN] = 0;
    m->i[I_ENUM_IN] = 1; /* "low" */
    m->b[B_BOOL_IN] = 0;
    m->s[S_STRING_IN] = model_strdup(m, "initial text");
}

static void outputs(Instance *m) {
    m->r[R_CONT_OUT] = m->r[R_CONT_IN];
    m->r[R_DISC_OUT] = m->r[R_DISC_IN];
    m->i[I_INT_OUT] = m->i[I_INT_IN];
    m->i[I_ENUM_OUT] = m->i[I_ENUM_IN];
    m->b[B_BOOL_OUT] = m->b[B_BOOL_IN];
    const char *text = m->s[S_STRING_IN] ? m->s[S_STRING_IN] : "";
    char *copy = model_strdup(m, text);
    if (copy) {
        model_free(m, m->s[S_STRING_OUT]);
        m->s[S_STRING_OUT] = copy;
    }
}

static fmi2Status initialize(Instance *m) {
    if (m->i[I_ENUM_IN] < 1 || m->i[I_ENUM_IN] > 3) {
        model_log(m, fmi2Error, "logStatusError", "enum_in = %d is not a Level (1, 2 or 3)",
                  m->i[I_ENUM_IN]);
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status step(Instance *m, double t, double h) {
    (void)m;
    (void)t;
    (void)h;
    return fmi2OK; /* nothing to integrate: the outputs follow the inputs */
}

const ModelSpec MODEL = {
    .model_identifier = "AllTypes",
    .guid = "{c0a1e2d3-0001-4d1c-9a11-a11765e50001}",
    .n_real = N_REAL, .n_integer = N_INTEGER, .n_boolean = N_BOOLEAN, .n_string = N_STRING,
    .real_set = REAL_SET, .integer_set = INTEGER_SET, .boolean_set = BOOLEAN_SET,
    .string_set = STRING_SET,
    .can_handle_variable_step = 1,
    .can_get_set_state = 1,
    .start = start,
    .initialize = initialize,
    .outputs = outputs,
    .step = step,
};
