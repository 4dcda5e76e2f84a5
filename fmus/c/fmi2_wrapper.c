/*
 * Shared FMI 2.0 Co-Simulation wrapper for rotorcosim components.
 *
 * This file holds no equations. The per-model header "model_config.h" gives
 * sizes, value-reference layout, start values, variable names and the names of
 * the generated (CasADi) functions:
 *
 *   RC_STEP  one integrator substep   x1 = step(t, x, xd, u, du, p, h)   (explicit)
 *   RC_RES   implicit residual        r  = res(t, x0, x1, xd, u, du, p, h)
 *   RC_JAC   its Jacobian d r / d x1 (dense, column-major)
 *   RC_OUT   outputs                  y  = out(t, x, xd, u, p)
 *   RC_UPD   discrete update          xd = upd(t, x, xd, u, p)   at clock ticks
 *
 * Value references (type Real): parameters [0, N_P), inputs, outputs,
 * continuous states, discrete states follow contiguously (offsets VR_*).
 * Integer value reference 0 is the fixed parameter n_substeps.
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_config.h"
#include "model_casadi.h"

/* zero-length arrays are not C: pad every array by one */
#define PAD(n) ((n) + 1)

#define VR_P 0
#define VR_U (VR_P + N_P)
#define VR_Y (VR_U + N_U)
#define VR_X (VR_Y + N_Y)
#define VR_XD (VR_X + N_X)
#define N_REAL_VR (VR_XD + N_XD)

#define STATE_MAGIC 0x52435354u /* "RCST" */

typedef enum {
    MODE_INSTANTIATED = 1,
    MODE_INITIALIZATION = 2,
    MODE_STEP_COMPLETE = 4,
    MODE_TERMINATED = 8,
    MODE_ERROR = 16
} Mode;

/* Everything that defines the simulation state: copied by get/set FMU state. */
typedef struct {
    double t;          /* current time */
    double x[PAD(N_X)];
    double xd[PAD(N_XD)];
    double u[PAD(N_U)];  /* input values at time t */
    double du[PAD(N_U)]; /* input time derivatives (first order) */
    double p[PAD(N_P)];
    long long next_tick; /* index k of the next clock tick k * Ts */
    int n_substeps;
    int mode;
} Dyn;

typedef struct Instance {
    unsigned magic;
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on;
    Dyn d;
    double y[PAD(N_Y)];
    int y_valid;
    /* CasADi work memory */
    const double *arg[PAD(RC_SZ_ARG)];
    double *res[PAD(RC_SZ_RES)];
    long long iw[PAD(RC_SZ_IW)];
    double w[PAD(RC_SZ_W)];
#if RC_IMPLICIT
    double jac[PAD(N_X * N_X)];
    double rhs[PAD(N_X)];
    double xnew[PAD(N_X)];
    int piv[PAD(N_X)];
#endif
    double ustage[PAD(N_U)];
} Instance;

#define INSTANCE_MAGIC 0x52434649u /* "RCFI" */

/* ------------------------------------------------------------------------- */
/* Registry of live instances, so that a freed or foreign pointer is detected
 * without being dereferenced (freeing twice, calls after free). */
#define MAX_INSTANCES 4096
static Instance *live[MAX_INSTANCES];
static int n_live = 0;

/* last few freed instances: callbacks kept to report misuse */
#define N_GRAVE 16
static struct {
    const void *ptr;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char name[64];
} grave[N_GRAVE];
static int grave_next = 0;

static int is_live(const void *c) {
    int i;
    if (!c) return 0;
    for (i = 0; i < n_live; i++)
        if (live[i] == c) return 1;
    return 0;
}

static void log_msg(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (!inst || !inst->cb.logger) return;
    if (status == fmi2OK && !inst->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    /* the logger treats its message as a format string: escape '%' */
    {
        char esc[2048];
        size_t i, j = 0;
        for (i = 0; buf[i] && j < sizeof esc - 2; i++) {
            if (buf[i] == '%') esc[j++] = '%';
            esc[j++] = buf[i];
        }
        esc[j] = 0;
        /* no varargs: loggers written in other languages read the message as is */
        inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, esc);
    }
}

