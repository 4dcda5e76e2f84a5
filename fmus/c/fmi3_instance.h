/*
 * The FMI 3.0 instance of a rotorcosim component, shared by fmi3_wrapper.c
 * (the API) and fmi3_unsupported.c (the functions this FMU does not provide).
 */
#ifndef FMI3_INSTANCE_H
#define FMI3_INSTANCE_H

#include "fmi3Functions.h"
#include "rc_model.h"

#define VR3_NSUB (N_REAL_VR)
#define VR3_TIME (N_REAL_VR + 1)
#define VR3_DU (N_REAL_VR + 2)
#define IS_DU(vr) ((vr) >= VR3_DU && (vr) < VR3_DU + N_U)

typedef struct {
    char *name;
    fmi3LogMessageCallback logger;
    fmi3InstanceEnvironment env;
    int logging_on;
    Model m;
} Instance;

/* Log through the instance's callback (fmi3OK messages only when logging is on). */
void rc3_log(Instance *inst, fmi3Status status, const char *category, const char *fmt, ...);

/* Log an error and return fmi3Error. */
fmi3Status rc3_fail(Instance *inst, const char *fmt, ...);

const char *rc3_mode_name(int m);

#define CHECK(c, func, allowed)                                                          \
    Instance *inst = (Instance *)(c);                                                    \
    do {                                                                                 \
        if (!rc_is_live(c)) {                                                            \
            rc_report_dead(c, func);                                                     \
            return fmi3Error;                                                            \
        }                                                                                \
        if (!(inst->m.d.mode & (allowed))) {                                             \
            if (inst->m.d.mode == MODE_ERROR)                                            \
                return rc3_fail(inst, "%s: not allowed after an error (call fmi3Reset)", func); \
            return rc3_fail(inst, "%s: not allowed in state %s", func, rc3_mode_name(inst->m.d.mode)); \
        }                                                                                \
    } while (0)

#define GET_MODES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED | MODE_ERROR)
#define SET_MODES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE)
#define LIVE_MODES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED)


#endif
