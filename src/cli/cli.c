/* cli.c - the pieces every command of the brk tool shares: messages,
 * the context and its parameters, number parsing, reading maps, writing
 * text, and the options every command has (cli_opts). */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <ctype.h>
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Set once a failure of standard output has been reported, so that the
 * check at exit (cli_stdout_reported) does not print it again. */
static int stdout_reported;

int cli_stdout_reported(void) { return stdout_reported; }

void cli_error(const char *file, const char *fmt, ...)
{
    va_list ap;
    if (file && strcmp(file, "stdout") == 0 && ferror(stdout))
        stdout_reported = 1;
    fputs("brk: ", stderr);
    if (file)
        fprintf(stderr, "%s: ", file);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static int vusage(const char *command, const char *fmt, va_list ap)
{
    fprintf(stderr, "brk %s: ", command);
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\nTry 'brk %s -h'.\n", command);
    return CLI_USAGE;
}

int cli_usage(const char *command, const char *fmt, ...)
{
    va_list ap;
    int rc;
    va_start(ap, fmt);
    rc = vusage(command, fmt, ap);
    va_end(ap);
    return rc;
}

int cli_bad_option(const char *command, int ch, char **argv)
{
    if (ch == ':') {
        if (optopt)
            return cli_usage(command, "option -%c needs a value", optopt);
        return cli_usage(command, "option '%s' needs a value",
                         argv[optind - 1]);
    }
    if (optopt)
        return cli_usage(command, "unknown option -%c", optopt);
    return cli_usage(command, "unknown option '%s'", argv[optind - 1]);
}

int cli_fail(brk_ctx *ctx, const char *file, brk_status st)
{
    const char *msg = ctx ? brk_ctx_last_error(ctx) : "";
    if (!msg[0])
        msg = brk_strerror(st);
    /* Library messages about files already start with the file's name. */
    if (file && strncmp(msg, file, strlen(file)) == 0)
        file = NULL;
    cli_error(file, "%s", msg);
    return CLI_FAIL;
}

int cli_stderr_is_tty(void) { return isatty(2); }

void cli_text_add(cli_text *t, const char *fmt, ...)
{
    va_list ap;
    int n;
    if (t->failed)
        return;
    for (;;) {
        size_t room = t->cap - t->len;
        va_start(ap, fmt);
        n = vsnprintf(t->s ? t->s + t->len : NULL, t->s ? room : 0, fmt, ap);
        va_end(ap);
        if (n < 0) {
            t->failed = 1;
            return;
        }
        if (t->s && (size_t)n < room) {
            t->len += (size_t)n;
            return;
        }
        {
            size_t ncap = t->cap * 2 + (size_t)n + 64;
            char *ns = realloc(t->s, ncap);
            if (!ns) {
                t->failed = 1;
                return;
            }
            t->s = ns;
            t->cap = ncap;
        }
    }
}

static void log_to_stderr(void *ud, brk_log_level level, const char *msg)
{
    (void)ud;
    if (level == BRK_LOG_WARNING)
        fprintf(stderr, "brk: warning: %s\n", msg);
    else if (level == BRK_LOG_INFO && cli_stderr_is_tty())
        fprintf(stderr, "brk: %s\n", msg);
}

brk_ctx *cli_context(uint64_t seed)
{
    brk_ctx *ctx = NULL;
    brk_status st = brk_ctx_new(&ctx, seed);
    if (st != BRK_OK) {
        cli_error(NULL, "%s", brk_strerror(st));
        return NULL;
    }
    brk_ctx_set_log(ctx, log_to_stderr, NULL);
    return ctx;
}

int cli_open(const char *command, uint64_t seed, char **params, size_t np,
             brk_ctx **ctx)
{
    size_t i;
    int rc = CLI_OK;
    *ctx = cli_context(seed);
    if (!*ctx)
        rc = CLI_FAIL;
    for (i = 0; i < np && rc == CLI_OK; i++)
        rc = cli_param(*ctx, command, params[i]);
    free(params);
    if (rc != CLI_OK) {
        brk_ctx_free(*ctx);
        *ctx = NULL;
    }
    return rc;
}

int cli_parse_u64(const char *s, uint64_t *out)
{
    char *end;
    unsigned long long v;
    /* digits only: strtoull would skip blanks and take a sign, so that
     * " -1" became 2^64 - 1 while "-1" was refused */
    if (!s || !isdigit((unsigned char)*s))
        return -1;
    errno = 0;
    v = strtoull(s, &end, 10);
    if (errno || *end)
        return -1;
    *out = (uint64_t)v;
    return 0;
}

int cli_parse_double(const char *s, double *out)
{
    char *end;
    double v;
    /* no leading blanks (strtod skips them; trailing ones are refused,
     * and so are both in -P values, by the library) */
    if (!s || !*s || isspace((unsigned char)*s))
        return -1;
    errno = 0;
    v = strtod(s, &end);
    if (errno || *end || isnan(v) || isinf(v))
        return -1;
    *out = v;
    return 0;
}

int cli_param(brk_ctx *ctx, const char *command, const char *assignment)
{
    char name[64];
    const char *eq = strchr(assignment, '=');
    double v;
    brk_param p;
    brk_status st;
    if (!eq || eq == assignment || (size_t)(eq - assignment) >= sizeof name)
        return cli_usage(command, "-P wants name=value, not '%s'",
                         assignment);
    memcpy(name, assignment, (size_t)(eq - assignment));
    name[eq - assignment] = '\0';
    if (brk_param_from_name(name, &p) != BRK_OK)
        return cli_usage(command,
                         "unknown parameter '%s' (brk params lists them)",
                         name);
    if (cli_parse_double(eq + 1, &v) != 0)
        return cli_usage(command, "parameter %s: '%s' is not a number", name,
                         eq + 1);
    st = brk_param_set(ctx, p, v);
    if (st != BRK_OK)
        return cli_usage(command, "%s", brk_ctx_last_error(ctx));
    return CLI_OK;
}

int cli_read_map(brk_ctx *ctx, const char *path, brk_grid **out)
{
    brk_status st = brk_grid_read(ctx, path, out);
    if (st != BRK_OK)
        return cli_fail(ctx, path, st);
    return CLI_OK;
}

int cli_write_text(const char *path, const char *text, size_t len)
{
    char *tmp;
    FILE *f;
    int ok;
    if (strcmp(path, "-") == 0) {
        if (fwrite(text, 1, len, stdout) != len || fflush(stdout) != 0) {
            cli_error("stdout", "%s", strerror(errno));
            return CLI_FAIL;
        }
        return CLI_OK;
    }
    tmp = malloc(strlen(path) + 16);
    if (!tmp) {
        cli_error(path, "out of memory");
        return CLI_FAIL;
    }
    sprintf(tmp, "%s.tmp%ld", path, (long)getpid());
    f = fopen(tmp, "wb");
    if (!f) {
        cli_error(path, "cannot create: %s", strerror(errno));
        free(tmp);
        return CLI_FAIL;
    }
    ok = fwrite(text, 1, len, f) == len;
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, path) != 0) {
        cli_error(path, "cannot write: %s", strerror(errno));
        remove(tmp);
        free(tmp);
        return CLI_FAIL;
    }
    free(tmp);
    return CLI_OK;
}