static void report_dead(const void *c, const char *func) {
    int i;
    for (i = 0; i < N_GRAVE; i++) {
        if (grave[i].ptr == c && c && grave[i].logger) {
            char buf[256];
            snprintf(buf, sizeof buf, "%s: instance '%s' was already freed", func, grave[i].name);
            grave[i].logger(grave[i].env, grave[i].name, fmi2Error, "logStatusError", buf);
            return;
        }
    }
    fprintf(stderr, "%s %s: called with an invalid or freed instance pointer %p\n",
            MODEL_IDENTIFIER_STRING, func, c);
}

static fmi2Status fail(Instance *inst, const char *fmt, ...) {
    char buf[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    log_msg(inst, fmi2Error, "logStatusError", "%s", buf);
    return fmi2Error;
}

/* Validate the instance pointer and the current mode. */
#define CHECK(c, func, allowed)                                                        \
    Instance *inst = (Instance *)(c);                                                  \
    do {                                                                               \
        if (!is_live(c)) {                                                             \
            report_dead(c, func);                                                      \
            return fmi2Error;                                                          \
        }                                                                              \
        if (!(inst->d.mode & (allowed))) {                                             \
            if (inst->d.mode == MODE_ERROR)                                            \
                return fail(inst, "%s: not allowed after an error (call fmi2Reset)", func); \
            return fail(inst, "%s: not allowed in state %s", func, mode_name(inst->d.mode)); \
        }                                                                              \
    } while (0)

static const char *mode_name(int m) {
    switch (m) {
    case MODE_INSTANTIATED: return "instantiated";
    case MODE_INITIALIZATION: return "initialization mode";
    case MODE_STEP_COMPLETE: return "step complete";
    case MODE_TERMINATED: return "terminated";
    case MODE_ERROR: return "error";
    default: return "unknown";
    }
}

#define ANY_MODE (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED | MODE_ERROR)

static const char *vr_name(fmi2ValueReference vr) {
    return vr < N_REAL_VR ? REAL_NAMES[vr] : "?";
}

static void set_defaults(Instance *inst) {
    int i;
    memset(&inst->d, 0, sizeof inst->d);
    for (i = 0; i < N_P; i++) inst->d.p[i] = P_START[i];
    for (i = 0; i < N_U; i++) inst->d.u[i] = U_START[i];
    for (i = 0; i < N_X; i++) inst->d.x[i] = X_START[i];
    for (i = 0; i < N_XD; i++) inst->d.xd[i] = XD_START[i];
    inst->d.n_substeps = N_SUBSTEPS_DEFAULT;
    inst->d.mode = MODE_INSTANTIATED;
    inst->y_valid = 0;
}

/* ------------------------------------------------------------------------- */
/* Generated-function calls */

static int call_out(Instance *inst, double t, const double *u) {
    inst->arg[0] = &t;
    inst->arg[1] = inst->d.x;
    inst->arg[2] = inst->d.xd;
    inst->arg[3] = u;
    inst->arg[4] = inst->d.p;
    inst->res[0] = inst->y;
    return RC_OUT(inst->arg, inst->res, inst->iw, inst->w, 0);
}

static void stage_inputs(Instance *inst, double tau) {
    int i;
    for (i = 0; i < N_U; i++) inst->ustage[i] = inst->d.u[i] + inst->d.du[i] * tau;
}

static int all_finite(const double *v, int n) {
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

#if RC_IMPLICIT
/* LU with partial pivoting on a column-major n x n matrix; 0 on success */
static int lu_solve(double *A, double *b, int *piv, int n) {
    int i, j, k;
    for (k = 0; k < n; k++) {
        int p = k;
        double amax = fabs(A[k + k * n]);
        for (i = k + 1; i < n; i++)
            if (fabs(A[i + k * n]) > amax) { amax = fabs(A[i + k * n]); p = i; }
        if (amax == 0.0 || !isfinite(amax)) return -1;
        piv[k] = p;
        if (p != k) {
            for (j = 0; j < n; j++) { double tmp = A[k + j * n]; A[k + j * n] = A[p + j * n]; A[p + j * n] = tmp; }
            { double tmp = b[k]; b[k] = b[p]; b[p] = tmp; }
        }
        for (i = k + 1; i < n; i++) {
            double l = A[i + k * n] / A[k + k * n];
            A[i + k * n] = l;
            for (j = k + 1; j < n; j++) A[i + j * n] -= l * A[k + j * n];
            b[i] -= l * b[k];
        }
    }
    for (i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (j = i + 1; j < n; j++) s -= A[i + j * n] * b[j];
        b[i] = s / A[i + i * n];
    }
    return 0;
}
#endif

/* Advance continuous states from t to t + h with inputs extrapolated from t0. */
static fmi2Status substep(Instance *inst, double t, double h, double t0) {
#if RC_IMPLICIT
    int it, i, converged = 0;
    double tau = t - t0, hh = h, err = 0.0;
    stage_inputs(inst, tau);
    memcpy(inst->xnew, inst->d.x, sizeof(double) * N_X);
    for (it = 0; it < RC_NEWTON_MAX_ITER; it++) {
        inst->arg[0] = &t; inst->arg[1] = inst->d.x; inst->arg[2] = inst->xnew;
        inst->arg[3] = inst->d.xd; inst->arg[4] = inst->ustage; inst->arg[5] = inst->d.du;
        inst->arg[6] = inst->d.p; inst->arg[7] = &hh;
        inst->res[0] = inst->rhs;
        if (RC_RES(inst->arg, inst->res, inst->iw, inst->w, 0)) return fail(inst, "residual evaluation failed at t=%g", t);
        inst->res[0] = inst->jac;
        if (RC_JAC(inst->arg, inst->res, inst->iw, inst->w, 0)) return fail(inst, "Jacobian evaluation failed at t=%g", t);
        if (lu_solve(inst->jac, inst->rhs, inst->piv, N_X))
            return fail(inst, "implicit step: singular Newton matrix at t=%g", t);
        err = 0.0;
        for (i = 0; i < N_X; i++) {
            double e;
            inst->xnew[i] -= inst->rhs[i];
            e = fabs(inst->rhs[i]) / (RC_NEWTON_ATOL * X_NOMINAL[i] + RC_NEWTON_RTOL * fabs(inst->xnew[i]));
            if (!(e <= err)) err = e; /* also catches NaN */
        }
        if (err <= 1.0) { converged = 1; break; }
    }
    if (!converged)
        return fail(inst, "implicit step: Newton did not converge in %d iterations at t=%g "
                          "(scaled correction %g); reduce the step or increase n_substeps",
                    RC_NEWTON_MAX_ITER, t, err);
    memcpy(inst->d.x, inst->xnew, sizeof(double) * N_X);
    return fmi2OK;
#else
    double tau = t - t0, hh = h, tt = t;
    double xnew[PAD(N_X)];
    stage_inputs(inst, tau);
    inst->arg[0] = &tt; inst->arg[1] = inst->d.x; inst->arg[2] = inst->d.xd;
    inst->arg[3] = inst->ustage; inst->arg[4] = inst->d.du; inst->arg[5] = inst->d.p;
    inst->arg[6] = &hh;
    inst->res[0] = xnew;
    if (RC_STEP(inst->arg, inst->res, inst->iw, inst->w, 0)) return fail(inst, "step evaluation failed at t=%g", t);
    memcpy(inst->d.x, xnew, sizeof(double) * N_X);
    return fmi2OK;
#endif
}

static fmi2Status integrate(Instance *inst, double ta, double tb, double t0, double hmax) {
    double len = tb - ta, h;
    long n, i;
    fmi2Status s;
    if (N_X == 0 || len <= 0.0) return fmi2OK;
    n = (long)ceil(len / hmax - 1e-9);
    if (n < 1) n = 1;
    h = len / (double)n;
    for (i = 0; i < n; i++) {
        s = substep(inst, ta + (double)i * h, h, t0);
        if (s != fmi2OK) return s;
    }
    return fmi2OK;
}

#if HAS_CLOCK
static double sample_period(Instance *inst) { return inst->d.p[CLOCK_PARAM]; }

static void discrete_update(Instance *inst, double t, double t0) {
    double xdn[PAD(N_XD)];
    stage_inputs(inst, t - t0);
    inst->arg[0] = &t; inst->arg[1] = inst->d.x; inst->arg[2] = inst->d.xd;
    inst->arg[3] = inst->ustage; inst->arg[4] = inst->d.p;
    inst->res[0] = xdn;
    RC_UPD(inst->arg, inst->res, inst->iw, inst->w, 0);
    memcpy(inst->d.xd, xdn, sizeof(double) * N_XD);
}
#endif

/* ------------------------------------------------------------------------- */
/* Inquire platform and version */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    size_t i;
    CHECK(c, "fmi2SetDebugLogging", ANY_MODE);
    if (nCategories > 0 && !categories) return fail(inst, "fmi2SetDebugLogging: categories is NULL");
    for (i = 0; i < nCategories; i++) {
        if (!categories[i] || (strcmp(categories[i], "logAll") && strcmp(categories[i], "logStatusError") &&
                               strcmp(categories[i], "logStatusWarning") && strcmp(categories[i], "logEvents")))
            return fail(inst, "fmi2SetDebugLogging: unknown log category '%s'", categories[i] ? categories[i] : "(null)");
    }
    inst->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

/* ------------------------------------------------------------------------- */
/* Creation and destruction */

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (!instanceName || !instanceName[0]) {
        functions->logger(functions->componentEnvironment, "?", fmi2Error, "logStatusError",
                          "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: %s supports only fmi2CoSimulation", MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID)) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: expected GUID %s but was %s", MODEL_GUID, fmuGUID ? fmuGUID : "(null)");
        return NULL;
    }
    if (n_live >= MAX_INSTANCES) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: too many live instances (%d)", MAX_INSTANCES);
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->name = (char *)malloc(strlen(instanceName) + 1);
    if (!inst->name) { free(inst); return NULL; }
    strcpy(inst->name, instanceName);
    inst->magic = INSTANCE_MAGIC;
    inst->cb = *functions;
    inst->logging_on = loggingOn ? 1 : 0;
    set_defaults(inst);
    live[n_live++] = inst;
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    int i;
    Instance *inst = (Instance *)c;
    if (!c) return;
    if (!is_live(c)) {
        report_dead(c, "fmi2FreeInstance");
        return;
    }
    for (i = 0; i < n_live; i++) {
        if (live[i] == inst) { live[i] = live[--n_live]; break; }
    }
    grave[grave_next].ptr = c;
    grave[grave_next].logger = inst->cb.logger;
    grave[grave_next].env = inst->cb.componentEnvironment;
    strncpy(grave[grave_next].name, inst->name, sizeof grave[0].name - 1);
    grave[grave_next].name[sizeof grave[0].name - 1] = 0;
    grave_next = (grave_next + 1) % N_GRAVE;
    inst->magic = 0;
    free(inst->name);
    free(inst);
}

