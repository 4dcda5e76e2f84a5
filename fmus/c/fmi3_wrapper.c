/*
 * FMI 3.0 Co-Simulation API of the rotorcosim component wrapper.
 *
 * The numerics are those of the FMI 2.0 wrapper (rc_model.c, rc_access.c);
 * this file maps the FMI 3.0 calls onto them. Value references:
 *
 *   Float64  [0, N_REAL_VR)      parameters, inputs, outputs, states, discrete states (rc_model.h)
 *   Int32    VR3_NSUB            fixed parameter n_substeps
 *   Float64  VR3_TIME            the independent variable time
 *   Float64  VR3_DU + i          der(input i): first-order input derivatives, inputs
 *                                themselves (FMI 3.0 has no fmi2SetRealInputDerivatives)
 *
 * No event mode, no clocks, no Model Exchange or Scheduled Execution: those
 * functions exist (fmi3Functions.h declares them all) and return fmi3Error.
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3_instance.h"
#include "rc_registry.h"

typedef struct {
    fmi3LogMessageCallback logger;
    fmi3InstanceEnvironment env;
} SavedLogger;

void rc3_log(Instance *inst, fmi3Status status, const char *category, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (!inst || !inst->logger) return;
    if (status == fmi3OK && !inst->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    inst->logger(inst->env, status, category, buf);
}

static void report_freed(const unsigned char *saved, const char *name, const char *msg) {
    SavedLogger s;
    (void)name;
    memcpy(&s, saved, sizeof s);
    if (s.logger) s.logger(s.env, fmi3Error, "logStatusError", msg);
}

fmi3Status rc3_fail(Instance *inst, const char *fmt, ...) {
    char buf[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    rc3_log(inst, fmi3Error, "logStatusError", "%s", buf);
    return fmi3Error;
}

const char *rc3_mode_name(int m) {
    switch (m) {
    case MODE_INSTANTIATED: return "instantiated";
    case MODE_INITIALIZATION: return "initialization mode";
    case MODE_STEP_COMPLETE: return "step mode";
    case MODE_TERMINATED: return "terminated";
    case MODE_ERROR: return "error";
    default: return "unknown";
    }
}

/* ------------------------------------------------------------------------- */
/* Version, logging, creation and destruction */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    size_t i;
    CHECK(c, "fmi3SetDebugLogging", ANY_MODE);
    if (nCategories > 0 && !categories) return rc3_fail(inst, "fmi3SetDebugLogging: categories is NULL");
    for (i = 0; i < nCategories; i++)
        if (!categories[i] || (strcmp(categories[i], "logAll") && strcmp(categories[i], "logStatusError") &&
                               strcmp(categories[i], "logStatusWarning") && strcmp(categories[i], "logEvents")))
            return rc3_fail(inst, "fmi3SetDebugLogging: unknown log category '%s'", categories[i] ? categories[i] : "(null)");
    inst->logging_on = loggingOn ? 1 : 0;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *inst;
    char buf[256];
    const char *why = NULL;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (!instanceName || !instanceName[0]) why = "fmi3InstantiateCoSimulation: missing instance name";
    else if (eventModeUsed) why = "fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode=false)";
    else if (nRequiredIntermediateVariables > 0)
        why = "fmi3InstantiateCoSimulation: intermediate update is not provided";
    else if (!instantiationToken || strcmp(instantiationToken, MODEL_GUID)) {
        snprintf(buf, sizeof buf, "fmi3InstantiateCoSimulation: expected instantiationToken %s but was %s",
                 MODEL_GUID, instantiationToken ? instantiationToken : "(null)");
        why = buf;
    }
    if (why) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", why);
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->name = (char *)malloc(strlen(instanceName) + 1);
    if (!inst->name) { free(inst); return NULL; }
    strcpy(inst->name, instanceName);
    inst->logger = logMessage;
    inst->env = instanceEnvironment;
    inst->logging_on = loggingOn ? 1 : 0;
    rc_set_defaults(&inst->m);
    if (rc_live_add(inst)) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                                   "fmi3InstantiateCoSimulation: too many live instances");
        free(inst->name);
        free(inst);
        return NULL;
    }
    return inst;
}

