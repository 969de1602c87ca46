/* C side of the importer's fmi2CallbackFunctions.
 *
 * fmi2CallbackLogger is C-variadic (a printf format plus arguments). Stable Rust can call but
 * not define such a function, so this shim defines it, formats the message with vsnprintf and
 * forwards the finished text to a Rust function registered once with
 * trrex_fmi2_set_log_forward. The memory callbacks are the C library's calloc and free, as
 * the standard expects (FMUs written in C allocate through them).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*trrex_log_forward_fn)(void *env, const char *instance, int status,
                                     const char *category, const char *message);

static trrex_log_forward_fn trrex_forward = NULL;

void trrex_fmi2_set_log_forward(trrex_log_forward_fn f) { trrex_forward = f; }

void trrex_fmi2_logger(void *env, const char *instance, int status, const char *category,
                       const char *format, ...) {
    char small[1024];
    char *text = small;
    va_list ap;
    if (format == NULL) {
        format = "";
    }
    va_start(ap, format);
    int n = vsnprintf(small, sizeof small, format, ap);
    va_end(ap);
    if (n < 0) {
        text = "(unformattable log message)";
    } else if ((size_t)n >= sizeof small) {
        char *big = malloc((size_t)n + 1);
        if (big != NULL) {
            va_start(ap, format);
            vsnprintf(big, (size_t)n + 1, format, ap);
            va_end(ap);
            text = big;
        }
    }
    if (trrex_forward != NULL) {
        trrex_forward(env, instance, status, category, text);
    } else {
        fprintf(stderr, "[%s] %s\n", instance ? instance : "?", text);
    }
    if (text != small && n >= 0 && (size_t)n >= sizeof small) {
        free(text);
    }
}

void *trrex_fmi2_calloc(size_t nobj, size_t size) { return calloc(nobj, size); }

void trrex_fmi2_free(void *obj) { free(obj); }