/* ------------------------------------------------------------------------- */
/* Initialization, termination, reset */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    CHECK(c, "fmi2SetupExperiment", MODE_INSTANTIATED);
    (void)toleranceDefined; (void)tolerance;
    if (!isfinite(startTime)) return fail(inst, "fmi2SetupExperiment: start time is not finite");
    if (stopTimeDefined && !(stopTime >= startTime))
        return fail(inst, "fmi2SetupExperiment: stop time %g is before start time %g", stopTime, startTime);
    inst->d.t = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK(c, "fmi2EnterInitializationMode", MODE_INSTANTIATED);
    inst->d.mode = MODE_INITIALIZATION;
    inst->y_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK(c, "fmi2ExitInitializationMode", MODE_INITIALIZATION);
#if HAS_CLOCK
    {
        double Ts = sample_period(inst);
        if (!(Ts > 0.0) || !isfinite(Ts))
            return fail(inst, "fmi2ExitInitializationMode: sample period %s must be > 0, found %g",
                        REAL_NAMES[VR_P + CLOCK_PARAM], Ts);
        inst->d.next_tick = (long long)ceil(inst->d.t / Ts - 1e-9);
    }
#endif
    inst->d.mode = MODE_STEP_COMPLETE;
    inst->y_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK(c, "fmi2Terminate", MODE_STEP_COMPLETE | MODE_INITIALIZATION);
    inst->d.mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK(c, "fmi2Reset", ANY_MODE);
    set_defaults(inst);
    return fmi2OK;
}

