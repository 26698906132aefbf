/*
 * brk_mexutils.h - what every libbrk MEX gateway shares (MATLAB and Octave).
 *
 * Included by exactly one gateway per MEX file, so everything here is
 * static. The core never sees mex.h; this header is the only place that
 * knows both worlds:
 *
 *  - IN(x) / OUT(x): named argument slots, as in VLFeat. A gateway declares
 *    `enum { IN_REF, IN_MAP, IN_END }; enum { OUT_RESULT, OUT_END };`.
 *  - brk_mx_context(): a brk_ctx whose allocator is mxMalloc / mxRealloc /
 *    mxFree, so that every library object lives in MX memory. MATLAB and
 *    Octave free such memory themselves when mexErrMsgIdAndTxt unwinds the
 *    gateway, so raising an error in the middle of a call leaks nothing.
 *    The rule that follows: after an error is raised nothing runs, and no
 *    library object is ever touched again (each gateway makes its own
 *    context per call; none is cached between calls). Errors are raised
 *    from gateway code only, never from inside a library call: library
 *    warnings are queued by the log callback and issued by brk_mx_flush()
 *    once the call has returned (a warning may be turned into an error).
 *  - brk_mx_error(ctx, status, fn): raises "libbrk:<brk_status_name>" with
 *    the context's last error message (copied to the stack first, because
 *    the context itself is MX memory that the unwinding frees).
 *  - brk_mx_fail(status, fn, fmt, ...): the same for errors found by the
 *    gateway itself (wrong argument types, ...).
 *  - brk_mx_next_option(): the table-driven name/value parser. Names are
 *    matched case-insensitively; a gateway's own options (its table) come
 *    first, every other name must be a library parameter
 *    (brk_param_from_name: the names of the CLI's -P and Python's keywords)
 *    and is set on the context.
 *  - brk_mx_grid(): an occupancy matrix (logical, uint8 codes, double), a
 *    brk_read_map struct or a map file name as a brk_grid, without copying
 *    logical / uint8 data.
 *
 * Octave quirks live under #ifdef HAVE_OCTAVE (Octave's mex.h defines it).
 */
#ifndef BRK_MEXUTILS_H
#define BRK_MEXUTILS_H

