/* The one FMI 2.0 Co-Simulation layer of the conformance FMUs: every exported fmi2* function,
 * the call sequence of FMI 2.0 §4.2.4 (a call in the wrong state is refused with fmi2Error and a
 * logged message), who may set a variable in which state, step-size checks, the status queries
 * of §4.2.3 and FMU states. The model it is linked with (`MODEL`, model.h) supplies only its
 * variables and equations.
 *
 * Written from the FMI 2.0.4 standard's text. Error and warning messages always reach the
 * importer's logger; the "logEvents" category only when logging is on (fmi2Instantiate's
 * loggingOn or fmi2SetDebugLogging). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

enum Phase { INSTANTIATED, INIT_MODE, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR_STATE };

static const char *const PHASE_NAMES[] = {"instantiated", "initializationMode", "stepComplete",
                                          "stepFailed",   "terminated",         "error"};

#define IN(p) (1 << (p))
#define ANY_BUT_NONE (IN(INSTANTIATED) | IN(INIT_MODE) | IN(STEP_COMPLETE) | IN(STEP_FAILED) | \
                      IN(TERMINATED) | IN(ERROR_STATE))
#define READABLE (IN(INIT_MODE) | IN(STEP_COMPLETE) | IN(STEP_FAILED) | IN(TERMINATED) | \
                  IN(ERROR_STATE))
#define WRITABLE (IN(INSTANTIATED) | IN(INIT_MODE) | IN(STEP_COMPLETE))

/* ---- memory and logging ------------------------------------------------------------------- */

void *model_alloc(Instance *inst, size_t n, size_t size) {
    if (n == 0) return NULL;
    return inst->alloc ? inst->alloc(n, size) : calloc(n, size);
}

void model_free(Instance *inst, void *p) {
    if (p == NULL) return;
    if (inst->dealloc) inst->dealloc(p);
    else free(p);
}

char *model_strdup(Instance *inst, const char *text) {
    size_t n = strlen(text) + 1;
    char *copy = model_alloc(inst, n, 1);
    if (copy) memcpy(copy, text, n);
    return copy;
}

/* The logger's message is a printf format in the standard; a literal '%' is written "%%". */
static void send_log(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *name,
                     fmi2Status status, const char *category, const char *text) {
    char escaped[2048];
    size_t o = 0;
    for (const char *p = text; *p && o + 2 < sizeof escaped; p++) {
        if (*p == '%') escaped[o++] = '%';
        escaped[o++] = *p;
    }
    escaped[o] = '\0';
    if (logger) logger(env, name, status, category, escaped);
}

void model_log(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...) {
    int is_event = strcmp(category, "logEvents") == 0;
    if (is_event && !(inst->logging_on && inst->log_events)) return;
    char text[1536];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    send_log(inst->logger, inst->env, inst->name, status, category, text);
}

