/* memory.c - the memory estimate of a run (see memory.h). */
#include "penumbra/util/memory.h"

#include <string.h>

void pn_mem_add(pn_mem_estimate *m, const char *name, uint64_t bytes) {
    m->total = bytes > UINT64_MAX - m->total ? UINT64_MAX : m->total + bytes;
    if (bytes == 0) return;
    for (int i = 0; i < m->n; ++i)
        if (m->name[i] == name || strcmp(m->name[i], name) == 0) {
            m->bytes[i] = bytes > UINT64_MAX - m->bytes[i] ? UINT64_MAX : m->bytes[i] + bytes;
            return;
        }
    if (m->n < PN_MEM_ITEMS) m->name[m->n] = name, m->bytes[m->n++] = bytes;
}
