/* The importer's side of fmi2CallbackFunctions, in C (feature `importer` of trrex-fmi2).
 *
 * fmi2CallbackLogger is C-variadic (a printf format plus arguments). Stable Rust can call but
 * not define such a function, so it is defined here: it formats the message with vsnprintf,
 * as C importers do, and forwards the finished text to the Rust function named in the
 * componentEnvironment. Every environment passed with this logger starts with a
 * trrex_log_env header (src/importer.rs, `LogEnv`, is #[repr(C)] with that field first), so
 * each instance's messages reach its own receiver and nothing here is global. A NULL
 * environment (an FMU that lost it) still gets its message printed on stderr.
 *
 * The memory callbacks are the C library's calloc and free, as the standard expects (FMUs
 * written in C allocate through them).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*trrex_log_forward_fn)(void *env, const char *instance, int status,
                                     const char *category, const char *format,
                                     const char *message);

/* The first field of every componentEnvironment given with trrex_fmi2_logger. */
typedef struct {
    trrex_log_forward_fn forward;
} trrex_log_env;

void trrex_fmi2_logger(void *env, const char *instance, int status, const char *category,
                       const char *format, ...) {
    char small[1024];
    char *text = small;
    char *big = NULL;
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
        big = malloc((size_t)n + 1);
        if (big != NULL) {
            va_start(ap, format);
            vsnprintf(big, (size_t)n + 1, format, ap);
            va_end(ap);
            text = big;
        }
    }
    trrex_log_env *header = env;
    if (header != NULL && header->forward != NULL) {
        header->forward(env, instance, status, category, format, text);
    } else {
        fprintf(stderr, "[%s] %s\n", instance ? instance : "?", text);
    }
    free(big);
}

void *trrex_fmi2_calloc(size_t nobj, size_t size) { return calloc(nobj, size); }

void trrex_fmi2_free(void *obj) { free(obj); }