/* ------------------------------------------------------------------------- */
/* Getting and setting values */

#define GET_MODES (MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED | MODE_ERROR)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    size_t i;
    CHECK(c, "fmi2GetReal", GET_MODES | MODE_INSTANTIATED);
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return fail(inst, "fmi2GetReal: vr or value is NULL");
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (r >= N_REAL_VR) return fail(inst, "fmi2GetReal: unknown value reference %u", r);
        if (r >= VR_Y && r < VR_X && !inst->y_valid) {
            if (call_out(inst, inst->d.t, inst->d.u))
                return fail(inst, "fmi2GetReal: output evaluation failed at t=%g", inst->d.t);
            inst->y_valid = 1;
        }
        if (r < VR_U) value[i] = inst->d.p[r - VR_P];
        else if (r < VR_Y) value[i] = inst->d.u[r - VR_U];
        else if (r < VR_X) value[i] = inst->y[r - VR_Y];
        else if (r < VR_XD) value[i] = inst->d.x[r - VR_X];
        else value[i] = inst->d.xd[r - VR_XD];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    size_t i;
    int mode;
    CHECK(c, "fmi2SetReal", MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE);
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return fail(inst, "fmi2SetReal: vr or value is NULL");
    mode = inst->d.mode;
    /* check everything first: a rejected call changes nothing */
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (r >= N_REAL_VR) return fail(inst, "fmi2SetReal: unknown value reference %u", r);
        if (!isfinite(value[i]))
            return fail(inst, "fmi2SetReal: %s: expected a finite value, found %g", vr_name(r), value[i]);
        if (r >= VR_Y && r < VR_X)
            return fail(inst, "fmi2SetReal: %s is an output and cannot be set", vr_name(r));
        if (r < VR_U) {
            double lo = P_MIN[r - VR_P], hi = P_MAX[r - VR_P];
            if (mode == MODE_STEP_COMPLETE && !P_TUNABLE[r - VR_P])
                return fail(inst, "fmi2SetReal: parameter %s is fixed and cannot change after initialization", vr_name(r));
            if (value[i] < lo || value[i] > hi)
                return fail(inst, "fmi2SetReal: %s: expected a value in [%g, %g], found %g", vr_name(r), lo, hi, value[i]);
        }
        if (r >= VR_X && mode == MODE_STEP_COMPLETE)
            return fail(inst, "fmi2SetReal: state %s can only be set before initialization ends "
                              "(use fmi2SetFMUstate to restore a state)", vr_name(r));
    }
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (r < VR_U) inst->d.p[r - VR_P] = value[i];
        else if (r < VR_Y) { inst->d.u[r - VR_U] = value[i]; inst->d.du[r - VR_U] = 0.0; }
        else if (r < VR_XD) inst->d.x[r - VR_X] = value[i];
        else inst->d.xd[r - VR_XD] = value[i];
    }
    inst->y_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    size_t i;
    CHECK(c, "fmi2GetInteger", GET_MODES | MODE_INSTANTIATED);
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return fail(inst, "fmi2GetInteger: vr or value is NULL");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 0) return fail(inst, "fmi2GetInteger: unknown value reference %u", vr[i]);
        value[i] = inst->d.n_substeps;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    size_t i;
    CHECK(c, "fmi2SetInteger", MODE_INSTANTIATED | MODE_INITIALIZATION);
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return fail(inst, "fmi2SetInteger: vr or value is NULL");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 0) return fail(inst, "fmi2SetInteger: unknown value reference %u", vr[i]);
        if (value[i] < 1 || value[i] > 100000000)
            return fail(inst, "fmi2SetInteger: n_substeps: expected 1..1e8, found %d", value[i]);
    }
    for (i = 0; i < nvr; i++) inst->d.n_substeps = value[i];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    CHECK(c, "fmi2GetBoolean", ANY_MODE);
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(inst, "fmi2GetBoolean: unknown value reference %u (no Boolean variables)", vr ? vr[0] : 0);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    CHECK(c, "fmi2SetBoolean", ANY_MODE);
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(inst, "fmi2SetBoolean: unknown value reference %u (no Boolean variables)", vr ? vr[0] : 0);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    CHECK(c, "fmi2GetString", ANY_MODE);
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(inst, "fmi2GetString: unknown value reference %u (no String variables)", vr ? vr[0] : 0);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    CHECK(c, "fmi2SetString", ANY_MODE);
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(inst, "fmi2SetString: unknown value reference %u (no String variables)", vr ? vr[0] : 0);
}

