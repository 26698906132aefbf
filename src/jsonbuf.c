/* jsonbuf.c - the snprintf-style text buffer behind the JSON writers. */
#include "brk_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void brki_buf_printf(brki_buf *b, const char *fmt, ...)
{
    va_list ap;
    size_t room = (b->out && b->len < b->cap) ? b->cap - b->len : 0;
    int n;
    char dummy[1];
    va_start(ap, fmt);
    n = vsnprintf(room ? b->out + b->len : dummy, room ? room : 1, fmt, ap);
    va_end(ap);
    if (n > 0)
        b->len += (size_t)n;
}

void brki_buf_number(brki_buf *b, double v)
{
    char s[40];
    int prec;
    if (!isfinite(v)) {
        brki_buf_printf(b, "null");
        return;
    }
    if (v == 0.0)
        v = 0.0; /* no "-0" */
    /* Integers as integers (90, not 9e+01); otherwise the shortest %.*g
     * that reads back to the same double. */
    if (fabs(v) < 1e15 && v == floor(v)) {
        brki_buf_printf(b, "%.0f", v);
        return;
    }
    for (prec = 1; prec <= 17; prec++) {
        snprintf(s, sizeof s, "%.*g", prec, v);
        if (strtod(s, NULL) == v)
            break;
    }
    /* The same bytes whatever LC_NUMERIC the host program set. */
    for (prec = 0; s[prec]; prec++)
        if (s[prec] == ',')
            s[prec] = '.';
    brki_buf_printf(b, "%s", s);
}

size_t brki_buf_finish(brki_buf *b)
{
    if (b->out && b->cap) {
        if (b->len < b->cap)
            b->out[b->len] = '\0';
        else
            b->out[b->cap - 1] = '\0';
    }
    return b->len;
}