void fmi3FreeInstance(fmi3Instance c) {
    Instance *inst = (Instance *)c;
    SavedLogger saved;
    if (!c) return;
    if (!rc_is_live(c)) {
        rc_report_dead(c, "fmi3FreeInstance");
        return;
    }
    saved.logger = inst->logger;
    saved.env = inst->env;
    rc_live_remove(inst, inst->name, report_freed, &saved, sizeof saved);
    free(inst->name);
    free(inst);
}

/* ------------------------------------------------------------------------- */
/* Initialization, termination, reset */

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    CHECK(c, "fmi3EnterInitializationMode", MODE_INSTANTIATED);
    (void)toleranceDefined; (void)tolerance;
    if (!isfinite(startTime)) return rc3_fail(inst, "fmi3EnterInitializationMode: start time is not finite");
    if (stopTimeDefined && !(stopTime >= startTime))
        return rc3_fail(inst, "fmi3EnterInitializationMode: stop time %g is before start time %g", stopTime, startTime);
    inst->m.d.t = startTime;
    inst->m.d.mode = MODE_INITIALIZATION;
    inst->m.y_valid = 0;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    CHECK(c, "fmi3ExitInitializationMode", MODE_INITIALIZATION);
    if (rc_exit_initialization(&inst->m)) return rc3_fail(inst, "fmi3ExitInitializationMode: %s", inst->m.msg);
    inst->m.d.mode = MODE_STEP_COMPLETE;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    CHECK(c, "fmi3Terminate", MODE_STEP_COMPLETE | MODE_INITIALIZATION);
    inst->m.d.mode = MODE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
    CHECK(c, "fmi3Reset", ANY_MODE);
    rc_set_defaults(&inst->m);
    return fmi3OK;
}

/* ------------------------------------------------------------------------- */
/* Float64 and Int32 variables */

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    size_t i;
    CHECK(c, "fmi3GetFloat64", GET_MODES);
    if (nvr != nValues) return rc3_fail(inst, "fmi3GetFloat64: %zu value references but %zu values", nvr, nValues);
    if (nvr && (!vr || !values)) return rc3_fail(inst, "fmi3GetFloat64: NULL argument");
    for (i = 0; i < nvr; i++) {
        if (vr[i] == VR3_TIME) values[i] = inst->m.d.t;
        else if (IS_DU(vr[i])) values[i] = inst->m.d.du[vr[i] - VR3_DU];
        else if (rc_get_reals(&inst->m, "fmi3GetFloat64", &vr[i], 1, &values[i])) return rc3_fail(inst, "%s", inst->m.msg);
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
    size_t i;
    CHECK(c, "fmi3SetFloat64", SET_MODES);
    if (nvr != nValues) return rc3_fail(inst, "fmi3SetFloat64: %zu value references but %zu values", nvr, nValues);
    if (nvr && (!vr || !values)) return rc3_fail(inst, "fmi3SetFloat64: NULL argument");
    /* check everything first: a rejected call changes nothing */
    for (i = 0; i < nvr; i++) {
        if (vr[i] == VR3_TIME) return rc3_fail(inst, "fmi3SetFloat64: time is the independent variable and cannot be set");
        if (IS_DU(vr[i])) {
            if (!isfinite(values[i]))
                return rc3_fail(inst, "fmi3SetFloat64: der(%s): expected a finite value, found %g",
                            rc_vr_name(VR_U + vr[i] - VR3_DU), values[i]);
        } else if (rc_check_real(&inst->m, "fmi3SetFloat64", "fmi3SetFMUState", vr[i], values[i])) {
            return rc3_fail(inst, "%s", inst->m.msg);
        }
    }
    /* der(input) is a variable of its own here: setting the input keeps it */
    for (i = 0; i < nvr; i++) {
        if (IS_DU(vr[i])) inst->m.d.du[vr[i] - VR3_DU] = values[i];
        else rc_apply_real(&inst->m, vr[i], values[i], 0);
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[], size_t nValues) {
    size_t i;
    CHECK(c, "fmi3GetInt32", GET_MODES);
    if (nvr != nValues) return rc3_fail(inst, "fmi3GetInt32: %zu value references but %zu values", nvr, nValues);
    if (nvr && (!vr || !values)) return rc3_fail(inst, "fmi3GetInt32: NULL argument");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR3_NSUB) return rc3_fail(inst, "fmi3GetInt32: unknown value reference %u", vr[i]);
        values[i] = inst->m.d.n_substeps;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues) {
    size_t i;
    CHECK(c, "fmi3SetInt32", MODE_INSTANTIATED | MODE_INITIALIZATION);
    if (nvr != nValues) return rc3_fail(inst, "fmi3SetInt32: %zu value references but %zu values", nvr, nValues);
    if (nvr && (!vr || !values)) return rc3_fail(inst, "fmi3SetInt32: NULL argument");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR3_NSUB) return rc3_fail(inst, "fmi3SetInt32: unknown value reference %u", vr[i]);
        if (values[i] < 1 || values[i] > 100000000)
            return rc3_fail(inst, "fmi3SetInt32: n_substeps: expected 1..1e8, found %d", (int)values[i]);
    }
    for (i = 0; i < nvr; i++) inst->m.d.n_substeps = values[i];
    return fmi3OK;
}

