/* A tiny FMI 2.0 co-simulation FMU for the runtime's tests: y' = k*u, integrated exactly over
 * each step (u is held), plus a step counter, a sign flag and a label.
 *
 * Variables (value references):
 *   Real    k         vr 0  parameter, tunable, start 1
 *   Real    u         vr 1  input, start 0
 *   Real    y         vr 2  output (state), start 0 (initial exact: settable before initialization)
 *   Real    max_step  vr 3  parameter, tunable, start 1e9: fmi2DoStep discards h > max_step
 *   Real    stop_at   vr 4  parameter, tunable, start 1e9: discards with Terminated once t >= stop_at
 *   Integer steps     vr 0  output
 *   Boolean positive  vr 0  output (y > 0)
 *   String  label     vr 0  parameter, start "none"
 *   Integer get_calls vr 1  local: how many fmi2GetReal calls this instance answered
 * Compile with -DOMIT_DIRECTIONAL_DERIVATIVE to leave one of the 34 symbols out. Faults of
 * fmi2DoStep at its step n (0-based, counted by `steps`) for the fault-tolerance tests:
 *   -DCRASH_AT_STEP=n    writes through a NULL pointer (SIGSEGV)
 *   -DHANG_AT_STEP=n     never returns (waits in pause())
 *   -DERROR_AT_STEP=n    returns fmi2Error, -DFATAL_AT_STEP=n returns fmi2Fatal (both logged)
 *   -DSLOW_STEP_US=n     sleeps n microseconds in every step (a slow model)
 *   -DDISCARD_AT_STEP=n  returns fmi2Discard once per process (a flag outside the FMU state,
 *                        so the step redone after fmi2SetFMUstate succeeds)
 * and -DCRASH_IF_K=x / -DHANG_IF_K=x to crash / hang only in an instance whose k is x (the
 * case of a sweep that fails).
 */
#include <stdlib.h>
#include <string.h>
#include <stdio.h>
#include <stdint.h>
#include <unistd.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))
#define GUID "{8c4e810f-3df3-4a00-8276-176fa3c9f000}"

typedef struct {
    double k, u, y, max_step, stop_at, time, last_ok;
    int steps, terminated, get_calls, initialized;
    char label[64];
} Model;

typedef struct {
    Model m;
    fmi2CallbackFunctions cb;
    char name[64];
} Inst;