/* ---- the options every command shares ----------------------------------- */

int cli_opts_init(cli_opts *o, const char *command, void (*usage)(FILE *),
                  int argc)
{
    memset(o, 0, sizeof *o);
    o->command = command;
    o->usage = usage;
    /* Parameters are applied after the context exists; collect them. */
    o->params = calloc((size_t)argc + 1, sizeof *o->params);
    if (!o->params) {
        cli_error(NULL, "out of memory");
        return CLI_FAIL;
    }
    return CLI_OK;
}

void cli_opts_free(cli_opts *o)
{
    free(o->params);
    o->params = NULL;
    o->np = 0;
}

int cli_opts_usage(cli_opts *o, const char *fmt, ...)
{
    va_list ap;
    int rc;
    cli_opts_free(o);
    va_start(ap, fmt);
    rc = vusage(o->command, fmt, ap);
    va_end(ap);
    return rc;
}

int cli_option(cli_opts *o, int ch, char **argv)
{
    switch (ch) {
    case 'h':
        cli_opts_free(o);
        o->usage(stdout);
        return CLI_OK;
    case 's':
        if (!o->seed_wants)
            break;
        if (cli_parse_u64(optarg, &o->seed) != 0)
            return cli_opts_usage(o, "%s, not '%s'", o->seed_wants, optarg);
        return CLI_MORE;
    case 'P':
        o->params[o->np++] = optarg;
        return CLI_MORE;
    }
    cli_opts_free(o);
    return cli_bad_option(o->command, ch, argv);
}

int cli_operands(cli_opts *o, int argc, int want, const char *wrong,
                 const char *none)
{
    if (argc - optind == want)
        return CLI_OK;
    return cli_opts_usage(o, "%s", none && argc == optind ? none : wrong);
}

int cli_no_stdout(cli_opts *o, const char *const *paths, size_t n,
                  const char *msg)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (paths[i] && strcmp(paths[i], "-") == 0)
            return cli_opts_usage(o, "%s", msg);
    return CLI_OK;
}

int cli_opts_open(cli_opts *o, brk_ctx **ctx)
{
    int rc = cli_open(o->command, o->seed, o->params, o->np, ctx);
    o->params = NULL; /* cli_open freed them */
    o->np = 0;
    return rc;
}
