/*
 * Registry of live instances, shared by the FMI wrappers, so that a freed or
 * foreign instance pointer is detected without being dereferenced (freeing
 * twice, calls after free). The last few freed instances keep a copy of their
 * logging callback so that misuse can still be reported through it.
 */
#ifndef RC_REGISTRY_H
#define RC_REGISTRY_H

#include <stddef.h>

#define RC_MAX_INSTANCES 4096
#define RC_REPORTER_BYTES 64

/* Report ``msg`` about the freed instance ``name`` with the saved callback bytes. */
typedef void (*RcDeadReporter)(const unsigned char *saved, const char *name, const char *msg);

/* Register a new instance; 0 on success, -1 when RC_MAX_INSTANCES are live. */
int rc_live_add(void *p);

/* 1 if ``p`` is a live instance. */
int rc_is_live(const void *p);

/* Unregister ``p``; ``saved`` (n <= RC_REPORTER_BYTES bytes) is handed to ``report`` later. */
void rc_live_remove(void *p, const char *name, RcDeadReporter report, const void *saved, size_t n);

/* Say that ``func`` was called with a dead or foreign pointer. */
void rc_report_dead(const void *p, const char *func);

#endif
