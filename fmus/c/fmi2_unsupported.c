/*
 * The FMI 2.0 calls a rotorcosim component FMU does not provide (Boolean and
 * String variables, directional derivatives, asynchronous steps) and the
 * status queries. Each says why it fails.
 */

#include <string.h>

#include "fmi2_instance.h"
#include "rc_registry.h"

/* No Boolean or String variables: any value reference is unknown. */
#define NO_VARIABLES(func, type)                                                                  \
    fmi2Status func(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, type value[]) {   \
        CHECK(c, #func, ANY_MODE);                                                                \
        (void)value;                                                                              \
        if (nvr == 0) return fmi2OK;                                                              \
        return rc2_fail(inst, #func ": unknown value reference %u (no %s variables)", vr ? vr[0] : 0, \
                    strstr(#func, "Boolean") ? "Boolean" : "String");                             \
    }
NO_VARIABLES(fmi2GetBoolean, fmi2Boolean)
NO_VARIABLES(fmi2SetBoolean, const fmi2Boolean)
NO_VARIABLES(fmi2GetString, fmi2String)
NO_VARIABLES(fmi2SetString, const fmi2String)

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    CHECK(c, "fmi2GetDirectionalDerivative", ANY_MODE);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return rc2_fail(inst, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative=false)");
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK(c, "fmi2CancelStep", ANY_MODE);
    return rc2_fail(inst, "fmi2CancelStep: doStep always completes synchronously");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    CHECK(c, "fmi2GetStatus", ANY_MODE);
    if (!value) return rc2_fail(inst, "fmi2GetStatus: value is NULL");
    if (s == fmi2DoStepStatus) { *value = inst->m.d.mode == MODE_ERROR ? fmi2Error : fmi2OK; return fmi2OK; }
    return rc2_fail(inst, "fmi2GetStatus: status kind %d not provided", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK(c, "fmi2GetRealStatus", ANY_MODE);
    if (!value) return rc2_fail(inst, "fmi2GetRealStatus: value is NULL");
    if (s == fmi2LastSuccessfulTime) { *value = inst->m.d.t; return fmi2OK; }
    return rc2_fail(inst, "fmi2GetRealStatus: status kind %d not provided", (int)s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    CHECK(c, "fmi2GetIntegerStatus", ANY_MODE);
    (void)s; (void)value;
    return rc2_fail(inst, "fmi2GetIntegerStatus: not provided");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK(c, "fmi2GetBooleanStatus", ANY_MODE);
    if (!value) return rc2_fail(inst, "fmi2GetBooleanStatus: value is NULL");
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    return rc2_fail(inst, "fmi2GetBooleanStatus: status kind %d not provided", (int)s);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    CHECK(c, "fmi2GetStringStatus", ANY_MODE);
    (void)s; (void)value;
    return rc2_fail(inst, "fmi2GetStringStatus: not provided");
}