/* ------------------------------------------------------------------------- */
/* FMU state: a plain copy of Dyn */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Dyn *s;
    CHECK(c, "fmi2GetFMUstate", MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED);
    if (!FMUstate) return fail(inst, "fmi2GetFMUstate: FMUstate is NULL");
    s = (Dyn *)(*FMUstate);
    if (!s) {
        s = (Dyn *)malloc(sizeof(Dyn));
        if (!s) return fail(inst, "fmi2GetFMUstate: out of memory");
    }
    *s = inst->d;
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK(c, "fmi2SetFMUstate", MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED | MODE_ERROR);
    if (!FMUstate) return fail(inst, "fmi2SetFMUstate: FMUstate is NULL");
    inst->d = *(const Dyn *)FMUstate;
    inst->y_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK(c, "fmi2FreeFMUstate", ANY_MODE);
    if (!FMUstate) return fail(inst, "fmi2FreeFMUstate: FMUstate is NULL");
    free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

typedef struct {
    unsigned magic;
    unsigned size;
    char guid[64];
} StateHeader;

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    CHECK(c, "fmi2SerializedFMUstateSize", ANY_MODE);
    if (!FMUstate || !size) return fail(inst, "fmi2SerializedFMUstateSize: NULL argument");
    *size = sizeof(StateHeader) + sizeof(Dyn);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    StateHeader h;
    CHECK(c, "fmi2SerializeFMUstate", ANY_MODE);
    if (!FMUstate || !serializedState) return fail(inst, "fmi2SerializeFMUstate: NULL argument");
    if (size < sizeof(StateHeader) + sizeof(Dyn))
        return fail(inst, "fmi2SerializeFMUstate: buffer of %zu bytes, expected %zu", size, sizeof(StateHeader) + sizeof(Dyn));
    memset(&h, 0, sizeof h);
    h.magic = STATE_MAGIC;
    h.size = (unsigned)sizeof(Dyn);
    strncpy(h.guid, MODEL_GUID, sizeof h.guid - 1);
    memcpy(serializedState, &h, sizeof h);
    memcpy(serializedState + sizeof h, FMUstate, sizeof(Dyn));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate) {
    StateHeader h;
    Dyn *s;
    CHECK(c, "fmi2DeSerializeFMUstate", ANY_MODE);
    if (!serializedState || !FMUstate) return fail(inst, "fmi2DeSerializeFMUstate: NULL argument");
    if (size != sizeof(StateHeader) + sizeof(Dyn))
        return fail(inst, "fmi2DeSerializeFMUstate: expected %zu bytes, found %zu", sizeof(StateHeader) + sizeof(Dyn), size);
    memcpy(&h, serializedState, sizeof h);
    if (h.magic != STATE_MAGIC || h.size != sizeof(Dyn) || strncmp(h.guid, MODEL_GUID, sizeof h.guid - 1))
        return fail(inst, "fmi2DeSerializeFMUstate: the state was not serialized by this FMU (%s)", MODEL_GUID);
    s = (Dyn *)(*FMUstate);
    if (!s) {
        s = (Dyn *)malloc(sizeof(Dyn));
        if (!s) return fail(inst, "fmi2DeSerializeFMUstate: out of memory");
    }
    memcpy(s, serializedState + sizeof h, sizeof(Dyn));
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    CHECK(c, "fmi2GetDirectionalDerivative", ANY_MODE);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return fail(inst, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative=false)");
}

