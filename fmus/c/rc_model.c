/*
 * Output evaluation, integrators and the clocked discrete update of a
 * rotorcosim component (see rc_model.h). The FMI wrappers call these and turn
 * a nonzero return into an FMI error carrying m->msg.
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "rc_model.h"

int rc_msg(Model *m, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m->msg, sizeof m->msg, fmt, ap);
    va_end(ap);
    return -1;
}

const char *rc_vr_name(unsigned vr) {
    return vr < N_REAL_VR ? REAL_NAMES[vr] : "?";
}

void rc_set_defaults(Model *m) {
    int i;
    memset(&m->d, 0, sizeof m->d);
    for (i = 0; i < N_P; i++) m->d.p[i] = P_START[i];
    for (i = 0; i < N_U; i++) m->d.u[i] = U_START[i];
    for (i = 0; i < N_X; i++) m->d.x[i] = X_START[i];
    for (i = 0; i < N_XD; i++) m->d.xd[i] = XD_START[i];
    m->d.n_substeps = N_SUBSTEPS_DEFAULT;
    m->d.mode = MODE_INSTANTIATED;
    m->y_valid = 0;
}

int rc_outputs(Model *m) {
    double t = m->d.t;
    if (m->y_valid) return 0;
    m->arg[0] = &t;
    m->arg[1] = m->d.x;
    m->arg[2] = m->d.xd;
    m->arg[3] = m->d.u;
    m->arg[4] = m->d.p;
    m->res[0] = m->y;
    if (RC_OUT(m->arg, m->res, m->iw, m->w, 0)) return rc_msg(m, "output evaluation failed at t=%g", t);
    m->y_valid = 1;
    return 0;
}

int rc_output_derivatives(Model *m, double *ydot) {
    double t = m->d.t;
    m->arg[0] = &t;
    m->arg[1] = m->d.x;
    m->arg[2] = m->d.xd;
    m->arg[3] = m->d.u;
    m->arg[4] = m->d.du;
    m->arg[5] = m->d.p;
    m->res[0] = ydot;
    if (RC_DOUT(m->arg, m->res, m->iw, m->w, 0))
        return rc_msg(m, "output derivative evaluation failed at t=%g", t);
    return 0;
}

static void stage_inputs(Model *m, double tau) {
    int i;
    for (i = 0; i < N_U; i++) m->ustage[i] = m->d.u[i] + m->d.du[i] * tau;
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

/* One Newton-solved implicit substep from t to t + h. */
static int substep(Model *m, double t, double h, double t0) {
    int it, i;
    double hh = h, err = 0.0;
    stage_inputs(m, t - t0);
    memcpy(m->xnew, m->d.x, sizeof(double) * N_X);
    for (it = 0; it < RC_NEWTON_MAX_ITER; it++) {
        m->arg[0] = &t; m->arg[1] = m->d.x; m->arg[2] = m->xnew;
        m->arg[3] = m->d.xd; m->arg[4] = m->ustage; m->arg[5] = m->d.du;
        m->arg[6] = m->d.p; m->arg[7] = &hh;
        m->res[0] = m->rhs;
        if (RC_RES(m->arg, m->res, m->iw, m->w, 0)) return rc_msg(m, "residual evaluation failed at t=%g", t);
        m->res[0] = m->jac;
        if (RC_JAC(m->arg, m->res, m->iw, m->w, 0)) return rc_msg(m, "Jacobian evaluation failed at t=%g", t);
        if (lu_solve(m->jac, m->rhs, m->piv, N_X))
            return rc_msg(m, "implicit step: singular Newton matrix at t=%g", t);
        err = 0.0;
        for (i = 0; i < N_X; i++) {
            double e;
            m->xnew[i] -= m->rhs[i];
            e = fabs(m->rhs[i]) / (RC_NEWTON_ATOL * X_NOMINAL[i] + RC_NEWTON_RTOL * fabs(m->xnew[i]));
            if (!(e <= err)) err = e; /* also catches NaN */
        }
        if (err <= 1.0) {
            memcpy(m->d.x, m->xnew, sizeof(double) * N_X);
            return 0;
        }
    }
    return rc_msg(m, "implicit step: Newton did not converge in %d iterations at t=%g "
                      "(scaled correction %g); reduce the step or increase n_substeps",
                   RC_NEWTON_MAX_ITER, t, err);
}
#else
#if RC_HAS_QUIET
/* Whether every guard of the dormant laws is negative at the start of a substep. */
static int quiet_start(Model *m, double t) {
    double g[PAD(RC_N_GUARD)];
    int i;
    m->arg[0] = &t; m->arg[1] = m->d.x; m->arg[2] = m->d.xd;
    m->arg[3] = m->ustage; m->arg[4] = m->d.p;
    m->res[0] = g;
    if (RC_GUARD(m->arg, m->res, m->iw, m->w, 0)) return 0;
    for (i = 0; i < RC_N_GUARD; i++)
        if (!(g[i] < 0.0)) return 0;
    return 1;
}
#endif