static fmi2Status fail(Instance *inst, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static fmi2Status fail(Instance *inst, const char *fmt, ...) {
    char text[1536];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    send_log(inst->logger, inst->env, inst->name, fmi2Error, "logStatusError", text);
    return fmi2Error;
}

/* Whether `fn` may be called now; if not, says so in the log. */
static int allowed(Instance *inst, const char *fn, int phases) {
    if (phases & IN(inst->phase)) return 1;
    fail(inst, "%s may not be called in the state %s (FMI 2.0 section 4.2.4)", fn,
         PHASE_NAMES[inst->phase]);
    return 0;
}

static void update_outputs(Instance *inst) {
    if (inst->spec->outputs) inst->spec->outputs(inst);
}

/* ---- creation and destruction ------------------------------------------------------------- */

FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
FMI2_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

static int hex_digit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* fmuResourceLocation as a local path: "file:///p", "file://localhost/p" and "file:/p" (all
 * seen from importers), percent-decoded, without a trailing '/'. NULL when it is not a local
 * file URI. */
static char *resource_path(Instance *inst, const char *uri) {
    if (uri == NULL || strncmp(uri, "file:", 5) != 0) return NULL;
    const char *p = uri + 5;
    if (strncmp(p, "//localhost/", 12) == 0) p += 11;
    else if (strncmp(p, "///", 3) == 0) p += 2;
    else if (strncmp(p, "//", 2) == 0) return NULL; /* another host */
    char *path = model_alloc(inst, strlen(p) + 1, 1);
    if (path == NULL) return NULL;
    size_t o = 0;
    for (; *p; p++) {
        int hi, lo;
        if (*p == '%' && (hi = hex_digit(p[1])) >= 0 && (lo = hex_digit(p[2])) >= 0) {
            path[o++] = (char)(hi * 16 + lo);
            p += 2;
        } else {
            path[o++] = *p;
        }
    }
#if defined(_WIN32)
    /* "/C:/dir" names "C:/dir" on Windows. */
    if (o > 2 && path[0] == '/' && path[2] == ':') {
        memmove(path, path + 1, o--);
    }
#endif
    while (o > 1 && path[o - 1] == '/') o--;
    path[o] = '\0';
    return path;
}

static void free_strings(Instance *inst) {
    for (int k = 0; k < inst->spec->n_string; k++) {
        model_free(inst, inst->s[k]);
        inst->s[k] = NULL;
    }
}

static void to_start(Instance *inst) {
    const ModelSpec *m = inst->spec;
    free_strings(inst);
    if (m->n_real) memset(inst->r, 0, sizeof(double) * (size_t)m->n_real);
    if (m->n_integer) memset(inst->i, 0, sizeof(int) * (size_t)m->n_integer);
    if (m->n_boolean) memset(inst->b, 0, sizeof(int) * (size_t)m->n_boolean);
    inst->phase = INSTANTIATED;
    inst->time = 0.0;
    inst->tolerance = 0.0;
    inst->first_step = 0.0;
    inst->stepped = 0;
    inst->terminate_requested = 0;
    m->start(inst);
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c);

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                          fmi2String resourceLocation,
                                          const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)visible;
    fmi2CallbackLogger logger = functions ? functions->logger : NULL;
    fmi2ComponentEnvironment env = functions ? functions->componentEnvironment : NULL;
    const char *shown = name ? name : "?";
    if (name == NULL || name[0] == '\0') {
        send_log(logger, env, shown, fmi2Error, "logStatusError",
                 "fmi2Instantiate: the instance name must not be empty");
        return NULL;
    }
    if (type != fmi2CoSimulation) {
        send_log(logger, env, shown, fmi2Error, "logStatusError",
                 "fmi2Instantiate: this FMU implements Co-Simulation only");
        return NULL;
    }
    if (guid == NULL || strcmp(guid, MODEL.guid) != 0) {
        char text[512];
        snprintf(text, sizeof text, "fmi2Instantiate: the GUID %s is not this FMU's (%s)",
                 guid ? guid : "(NULL)", MODEL.guid);
        send_log(logger, env, shown, fmi2Error, "logStatusError", text);
        return NULL;
    }
    fmi2CallbackAllocateMemory alloc = functions ? functions->allocateMemory : NULL;
    Instance *inst = alloc ? alloc(1, sizeof(Instance)) : calloc(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    inst->spec = &MODEL;
    inst->alloc = alloc;
    inst->dealloc = functions ? functions->freeMemory : NULL;
    inst->logger = logger;
    inst->env = env;
    inst->logging_on = loggingOn != fmi2False;
    inst->log_events = inst->logging_on;
    inst->name = model_strdup(inst, name);
    inst->resource_dir = resource_path(inst, resourceLocation);
    inst->r = model_alloc(inst, (size_t)MODEL.n_real, sizeof(double));
    inst->i = model_alloc(inst, (size_t)MODEL.n_integer, sizeof(int));
    inst->b = model_alloc(inst, (size_t)MODEL.n_boolean, sizeof(int));
    inst->s = model_alloc(inst, (size_t)MODEL.n_string, sizeof(char *));
    if (inst->name == NULL || (MODEL.n_real && !inst->r) || (MODEL.n_integer && !inst->i) ||
        (MODEL.n_boolean && !inst->b) || (MODEL.n_string && !inst->s)) {
        send_log(logger, env, shown, fmi2Error, "logStatusError", "fmi2Instantiate: out of memory");
        fmi2FreeInstance(inst);
        return NULL;
    }
    to_start(inst);
    if (MODEL.load && MODEL.load(inst) != fmi2OK) {
        fmi2FreeInstance(inst);
        return NULL;
    }
    update_outputs(inst);
    return inst;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = c;
    if (inst == NULL) return;
    if (inst->s) free_strings(inst);
    if (inst->spec->free_data && inst->model_data) inst->spec->free_data(inst);
    model_free(inst, inst->r);
    model_free(inst, inst->i);
    model_free(inst, inst->b);
    model_free(inst, inst->s);
    model_free(inst, inst->name);
    model_free(inst, inst->resource_dir);
    fmi2CallbackFreeMemory dealloc = inst->dealloc;
    if (dealloc) dealloc(inst);
    else free(inst);
}

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n,
                                           const fmi2String categories[]) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (n > 0 && categories == NULL) return fail(inst, "fmi2SetDebugLogging: categories is NULL");
    for (size_t k = 0; k < n; k++) {
        const char *cat = categories[k];
        if (cat == NULL || (strcmp(cat, "logEvents") != 0 && strcmp(cat, "logStatusError") != 0))
            return fail(inst, "fmi2SetDebugLogging: unknown log category %s",
                        cat ? cat : "(NULL)");
    }
    inst->logging_on = loggingOn != fmi2False;
    if (n == 0) inst->log_events = inst->logging_on;
    for (size_t k = 0; k < n; k++)
        if (strcmp(categories[k], "logEvents") == 0) inst->log_events = inst->logging_on;
    return fmi2OK;
}

