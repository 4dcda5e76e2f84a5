/*
 * FMI 2.0 Co-Simulation API of the rotorcosim component wrapper.
 *
 * This file holds no equations and no numerics: the simulation state, the
 * integrators and the discrete update are in rc_model.c (shared with the
 * FMI 3.0 wrapper), the instance registry in rc_registry.c. Value references
 * (type Real): parameters, inputs, outputs, continuous states, discrete
 * states, contiguous from 0 (see rc_model.h). Integer value reference 0 is
 * the fixed parameter n_substeps.
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_instance.h"
#include "rc_registry.h"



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

typedef struct {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
} SavedLogger;

static void report_freed(const unsigned char *saved, const char *name, const char *msg) {
    SavedLogger s;
    memcpy(&s, saved, sizeof s);
    if (s.logger) s.logger(s.env, name, fmi2Error, "logStatusError", msg);
}

fmi2Status rc2_fail(Instance *inst, const char *fmt, ...) {
    char buf[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    log_msg(inst, fmi2Error, "logStatusError", "%s", buf);
    return fmi2Error;
}

const char *rc2_mode_name(int m) {
    switch (m) {
    case MODE_INSTANTIATED: return "instantiated";
    case MODE_INITIALIZATION: return "initialization mode";
    case MODE_STEP_COMPLETE: return "step complete";
    case MODE_TERMINATED: return "terminated";
    case MODE_ERROR: return "error";
    default: return "unknown";
    }
}

/* ------------------------------------------------------------------------- */
/* Inquire platform and version */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    size_t i;
    CHECK(c, "fmi2SetDebugLogging", ANY_MODE);
    if (nCategories > 0 && !categories) return rc2_fail(inst, "fmi2SetDebugLogging: categories is NULL");
    for (i = 0; i < nCategories; i++) {
        if (!categories[i] || (strcmp(categories[i], "logAll") && strcmp(categories[i], "logStatusError") &&
                               strcmp(categories[i], "logStatusWarning") && strcmp(categories[i], "logEvents")))
            return rc2_fail(inst, "fmi2SetDebugLogging: unknown log category '%s'", categories[i] ? categories[i] : "(null)");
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
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->name = (char *)malloc(strlen(instanceName) + 1);
    if (!inst->name) { free(inst); return NULL; }
    strcpy(inst->name, instanceName);
    inst->magic = INSTANCE_MAGIC;
    inst->cb = *functions;
    inst->logging_on = loggingOn ? 1 : 0;
    rc_set_defaults(&inst->m);
    if (rc_live_add(inst)) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: too many live instances (%d)", RC_MAX_INSTANCES);
        free(inst->name);
        free(inst);
        return NULL;
    }
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    SavedLogger saved;
    if (!c) return;
    if (!rc_is_live(c)) {
        rc_report_dead(c, "fmi2FreeInstance");
        return;
    }
    saved.logger = inst->cb.logger;
    saved.env = inst->cb.componentEnvironment;
    rc_live_remove(inst, inst->name, report_freed, &saved, sizeof saved);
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
    if (!isfinite(startTime)) return rc2_fail(inst, "fmi2SetupExperiment: start time is not finite");
    if (stopTimeDefined && !(stopTime >= startTime))
        return rc2_fail(inst, "fmi2SetupExperiment: stop time %g is before start time %g", stopTime, startTime);
    inst->m.d.t = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK(c, "fmi2EnterInitializationMode", MODE_INSTANTIATED);
    inst->m.d.mode = MODE_INITIALIZATION;
    inst->m.y_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK(c, "fmi2ExitInitializationMode", MODE_INITIALIZATION);
    if (rc_exit_initialization(&inst->m)) return rc2_fail(inst, "fmi2ExitInitializationMode: %s", inst->m.msg);
    inst->m.d.mode = MODE_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK(c, "fmi2Terminate", MODE_STEP_COMPLETE | MODE_INITIALIZATION);
    inst->m.d.mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK(c, "fmi2Reset", ANY_MODE);
    rc_set_defaults(&inst->m);
    return fmi2OK;
}

/* ------------------------------------------------------------------------- */
/* Getting and setting values */

