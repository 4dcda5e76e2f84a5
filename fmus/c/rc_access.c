/*
 * Reading and writing the Real (Float64) variables of a rotorcosim component,
 * with the checks every FMI version needs (bounds, fixed parameters, outputs,
 * states after initialization), and the FMU state: a plain copy of Dyn and
 * its serialized form. Messages start with the calling API function's name.
 */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rc_model.h"

#define STATE_MAGIC 0x52435354u /* "RCST" */

typedef struct {
    unsigned magic;
    unsigned size;
    char guid[64];
} StateHeader;

int rc_get_reals(Model *m, const char *api, const unsigned vr[], size_t n, double value[]) {
    size_t i;
    if (n == 0) return 0;
    if (!vr || !value) return rc_msg(m, "%s: vr or value is NULL", api);
    for (i = 0; i < n; i++) {
        unsigned r = vr[i];
        if (r >= N_REAL_VR) return rc_msg(m, "%s: unknown value reference %u", api, r);
        if (r >= VR_Y && r < VR_X && rc_outputs(m)) {
            char why[sizeof m->msg];
            memcpy(why, m->msg, sizeof why);
            return rc_msg(m, "%s: %s", api, why);
        }
        if (r < VR_U) value[i] = m->d.p[r - VR_P];
        else if (r < VR_Y) value[i] = m->d.u[r - VR_U];
        else if (r < VR_X) value[i] = m->y[r - VR_Y];
        else if (r < VR_XD) value[i] = m->d.x[r - VR_X];
        else value[i] = m->d.xd[r - VR_XD];
    }
    return 0;
}

int rc_get_output_derivatives(Model *m, const char *api, const unsigned vr[], size_t n, const int order[],
                              double value[]) {
    size_t i;
    int nonsmooth = 0;
    double ydot[PAD(N_Y)];
    if (n == 0) return 0;
    if (!vr || !order || !value) return rc_msg(m, "%s: NULL argument", api);
    for (i = 0; i < n; i++) {
        if (vr[i] < VR_Y || vr[i] >= VR_X) return rc_msg(m, "%s: value reference %u is not an output", api, vr[i]);
        if (order[i] != 1)
            return rc_msg(m, "%s: %s: only order 1 is provided (maxOutputDerivativeOrder=1), found %d", api,
                           rc_vr_name(vr[i]), order[i]);
    }
    if (rc_output_derivatives(m, ydot)) {
        char why[sizeof m->msg];
        memcpy(why, m->msg, sizeof why);
        return rc_msg(m, "%s: %s", api, why);
    }
    for (i = 0; i < n; i++) {
        value[i] = ydot[vr[i] - VR_Y];
        if (!isfinite(value[i])) {
            /* a kink of the equations (e.g. a distance at exactly zero): no derivative exists */
            value[i] = 0.0;
            if (!nonsmooth++)
                rc_msg(m, "%s: d(%s)/dt is not defined at t=%g (nonsmooth point of the equations); 0 returned",
                        api, rc_vr_name(vr[i]), m->d.t);
        }
    }
    return nonsmooth ? 1 : 0;
}

int rc_check_real(Model *m, const char *api, const char *restore, unsigned r, double v) {
    int mode = m->d.mode;
    if (r >= N_REAL_VR) return rc_msg(m, "%s: unknown value reference %u", api, r);
    if (!isfinite(v)) return rc_msg(m, "%s: %s: expected a finite value, found %g", api, rc_vr_name(r), v);
    if (r >= VR_Y && r < VR_X) return rc_msg(m, "%s: %s is an output and cannot be set", api, rc_vr_name(r));
    if (r < VR_U) {
        double lo = P_MIN[r - VR_P], hi = P_MAX[r - VR_P];
        if (mode == MODE_STEP_COMPLETE && !P_TUNABLE[r - VR_P])
            return rc_msg(m, "%s: parameter %s is fixed and cannot change after initialization", api,
                           rc_vr_name(r));
        if (v < lo || v > hi)
            return rc_msg(m, "%s: %s: expected a value in [%g, %g], found %g", api, rc_vr_name(r), lo, hi, v);
    }
    if (r >= VR_X && mode == MODE_STEP_COMPLETE)
        return rc_msg(m, "%s: state %s can only be set before initialization ends "
                          "(use %s to restore a state)", api, rc_vr_name(r), restore);
    return 0;
}

