/*
 * The numerics shared by the FMI 2.0 and FMI 3.0 wrappers of rotorcosim
 * components: the simulation state, output evaluation, the integrators
 * (explicit one-step map or Newton on the implicit residual with an LU
 * solve) and the clocked discrete update. Nothing here knows FMI.
 *
 * The per-model header "model_config.h" gives sizes, value-reference layout,
 * start values, variable names and the names of the generated (CasADi)
 * functions:
 *
 *   RC_STEP  one integrator substep   x1 = step(t, x, xd, u, du, p, h)   (explicit)
 *   RC_STEP_QUIET  (RC_HAS_QUIET) the substep with the dormant laws zero, and the
 *            number of its stages at which a law's guard is not negative
 *                                     (x1, engaged) = step_quiet(t, x, xd, u, du, p, h)
 *   RC_RES   implicit residual        r  = res(t, x0, x1, xd, u, du, p, h)
 *   RC_JAC   its Jacobian d r / d x1 (dense, column-major)
 *   RC_OUT   outputs                  y  = out(t, x, xd, u, p)
 *   RC_DOUT  output time derivatives  dy = dout(t, x, xd, u, du, p)
 *   RC_UPD   discrete update          xd = upd(t, x, xd, u, p)   at clock ticks
 *
 * Value references of the Real (Float64) variables: parameters [0, N_P),
 * inputs, outputs, continuous states, discrete states follow contiguously
 * (offsets VR_*).
 */
#ifndef RC_MODEL_H
#define RC_MODEL_H

#include <stddef.h>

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

typedef enum {
    MODE_INSTANTIATED = 1,
    MODE_INITIALIZATION = 2,
    MODE_STEP_COMPLETE = 4,
    MODE_TERMINATED = 8,
    MODE_ERROR = 16,
    MODE_CONFIGURATION = 32
} Mode;

#define ANY_MODE (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED | \
                  MODE_ERROR | MODE_CONFIGURATION)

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

/* One model instance: its state, its outputs and the CasADi work memory. */
typedef struct {
    Dyn d;
    double y[PAD(N_Y)];
    int y_valid;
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
    char msg[900]; /* why the last call returned nonzero */
} Model;

/* Start values of everything; mode MODE_INSTANTIATED. */
void rc_set_defaults(Model *m);

/* Name of a Real value reference ("?" when out of range). */
const char *rc_vr_name(unsigned vr);

/* Write a printf-style message into m->msg; returns -1 (the error return of the rc_ functions). */
int rc_msg(Model *m, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Make m->y the outputs at the current time and inputs; 0 on success. */
int rc_outputs(Model *m);

/* dy/dt of every output at the current time, inputs moving at m->d.du
 * (ydot has N_Y entries); 0 on success. */
int rc_output_derivatives(Model *m, double *ydot);

/* Checks and clock set-up when initialization ends; 0 on success. */
int rc_exit_initialization(Model *m);

/* Advance from the communication point t0 (the caller checked it against
 * m->d.t) by h; inputs are extrapolated with m->d.du. 0 on success; on
 * failure the message is in m->msg (``api`` names the calling function). */
int rc_do_step(Model *m, double t0, double h, const char *api);

/* --- rc_access.c: variables and FMU state; messages start with ``api`` --- */

/* Real values by value reference (outputs evaluated on demand). */
int rc_get_reals(Model *m, const char *api, const unsigned vr[], size_t n, double value[]);

/* Set Real values: all checked first (bounds, fixed parameters after
 * initialization, no outputs, states only before initialization ends, where
 * ``restore`` names the state-restoring function); a rejected call changes
 * nothing. Setting an input resets its derivative to zero. */
int rc_set_reals(Model *m, const char *api, const char *restore, const unsigned vr[], size_t n,
                 const double value[]);

/* The two halves of rc_set_reals for one value: the check (0 when allowed),
 * then the assignment (an input's derivative is zeroed when reset_du). */
int rc_check_real(Model *m, const char *api, const char *restore, unsigned vr, double v);
void rc_apply_real(Model *m, unsigned vr, double v, int reset_du);

/* First-order output derivatives by value reference: 0 on success, -1 on
 * error, 1 when some derivative does not exist (nonsmooth point; 0 is
 * returned for it and m->msg says which). */
int rc_get_output_derivatives(Model *m, const char *api, const unsigned vr[], size_t n, const int order[],
                              double value[]);

/* FMU state: copy m->d into *state (allocated when NULL) / back from state. */
int rc_state_get(Model *m, const char *api, void **state);
int rc_state_set(Model *m, const char *api, const void *state);

/* Serialized FMU state: a header (magic, size, GUID) followed by Dyn. */
size_t rc_serialized_size(void);
int rc_serialize(Model *m, const char *api, const void *state, unsigned char out[], size_t size);
int rc_deserialize(Model *m, const char *api, const unsigned char in[], size_t size, void **state);

#endif