#define GET_MODES (MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED | MODE_ERROR)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    CHECK(c, "fmi2GetReal", GET_MODES | MODE_INSTANTIATED);
    if (rc_get_reals(&inst->m, "fmi2GetReal", vr, nvr, value)) return rc2_fail(inst, "%s", inst->m.msg);
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    CHECK(c, "fmi2SetReal", MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE);
    if (rc_set_reals(&inst->m, "fmi2SetReal", "fmi2SetFMUstate", vr, nvr, value))
        return rc2_fail(inst, "%s", inst->m.msg);
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    size_t i;
    CHECK(c, "fmi2GetInteger", GET_MODES | MODE_INSTANTIATED);
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return rc2_fail(inst, "fmi2GetInteger: vr or value is NULL");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 0) return rc2_fail(inst, "fmi2GetInteger: unknown value reference %u", vr[i]);
        value[i] = inst->m.d.n_substeps;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    size_t i;
    CHECK(c, "fmi2SetInteger", MODE_INSTANTIATED | MODE_INITIALIZATION);
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return rc2_fail(inst, "fmi2SetInteger: vr or value is NULL");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 0) return rc2_fail(inst, "fmi2SetInteger: unknown value reference %u", vr[i]);
        if (value[i] < 1 || value[i] > 100000000)
            return rc2_fail(inst, "fmi2SetInteger: n_substeps: expected 1..1e8, found %d", value[i]);
    }
    for (i = 0; i < nvr; i++) inst->m.d.n_substeps = value[i];
    return fmi2OK;
}

/* ------------------------------------------------------------------------- */
/* FMU state: a plain copy of Dyn */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK(c, "fmi2GetFMUstate", MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED);
    if (rc_state_get(&inst->m, "fmi2GetFMUstate", FMUstate)) return rc2_fail(inst, "%s", inst->m.msg);
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK(c, "fmi2SetFMUstate", MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED | MODE_ERROR);
    if (rc_state_set(&inst->m, "fmi2SetFMUstate", FMUstate)) return rc2_fail(inst, "%s", inst->m.msg);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK(c, "fmi2FreeFMUstate", ANY_MODE);
    if (!FMUstate) return rc2_fail(inst, "fmi2FreeFMUstate: FMUstate is NULL");
    free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    CHECK(c, "fmi2SerializedFMUstateSize", ANY_MODE);
    if (!FMUstate || !size) return rc2_fail(inst, "fmi2SerializedFMUstateSize: NULL argument");
    *size = rc_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    CHECK(c, "fmi2SerializeFMUstate", ANY_MODE);
    if (rc_serialize(&inst->m, "fmi2SerializeFMUstate", FMUstate, (unsigned char *)serializedState, size))
        return rc2_fail(inst, "%s", inst->m.msg);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate) {
    CHECK(c, "fmi2DeSerializeFMUstate", ANY_MODE);
    if (rc_deserialize(&inst->m, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size, FMUstate))
        return rc2_fail(inst, "%s", inst->m.msg);
    return fmi2OK;
}

/* ------------------------------------------------------------------------- */
/* Co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    size_t i;
    CHECK(c, "fmi2SetRealInputDerivatives", MODE_INITIALIZATION | MODE_STEP_COMPLETE);
    if (nvr == 0) return fmi2OK;
    if (!vr || !order || !value) return rc2_fail(inst, "fmi2SetRealInputDerivatives: NULL argument");
    for (i = 0; i < nvr; i++) {
        if (vr[i] < VR_U || vr[i] >= VR_Y)
            return rc2_fail(inst, "fmi2SetRealInputDerivatives: value reference %u is not an input", vr[i]);
        if (order[i] != 1)
            return rc2_fail(inst, "fmi2SetRealInputDerivatives: %s: only order 1 is supported, found %d", rc_vr_name(vr[i]), order[i]);
        if (!isfinite(value[i]))
            return rc2_fail(inst, "fmi2SetRealInputDerivatives: %s: expected a finite value, found %g", rc_vr_name(vr[i]), value[i]);
    }
    for (i = 0; i < nvr; i++) inst->m.d.du[vr[i] - VR_U] = value[i];
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    int r;
    CHECK(c, "fmi2GetRealOutputDerivatives", MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED);
    r = rc_get_output_derivatives(&inst->m, "fmi2GetRealOutputDerivatives", vr, nvr, order, value);
    if (r < 0) return rc2_fail(inst, "%s", inst->m.msg);
    if (r > 0) {
        log_msg(inst, fmi2Warning, "logStatusWarning", "%s", inst->m.msg);
        return fmi2Warning;
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    CHECK(c, "fmi2DoStep", MODE_STEP_COMPLETE);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!(communicationStepSize > 0.0) || !isfinite(communicationStepSize))
        return rc2_fail(inst, "fmi2DoStep: expected a step size > 0, found %g", communicationStepSize);
    if (!isfinite(currentCommunicationPoint) ||
        fabs(currentCommunicationPoint - inst->m.d.t) > 1e-9 * (1.0 + fabs(inst->m.d.t)))
        return rc2_fail(inst, "fmi2DoStep: expected communication point %.17g but was %.17g", inst->m.d.t, currentCommunicationPoint);
    if (rc_do_step(&inst->m, currentCommunicationPoint, communicationStepSize, "fmi2DoStep")) {
        rc2_fail(inst, "%s", inst->m.msg);
        inst->m.d.mode = MODE_ERROR;
        return fmi2Error;
    }
    return fmi2OK;
}