static void step_args(Model *m, double *tt, double *hh, double *xnew) {
    m->arg[0] = tt; m->arg[1] = m->d.x; m->arg[2] = m->d.xd;
    m->arg[3] = m->ustage; m->arg[4] = m->d.du; m->arg[5] = m->d.p;
    m->arg[6] = hh;
    m->res[0] = xnew;
}

#if RC_HAS_QUIET
/* The RK4 substep without the dormant laws from t to t + h, taken (*taken = 1) only if
   no guard is non-negative at any of its stages; the inputs are staged at t already. */
static int quiet_substep(Model *m, double t, double h, int *taken) {
    double hh = h, tt = t, engaged = 1.0;
    double xnew[PAD(N_X)];
    int failed;
    *taken = 0;
    step_args(m, &tt, &hh, xnew);
    m->res[1] = &engaged;
    failed = RC_STEP_QUIET(m->arg, m->res, m->iw, m->w, 0);
    m->res[1] = 0;
    if (failed) return rc_msg(m, "step evaluation failed at t=%g", t);
    if (engaged == 0.0) {
        memcpy(m->d.x, xnew, sizeof(double) * N_X);
        *taken = 1;
    }
    return 0;
}
#endif

/* One explicit substep from t to t + h (inputs extrapolated from t0). With dormant laws
   (RC_HAS_QUIET), where their guards are negative at the start the substep without them
   comes first; it counts the RK4 stages at which a guard is not negative, and only then
   is the full substep evaluated. */
static int substep(Model *m, double t, double h, double t0) {
    double hh = h, tt = t;
    double xnew[PAD(N_X)];
    stage_inputs(m, t - t0);
#if RC_HAS_QUIET
    if (quiet_start(m, t)) {
        int taken;
        if (quiet_substep(m, t, h, &taken)) return -1;
        if (taken) return 0;
    }
#endif
    step_args(m, &tt, &hh, xnew);
    if (RC_STEP(m->arg, m->res, m->iw, m->w, 0)) return rc_msg(m, "step evaluation failed at t=%g", t);
    memcpy(m->d.x, xnew, sizeof(double) * N_X);
    return 0;
}
#endif

/* equal substeps, none longer than hmax, over len from ta */
static int fine_steps(Model *m, double ta, double len, double t0, double hmax) {
    double h;
    long n, i;
    n = (long)ceil(len / hmax - 1e-9);
    if (n < 1) n = 1;
    h = len / (double)n;
    for (i = 0; i < n; i++)
        if (substep(m, ta + (double)i * h, h, t0)) return -1;
    return 0;
}

/* From ta to tb. With a quiet step longer than the substep (RC_QUIET_SUBSTEPS), the
   interval is cut into quiet segments: a segment whose dormant laws stay dormant at every
   stage of one RK4 step over it is that step; any other segment is taken in substeps. */
static int integrate(Model *m, double ta, double tb, double t0, double hmax, double hquiet) {
    double len = tb - ta;
    if (N_X == 0 || len <= 0.0) return 0;
#if RC_HAS_QUIET && !RC_IMPLICIT
    if (hquiet > hmax) {
        long n = (long)ceil(len / hquiet - 1e-9), i;
        double hs;
        if (n < 1) n = 1;
        hs = len / (double)n;
        for (i = 0; i < n; i++) {
            double a = ta + (double)i * hs;
            int taken = 0;
            stage_inputs(m, a - t0);
            if (quiet_start(m, a) && quiet_substep(m, a, hs, &taken)) return -1;
            if (!taken && fine_steps(m, a, hs, t0, hmax)) return -1;
        }
        return 0;
    }
#else
    (void)hquiet;
#endif
    return fine_steps(m, ta, len, t0, hmax);
}

