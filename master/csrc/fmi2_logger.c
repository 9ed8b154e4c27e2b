/* FMI 2.0 logger shim: fmi2CallbackLogger is variadic (printf-style). Rust cannot
 * define a C-variadic function on stable, so this shim formats the message with
 * vsnprintf and hands the finished string to a plain (non-variadic) Rust sink. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*tp_sink_fn)(void *user, const char *instance, int status,
                           const char *category, const char *message);

typedef struct {
    tp_sink_fn sink;
    void *user;
} tp_log_env;

void tp_fmi2_logger(void *env, const char *instance, int status,
                    const char *category, const char *fmt, ...) {
    tp_log_env *e = (tp_log_env *)env;
    char buf[1024];
    va_list ap;
    int n;
    if (e == NULL || e->sink == NULL) return;
    if (fmt == NULL) { e->sink(e->user, instance, status, category, ""); return; }
    va_start(ap, fmt);
    n = vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n < 0) { e->sink(e->user, instance, status, category, fmt); return; }
    if ((size_t)n < sizeof buf) { e->sink(e->user, instance, status, category, buf); return; }
    {
        char *big = (char *)malloc((size_t)n + 1);
        if (big == NULL) { e->sink(e->user, instance, status, category, buf); return; }
        va_start(ap, fmt);
        vsnprintf(big, (size_t)n + 1, fmt, ap);
        va_end(ap);
        e->sink(e->user, instance, status, category, big);
        free(big);
    }
}

void *tp_fmi2_calloc(size_t n, size_t size) { return calloc(n, size); }
void tp_fmi2_free(void *p) { free(p); }