/* ------------------------------------------------------------------------- */
/* Co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    size_t i;
    CHECK(c, "fmi2SetRealInputDerivatives", MODE_INITIALIZATION | MODE_STEP_COMPLETE);
    if (nvr == 0) return fmi2OK;
    if (!vr || !order || !value) return fail(inst, "fmi2SetRealInputDerivatives: NULL argument");
    for (i = 0; i < nvr; i++) {
        if (vr[i] < VR_U || vr[i] >= VR_Y)
            return fail(inst, "fmi2SetRealInputDerivatives: value reference %u is not an input", vr[i]);
        if (order[i] != 1)
            return fail(inst, "fmi2SetRealInputDerivatives: %s: only order 1 is supported, found %d", vr_name(vr[i]), order[i]);
        if (!isfinite(value[i]))
            return fail(inst, "fmi2SetRealInputDerivatives: %s: expected a finite value, found %g", vr_name(vr[i]), value[i]);
    }
    for (i = 0; i < nvr; i++) inst->d.du[vr[i] - VR_U] = value[i];
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    CHECK(c, "fmi2GetRealOutputDerivatives", ANY_MODE);
    (void)vr; (void)order; (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(inst, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder=0)");
}

/* A state became non-finite: name the first such state variable (model order) and the
   parameter or input of largest magnitude, the usual cause when it is extreme. */
