/* memory.h - what a run will need, by named part, before it allocates any of it.
 *
 * The render and reference commands add up their planes, tables and acceleration structures
 * here (render.h: pn_render_memory_*) and the command line compares the total with
 * --max-memory (cli.h: pn_mem_check) before anything is allocated. */
#ifndef PN_MEMORY_H
#define PN_MEMORY_H

#include <stdint.h>

/* What a run needs, by item (up to PN_MEM_ITEMS named parts), for the up-front check. */
#define PN_MEM_ITEMS 10
typedef struct pn_mem_estimate {
    uint64_t total;
    int n;
    const char *name[PN_MEM_ITEMS];
    uint64_t bytes[PN_MEM_ITEMS];
} pn_mem_estimate;

/* Adds a named part (saturating at UINT64_MAX; parts of 0 bytes are not listed). */
void pn_mem_add(pn_mem_estimate *m, const char *name, uint64_t bytes);

#endif
