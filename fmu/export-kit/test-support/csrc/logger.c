/* The importer's logger for the kit's tests. FMI 2.0 declares fmi2CallbackLogger C-variadic, and
 * calling a fixed-argument function through a variadic pointer is undefined behaviour, so the
 * tests use this real variadic function. It formats the message with vsnprintf (any length) and
 * forwards it to the non-variadic Rust function whose pointer is the first field of the
 * componentEnvironment (`fmi2_test_support::Log`). A NULL environment discards the message
 * without formatting it (the allocation tests log nowhere). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*fmi2_test_forward_fn)(void *env, const char *instance, int status,
                                     const char *category, const char *format,
                                     const char *message);

struct fmi2_test_sink_header {
    fmi2_test_forward_fn forward;
};

void fmi2_test_logger(void *env, const char *instance, int status, const char *category,
                      const char *fmt, ...) {
    char small[1024];
    char *buf = small;
    if (env == NULL) {
        return;
    }
    small[0] = '\0';
    if (fmt != NULL) {
        va_list ap, again;
        int n;
        va_start(ap, fmt);
        va_copy(again, ap);
        n = vsnprintf(small, sizeof small, fmt, ap);
        va_end(ap);
        if (n < 0) {
            small[0] = '\0';
        } else if ((size_t)n >= sizeof small) {
            char *big = malloc((size_t)n + 1);
            if (big != NULL) {
                vsnprintf(big, (size_t)n + 1, fmt, again);
                buf = big;
            }
        }
        va_end(again);
    }
    ((struct fmi2_test_sink_header *)env)->forward(env, instance, status, category, fmt, buf);
    if (buf != small) {
        free(buf);
    }
}
