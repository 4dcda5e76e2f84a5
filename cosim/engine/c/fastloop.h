/*
 * Compiled inner loop of the co-simulation master.
 *
 * The loop runs a *program*: a flat table of operations on FMI 2.0
 * Co-Simulation instances (fmi2SetReal, fmi2SetRealInputDerivatives,
 * fmi2DoStep, fmi2GetReal, or a pure value copy), grouped by phase. One
 * communication step k runs the step operations of phase k % period; a
 * refresh at point k runs the refresh operations of phase k % period, and
 * recording a row at point k first runs the record operations of phase
 * k % period. All values live in one double array (the value pool); value
 * copies along connections are entries of a copy table executed before or
 * after an operation's FMI call. The Python side (rotorcosim.cosim.fastpath)
 * builds every table, owns all memory, and interprets the very same tables
 * in pure Python as the reference: both engines must give bit-identical
 * results.
 *
 * Time: master time is integer ticks. The float time of communication point
 * k is
 *
 *     t_k = (double)(t0 + k * dt) / (double)ticks_per_second
 *
 * computed from the integer tick count at every step (never accumulated).
 * The integer is converted exactly as long as t0 + k * dt <= 2^53, which the
 * Python side checks, so t_k is the correctly rounded quotient -- the same
 * double as Python's (t0 + k * dt) / ticks_per_second.
 *
 * Arithmetic of a copy (no FMA contraction: compiled with -ffp-contract=off;
 * every expression is evaluated left to right exactly as written, which is
 * also the evaluation order of the Python expressions it mirrors):
 *
 *     RC_COPY_PLAIN   v[dst] = v[src]
 *     RC_COPY_AFFINE  v[dst] = v[src] * a + b
 *     RC_COPY_DIFF    v[dst] = (v[src] - v[aux]) * a
 *     RC_COPY_SLOPE   v[dst] = v[flag] != 0 ? (v[src] - v[aux]) * a * b / c : 0
 *     RC_COPY_EXTRAP  v[dst] = v[flag] != 0 ? v[src] * a + b + v[aux] * c : v[src] * a + b
 *     RC_COPY_CONST   v[dst] = a
 *
 * SLOPE and EXTRAP are the master's input extrapolation: with a the
 * connection factor, b = ticks_per_second and c = the source's step in
 * ticks, SLOPE is the backward difference of the source over its last step;
 * EXTRAP adds slope * (t - t_source) (c = that time difference in seconds)
 * to the connection value. v[flag] is nonzero once the source has two
 * values read at distinct points.
 *
 * Status handling: fmi2Warning is counted and logged (and, with
 * stop_on_warning, the run returns at the end of that step); fmi2Discard,
 * fmi2Error, fmi2Fatal (and fmi2Pending) stop the run at once, the failing
 * operation is reported in `error`, and k is left at the failed step.
 * Record operations ignore warnings (an observer reading values does not
 * report them); a record operation that fails stops the run like any other.
 */
#ifndef ROTORCOSIM_FASTLOOP_H
#define ROTORCOSIM_FASTLOOP_H

#include <stdint.h>
#include "fmi2FunctionTypes.h"

/* bumped whenever a struct or a signature below changes; checked by the Python side */
#define RC_FASTLOOP_ABI 2

/* operation kinds; every op runs copies [copy_begin, copy_mid), its FMI call, then
   copies [copy_mid, copy_end) if the call returned < fmi2Discard */
enum {
    RC_OP_SET = 0,      /* fmi2SetReal(vrs + vr, n, values + val) */
    RC_OP_SET_DER = 1,  /* fmi2SetRealInputDerivatives(vrs + vr, n, orders, values + val) */
    RC_OP_STEP = 2,     /* fmi2DoStep(t_k, h, fmi2True) */
    RC_OP_GET = 3,      /* fmi2GetReal(vrs + vr, n, values + val) */
    RC_OP_COPY = 4      /* no FMI call (copies only) */
};

/* copy modes */
enum {
    RC_COPY_PLAIN = 0, RC_COPY_AFFINE = 1, RC_COPY_DIFF = 2, RC_COPY_SLOPE = 3,
    RC_COPY_EXTRAP = 4, RC_COPY_CONST = 5
};