#include "mex.h"
#include <brk.h>

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define IN(x) (in[IN_##x])
#define OUT(x) (out[OUT_##x])
/* The number of names in a field-name table, for mxCreateStructMatrix. */
#define BRK_MX_NFIELDS(names) ((int)(sizeof(names) / sizeof((names)[0])))

/* ---- host differences --------------------------------------------------- */
/* Sizes are compared as size_t: Octave's mwSize is a signed 64-bit integer,
 * MATLAB's (with -largeArrayDims) is size_t. BRK_MX_SIZE() converts. */
#define BRK_MX_SIZE(v) ((size_t)(v))
#ifdef HAVE_OCTAVE
/* Octave's mexErrMsgIdAndTxt throws a C++ exception through the C frames of
 * the gateway: the Makefile and make.m compile with -fexceptions so that the
 * unwind tables are there on every target. Octave does not declare it
 * noreturn, so code after a raise must stay well defined: it is never
 * reached, but every variable is initialised anyway. */
#endif

/* Compile-time check: both hosts store mxLogical in one byte, which is what
 * lets logical matrices be wrapped without a copy. */
typedef char brk_mx_logical_is_one_byte[sizeof(mxLogical) == 1 ? 1 : -1];

/* ---- errors ------------------------------------------------------------- */
#define BRK_MX_MSG_LEN 768

/* Raises id with the message "FN: text". Octave's mexErrMsgIdAndTxt puts
 * "FN: " in front of every message itself, MATLAB's does not: the prefix
 * is added here only for MATLAB, so the text is the same in both hosts. A
 * text that already starts with "FN:" (library messages often name the
 * function) is not prefixed twice. */
static inline void brk_mx_raise(const char *id, const char *fn,
                                const char *text)
{
    size_t n = strlen(fn);
    int named = strncmp(text, fn, n) == 0 && text[n] == ':';
#ifdef HAVE_OCTAVE
    if (named) {
        text += n + 1;
        while (*text == ' ')
            text++;
    }
    mexErrMsgIdAndTxt(id, "%s", text);
#else
    if (named)
        mexErrMsgIdAndTxt(id, "%s", text);
    else
        mexErrMsgIdAndTxt(id, "%s: %s", fn, text);
#endif
}

#if defined(__GNUC__)
static inline void brk_mx_fail(brk_status status, const char *fn,
                               const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
#endif

/*! brk_mx_fail() : raises the error "libbrk:<status name>" with the message
 *  "FN: <formatted text>". Never returns. */
static inline void brk_mx_fail(brk_status status, const char *fn,
                               const char *fmt, ...)
{
    char id[64];
    char msg[BRK_MX_MSG_LEN];
    va_list ap;
    snprintf(id, sizeof id, "libbrk:%s", brk_status_name(status));
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    brk_mx_raise(id, fn, msg);
}

/*! brk_mx_error() : raises "libbrk:<status name>" with the last error of
 *  ctx (or brk_strerror(status) when the library left none). The message is
 *  copied first: ctx is MX memory, which the unwinding frees. */
static inline void brk_mx_error(const brk_ctx *ctx, brk_status status,
                                const char *fn)
{
    char text[BRK_MX_MSG_LEN];
    const char *m = ctx ? brk_ctx_last_error(ctx) : "";
    if (!m[0])
        m = brk_strerror(status);
    snprintf(text, sizeof text, "%s", m);
    brk_mx_fail(status, fn, "%s", text);
}

/* ---- allocator and context ---------------------------------------------- */
static inline void *brk_mx_malloc(void *ud, size_t n)
{
    (void)ud;
    return mxMalloc(n ? n : 1);
}

static inline void *brk_mx_realloc(void *ud, void *p, size_t n)
{
    (void)ud;
    if (!p)
        return mxMalloc(n ? n : 1);
    return mxRealloc(p, n ? n : 1);
}

static inline void brk_mx_free(void *ud, void *p)
{
    (void)ud;
    if (p)
        mxFree(p);
}

/* Library warnings (for example the nav2 unknown-as-free trap) become host
 * warnings with the id libbrk:warning; progress and debug are dropped. The
 * callback only queues them: a host warning can be turned into an error
 * (warning('error', 'libbrk:warning')), and an error must never unwind
 * through library frames, which may hold a FILE or be half way through an
 * update. brk_mx_flush() issues the queue from the gateway, after the
 * library call has returned. */
#define BRK_MX_MAX_WARN 4
typedef struct brk_mx_log {
    int count;   /* queued                       */
    int dropped; /* beyond BRK_MX_MAX_WARN       */
    char text[BRK_MX_MAX_WARN][BRK_MX_MSG_LEN];
} brk_mx_log;

static inline void brk_mx_log_fn(void *ud, brk_log_level level,
                                 const char *message)
{
    brk_mx_log *log = (brk_mx_log *)ud;
    if (level != BRK_LOG_WARNING)
        return;
    if (log->count < BRK_MX_MAX_WARN)
        snprintf(log->text[log->count++], BRK_MX_MSG_LEN, "%s", message);
    else
        log->dropped++;
}

/*! brk_mx_flush() : issues and clears the queued library warnings. Call it
 *  after every library call that may warn (file reading, registration,
 *  analysis), before anything else can raise. */
static inline void brk_mx_flush(brk_mx_log *log, const char *fn)
{
    int i, n = log->count, dropped = log->dropped;
    char text[BRK_MX_MSG_LEN];
    log->count = 0;
    log->dropped = 0;
    for (i = 0; i < n; i++) {
        /* A copy: the warning may become an error that unwinds. */
        snprintf(text, sizeof text, "%s", log->text[i]);
#ifdef HAVE_OCTAVE
        /* Octave puts "FN: " in front itself, as for errors. */
        mexWarnMsgIdAndTxt("libbrk:warning", "%s", text);
#else
        mexWarnMsgIdAndTxt("libbrk:warning", "%s: %s", fn, text);
#endif
    }
    if (dropped)
        mexWarnMsgIdAndTxt("libbrk:warning", "%d more library warnings",
                           dropped);
#ifdef HAVE_OCTAVE
    (void)fn;
#endif
}

/*! brk_mx_context() : a fresh context on MX memory, seed 0 (the CLI's
 *  default as well), warnings queued in *log (see brk_mx_flush). Checks
 *  that the library compiled into this MEX file has the major version of
 *  the header. */
static inline brk_ctx *brk_mx_context(const char *fn, brk_mx_log *log)
{
    brk_allocator a;
    brk_ctx *ctx = NULL;
    brk_status st;
    if (brk_version_number() / 10000 != BRK_VERSION_MAJOR)
        brk_mx_fail(BRK_E_NOT_SUPPORTED, fn,
                    "libbrk %s does not match the header %s it was built for",
                    brk_version_string(), BRK_VERSION_STRING);
    a.malloc_fn = brk_mx_malloc;
    a.realloc_fn = brk_mx_realloc;
    a.free_fn = brk_mx_free;
    a.userdata = NULL;
    st = brk_ctx_new_with_allocator(&ctx, 0, &a);
    if (st != BRK_OK)
        brk_mx_error(NULL, st, fn);
    log->count = 0;
    log->dropped = 0;
    brk_ctx_set_log(ctx, brk_mx_log_fn, log);
    return ctx;
}

/* ---- scalar arguments --------------------------------------------------- */
static inline int brk_mx_is_real_scalar(const mxArray *a)
{
    return a && (mxIsNumeric(a) || mxIsLogical(a)) && !mxIsComplex(a) &&
           !mxIsSparse(a) && mxGetNumberOfElements(a) == 1;
}

/*! brk_mx_scalar() : a real numeric or logical scalar as double. */
static inline double brk_mx_scalar(const mxArray *a, const char *fn,
                            const char *what)
{
    if (!brk_mx_is_real_scalar(a))
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, fn,
                    "%s must be a real numeric scalar", what);
    return mxGetScalar(a);
}

/*! brk_mx_flag() : a logical or numeric scalar as 0 / 1. */
static inline int brk_mx_flag(const mxArray *a, const char *fn,
                              const char *what)
{
    double v = brk_mx_scalar(a, fn, what);
    if (isnan(v))
        brk_mx_fail(BRK_E_OUT_OF_RANGE, fn,
                    "%s must be true or false, not NaN", what);
    return v != 0;
}

/*! brk_mx_seed() : a non-negative integral scalar (double below 2^64 or any
 *  integer class) as the 64-bit seed; uint64 values are taken exactly. */
static inline uint64_t brk_mx_seed(const mxArray *a, const char *fn)
{
    double v;
    if (brk_mx_is_real_scalar(a) && mxGetClassID(a) == mxUINT64_CLASS) {
        uint64_t s;
        memcpy(&s, mxGetData(a), sizeof s);
        return s;
    }
    v = brk_mx_scalar(a, fn, "'seed'");
    if (isnan(v) || v < 0 || v != floor(v) || v >= 18446744073709551616.0)
        brk_mx_fail(BRK_E_OUT_OF_RANGE, fn,
                    "'seed' must be an integer in [0, 2^64), not %g", v);
    return (uint64_t)v;
}

/*! brk_mx_string() : a char row vector as a NUL-terminated string in MX
 *  memory (mxFree it, or let the host free it). */
static inline char *brk_mx_string(const mxArray *a, const char *fn,
                                  const char *what)
{
    char *s;
    if (!a || !mxIsChar(a) || mxGetNumberOfDimensions(a) != 2 ||
        (mxGetM(a) != 1 && mxGetNumberOfElements(a) != 0))
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, fn,
                    "%s must be a character row vector", what);
    s = mxArrayToString(a);
    if (!s)
        brk_mx_fail(BRK_E_NO_MEMORY, fn, "cannot convert %s", what);
    return s;
}

/* ---- name/value options ------------------------------------------------- */
/* One option of a gateway: its name (lower case) and a nonzero code. */
typedef struct brk_mx_option {
    const char *name;
    int code;
} brk_mx_option;

/*! brk_mx_next_option() : walks the name/value pairs in[*next], in[*next+1],
 *  ... (nin arguments in all). A name found in `table` (a {NULL, 0}
 *  terminated list) returns its code with *value set; any other name must be
 *  a library parameter, whose value (a real scalar) is set on ctx at once,
 *  and the walk goes on. Returns 0 when the pairs are exhausted. Errors:
 *  libbrk:invalid_argument (not a name, missing value, not a scalar),
 *  libbrk:unknown_param, libbrk:out_of_range (from brk_param_set). */
static inline int brk_mx_next_option(brk_ctx *ctx, const char *fn,
                                     const brk_mx_option *table, int nin,
                                     const mxArray **in, int *next,
                                     const mxArray **value)
{
    while (*next < nin) {
        char name[64];
        size_t i;
        brk_param p;
        brk_status st;
        double v;
        const mxArray *a = in[*next];
        if (!mxIsChar(a) || mxGetM(a) != 1 ||
            BRK_MX_SIZE(mxGetN(a)) >= sizeof name ||
            mxGetString(a, name, (mwSize)sizeof name) != 0)
            brk_mx_fail(BRK_E_INVALID_ARGUMENT, fn,
                        "argument %d: expected an option name (a character "
                        "row vector)",
                        *next + 1);
        for (i = 0; name[i]; i++)
            if (name[i] >= 'A' && name[i] <= 'Z')
                name[i] = (char)(name[i] - 'A' + 'a');
        if (*next + 1 >= nin)
            brk_mx_fail(BRK_E_INVALID_ARGUMENT, fn,
                        "option '%s' has no value", name);
        *value = in[*next + 1];
        *next += 2;
        for (i = 0; table && table[i].name; i++)
            if (strcmp(table[i].name, name) == 0)
                return table[i].code;
        if (brk_param_from_name(name, &p) != BRK_OK)
            brk_mx_fail(BRK_E_UNKNOWN_PARAM, fn,
                        "unknown option '%s' (options are the library "
                        "parameters listed by 'brk params', and those in "
                        "'help %s')",
                        name, fn);
        {
            char what[96];
            snprintf(what, sizeof what, "option '%s'", name);
            v = brk_mx_scalar(*value, fn, what);
        }
        st = brk_param_set(ctx, p, v);
        if (st != BRK_OK)
            brk_mx_error(ctx, st, fn);
    }
    return 0;
}

/* ---- grids -------------------------------------------------------------- */
/*! brk_mx_grid() : the grid of one map argument, borrowed for the duration
 *  of the gateway call:
 *   - char: a map file name, read with brk_grid_read (YAML, PNG, PGM);
 *   - logical H x W: nonzero occupied, else free; wrapped, no copy;
 *   - uint8 H x W: brk_cell codes 0 free, 1 occupied, 2 unknown (what
 *     brk_read_map returns in .occupancy); wrapped, no copy; other values
 *     give libbrk:invalid_argument;
 *   - double H x W: nonzero occupied, 0 free, NaN an error
 *     (libbrk:out_of_range); converted once into a uint8 copy;
 *   - a struct from brk_read_map: its .occupancy, with its resolution and
 *     origin.
 *  Rows are y and columns x: C cell (x, y) is the element (y+1, x+1). The
 *  column-major layout is passed as strides (row_stride 1, col_stride H). */
static inline brk_grid *brk_mx_grid(brk_ctx *ctx, brk_mx_log *log,
                                    const mxArray *a, const char *fn,
                                    const char *what)
{
    brk_grid *g = NULL;
    brk_status st;
    size_t h, w;
    const mxArray *meta = NULL;

    if (a && mxIsChar(a)) {
        char *path = brk_mx_string(a, fn, what);
        st = brk_grid_read(ctx, path, &g);
        mxFree(path);
        brk_mx_flush(log, fn);
        if (st != BRK_OK)
            brk_mx_error(ctx, st, fn);
        return g;
    }
    if (a && mxIsStruct(a) && mxGetNumberOfElements(a) == 1) {
        meta = a;
        a = mxGetField(meta, 0, "occupancy");
        if (!a)
            brk_mx_fail(BRK_E_INVALID_ARGUMENT, fn,
                        "%s: a struct must have the field 'occupancy' (as "
                        "brk_read_map returns)",
                        what);
    }
    if (!a || mxGetNumberOfDimensions(a) != 2 || mxIsComplex(a) ||
        mxIsSparse(a) ||
        !(mxIsLogical(a) || mxGetClassID(a) == mxUINT8_CLASS ||
          mxGetClassID(a) == mxDOUBLE_CLASS))
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, fn,
                    "%s must be a map file name or a real, full, 2-D "
                    "logical, uint8 or double matrix (got %s)",
                    what, a ? mxGetClassName(a) : "nothing");
    h = (size_t)mxGetM(a);
    w = (size_t)mxGetN(a);
    if (h == 0 || w == 0)
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, fn, "%s is empty (%lu x %lu)",
                    what, (unsigned long)h, (unsigned long)w);
    if (mxIsLogical(a)) {
        st = brk_grid_wrap(ctx, mxGetLogicals(a), w, h, 1, (ptrdiff_t)h,
                           BRK_WRAP_NONZERO, &g);
    } else if (mxGetClassID(a) == mxUINT8_CLASS) {
        /* Checked here too, to name the element in MATLAB's terms. */
        const uint8_t *u = (const uint8_t *)mxGetData(a);
        size_t i, n = h * w;
        for (i = 0; i < n; i++)
            if (u[i] > BRK_CELL_UNKNOWN)
                brk_mx_fail(BRK_E_INVALID_ARGUMENT, fn,
                            "%s(%lu,%lu) is %u; a uint8 map holds cell codes "
                            "0 free, 1 occupied, 2 unknown (use logical(%s) "
                            "for a 0/nonzero mask)",
                            what, (unsigned long)(i % h + 1),
                            (unsigned long)(i / h + 1), (unsigned)u[i], what);
        st = brk_grid_wrap(ctx, mxGetData(a), w, h, 1, (ptrdiff_t)h,
                           BRK_WRAP_CODES, &g);
    } else {
        /* double: one converted copy, column-major like the input. It is
         * MX memory, freed with the call (or by the unwinding). */
        const double *d = mxGetPr(a);
        size_t i, n = h * w;
        uint8_t *c = (uint8_t *)mxMalloc(n);
        for (i = 0; i < n; i++) {
            if (isnan(d[i]))
                brk_mx_fail(BRK_E_OUT_OF_RANGE, fn,
                            "%s(%lu,%lu) is NaN; occupancy must be 0 (free) "
                            "or nonzero (occupied)",
                            what, (unsigned long)(i % h + 1),
                            (unsigned long)(i / h + 1));
            c[i] = d[i] != 0;
        }
        st = brk_grid_wrap(ctx, c, w, h, 1, (ptrdiff_t)h, BRK_WRAP_CODES, &g);
    }
    if (st != BRK_OK)
        brk_mx_error(ctx, st, fn);
    if (meta) {
        const mxArray *r = mxGetField(meta, 0, "resolution");
        const mxArray *o = mxGetField(meta, 0, "origin");
        if (r && brk_mx_is_real_scalar(r)) {
            st = brk_grid_set_resolution(g, mxGetScalar(r));
            if (st != BRK_OK)
                brk_mx_fail(st, fn, "%s: bad resolution %g", what,
                            mxGetScalar(r));
        }
        if (o && mxGetClassID(o) == mxDOUBLE_CLASS && !mxIsComplex(o) &&
            mxGetNumberOfElements(o) == 3) {
            const double *od = mxGetPr(o);
            st = brk_grid_set_origin(g, od[0], od[1], od[2]);
            if (st != BRK_OK)
                brk_mx_fail(st, fn, "%s: bad origin", what);
        }
    }
    return g;
}

/* ---- outputs ------------------------------------------------------------ */
static inline mxArray *brk_mx_double(double v)
{
    return mxCreateDoubleScalar(v);
}


/* A homogeneous 3 x 3 matrix of (theta, tx, ty) acting on 1-based
 * [column; row; 1]: with c = x + 1, r = y + 1 the C transform
 * x' = R x + t becomes c' = R c + t + (I - R) [1; 1]. */
static inline mxArray *brk_mx_matrix(const brk_pose2 *p)
{
    mxArray *m = mxCreateDoubleMatrix(3, 3, mxREAL);
    double *d = mxGetPr(m);
    double c = cos(p->theta), s = sin(p->theta);
    /* column-major: d[row + 3 * col] */
    d[0] = c;
    d[1] = s;
    d[2] = 0;
    d[3] = -s;
    d[4] = c;
    d[5] = 0;
    d[6] = p->tx + 1.0 - (c - s);
    d[7] = p->ty + 1.0 - (s + c);
    d[8] = 1;
    return m;
}

#endif /* BRK_MEXUTILS_H */