static fmi2Status fail_non_finite(Instance *inst, double t0, double t1) {
    int j = 0, k, big = -1;
    double vbig = -1.0, v;
    while (j < N_X - 1 && isfinite(inst->d.x[j])) j++;
    for (k = 0; k < N_P + N_U; k++) {
        v = k < N_P ? inst->d.p[k] : inst->d.u[k - N_P];
        if (fabs(v) > vbig) { vbig = fabs(v); big = k; }
    }
    if (big < 0)
        return fail(inst, "fmi2DoStep: the state became non-finite in [%g, %g]: first non-finite "
                    "state %s = %g; the step is too large for this model", t0, t1,
                    vr_name((fmi2ValueReference)(VR_X + j)), inst->d.x[j]);
    v = big < N_P ? inst->d.p[big] : inst->d.u[big - N_P];
    return fail(inst, "fmi2DoStep: the state became non-finite in [%g, %g]: first non-finite "
                "state %s = %g; largest parameter or input: %s = %g (an extreme value there "
                "overflows the model; with sensible values the step is too large)", t0, t1,
                vr_name((fmi2ValueReference)(VR_X + j)), inst->d.x[j],
                vr_name((fmi2ValueReference)big), v);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    double t0, t1, t, hmax;
    int i;
    fmi2Status s = fmi2OK;
    CHECK(c, "fmi2DoStep", MODE_STEP_COMPLETE);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!(communicationStepSize > 0.0) || !isfinite(communicationStepSize))
        return fail(inst, "fmi2DoStep: expected a step size > 0, found %g", communicationStepSize);
    if (!isfinite(currentCommunicationPoint) ||
        fabs(currentCommunicationPoint - inst->d.t) > 1e-9 * (1.0 + fabs(inst->d.t)))
        return fail(inst, "fmi2DoStep: expected communication point %.17g but was %.17g", inst->d.t, currentCommunicationPoint);
    t0 = currentCommunicationPoint;
    t1 = t0 + communicationStepSize;
    hmax = communicationStepSize / (double)inst->d.n_substeps;
    if (RC_MAX_STEP > 0.0 && hmax > RC_MAX_STEP) hmax = RC_MAX_STEP;
    t = t0;
#if HAS_CLOCK
    {
        double Ts = sample_period(inst);
        while (t < t1 && s == fmi2OK) {
            double tk = (double)inst->d.next_tick * Ts, seg;
            if (t >= tk - 1e-9 * Ts) {
                discrete_update(inst, t, t0);
                inst->d.next_tick++;
                tk = (double)inst->d.next_tick * Ts;
            }
            seg = tk < t1 - 1e-9 * Ts ? tk : t1;
            s = integrate(inst, t, seg, t0, hmax);
            t = seg;
        }
    }
#else
    s = integrate(inst, t, t1, t0, hmax);
#endif
    if (s == fmi2OK && !all_finite(inst->d.x, N_X))
        s = fail_non_finite(inst, t0, t1);
    if (s != fmi2OK) {
        inst->d.mode = MODE_ERROR;
        return fmi2Error;
    }
    for (i = 0; i < N_U; i++) inst->d.u[i] += inst->d.du[i] * communicationStepSize;
    inst->d.t = t1;
    inst->y_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK(c, "fmi2CancelStep", ANY_MODE);
    return fail(inst, "fmi2CancelStep: doStep always completes synchronously");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    CHECK(c, "fmi2GetStatus", ANY_MODE);
    if (!value) return fail(inst, "fmi2GetStatus: value is NULL");
    if (s == fmi2DoStepStatus) { *value = inst->d.mode == MODE_ERROR ? fmi2Error : fmi2OK; return fmi2OK; }
    return fail(inst, "fmi2GetStatus: status kind %d not provided", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK(c, "fmi2GetRealStatus", ANY_MODE);
    if (!value) return fail(inst, "fmi2GetRealStatus: value is NULL");
    if (s == fmi2LastSuccessfulTime) { *value = inst->d.t; return fmi2OK; }
    return fail(inst, "fmi2GetRealStatus: status kind %d not provided", (int)s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    CHECK(c, "fmi2GetIntegerStatus", ANY_MODE);
    (void)s; (void)value;
    return fail(inst, "fmi2GetIntegerStatus: not provided");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK(c, "fmi2GetBooleanStatus", ANY_MODE);
    if (!value) return fail(inst, "fmi2GetBooleanStatus: value is NULL");
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    return fail(inst, "fmi2GetBooleanStatus: status kind %d not provided", (int)s);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    CHECK(c, "fmi2GetStringStatus", ANY_MODE);
    (void)s; (void)value;
    return fail(inst, "fmi2GetStringStatus: not provided");
}
