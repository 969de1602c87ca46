/* Baseline for `cargo xtask bench` (master): the bare FMI loop a co-simulation master has to
 * make, with nothing around it. Loads an FMU's shared library, instantiates it, and for each of
 * N communication steps calls fmi2DoStep and reads the outputs (Reals,
 * Integers, Booleans given on the command line): the FMI calls `trrex simulate` makes. The
 * input is set once before initialization (as `--param u=1` does), not at every step.
 * Prints the wall time of the loop in nanoseconds per step on stdout.
 *
 * usage: master_harness <library.so> <guid> <resource-uri> <steps> <step-size>
 *                       <u-vr> <real-vrs,...> <int-vrs,...> <bool-vrs,...>   (lists may be "-")
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef int fmi2Boolean;
typedef void (*Logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} Callbacks;

static void logger(void *env, const char *name, fmi2Status s, const char *cat, const char *msg, ...) {
    (void)env; (void)name; (void)cat;
    if (s >= 3) {
        va_list ap;
        va_start(ap, msg);
        vfprintf(stderr, msg, ap);
        va_end(ap);
        fputc('\n', stderr);
    }
}

static void *sym(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) { fprintf(stderr, "missing symbol %s\n", name); exit(2); }
    return f;
}

static size_t parse_list(const char *s, fmi2ValueReference *out, size_t max) {
    size_t n = 0;
    if (strcmp(s, "-") == 0) return 0;
    char *copy = strdup(s), *tok = strtok(copy, ",");
    while (tok && n < max) { out[n++] = (fmi2ValueReference)strtoul(tok, NULL, 10); tok = strtok(NULL, ","); }
    free(copy);
    return n;
}

#define CHECK(call) do { if ((call) > 1) { fprintf(stderr, "%s failed\n", #call); return 3; } } while (0)

int main(int argc, char **argv) {
    if (argc != 10) { fprintf(stderr, "usage: see source\n"); return 1; }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    long steps = atol(argv[4]);
    double h = atof(argv[5]);
    fmi2ValueReference u = (fmi2ValueReference)atol(argv[6]);
    fmi2ValueReference rv[64], iv[64], bv[64];
    size_t nr = parse_list(argv[7], rv, 64), ni = parse_list(argv[8], iv, 64), nb = parse_list(argv[9], bv, 64);
    double reals[64]; int ints[64]; fmi2Boolean bools[64];

    fmi2Component (*inst)(const char *, int, const char *, const char *, const Callbacks *, fmi2Boolean, fmi2Boolean) = sym(lib, "fmi2Instantiate");
    fmi2Status (*setup)(fmi2Component, fmi2Boolean, double, double, fmi2Boolean, double) = sym(lib, "fmi2SetupExperiment");
    fmi2Status (*enter)(fmi2Component) = sym(lib, "fmi2EnterInitializationMode");
    fmi2Status (*exit_)(fmi2Component) = sym(lib, "fmi2ExitInitializationMode");
    fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference *, size_t, const double *) = sym(lib, "fmi2SetReal");
    fmi2Status (*get_real)(fmi2Component, const fmi2ValueReference *, size_t, double *) = sym(lib, "fmi2GetReal");
    fmi2Status (*get_int)(fmi2Component, const fmi2ValueReference *, size_t, int *) = sym(lib, "fmi2GetInteger");
    fmi2Status (*get_bool)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Boolean *) = sym(lib, "fmi2GetBoolean");
    fmi2Status (*do_step)(fmi2Component, double, double, fmi2Boolean) = sym(lib, "fmi2DoStep");
    fmi2Status (*terminate)(fmi2Component) = sym(lib, "fmi2Terminate");
    void (*free_inst)(fmi2Component) = sym(lib, "fmi2FreeInstance");

    Callbacks cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = inst("bench", 1, argv[2], argv[3], &cb, 0, 0);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 3; }
    double input = 1.0;
    CHECK(set_real(c, &u, 1, &input));
    CHECK(setup(c, 0, 0.0, 0.0, 1, steps * h));
    CHECK(enter(c));
    CHECK(exit_(c));

    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long k = 0; k < steps; k++) {
        /* Communication points t_k = k h without accumulated rounding, as trrex's master. */
        double t0 = k * h, t1 = (k + 1) * h;
        CHECK(do_step(c, t0, t1 - t0, 1));
        if (nr) CHECK(get_real(c, rv, nr, reals));
        if (ni) CHECK(get_int(c, iv, ni, ints));
        if (nb) CHECK(get_bool(c, bv, nb, bools));
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    double ns = ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / (double)steps;
    terminate(c);
    free_inst(c);
    printf("%.3f\n", ns);
    return 0;
}