/* ------------------------------------------------------------------------- */
/* FMU state */

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *FMUState) {
    CHECK(c, "fmi3GetFMUState", LIVE_MODES);
    if (rc_state_get(&inst->m, "fmi3GetFMUState", FMUState)) return rc3_fail(inst, "%s", inst->m.msg);
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState) {
    CHECK(c, "fmi3SetFMUState", LIVE_MODES | MODE_ERROR);
    if (rc_state_set(&inst->m, "fmi3SetFMUState", FMUState)) return rc3_fail(inst, "%s", inst->m.msg);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *FMUState) {
    CHECK(c, "fmi3FreeFMUState", ANY_MODE);
    if (!FMUState) return rc3_fail(inst, "fmi3FreeFMUState: FMUState is NULL");
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t *size) {
    CHECK(c, "fmi3SerializedFMUStateSize", ANY_MODE);
    if (!FMUState || !size) return rc3_fail(inst, "fmi3SerializedFMUStateSize: NULL argument");
    *size = rc_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    CHECK(c, "fmi3SerializeFMUState", ANY_MODE);
    if (rc_serialize(&inst->m, "fmi3SerializeFMUState", FMUState, serializedState, size))
        return rc3_fail(inst, "%s", inst->m.msg);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    CHECK(c, "fmi3DeserializeFMUState", ANY_MODE);
    if (rc_deserialize(&inst->m, "fmi3DeserializeFMUState", serializedState, size, FMUState))
        return rc3_fail(inst, "%s", inst->m.msg);
    return fmi3OK;
}

/* ------------------------------------------------------------------------- */
/* Co-Simulation */

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    int r;
    CHECK(c, "fmi3GetOutputDerivatives", MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED);
    if (nvr != nValues) return rc3_fail(inst, "fmi3GetOutputDerivatives: %zu value references but %zu values", nvr, nValues);
    r = rc_get_output_derivatives(&inst->m, "fmi3GetOutputDerivatives", vr, nvr, orders, values);
    if (r < 0) return rc3_fail(inst, "%s", inst->m.msg);
    if (r > 0) {
        rc3_log(inst, fmi3Warning, "logStatusWarning", "%s", inst->m.msg);
        return fmi3Warning;
    }
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    CHECK(c, "fmi3DoStep", MODE_STEP_COMPLETE);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        return rc3_fail(inst, "fmi3DoStep: NULL output argument");
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = inst->m.d.t;
    if (!(communicationStepSize > 0.0) || !isfinite(communicationStepSize))
        return rc3_fail(inst, "fmi3DoStep: expected a step size > 0, found %g", communicationStepSize);
    if (!isfinite(currentCommunicationPoint) ||
        fabs(currentCommunicationPoint - inst->m.d.t) > 1e-9 * (1.0 + fabs(inst->m.d.t)))
        return rc3_fail(inst, "fmi3DoStep: expected communication point %.17g but was %.17g", inst->m.d.t,
                    currentCommunicationPoint);
    if (rc_do_step(&inst->m, currentCommunicationPoint, communicationStepSize, "fmi3DoStep")) {
        rc3_fail(inst, "%s", inst->m.msg);
        inst->m.d.mode = MODE_ERROR;
        return fmi3Error;
    }
    *lastSuccessfulTime = inst->m.d.t;
    return fmi3OK;
}

