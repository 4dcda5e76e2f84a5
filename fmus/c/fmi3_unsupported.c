/*
 * The FMI 3.0 functions a rotorcosim component FMU does not provide: value
 * types it has no variables of, event mode, clocks, configuration mode,
 * directional derivatives, Model Exchange and Scheduled Execution. Each
 * exists (fmi3Functions.h declares them all) and says why it fails.
 */

#include <string.h>

/* The stubs fail whatever their arguments are: their parameters go unused by design. */
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif

#include "fmi3_instance.h"
#include "rc_registry.h"

/* Types this FMU has no variables of: any value reference is unknown. */
#define NO_VARIABLES(func, type)                                                                  \
    fmi3Status func(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, type values[],     \
                    size_t nValues) {                                                             \
        CHECK(c, #func, ANY_MODE);                                                                \
        (void)values; (void)nValues;                                                              \
        if (nvr == 0) return fmi3OK;                                                              \
        return rc3_fail(inst, #func ": unknown value reference %u (no variables of this type)", vr ? vr[0] : 0); \
    }
NO_VARIABLES(fmi3GetFloat32, fmi3Float32) NO_VARIABLES(fmi3SetFloat32, const fmi3Float32)
NO_VARIABLES(fmi3GetInt8, fmi3Int8) NO_VARIABLES(fmi3SetInt8, const fmi3Int8)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8) NO_VARIABLES(fmi3SetUInt8, const fmi3UInt8)
NO_VARIABLES(fmi3GetInt16, fmi3Int16) NO_VARIABLES(fmi3SetInt16, const fmi3Int16)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16) NO_VARIABLES(fmi3SetUInt16, const fmi3UInt16)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32) NO_VARIABLES(fmi3SetUInt32, const fmi3UInt32)
NO_VARIABLES(fmi3GetInt64, fmi3Int64) NO_VARIABLES(fmi3SetInt64, const fmi3Int64)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64) NO_VARIABLES(fmi3SetUInt64, const fmi3UInt64)
NO_VARIABLES(fmi3GetBoolean, fmi3Boolean) NO_VARIABLES(fmi3SetBoolean, const fmi3Boolean)
NO_VARIABLES(fmi3GetString, fmi3String) NO_VARIABLES(fmi3SetString, const fmi3String)

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    CHECK(c, "fmi3GetClock", ANY_MODE);
    (void)values;
    if (nvr == 0) return fmi3OK;
    return rc3_fail(inst, "fmi3GetClock: unknown value reference %u (this FMU has no clocks)", vr ? vr[0] : 0);
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    CHECK(c, "fmi3SetClock", ANY_MODE);
    (void)values;
    if (nvr == 0) return fmi3OK;
    return rc3_fail(inst, "fmi3SetClock: unknown value reference %u (this FMU has no clocks)", vr ? vr[0] : 0);
}

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) {
    CHECK(c, "fmi3GetBinary", ANY_MODE);
    (void)valueSizes; (void)values; (void)nValues;
    if (nvr == 0) return fmi3OK;
    return rc3_fail(inst, "fmi3GetBinary: unknown value reference %u (no variables of this type)", vr ? vr[0] : 0);
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    CHECK(c, "fmi3SetBinary", ANY_MODE);
    (void)valueSizes; (void)values; (void)nValues;
    if (nvr == 0) return fmi3OK;
    return rc3_fail(inst, "fmi3SetBinary: unknown value reference %u (no variables of this type)", vr ? vr[0] : 0);
}

/* ------------------------------------------------------------------------- */
/* Not provided: each says why with fmi3Error (the signatures are the standard's) */

