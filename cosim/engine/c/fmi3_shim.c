/*
 * FMI 2.0-shaped entry points onto an FMI 3.0 Co-Simulation instance, so that the
 * compiled loop (which calls fmi2SetReal, fmi2GetReal, fmi2DoStep and
 * fmi2SetRealInputDerivatives through an rc_slot) steps FMI 3.0 FMUs too. The
 * "component" the loop passes is an rc3_ctx: the FMI 3.0 instance, its
 * functions, and the value references of the der(input) variables.
 */
#include <stdbool.h>
#include <stddef.h>

#include "fmi3FunctionTypes.h"

typedef struct {
    fmi3Instance instance;
    fmi3SetFloat64TYPE *set_float64;
    fmi3GetFloat64TYPE *get_float64;
    fmi3DoStepTYPE *do_step;
    int32_t n_der;                  /* entries of der_of / der_vr */
    const fmi3ValueReference *der_of; /* input value references ... */
    const fmi3ValueReference *der_vr; /* ... and the value references of their der() */
    fmi3ValueReference *scratch;    /* n_der entries */
} rc3_ctx;

int rc3_set_real(void *c, const unsigned int vr[], size_t n, const double value[]) {
    rc3_ctx *x = (rc3_ctx *)c;
    return (int)x->set_float64(x->instance, vr, n, value, n);
}

int rc3_get_real(void *c, const unsigned int vr[], size_t n, double value[]) {
    rc3_ctx *x = (rc3_ctx *)c;
    return (int)x->get_float64(x->instance, vr, n, value, n);
}

int rc3_do_step(void *c, double t, double h, int no_set_prior) {
    rc3_ctx *x = (rc3_ctx *)c;
    fmi3Boolean event = false, terminate = false, early = false;
    fmi3Float64 last = t;
    return (int)x->do_step(x->instance, t, h, no_set_prior != 0, &event, &terminate, &early, &last);
}

/* order is 1 for every entry (the loop sets first-order derivatives only) */
int rc3_set_real_input_derivatives(void *c, const unsigned int vr[], size_t n, const int order[],
                                   const double value[]) {
    rc3_ctx *x = (rc3_ctx *)c;
    size_t i;
    int32_t j;
    (void)order;
    if ((int32_t)n > x->n_der) return (int)fmi3Error;
    for (i = 0; i < n; i++) {
        for (j = 0; j < x->n_der && x->der_of[j] != vr[i]; j++) {
        }
        if (j == x->n_der) return (int)fmi3Error; /* an input without der(): not planned */
        x->scratch[i] = x->der_vr[j];
    }
    return (int)x->set_float64(x->instance, x->scratch, n, value, n);
}
