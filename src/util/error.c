/* error.c - setting and clearing the one error value (see error.h). */
#include "penumbra/util/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int pn_error_set(pn_error *err, int status, const char *fmt, ...) {
    if (!err || err->status != 0) return -1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
    /* One line: a message is never allowed to break a log into several. */
    for (char *p = err->msg; *p; ++p)
        if (*p == '\n' || *p == '\r') *p = ' ';
    err->status = status ? status : 1;
    return -1;
}

void pn_error_clear(pn_error *err) {
    err->status = 0;
    err->msg[0] = '\0';
}