#if HAS_CLOCK
static double sample_period(const Model *m) { return m->d.p[CLOCK_PARAM]; }

static void discrete_update(Model *m, double t, double t0) {
    double xdn[PAD(N_XD)];
    stage_inputs(m, t - t0);
    m->arg[0] = &t; m->arg[1] = m->d.x; m->arg[2] = m->d.xd;
    m->arg[3] = m->ustage; m->arg[4] = m->d.p;
    m->res[0] = xdn;
    RC_UPD(m->arg, m->res, m->iw, m->w, 0);
    memcpy(m->d.xd, xdn, sizeof(double) * N_XD);
}
#endif

/* A state became non-finite: name the first such state variable (model order) and the
   parameter or input of largest magnitude, the usual cause when it is extreme. */
static int non_finite_state(Model *m, const char *api, double t0, double t1) {
    int j = 0, k, big = -1;
    double vbig = -1.0, v;
    while (j < N_X - 1 && isfinite(m->d.x[j])) j++;
    for (k = 0; k < N_P + N_U; k++) {
        v = k < N_P ? m->d.p[k] : m->d.u[k - N_P];
        if (fabs(v) > vbig) { vbig = fabs(v); big = k; }
    }
    if (big < 0)
        return rc_msg(m, "%s: the state became non-finite in [%g, %g]: first non-finite state "
                       "%s = %g; the step is too large for this model", api, t0, t1,
                       rc_vr_name((unsigned)(VR_X + j)), m->d.x[j]);
    v = big < N_P ? m->d.p[big] : m->d.u[big - N_P];
    return rc_msg(m, "%s: the state became non-finite in [%g, %g]: first non-finite state "
                   "%s = %g; largest parameter or input: %s = %g (an extreme value there "
                   "overflows the model; with sensible values the step is too large)", api, t0,
                   t1, rc_vr_name((unsigned)(VR_X + j)), m->d.x[j], rc_vr_name((unsigned)big), v);
}

int rc_exit_initialization(Model *m) {
#if HAS_CLOCK
    double Ts = sample_period(m);
    if (!(Ts > 0.0) || !isfinite(Ts))
        return rc_msg(m, "sample period %s must be > 0, found %g", REAL_NAMES[VR_P + CLOCK_PARAM], Ts);
    m->d.next_tick = (long long)ceil(m->d.t / Ts - 1e-9);
#endif
    m->y_valid = 0;
    return 0;
}

int rc_do_step(Model *m, double t0, double h, const char *api) {
    double t1 = t0 + h, t = t0, hmax, hquiet = 0.0;
    int i, s = 0;
    hmax = h / (double)m->d.n_substeps;
    if (RC_MAX_STEP > 0.0 && hmax > RC_MAX_STEP) hmax = RC_MAX_STEP;
    if (RC_QUIET_SUBSTEPS > 0) {
        hquiet = h / (double)RC_QUIET_SUBSTEPS;
        if (RC_MAX_STEP > 0.0 && hquiet > RC_MAX_STEP) hquiet = RC_MAX_STEP;
    }
#if HAS_CLOCK
    {
        double Ts = sample_period(m);
        while (t < t1 && s == 0) {
            double tk = (double)m->d.next_tick * Ts, seg;
            if (t >= tk - 1e-9 * Ts) {
                discrete_update(m, t, t0);
                m->d.next_tick++;
                tk = (double)m->d.next_tick * Ts;
            }
            seg = tk < t1 - 1e-9 * Ts ? tk : t1;
            s = integrate(m, t, seg, t0, hmax, hquiet);
            t = seg;
        }
    }
#else
    s = integrate(m, t, t1, t0, hmax, hquiet);
#endif
    if (s) return s;
    if (!all_finite(m->d.x, N_X))
        return non_finite_state(m, api, t0, t1);
    for (i = 0; i < N_U; i++) m->d.u[i] += m->d.du[i] * h;
    m->d.t = t1;
    m->y_valid = 0;
    return 0;
}
