/* progress.c - the progress bar on stderr (see progress.h). */
#include "penumbra/util/progress.h"

#include <stdio.h>
#include <unistd.h>

void pn_progress_init(pn_progress *p, const char *label, uint64_t total, bool quiet) {
    p->label = label;
    p->total = total ? total : 1;
    atomic_init(&p->done, 0);
    p->enabled = !quiet && isatty(STDERR_FILENO);
}

void pn_progress_draw(pn_progress *p) {
    if (!p->enabled) return;
    uint64_t d = atomic_load(&p->done);
    double f = (double)d / (double)p->total;
    if (f > 1) f = 1;
    int w = 40, k = (int)(f * w);
    char bar[41];
    for (int i = 0; i < w; ++i) bar[i] = i < k ? '#' : '.';
    bar[w] = '\0';
    fprintf(stderr, "\r%s [%s] %5.1f%%", p->label, bar, 100.0 * f);
    fflush(stderr);
}

void pn_progress_finish(pn_progress *p) {
    if (!p->enabled) return;
    pn_progress_draw(p);
    fputc('\n', stderr);
}