/* ---- initialization, termination ---------------------------------------------------------- */

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                           fmi2Real tolerance, fmi2Real startTime,
                                           fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (!allowed(inst, "fmi2SetupExperiment", IN(INSTANTIATED))) return fmi2Error;
    if (toleranceDefined && !(tolerance > 0.0 && isfinite(tolerance)))
        return fail(inst, "fmi2SetupExperiment: tolerance %.17g must be finite and > 0", tolerance);
    inst->tolerance = toleranceDefined ? tolerance : 0.0;
    if (!isfinite(startTime)) return fail(inst, "fmi2SetupExperiment: startTime is not finite");
    if (stopTimeDefined && !(stopTime >= startTime))
        return fail(inst, "fmi2SetupExperiment: stopTime %.17g is before startTime %.17g",
                    stopTime, startTime);
    inst->time = startTime;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (!allowed(inst, "fmi2EnterInitializationMode", IN(INSTANTIATED))) return fmi2Error;
    inst->phase = INIT_MODE;
    update_outputs(inst);
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (!allowed(inst, "fmi2ExitInitializationMode", IN(INIT_MODE))) return fmi2Error;
    if (inst->spec->initialize && inst->spec->initialize(inst) != fmi2OK) {
        inst->phase = ERROR_STATE;
        return fmi2Error;
    }
    inst->phase = STEP_COMPLETE;
    update_outputs(inst);
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (!allowed(inst, "fmi2Terminate", IN(STEP_COMPLETE) | IN(STEP_FAILED))) return fmi2Error;
    inst->phase = TERMINATED;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    to_start(inst);
    update_outputs(inst);
    return fmi2OK;
}

/* ---- getting and setting values ----------------------------------------------------------- */

static int settable_now(const Instance *inst, Settable who) {
    switch (who) {
    case SET_INPUT:
    case SET_TUNABLE:
        return (WRITABLE & IN(inst->phase)) != 0;
    case SET_FIXED:
        return inst->phase == INSTANTIATED || inst->phase == INIT_MODE;
    default:
        return 0;
    }
}

/* The checks every getter and setter shares: the instance, the state, the arrays, each value
 * reference, and for a setter whether each variable may be set now. */