/* why rc_run returned */
enum {
    RC_DONE = 0,          /* reached k_end */
    RC_BUFFER_FULL = 1,   /* the observer buffer is full: flush it and call again */
    RC_ERROR = 2,         /* an FMI call returned >= fmi2Discard; see error */
    RC_WARNING = 3,       /* a step produced warnings (stop_on_warning); see log */
    RC_FAILED = 4         /* the engine stopped on an error before; it does not run again */
};

typedef struct {
    fmi2Component component;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2SetRealInputDerivativesTYPE *set_real_input_derivatives; /* NULL if unused */
} rc_slot;

typedef struct {
    int32_t kind;
    int32_t slot;
    int32_t n;            /* number of values passed to the FMI call */
    int32_t vr;           /* offset into vrs */
    int32_t val;          /* offset into values */
    int32_t copy_begin;   /* copies [copy_begin, copy_mid) run before the call */
    int32_t copy_mid;     /* copies [copy_mid, copy_end) run after a successful call */
    int32_t copy_end;
    int32_t tick_offset;  /* a status is reported at point k + tick_offset */
    int32_t function;     /* FMI function code for reports (the kind, by default) */
    double h;             /* communication step size of RC_OP_STEP (s) */
} rc_op;

typedef struct {
    int32_t mode;
    int32_t dst;
    int32_t src;
    int32_t aux;
    int32_t flag;         /* pool index of the history flag (SLOPE, EXTRAP) */
    int32_t reserved;
    double a;
    double b;
    double c;
} rc_copy;

typedef struct {
    int32_t slot;
    int32_t op;           /* index into ops */
    int32_t function;     /* the op's function code */
    int32_t status;       /* fmi2Status */
    int64_t k;            /* communication point the status belongs to */
} rc_report;

typedef struct {
    /* program (read only while running) */
    int32_t n_slots;
    int32_t period;
    rc_slot *slots;
    rc_op *ops;
    rc_copy *copies;
    int32_t *phase_begin;   /* step ops of phase r: [phase_begin[r], phase_end[r]) */
    int32_t *phase_end;
    int32_t *refresh_begin; /* refresh ops of phase r */
    int32_t *refresh_end;
    int32_t *record_begin;  /* ops run before a row of phase r is recorded */
    int32_t *record_end;
    fmi2ValueReference *vrs;
    fmi2Integer *orders;    /* all ones, at least as long as the longest SET_DER */
    double *values;         /* the value pool */
    int64_t t0;             /* ticks of communication point 0 */
    int64_t dt;             /* ticks per communication step */
    int64_t ticks_per_second;
    /* observers */
    int32_t n_obs;
    int32_t stop_on_warning;
    int32_t *obs;           /* pool indices recorded in a row */
    int64_t decimation;     /* record point k when k % decimation == 0 (0: never) */
    int64_t buf_rows;       /* capacity of buf in rows */
    int64_t rows;           /* rows written since the last flush */
    double *buf;            /* buf_rows x n_obs, row-major */
    int64_t *buf_k;         /* communication point of each row */
    /* state */
    int64_t k;              /* current communication point */
    int64_t n_warnings;     /* warnings seen in total */
    int32_t log_capacity;
    int32_t log_count;      /* warnings logged since the log was last drained */
    rc_report *log;
    rc_report error;        /* the failure that stopped the run (status 0 if none) */
    int32_t failed;
    int32_t reserved;
} rc_engine;

int rc_abi_version(void);
int32_t rc_sizeof_engine(void);
/* Run communication steps from e->k up to k_end; the row of point k_end itself is
   recorded only if record_end is nonzero (the caller records it later otherwise). */
int rc_run(rc_engine *e, int64_t k_end, int32_t record_end);
/* Run the refresh ops of phase e->k % period at the current point e->k. */
int rc_refresh(rc_engine *e);
/* Run the record ops of the current point, then write one observer row:
   1 if written, 0 if the buffer is full, -1 if a record op failed (see error). */
int rc_record(rc_engine *e);

#endif
