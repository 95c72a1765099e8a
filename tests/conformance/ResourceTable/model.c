/* ResourceTable: y(t), linear between the rows of `resources/table.txt` (time, value; '#'
 * starts a comment) and held beyond its ends, evaluated at every communication point. The
 * file is found through fmi2Instantiate's fmuResourceLocation (a file URI); without it, or
 * with a malformed file, fmi2Instantiate logs why and returns NULL. */
#include <stdio.h>
#include <string.h>

#include "../model.h"

enum { R_Y, N_REAL };
enum { I_ROWS, N_INTEGER };

static const Settable REAL_SET[N_REAL] = {SET_NEVER};
static const Settable INTEGER_SET[N_INTEGER] = {SET_NEVER};

#define MAX_ROWS 256

typedef struct {
    int n;
    double t[MAX_ROWS], y[MAX_ROWS];
} Table;

static void start(Instance *m) { (void)m; }

static double lookup(const Table *tab, double t) {
    if (t <= tab->t[0]) return tab->y[0];
    for (int k = 1; k < tab->n; k++)
        if (t <= tab->t[k]) {
            double w = (t - tab->t[k - 1]) / (tab->t[k] - tab->t[k - 1]);
            return tab->y[k - 1] + w * (tab->y[k] - tab->y[k - 1]);
        }
    return tab->y[tab->n - 1];
}

static fmi2Status load(Instance *m) {
    if (m->resource_dir == NULL) {
        model_log(m, fmi2Error, "logStatusError",
                  "fmuResourceLocation is missing or not a local file URI: cannot find "
                  "resources/table.txt");
        return fmi2Error;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/table.txt", m->resource_dir);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        model_log(m, fmi2Error, "logStatusError", "cannot open %s", path);
        return fmi2Error;
    }
    Table *tab = model_alloc(m, 1, sizeof(Table));
    if (tab == NULL) {
        fclose(f);
        model_log(m, fmi2Error, "logStatusError", "out of memory");
        return fmi2Error;
    }
    char line[512];
    int lineno = 0, bad = 0;
    while (!bad && fgets(line, sizeof line, f)) {
        lineno++;
        char *hash = strchr(line, '#');
        if (hash) *hash = '\0';
        double t, y;
        char rest;
        int got = sscanf(line, " %lf %lf %c", &t, &y, &rest);
        if (got == EOF) continue; /* blank or comment */
        if (got != 2 || tab->n == MAX_ROWS || (tab->n > 0 && !(t > tab->t[tab->n - 1]))) {
            model_log(m, fmi2Error, "logStatusError",
                      "%s:%d: expected two numbers, time increasing (at most %d rows)", path,
                      lineno, MAX_ROWS);
            bad = 1;
            break;
        }
        tab->t[tab->n] = t;
        tab->y[tab->n] = y;
        tab->n++;
    }
    fclose(f);
    if (!bad && tab->n == 0) {
        model_log(m, fmi2Error, "logStatusError", "%s has no rows", path);
        bad = 1;
    }
    if (bad) {
        model_free(m, tab);
        return fmi2Error;
    }
    m->model_data = tab;
    return fmi2OK;
}

static void outputs(Instance *m) {
    const Table *tab = m->model_data;
    if (tab == NULL) return; /* before load */
    m->i[I_ROWS] = tab->n;
    m->r[R_Y] = lookup(tab, m->time);
}

static fmi2Status step(Instance *m, double t, double h) {
    /* The layer sets the time to t + h and then calls outputs(): nothing to integrate. */
    (void)m;
    (void)t;
    (void)h;
    return fmi2OK;
}

static void free_data(Instance *m) { model_free(m, m->model_data); }

const ModelSpec MODEL = {
    .model_identifier = "ResourceTable",
    .guid = "{c0a1e2d3-0007-4d1c-9a11-a11765e50007}",
    .n_real = N_REAL, .n_integer = N_INTEGER,
    .real_set = REAL_SET, .integer_set = INTEGER_SET,
    .can_handle_variable_step = 1,
    .can_get_set_state = 1,
    .start = start,
    .load = load,
    .outputs = outputs,
    .step = step,
    .free_data = free_data,
};