#define NOT_PROVIDED(func, why, params)                              \
    fmi3Status func params {                                         \
        CHECK(c, #func, ANY_MODE);                                   \
        return rc3_fail(inst, #func ": " why);                           \
    }
#define NO_EVENTS "this FMU has no event mode (hasEventMode=false)"
#define NO_CLOCKS "this FMU has no clocks"
#define NO_ME "this FMU supports Co-Simulation only"
NOT_PROVIDED(fmi3EnterEventMode, NO_EVENTS, (fmi3Instance c))
NOT_PROVIDED(fmi3EnterStepMode, NO_EVENTS "; it is in step mode after fmi3ExitInitializationMode", (fmi3Instance c))
NOT_PROVIDED(fmi3EvaluateDiscreteStates, NO_EVENTS, (fmi3Instance c))
NOT_PROVIDED(fmi3UpdateDiscreteStates, NO_EVENTS, (fmi3Instance c, fmi3Boolean *a, fmi3Boolean *b, fmi3Boolean *d, fmi3Boolean *e, fmi3Boolean *f, fmi3Float64 *g))
NOT_PROVIDED(fmi3EnterConfigurationMode, "this FMU has no structural parameters", (fmi3Instance c))
NOT_PROVIDED(fmi3ExitConfigurationMode, "this FMU has no structural parameters", (fmi3Instance c))
NOT_PROVIDED(fmi3GetNumberOfVariableDependencies, "not provided (see ModelStructure)", (fmi3Instance c, fmi3ValueReference r, size_t *n))
NOT_PROVIDED(fmi3GetVariableDependencies, "not provided (see ModelStructure)", (fmi3Instance c, fmi3ValueReference r, size_t a[], fmi3ValueReference b[], size_t d[], fmi3DependencyKind e[], size_t n))
NOT_PROVIDED(fmi3GetDirectionalDerivative, "not provided (providesDirectionalDerivatives=false)", (fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[], size_t ns, fmi3Float64 d[], size_t nd))
NOT_PROVIDED(fmi3GetAdjointDerivative, "not provided (providesAdjointDerivatives=false)", (fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[], size_t ns, fmi3Float64 d[], size_t nd))
NOT_PROVIDED(fmi3GetIntervalDecimal, NO_CLOCKS, (fmi3Instance c, const fmi3ValueReference v[], size_t n, fmi3Float64 a[], fmi3IntervalQualifier q[]))
NOT_PROVIDED(fmi3GetIntervalFraction, NO_CLOCKS, (fmi3Instance c, const fmi3ValueReference v[], size_t n, fmi3UInt64 a[], fmi3UInt64 b[], fmi3IntervalQualifier q[]))
NOT_PROVIDED(fmi3GetShiftDecimal, NO_CLOCKS, (fmi3Instance c, const fmi3ValueReference v[], size_t n, fmi3Float64 a[]))
NOT_PROVIDED(fmi3GetShiftFraction, NO_CLOCKS, (fmi3Instance c, const fmi3ValueReference v[], size_t n, fmi3UInt64 a[], fmi3UInt64 b[]))
NOT_PROVIDED(fmi3SetIntervalDecimal, NO_CLOCKS, (fmi3Instance c, const fmi3ValueReference v[], size_t n, const fmi3Float64 a[]))
NOT_PROVIDED(fmi3SetIntervalFraction, NO_CLOCKS, (fmi3Instance c, const fmi3ValueReference v[], size_t n, const fmi3UInt64 a[], const fmi3UInt64 b[]))
NOT_PROVIDED(fmi3SetShiftDecimal, NO_CLOCKS, (fmi3Instance c, const fmi3ValueReference v[], size_t n, const fmi3Float64 a[]))
NOT_PROVIDED(fmi3SetShiftFraction, NO_CLOCKS, (fmi3Instance c, const fmi3ValueReference v[], size_t n, const fmi3UInt64 a[], const fmi3UInt64 b[]))
NOT_PROVIDED(fmi3ActivateModelPartition, NO_CLOCKS, (fmi3Instance c, fmi3ValueReference r, fmi3Float64 t))
NOT_PROVIDED(fmi3EnterContinuousTimeMode, NO_ME, (fmi3Instance c))
NOT_PROVIDED(fmi3CompletedIntegratorStep, NO_ME, (fmi3Instance c, fmi3Boolean a, fmi3Boolean *b, fmi3Boolean *d))
NOT_PROVIDED(fmi3SetTime, NO_ME, (fmi3Instance c, fmi3Float64 t))
NOT_PROVIDED(fmi3SetContinuousStates, NO_ME, (fmi3Instance c, const fmi3Float64 x[], size_t n))
NOT_PROVIDED(fmi3GetContinuousStateDerivatives, NO_ME, (fmi3Instance c, fmi3Float64 x[], size_t n))
NOT_PROVIDED(fmi3GetEventIndicators, NO_ME, (fmi3Instance c, fmi3Float64 x[], size_t n))
NOT_PROVIDED(fmi3GetContinuousStates, NO_ME, (fmi3Instance c, fmi3Float64 x[], size_t n))
NOT_PROVIDED(fmi3GetNominalsOfContinuousStates, NO_ME, (fmi3Instance c, fmi3Float64 x[], size_t n))
NOT_PROVIDED(fmi3GetNumberOfEventIndicators, NO_ME, (fmi3Instance c, size_t *n))
NOT_PROVIDED(fmi3GetNumberOfContinuousStates, NO_ME, (fmi3Instance c, size_t *n))

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "fmi3InstantiateModelExchange: " NO_ME);
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "fmi3InstantiateScheduledExecution: " NO_ME);
    return NULL;
}