static fmi2Status check_access(Instance *inst, const char *fn, const fmi2ValueReference vr[],
                               size_t n, const void *values, int count, const Settable *set) {
    if (!allowed(inst, fn, set ? WRITABLE : READABLE)) return fmi2Error;
    if (n > 0 && (vr == NULL || values == NULL))
        return fail(inst, "%s: a NULL array for %zu values", fn, n);
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= (fmi2ValueReference)count)
            return fail(inst, "%s: %u is not a value reference of this type", fn, vr[k]);
        if (set && !settable_now(inst, set[vr[k]]))
            return fail(inst, "%s: the variable with value reference %u may not be set in the "
                        "state %s", fn, vr[k], PHASE_NAMES[inst->phase]);
    }
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   fmi2Real value[]) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (check_access(inst, "fmi2GetReal", vr, n, value, inst->spec->n_real, NULL) != fmi2OK)
        return fmi2Error;
    for (size_t k = 0; k < n; k++) value[k] = inst->r[vr[k]];
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      fmi2Integer value[]) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (check_access(inst, "fmi2GetInteger", vr, n, value, inst->spec->n_integer, NULL) != fmi2OK)
        return fmi2Error;
    for (size_t k = 0; k < n; k++) value[k] = inst->i[vr[k]];
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      fmi2Boolean value[]) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (check_access(inst, "fmi2GetBoolean", vr, n, value, inst->spec->n_boolean, NULL) != fmi2OK)
        return fmi2Error;
    for (size_t k = 0; k < n; k++) value[k] = inst->b[vr[k]] ? fmi2True : fmi2False;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                     fmi2String value[]) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (check_access(inst, "fmi2GetString", vr, n, value, inst->spec->n_string, NULL) != fmi2OK)
        return fmi2Error;
    /* The pointers stay valid until the next call of this instance (a computed output is
     * made anew by every set and step), as FMI 2.0 §2.1.7 requires no longer. */
    for (size_t k = 0; k < n; k++) value[k] = inst->s[vr[k]] ? inst->s[vr[k]] : "";
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   const fmi2Real value[]) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (check_access(inst, "fmi2SetReal", vr, n, value, inst->spec->n_real,
                     inst->spec->real_set) != fmi2OK)
        return fmi2Error;
    for (size_t k = 0; k < n; k++)
        if (isnan(value[k]))
            return fail(inst, "fmi2SetReal: NaN for value reference %u", vr[k]);
    for (size_t k = 0; k < n; k++) inst->r[vr[k]] = value[k];
    update_outputs(inst);
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Integer value[]) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (check_access(inst, "fmi2SetInteger", vr, n, value, inst->spec->n_integer,
                     inst->spec->integer_set) != fmi2OK)
        return fmi2Error;
    for (size_t k = 0; k < n; k++) inst->i[vr[k]] = value[k];
    update_outputs(inst);
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Boolean value[]) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (check_access(inst, "fmi2SetBoolean", vr, n, value, inst->spec->n_boolean,
                     inst->spec->boolean_set) != fmi2OK)
        return fmi2Error;
    for (size_t k = 0; k < n; k++) inst->b[vr[k]] = value[k] != fmi2False;
    update_outputs(inst);
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                     const fmi2String value[]) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (check_access(inst, "fmi2SetString", vr, n, value, inst->spec->n_string,
                     inst->spec->string_set) != fmi2OK)
        return fmi2Error;
    for (size_t k = 0; k < n; k++)
        if (value[k] == NULL)
            return fail(inst, "fmi2SetString: NULL for value reference %u", vr[k]);
    for (size_t k = 0; k < n; k++) {
        char *copy = model_strdup(inst, value[k]);
        if (copy == NULL) return fail(inst, "fmi2SetString: out of memory");
        model_free(inst, inst->s[vr[k]]);
        inst->s[vr[k]] = copy;
    }
    update_outputs(inst);
    return fmi2OK;
}

/* ---- FMU states (canGetAndSetFMUstate; never serializable) -------------------------------- */

typedef struct {
    int phase, stepped, terminate_requested;
    double time, first_step;
    double *r;
    int *i;
    int *b;
    char **s;
} Snapshot;

static void free_snapshot(Instance *inst, Snapshot *snap) {
    if (snap == NULL) return;
    for (int k = 0; snap->s && k < inst->spec->n_string; k++) model_free(inst, snap->s[k]);
    model_free(inst, snap->r);
    model_free(inst, snap->i);
    model_free(inst, snap->b);
    model_free(inst, snap->s);
    model_free(inst, snap);
}

FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (!inst->spec->can_get_set_state)
        return fail(inst, "fmi2GetFMUstate: this FMU has canGetAndSetFMUstate=false");
    if (!allowed(inst, "fmi2GetFMUstate", ANY_BUT_NONE)) return fmi2Error;
    if (state == NULL) return fail(inst, "fmi2GetFMUstate: FMUstate is NULL");
    const ModelSpec *m = inst->spec;
    Snapshot *snap = model_alloc(inst, 1, sizeof(Snapshot));
    if (snap == NULL) return fail(inst, "fmi2GetFMUstate: out of memory");
    snap->r = model_alloc(inst, (size_t)m->n_real, sizeof(double));
    snap->i = model_alloc(inst, (size_t)m->n_integer, sizeof(int));
    snap->b = model_alloc(inst, (size_t)m->n_boolean, sizeof(int));
    snap->s = model_alloc(inst, (size_t)m->n_string, sizeof(char *));
    int ok = (!m->n_real || snap->r) && (!m->n_integer || snap->i) &&
             (!m->n_boolean || snap->b) && (!m->n_string || snap->s);
    for (int k = 0; ok && k < m->n_string; k++)
        ok = (snap->s[k] = model_strdup(inst, inst->s[k] ? inst->s[k] : "")) != NULL;
    if (!ok) {
        free_snapshot(inst, snap);
        return fail(inst, "fmi2GetFMUstate: out of memory");
    }
    if (m->n_real) memcpy(snap->r, inst->r, sizeof(double) * (size_t)m->n_real);
    if (m->n_integer) memcpy(snap->i, inst->i, sizeof(int) * (size_t)m->n_integer);
    if (m->n_boolean) memcpy(snap->b, inst->b, sizeof(int) * (size_t)m->n_boolean);
    snap->phase = inst->phase;
    snap->stepped = inst->stepped;
    snap->terminate_requested = inst->terminate_requested;
    snap->time = inst->time;
    snap->first_step = inst->first_step;
    /* A state passed in is overwritten (FMI 2.0 §2.1.8): the old copy is freed. */
    free_snapshot(inst, *state);
    *state = snap;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (!inst->spec->can_get_set_state)
        return fail(inst, "fmi2SetFMUstate: this FMU has canGetAndSetFMUstate=false");
    if (!allowed(inst, "fmi2SetFMUstate", ANY_BUT_NONE)) return fmi2Error;
    const Snapshot *snap = state;
    if (snap == NULL) return fail(inst, "fmi2SetFMUstate: FMUstate is NULL");
    const ModelSpec *m = inst->spec;
    for (int k = 0; k < m->n_string; k++) {
        char *copy = model_strdup(inst, snap->s[k]);
        if (copy == NULL) return fail(inst, "fmi2SetFMUstate: out of memory");
        model_free(inst, inst->s[k]);
        inst->s[k] = copy;
    }
    if (m->n_real) memcpy(inst->r, snap->r, sizeof(double) * (size_t)m->n_real);
    if (m->n_integer) memcpy(inst->i, snap->i, sizeof(int) * (size_t)m->n_integer);
    if (m->n_boolean) memcpy(inst->b, snap->b, sizeof(int) * (size_t)m->n_boolean);
    inst->phase = snap->phase;
    inst->stepped = snap->stepped;
    inst->terminate_requested = snap->terminate_requested;
    inst->time = snap->time;
    inst->first_step = snap->first_step;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (!inst->spec->can_get_set_state)
        return fail(inst, "fmi2FreeFMUstate: this FMU has canGetAndSetFMUstate=false");
    if (state == NULL) return fail(inst, "fmi2FreeFMUstate: FMUstate is NULL");
    free_snapshot(inst, *state);
    *state = NULL;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state,
                                                  size_t *size) {
    (void)state;
    (void)size;
    return c ? fail(c, "fmi2SerializedFMUstateSize: this FMU has canSerializeFMUstate=false")
             : fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state,
                                             fmi2Byte bytes[], size_t size) {
    (void)state;
    (void)bytes;
    (void)size;
    return c ? fail(c, "fmi2SerializeFMUstate: this FMU has canSerializeFMUstate=false")
             : fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[],
                                               size_t size, fmi2FMUstate *state) {
    (void)bytes;
    (void)size;
    (void)state;
    return c ? fail(c, "fmi2DeSerializeFMUstate: this FMU has canSerializeFMUstate=false")
             : fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                                    const fmi2ValueReference unknown[],
                                                    size_t n_unknown,
                                                    const fmi2ValueReference known[],
                                                    size_t n_known, const fmi2Real dv_known[],
                                                    fmi2Real dv_unknown[]) {
    (void)unknown;
    (void)n_unknown;
    (void)known;
    (void)n_known;
    (void)dv_known;
    (void)dv_unknown;
    return c ? fail(c, "fmi2GetDirectionalDerivative: providesDirectionalDerivative=false")
             : fmi2Error;
}

/* ---- Co-Simulation ------------------------------------------------------------------------ */

FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                   size_t n, const fmi2Integer order[],
                                                   const fmi2Real value[]) {
    (void)vr;
    (void)n;
    (void)order;
    (void)value;
    return c ? fail(c, "fmi2SetRealInputDerivatives: canInterpolateInputs=false") : fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c,
                                                    const fmi2ValueReference vr[], size_t n,
                                                    const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)n;
    (void)order;
    (void)value;
    return c ? fail(c, "fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder=0") : fmi2Error;
}

