/* The seam between the conformance models and their one FMI 2.0 layer (fmi2_cosim.c).
 *
 * A model is a `model.c` that defines `MODEL`, a ModelSpec: how many variables of each base type
 * it has (a value reference is an index into its type's array, as FMI 2.0 allows value
 * references to repeat across types), who may set each of them, its capability flags, and four
 * functions: start values, a check when initialization ends, the outputs computed from the
 * inputs (called after every change, so Get* always sees current values), and the step. All
 * FMI rules — the call sequence, the per-state settability, step sizes, status queries, FMU
 * states, logging — live once in fmi2_cosim.c, so a model is only its equations. The variables
 * and flags must agree with the model's modelDescription.xml; the test suite checks the pair
 * with fmpy's validator and by running it. */
#ifndef CONFORMANCE_MODEL_H
#define CONFORMANCE_MODEL_H

#include "fmi2_types.h"

/* Who may set a variable, and when (FMI 2.0 §4.2.4, the table of the Co-Simulation calls). */
typedef enum {
    SET_NEVER = 0, /* outputs, locals, calculated parameters */
    SET_INPUT,     /* causality input: before, during and after initialization */
    SET_FIXED,     /* fixed parameter: before initialization ends */
    SET_TUNABLE    /* tunable parameter: also between steps */
} Settable;

typedef struct Instance Instance;

typedef struct {
    const char *model_identifier;
    const char *guid;
    int n_real, n_integer, n_boolean, n_string;
    const Settable *real_set, *integer_set, *boolean_set, *string_set;
    int can_handle_variable_step; /* canHandleVariableCommunicationStepSize */
    int can_get_set_state;        /* canGetAndSetFMUstate */
    /* Start values into the instance's arrays (at fmi2Instantiate and fmi2Reset). */
    void (*start)(Instance *inst);
    /* At fmi2Instantiate, after `start`: read resources into `inst->model_data`; may be NULL.
     * Return fmi2OK, or log with model_log and return fmi2Error (no instance is made). */
    fmi2Status (*load)(Instance *inst);
    /* When initialization ends: check the parameters. Return fmi2OK, or log with
     * model_log and return fmi2Error. */
    fmi2Status (*initialize)(Instance *inst);
    /* Outputs that depend on inputs without a step (direct feedthrough); may be NULL. */
    void (*outputs)(Instance *inst);
    /* One communication step from t to t + h. Return fmi2OK (the layer then sets `inst->time`
     * to t + h); fmi2Discard, with `inst->time` left at the last time the model reached and
     * `inst->terminate_requested` set when it asks to end the simulation; or fmi2Error, after
     * model_log. */
    fmi2Status (*step)(Instance *inst, double t, double h);
    /* Frees `inst->model_data` with `inst->dealloc`; may be NULL when the model keeps none. */
    void (*free_data)(Instance *inst);
} ModelSpec;

struct Instance {
    const ModelSpec *spec;
    char *name;
    char *resource_dir; /* a local path, decoded from fmuResourceLocation; NULL when none */
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory alloc;
    fmi2CallbackFreeMemory dealloc;
    fmi2ComponentEnvironment env;
    int logging_on;
    int log_events; /* the "logEvents" category */
    int phase;      /* the state of FMI 2.0 §4.2.4, an enum of fmi2_cosim.c */
    double time;    /* the end of the last completed step (the start time before the first) */
    double tolerance; /* fmi2SetupExperiment's, 0 when the importer defined none */
    double first_step;
    int stepped;
    int terminate_requested;
    double *r;
    int *i;
    int *b;
    char **s;
    void *model_data; /* read-only after initialization; shared by saved FMU states */
};

extern const ModelSpec MODEL;

/* Logs through the importer's callback (category "logStatusError" for errors, "logEvents" for
 * model events, which only go out when logging and that category are on). */
void model_log(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* A copy of `text` in the importer's memory, NULL when out of memory (strings the model keeps),
 * and the release of such memory (anything from model_strdup or model_alloc; NULL is fine). */
char *model_strdup(Instance *inst, const char *text);
void *model_alloc(Instance *inst, size_t n, size_t size);
void model_free(Instance *inst, void *p);

#endif