void rc_apply_real(Model *m, unsigned r, double v, int reset_du) {
    if (r < VR_U) m->d.p[r - VR_P] = v;
    else if (r < VR_Y) {
        m->d.u[r - VR_U] = v;
        if (reset_du) m->d.du[r - VR_U] = 0.0;
    }
    else if (r < VR_XD) m->d.x[r - VR_X] = v;
    else m->d.xd[r - VR_XD] = v;
    m->y_valid = 0;
}

int rc_set_reals(Model *m, const char *api, const char *restore, const unsigned vr[], size_t n,
                 const double value[]) {
    size_t i;
    if (n == 0) return 0;
    if (!vr || !value) return rc_msg(m, "%s: vr or value is NULL", api);
    /* check everything first: a rejected call changes nothing */
    for (i = 0; i < n; i++)
        if (rc_check_real(m, api, restore, vr[i], value[i])) return -1;
    for (i = 0; i < n; i++) rc_apply_real(m, vr[i], value[i], 1);
    m->y_valid = 0;
    return 0;
}

int rc_state_get(Model *m, const char *api, void **state) {
    Dyn *s;
    if (!state) return rc_msg(m, "%s: FMUstate is NULL", api);
    s = (Dyn *)(*state);
    if (!s) {
        s = (Dyn *)malloc(sizeof(Dyn));
        if (!s) return rc_msg(m, "%s: out of memory", api);
    }
    *s = m->d;
    *state = s;
    return 0;
}

int rc_state_set(Model *m, const char *api, const void *state) {
    if (!state) return rc_msg(m, "%s: FMUstate is NULL", api);
    m->d = *(const Dyn *)state;
    m->y_valid = 0;
    return 0;
}

size_t rc_serialized_size(void) { return sizeof(StateHeader) + sizeof(Dyn); }

int rc_serialize(Model *m, const char *api, const void *state, unsigned char out[], size_t size) {
    StateHeader h;
    if (!state || !out) return rc_msg(m, "%s: NULL argument", api);
    if (size < rc_serialized_size())
        return rc_msg(m, "%s: buffer of %zu bytes, expected %zu", api, size, rc_serialized_size());
    memset(&h, 0, sizeof h);
    h.magic = STATE_MAGIC;
    h.size = (unsigned)sizeof(Dyn);
    strncpy(h.guid, MODEL_GUID, sizeof h.guid - 1);
    memcpy(out, &h, sizeof h);
    memcpy(out + sizeof h, state, sizeof(Dyn));
    return 0;
}

int rc_deserialize(Model *m, const char *api, const unsigned char in[], size_t size, void **state) {
    StateHeader h;
    Dyn *s;
    if (!in || !state) return rc_msg(m, "%s: NULL argument", api);
    if (size != rc_serialized_size())
        return rc_msg(m, "%s: expected %zu bytes, found %zu", api, rc_serialized_size(), size);
    memcpy(&h, in, sizeof h);
    if (h.magic != STATE_MAGIC || h.size != sizeof(Dyn) || strncmp(h.guid, MODEL_GUID, sizeof h.guid - 1))
        return rc_msg(m, "%s: the state was not serialized by this FMU (%s)", api, MODEL_GUID);
    s = (Dyn *)(*state);
    if (!s) {
        s = (Dyn *)malloc(sizeof(Dyn));
        if (!s) return rc_msg(m, "%s: out of memory", api);
    }
    memcpy(s, in + sizeof h, sizeof(Dyn));
    *state = s;
    return 0;
}
