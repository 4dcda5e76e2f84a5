/*
 * The FMI 2.0 instance of a rotorcosim component, shared by fmi2_wrapper.c (the
 * API) and fmi2_unsupported.c (the calls it does not provide).
 */
#ifndef FMI2_INSTANCE_H
#define FMI2_INSTANCE_H

#include "fmi2Functions.h"
#include "rc_model.h"

#define INSTANCE_MAGIC 0x52434649u /* "RCFI" */

typedef struct Instance {
    unsigned magic;
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on;
    Model m;
} Instance;

/* Log an error through the instance's logger and return fmi2Error. */
fmi2Status rc2_fail(Instance *inst, const char *fmt, ...);

const char *rc2_mode_name(int m);

/* Validate the instance pointer and the current mode. */
#define CHECK(c, func, allowed)                                                        \
    Instance *inst = (Instance *)(c);                                                  \
    do {                                                                               \
        if (!rc_is_live(c)) {                                                          \
            rc_report_dead(c, func);                                                   \
            return fmi2Error;                                                          \
        }                                                                              \
        if (!(inst->m.d.mode & (allowed))) {                                           \
            if (inst->m.d.mode == MODE_ERROR)                                          \
                return rc2_fail(inst, "%s: not allowed after an error (call fmi2Reset)", func); \
            return rc2_fail(inst, "%s: not allowed in state %s", func, rc2_mode_name(inst->m.d.mode)); \
        }                                                                              \
    } while (0)

#endif