/* Masters compute communication points as start + k·h and pass h as their difference, so
 * the point and the size may be off by rounding from where the last step ended; more than this
 * fraction of a step is a master error. */
#define TIME_SLACK 1e-6

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h,
                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst == NULL) return fmi2Error;
    if (!allowed(inst, "fmi2DoStep", IN(STEP_COMPLETE))) return fmi2Error;
    if (!(h > 0.0) || !isfinite(h))
        return fail(inst, "fmi2DoStep: communicationStepSize must be finite and > 0, not %.17g", h);
    if (!isfinite(t) || fabs(t - inst->time) > TIME_SLACK * h)
        return fail(inst, "fmi2DoStep: currentCommunicationPoint %.17g is not where the last "
                    "step ended (%.17g)", t, inst->time);
    if (!inst->spec->can_handle_variable_step && inst->stepped &&
        fabs(h - inst->first_step) > TIME_SLACK * inst->first_step)
        return fail(inst, "fmi2DoStep: this FMU has canHandleVariableCommunicationStepSize=false; "
                    "the step %.17g differs from the first one, %.17g", h, inst->first_step);
    if (!inst->stepped) {
        inst->first_step = h;
        inst->stepped = 1;
    }
    fmi2Status status = inst->spec->step(inst, t, h);
    switch (status) {
    case fmi2OK:
    case fmi2Warning:
        inst->time = t + h;
        update_outputs(inst);
        return status;
    case fmi2Discard:
        inst->phase = STEP_FAILED;
        update_outputs(inst);
        return fmi2Discard;
    default:
        inst->phase = ERROR_STATE;
        return fmi2Error;
    }
}

FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    return c ? fail(c, "fmi2CancelStep: canRunAsynchronuously=false, no step is pending")
             : fmi2Error;
}

#define STATUS_PHASES (IN(STEP_COMPLETE) | IN(STEP_FAILED) | IN(TERMINATED))

FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind kind,
                                     fmi2Status *value) {
    Instance *inst = c;
    (void)value;
    if (inst == NULL) return fmi2Error;
    if (!allowed(inst, "fmi2GetStatus", STATUS_PHASES)) return fmi2Error;
    /* fmi2DoStepStatus is only defined while a step is pending, and no step ever is. */
    model_log(inst, fmi2Discard, "logStatusError",
              "fmi2GetStatus: status kind %d is not available (steps run synchronously)",
              (int)kind);
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind,
                                         fmi2Real *value) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (!allowed(inst, "fmi2GetRealStatus", STATUS_PHASES)) return fmi2Error;
    if (value == NULL) return fail(inst, "fmi2GetRealStatus: value is NULL");
    if (kind != fmi2LastSuccessfulTime) {
        model_log(inst, fmi2Discard, "logStatusError",
                  "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available, not kind %d",
                  (int)kind);
        return fmi2Discard;
    }
    *value = inst->time;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind kind,
                                            fmi2Integer *value) {
    Instance *inst = c;
    (void)value;
    if (inst == NULL) return fmi2Error;
    if (!allowed(inst, "fmi2GetIntegerStatus", STATUS_PHASES)) return fmi2Error;
    model_log(inst, fmi2Discard, "logStatusError",
              "fmi2GetIntegerStatus: status kind %d is not available", (int)kind);
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind,
                                            fmi2Boolean *value) {
    Instance *inst = c;
    if (inst == NULL) return fmi2Error;
    if (!allowed(inst, "fmi2GetBooleanStatus", STATUS_PHASES)) return fmi2Error;
    if (value == NULL) return fail(inst, "fmi2GetBooleanStatus: value is NULL");
    if (kind != fmi2Terminated) {
        model_log(inst, fmi2Discard, "logStatusError",
                  "fmi2GetBooleanStatus: only fmi2Terminated is available, not kind %d",
                  (int)kind);
        return fmi2Discard;
    }
    *value = inst->terminate_requested ? fmi2True : fmi2False;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind kind,
                                           fmi2String *value) {
    Instance *inst = c;
    (void)value;
    if (inst == NULL) return fmi2Error;
    if (!allowed(inst, "fmi2GetStringStatus", STATUS_PHASES)) return fmi2Error;
    model_log(inst, fmi2Discard, "logStatusError",
              "fmi2GetStringStatus: status kind %d is not available", (int)kind);
    return fmi2Discard;
}
