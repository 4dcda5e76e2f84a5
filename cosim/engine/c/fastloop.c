/*
 * Compiled inner loop of the co-simulation master; see fastloop.h for the
 * program model, the time formula and the status rules. The pure-Python
 * twin in rotorcosim/cosim/fastpath.py implements the same semantics line by
 * line; keep the two in step.
 */
#include <stddef.h>
#include "fastloop.h"

int rc_abi_version(void) { return RC_FASTLOOP_ABI; }

int32_t rc_sizeof_engine(void) { return (int32_t)sizeof(rc_engine); }

static void run_copies(double *v, const rc_copy *c, int32_t begin, int32_t end) {
    int32_t i;
    for (i = begin; i < end; i++) {
        const rc_copy *p = c + i;
        double x;
        switch (p->mode) {
        case RC_COPY_PLAIN:
            v[p->dst] = v[p->src];
            break;
        case RC_COPY_AFFINE:
            v[p->dst] = v[p->src] * p->a + p->b;
            break;
        case RC_COPY_DIFF:
            v[p->dst] = (v[p->src] - v[p->aux]) * p->a;
            break;
        case RC_COPY_SLOPE:
            if (v[p->flag] != 0.0) v[p->dst] = (v[p->src] - v[p->aux]) * p->a * p->b / p->c;
            else v[p->dst] = 0.0;
            break;
        case RC_COPY_EXTRAP:
            x = v[p->src] * p->a + p->b;
            if (v[p->flag] != 0.0) x = x + v[p->aux] * p->c;
            v[p->dst] = x;
            break;
        default: /* RC_COPY_CONST */
            v[p->dst] = p->a;
            break;
        }
    }
}

/* One operation at time t; returns the fmi2Status. Copies [copy_begin, copy_mid) run
 * before the FMI call, [copy_mid, copy_end) after it if it returned < fmi2Discard. */
static int exec_op(rc_engine *e, const rc_op *op, double t) {
    const rc_slot *s = e->slots + op->slot;
    double *v = e->values;
    int st;
    run_copies(v, e->copies, op->copy_begin, op->copy_mid);
    switch (op->kind) {
    case RC_OP_SET:
        st = (int)s->set_real(s->component, e->vrs + op->vr, (size_t)op->n, v + op->val);
        break;
    case RC_OP_SET_DER:
        st = (int)s->set_real_input_derivatives(s->component, e->vrs + op->vr, (size_t)op->n,
                                                e->orders, v + op->val);
        break;
    case RC_OP_STEP:
        st = (int)s->do_step(s->component, t, op->h, fmi2True);
        break;
    case RC_OP_GET:
        st = (int)s->get_real(s->component, e->vrs + op->vr, (size_t)op->n, v + op->val);
        break;
    default: /* RC_OP_COPY */
        st = fmi2OK;
        break;
    }
    if (st < fmi2Discard) run_copies(v, e->copies, op->copy_mid, op->copy_end);
    return st;
}

static void report(rc_report *r, const rc_op *op, int32_t index, int status, int64_t k) {
    r->slot = op->slot;
    r->op = index;
    r->function = op->function;
    r->status = status;
    r->k = k + op->tick_offset;
}

/* Run ops [begin, end) at point k; 0 if all passed (warnings logged unless `quiet`),
 * else the failing status. */
static int run_ops(rc_engine *e, int32_t begin, int32_t end, int64_t k, int *warned, int quiet) {
    int32_t i;
    double t = (double)(e->t0 + k * e->dt) / (double)e->ticks_per_second;
    for (i = begin; i < end; i++) {
        const rc_op *op = e->ops + i;
        int st = exec_op(e, op, t);
        if (st == fmi2OK) continue;
        if (st == fmi2Warning) {
            if (quiet) continue;
            e->n_warnings++;
            if (e->log_count < e->log_capacity) report(e->log + e->log_count++, op, i, st, k);
            *warned = 1;
            continue;
        }
        report(&e->error, op, i, st, k);
        e->failed = 1;
        return st;
    }
    return 0;
}

int rc_record(rc_engine *e) {
    int32_t j, r;
    int warned = 0;
    double *row;
    if (e->failed) return -1;
    if (e->rows >= e->buf_rows) return 0;
    r = (int32_t)(e->k % e->period);
    if (run_ops(e, e->record_begin[r], e->record_end[r], e->k, &warned, 1)) return -1;
    row = e->buf + e->rows * (int64_t)e->n_obs;
    for (j = 0; j < e->n_obs; j++) row[j] = e->values[e->obs[j]];
    e->buf_k[e->rows] = e->k;
    e->rows++;
    return 1;
}

int rc_refresh(rc_engine *e) {
    int warned = 0;
    int32_t r;
    if (e->failed) return RC_FAILED;
    r = (int32_t)(e->k % e->period);
    if (run_ops(e, e->refresh_begin[r], e->refresh_end[r], e->k, &warned, 0)) return RC_ERROR;
    return warned && e->stop_on_warning ? RC_WARNING : RC_DONE;
}

int rc_run(rc_engine *e, int64_t k_end, int32_t record_end) {
    const int64_t dec = e->decimation;
    if (e->failed) return RC_FAILED;
    if (dec > 0 && e->rows >= e->buf_rows && e->k < k_end) return RC_BUFFER_FULL;
    while (e->k < k_end) {
        const int64_t k = e->k;
        const int32_t r = (int32_t)(k % e->period);
        int warned = 0;
        if (run_ops(e, e->phase_begin[r], e->phase_end[r], k, &warned, 0)) return RC_ERROR;
        e->k = k + 1;
        if (dec > 0 && e->k % dec == 0 && (e->k < k_end || record_end)) {
            if (rc_record(e) < 0) return RC_ERROR;
            if (e->rows >= e->buf_rows && e->k < k_end) return RC_BUFFER_FULL;
        }
        if (warned && e->stop_on_warning) return RC_WARNING;
    }
    return RC_DONE;
}