static void say(Inst *c, fmi2Status s, const char *msg, double x) {
    if (c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, s, "logAll", "%s (%g)", msg, x);
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return c ? fmi2OK : fmi2Error; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                                     const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean log) {
    if (!cb || !name || !guid) return NULL;
    if (strcmp(guid, GUID) != 0) {
        if (cb->logger) cb->logger(cb->componentEnvironment, name, fmi2Error, "logAll", "wrong GUID %s, expected %s", guid, GUID);
        return NULL;
    }
    if (!res || strncmp(res, "file:///", 8) != 0) {
        if (cb->logger) cb->logger(cb->componentEnvironment, name, fmi2Error, "logAll", "bad resource location %s", res ? res : "NULL");
        return NULL;
    }
    Inst *c = calloc(1, sizeof(Inst));
    c->cb = *cb;
    snprintf(c->name, sizeof c->name, "%s", name);
    c->m.k = 1; c->m.max_step = 1e9; c->m.stop_at = 1e9;
    strcpy(c->m.label, "none");
    return c;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real t1) {
    if (!c) return fmi2Error;
    ((Inst *)c)->m.time = t0;
    ((Inst *)c)->m.last_ok = t0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { if (!c) return fmi2Error; ((Inst *)c)->m.initialized = 1; return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return c ? fmi2OK : fmi2Error; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return c ? fmi2OK : fmi2Error; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { return fmi2Error; }

static double *real_ref(Inst *c, fmi2ValueReference vr) {
    switch (vr) {
    case 0: return &c->m.k;
    case 1: return &c->m.u;
    case 2: return &c->m.y;
    case 3: return &c->m.max_step;
    case 4: return &c->m.stop_at;
    default: return NULL;
    }
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    ((Inst *)c)->m.get_calls++;
    for (size_t i = 0; i < n; i++) { double *p = real_ref(c, vr[i]); if (!p) return fmi2Error; v[i] = *p; }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) {
        double *p = real_ref(c, vr[i]);
        if (!p || (vr[i] == 2 && ((Inst *)c)->m.initialized)) { say(c, fmi2Error, "cannot set value reference", vr[i]); return fmi2Error; }
        *p = v[i];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] > 1) return fmi2Error;
        v[i] = vr[i] == 0 ? ((Inst *)c)->m.steps : ((Inst *)c)->m.get_calls;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; v[i] = ((Inst *)c)->m.y > 0; }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; v[i] = ((Inst *)c)->m.label; }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 0) return fmi2Error; snprintf(((Inst *)c)->m.label, 64, "%s", v[i]); }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    if (!*s) *s = malloc(sizeof(Model));
    memcpy(*s, &((Inst *)c)->m, sizeof(Model));
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    if (!s) return fmi2Error;
    memcpy(&((Inst *)c)->m, s, sizeof(Model));
    return fmi2OK;
}
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { if (s) { free(*s); *s = NULL; } return fmi2OK; }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return fmi2Error; }
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { return fmi2Error; }
#ifndef OMIT_DIRECTIONAL_DERIVATIVE
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                               const fmi2ValueReference k[], size_t nk, const fmi2Real dk[], fmi2Real du[]) { return fmi2Error; }
#endif
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { return fmi2Error; }

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noPrior) {
    Inst *i = c;
    if (h <= 0 || t != i->m.time) { say(i, fmi2Error, "bad communication point", t); return fmi2Error; }
    if (t >= i->m.stop_at) { i->m.terminated = 1; say(i, fmi2Warning, "asked to terminate at", t); return fmi2Discard; }
    if (h > i->m.max_step) { say(i, fmi2Warning, "step too large", h); return fmi2Discard; }
#ifndef CRASH_IF_K
#define CRASH_IF_K i->m.k
#endif
#ifndef HANG_IF_K
#define HANG_IF_K i->m.k
#endif
#ifdef CRASH_AT_STEP
    if (i->m.steps == CRASH_AT_STEP && i->m.k == CRASH_IF_K) { volatile uintptr_t zero = 0; *(volatile int *)zero = 1; }
#endif
#ifdef HANG_AT_STEP
    if (i->m.steps == HANG_AT_STEP && i->m.k == HANG_IF_K) for (;;) pause();
#endif
#ifdef SLOW_STEP_US
    usleep(SLOW_STEP_US);
#endif
#ifdef ERROR_AT_STEP
    if (i->m.steps == ERROR_AT_STEP) { say(i, fmi2Error, "injected error at step", i->m.steps); return fmi2Error; }
#endif
#ifdef FATAL_AT_STEP
    if (i->m.steps == FATAL_AT_STEP) { say(i, fmi2Fatal, "injected fatal error at step", i->m.steps); return fmi2Fatal; }
#endif
#ifdef DISCARD_AT_STEP
    static int discarded = 0;
    if (i->m.steps == DISCARD_AT_STEP && !discarded) {
        discarded = 1; say(i, fmi2Warning, "injected discard at step", i->m.steps); return fmi2Discard;
    }
#endif
    i->m.y += i->m.k * i->m.u * h;
    i->m.time = t + h;
    i->m.last_ok = i->m.time;
    i->m.steps++;
    return fmi2OK;
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Discard; }
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((Inst *)c)->m.last_ok;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Discard; }
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s != fmi2Terminated) return fmi2Discard;
    *v = ((Inst *)c)->m.terminated;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Discard; }
