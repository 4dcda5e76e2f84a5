/* Registry of live instances (see rc_registry.h). */

#include <stdio.h>
#include <string.h>

#include "model_config.h"
#include "rc_registry.h"

static void *live[RC_MAX_INSTANCES];
static int n_live = 0;

#define N_GRAVE 16
static struct {
    const void *ptr;
    RcDeadReporter report;
    unsigned char saved[RC_REPORTER_BYTES];
    char name[64];
} grave[N_GRAVE];
static int grave_next = 0;

int rc_live_add(void *p) {
    if (n_live >= RC_MAX_INSTANCES) return -1;
    live[n_live++] = p;
    return 0;
}

int rc_is_live(const void *p) {
    int i;
    if (!p) return 0;
    for (i = 0; i < n_live; i++)
        if (live[i] == p) return 1;
    return 0;
}

void rc_live_remove(void *p, const char *name, RcDeadReporter report, const void *saved, size_t n) {
    int i;
    for (i = 0; i < n_live; i++) {
        if (live[i] == p) { live[i] = live[--n_live]; break; }
    }
    grave[grave_next].ptr = p;
    grave[grave_next].report = report;
    memset(grave[grave_next].saved, 0, RC_REPORTER_BYTES);
    memcpy(grave[grave_next].saved, saved, n < RC_REPORTER_BYTES ? n : RC_REPORTER_BYTES);
    strncpy(grave[grave_next].name, name, sizeof grave[0].name - 1);
    grave[grave_next].name[sizeof grave[0].name - 1] = 0;
    grave_next = (grave_next + 1) % N_GRAVE;
}

void rc_report_dead(const void *p, const char *func) {
    int i;
    for (i = 0; i < N_GRAVE; i++) {
        if (grave[i].ptr == p && p && grave[i].report) {
            char buf[256];
            snprintf(buf, sizeof buf, "%s: instance '%s' was already freed", func, grave[i].name);
            grave[i].report(grave[i].saved, grave[i].name, buf);
            return;
        }
    }
    fprintf(stderr, "%s %s: called with an invalid or freed instance pointer %p\n",
            MODEL_IDENTIFIER_STRING, func, p);
}
