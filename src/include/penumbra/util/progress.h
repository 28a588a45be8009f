/* progress.h - a progress bar on stderr, drawn only when stderr is a terminal and not --quiet.
 * Workers bump an atomic counter; one thread (the caller of pn_progress_wait) draws. */
#ifndef PN_PROGRESS_H
#define PN_PROGRESS_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

typedef struct pn_progress {
    const char *label;
    uint64_t total;
    atomic_uint_fast64_t done;
    bool enabled;
} pn_progress;

void pn_progress_init(pn_progress *p, const char *label, uint64_t total, bool quiet);
static inline void pn_progress_add(pn_progress *p, uint64_t n) { atomic_fetch_add(&p->done, n); }
void pn_progress_draw(pn_progress *p);
void pn_progress_finish(pn_progress *p);

#endif
