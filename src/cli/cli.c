/* cli.c - the pieces every command of the brk tool shares: messages,
 * the context and its parameters, number parsing, reading maps, writing
 * text, and the options every command has (cli_opts). */
#define _POSIX_C_SOURCE 200809L
#define _XOPEN_SOURCE 700
#include "cli.h"

#include <ctype.h>
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <time.h>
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

/* ---- outputs ------------------------------------------------------------ */

/* Replaces every `from` in msg by `to` into a new string (NULL: no
 * memory). */
static char *replace_all(const char *msg, const char *from, const char *to)
{
    size_t fl = strlen(from), tl = strlen(to), n = 0, len;
    const char *p;
    char *out, *q;
    if (fl == 0)
        return NULL;
    for (p = msg; (p = strstr(p, from)) != NULL; p += fl)
        n++;
    len = strlen(msg) + n * (tl > fl ? tl - fl : 0) + 1;
    out = malloc(len);
    if (!out)
        return NULL;
    for (q = out, p = msg; *p;) {
        if (strncmp(p, from, fl) == 0) {
            memcpy(q, to, tl);
            q += tl;
            p += fl;
        } else {
            *q++ = *p++;
        }
    }
    *q = '\0';
    return out;
}

int cli_fail_as(brk_ctx *ctx, const char *from, const char *to,
                brk_status st)
{
    const char *msg = ctx ? brk_ctx_last_error(ctx) : "";
    char *fixed;
    if (!msg[0])
        msg = brk_strerror(st);
    fixed = from && to && strstr(msg, from) ? replace_all(msg, from, to)
                                            : NULL;
    if (fixed) {
        if (strncmp(fixed, to, strlen(to)) == 0)
            cli_error(NULL, "%s", fixed);
        else
            cli_error(to, "%s", fixed);
        free(fixed);
        return CLI_FAIL;
    }
    return cli_fail(ctx, to, st);
}

int cli_out_fail(brk_ctx *ctx, const cli_out *o, brk_status st)
{
    return cli_fail_as(ctx, o->tmp, o->path, st);
}

/* A name no one can predict in the directory of `target`:
 * "<dir>/.brkXXXXXX<ext>" with target's extension (the image writers
 * choose the format by it), short enough for any name the target fits. */
static void tmp_name(char *buf, const char *target, const char *ext)
{
    static const char chars[] =
        "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
    static unsigned long long state;
    const char *slash = strrchr(target, '/');
    size_t dlen = slash ? (size_t)(slash - target) + 1 : 0;
    struct timespec ts;
    int i;
    clock_gettime(CLOCK_REALTIME, &ts);
    state += (unsigned long long)ts.tv_nsec ^
             (unsigned long long)ts.tv_sec << 20 ^
             (unsigned long long)getpid() << 40 ^ 0x9e3779b97f4a7c15ull;
    memcpy(buf, target, dlen);
    memcpy(buf + dlen, ".brk", 4);
    for (i = 0; i < 6; i++) {
        unsigned long long r = state + (unsigned long long)i * 0x632be5ab;
        r ^= r >> 29;
        r *= 0xbf58476d1ce4e5b9ull;
        r ^= r >> 32;
        buf[dlen + 4 + i] = chars[r % 62];
    }
    strcpy(buf + dlen + 10, ext);
}

/* A new file created exclusively (never through a link) under a fresh
 * name beside `target`; the descriptor, or -1 with errno. */
static int create_beside(const char *target, const char *ext, int mode,
                         char **name)
{
    size_t n = strlen(target) + strlen(ext) + 16;
    int k, fd = -1;
    *name = malloc(n);
    if (!*name) {
        errno = ENOMEM;
        return -1;
    }
    for (k = 0; k < 100; k++) {
        tmp_name(*name, target, ext);
        fd = open(*name, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_NOCTTY,
                  mode);
        if (fd >= 0 || errno != EEXIST)
            break;
    }
    if (fd < 0) {
        int e = errno;
        free(*name);
        *name = NULL;
        errno = e;
    }
    return fd;
}

int cli_out_check(cli_out *o, const char *path)
{
    struct stat sb;
    const char *slash;
    char *dir;
    int have = 0;
    memset(o, 0, sizeof *o);
    o->path = path;
    if (!path || !*path) {
        cli_error("''", "not a file name");
        return CLI_FAIL;
    }
    if (lstat(path, &sb) == 0) {
        have = 1;
        if (S_ISLNK(sb.st_mode)) {
            have = stat(path, &sb) == 0;
            if (have && S_ISREG(sb.st_mode)) {
                /* replaced where the link points; the link stays */
                o->target = realpath(path, NULL);
                if (!o->target) {
                    cli_error(path, "cannot resolve: %s", strerror(errno));
                    return CLI_FAIL;
                }
            }
        }
    }
    if (have && S_ISDIR(sb.st_mode)) {
        cli_error(path, "cannot write: %s", strerror(EISDIR));
        return CLI_FAIL;
    }
    if (have) {
        o->exists = 1;
        o->dev = sb.st_dev;
        o->ino = sb.st_ino;
        o->mode = sb.st_mode & 07777;
        /* a device or FIFO, or /dev/stdout and its kin even when they
         * lead to a file (an append to it must stay an append): written,
         * never replaced */
        if (!S_ISREG(sb.st_mode) || strncmp(path, "/dev/", 5) == 0 ||
            strncmp(path, "/proc/", 6) == 0) {
            free(o->target);
            o->target = NULL;
            o->inplace = 1;
            return CLI_OK;
        }
        if (access(path, W_OK) != 0) {
            cli_error(path, "cannot write: %s", strerror(errno));
            return CLI_FAIL;
        }
    }
    if (!o->target) {
        o->target = strdup(path);
        if (!o->target) {
            cli_error(path, "out of memory");
            return CLI_FAIL;
        }
    }
    slash = strrchr(o->target, '/');
    if (!slash)
        dir = strdup(".");
    else if (slash == o->target)
        dir = strdup("/");
    else if ((dir = malloc((size_t)(slash - o->target) + 1)) != NULL) {
        memcpy(dir, o->target, (size_t)(slash - o->target));
        dir[slash - o->target] = '\0';
    }
    if (!dir) {
        cli_error(path, "out of memory");
        return CLI_FAIL;
    }
    if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode) ||
        access(dir, W_OK) != 0) {
        int e = errno;
        if (stat(dir, &sb) == 0 && !S_ISDIR(sb.st_mode))
            e = ENOTDIR;
        cli_error(path, "cannot write into %s: %s", dir, strerror(e));
        free(dir);
        cli_out_discard(o);
        return CLI_FAIL;
    }
    free(dir);
    return CLI_OK;
}

int cli_out_stage(cli_out *o)
{
    const char *base, *dot;
    char ext[24] = "";
    int fd;
    if (o->inplace || o->tmp)
        return CLI_OK;
    base = strrchr(o->target, '/');
    base = base ? base + 1 : o->target;
    dot = strrchr(base, '.');
    if (dot && dot != base && strlen(dot) < sizeof ext)
        strcpy(ext, dot);
    fd = create_beside(o->target, ext, o->exists ? 0600 : 0666, &o->tmp);
    if (fd < 0) {
        cli_error(o->path, "cannot create: %s", strerror(errno));
        return CLI_FAIL;
    }
    close(fd);
    return CLI_OK;
}

const char *cli_out_name(const cli_out *o)
{
    return o->inplace ? o->path : o->tmp;
}

int cli_out_write(cli_out *o, const char *text, size_t len)
{
    int fd, ok;
    if (cli_out_stage(o) != CLI_OK)
        return CLI_FAIL;
    fd = open(cli_out_name(o),
              O_WRONLY | O_NOCTTY |
                  (o->inplace ? O_APPEND : O_NOFOLLOW | O_TRUNC));
    if (fd < 0) {
        cli_error(o->path, "cannot open: %s", strerror(errno));
        return CLI_FAIL;
    }
    ok = 1;
    while (ok && len > 0) {
        ssize_t w = write(fd, text, len);
        if (w < 0 && errno == EINTR)
            continue;
        ok = w > 0;
        if (ok) {
            text += w;
            len -= (size_t)w;
        }
    }
    if (!ok && errno == 0)
        errno = ENOSPC;
    if (!ok) {
        int e = errno;
        close(fd);
        errno = e;
    } else {
        ok = close(fd) == 0;
    }
    if (!ok) {
        cli_error(o->path, "cannot write: %s", strerror(errno));
        return CLI_FAIL;
    }
    return CLI_OK;
}

int cli_outs_commit(cli_out *outs, size_t n)
{
    size_t i, j;
    int rc = CLI_OK;
    char **backup = calloc(n + 1, sizeof *backup);
    if (!backup) {
        cli_error(NULL, "out of memory");
        return CLI_FAIL;
    }
    for (i = 0; i < n; i++) {
        cli_out *o = &outs[i];
        if (o->inplace || !o->tmp)
            continue;
        if (o->exists && chmod(o->tmp, o->mode) != 0) {
            cli_error(o->path, "cannot set its mode: %s", strerror(errno));
            rc = CLI_FAIL;
            break;
        }
        if (n > 1 && o->exists) {
            /* a second name of the old file, to put it back if a later
             * rename fails */
            int k;
            backup[i] = malloc(strlen(o->target) + 16);
            for (k = 0; backup[i] && k < 100; k++) {
                tmp_name(backup[i], o->target, "");
                if (link(o->target, backup[i]) == 0)
                    break;
                if (errno != EEXIST)
                    k = 100;
            }
            if (backup[i] && k >= 100) {
                free(backup[i]);
                backup[i] = NULL;
            }
        }
        if (rename(o->tmp, o->target) != 0) {
            cli_error(o->path, "cannot move into place: %s",
                      strerror(errno));
            rc = CLI_FAIL;
            break;
        }
        free(o->tmp);
        o->tmp = NULL;
    }
    if (rc != CLI_OK) /* put back what the earlier renames replaced */
        for (j = i; j-- > 0;) {
            if (outs[j].inplace)
                continue;
            if (backup[j])
                rename(backup[j], outs[j].target);
            else
                remove(outs[j].target);
        }
    for (j = 0; j < n; j++)
        if (backup[j]) {
            remove(backup[j]); /* nothing left once put back */
            free(backup[j]);
        }
    free(backup);
    return rc;
}

void cli_out_discard(cli_out *o)
{
    if (o->tmp)
        remove(o->tmp);
    free(o->tmp);
    free(o->target);
    o->tmp = NULL;
    o->target = NULL;
}

/* The image a map_server YAML names (relative to the YAML's directory),
 * from a look at its first lines; NULL when path is no such YAML. */
static char *yaml_image(const char *path)
{
    char buf[4096], *line, *img = NULL;
    struct stat sb;
    size_t n;
    FILE *f;
    if (stat(path, &sb) != 0 || !S_ISREG(sb.st_mode))
        return NULL;
    f = fopen(path, "rb");
    if (!f)
        return NULL;
    n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    for (line = buf; line && *line; line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL) {
        char *v, *end;
        const char *slash;
        size_t dl;
        if (strncmp(line, "image:", 6) != 0)
            continue;
        v = line + 6;
        while (*v == ' ' || *v == '\t')
            v++;
        end = v + strcspn(v, "\r\n#");
        while (end > v && (end[-1] == ' ' || end[-1] == '\t'))
            end--;
        if (end - v >= 2 && (*v == '"' || *v == '\'') && end[-1] == *v) {
            v++;
            end--;
        }
        if (end == v)
            return NULL;
        slash = *v == '/' ? NULL : strrchr(path, '/');
        dl = slash ? (size_t)(slash - path) + 1 : 0;
        img = malloc(dl + (size_t)(end - v) + 1);
        if (img) {
            memcpy(img, path, dl);
            memcpy(img + dl, v, (size_t)(end - v));
            img[dl + (size_t)(end - v)] = '\0';
        }
        return img;
    }
    return NULL;
}

/* Whether output o is the file `input` (device and inode). */
static int same_file(const cli_out *o, const char *input)
{
    struct stat sb;
    return o->exists && stat(input, &sb) == 0 && sb.st_dev == o->dev &&
           sb.st_ino == o->ino && S_ISREG(sb.st_mode);
}

int cli_not_an_input(const cli_out *o, const char *const *inputs, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        char *img;
        if (!inputs[i])
            continue;
        if (same_file(o, inputs[i])) {
            cli_error(o->path,
                      "is the input %s; refusing to overwrite it", inputs[i]);
            return CLI_FAIL;
        }
        img = yaml_image(inputs[i]);
        if (img && same_file(o, img)) {
            cli_error(o->path,
                      "is the image of the input %s; refusing to overwrite "
                      "it",
                      inputs[i]);
            free(img);
            return CLI_FAIL;
        }
        free(img);
    }
    return CLI_OK;
}

int cli_write_text(const char *path, const char *text, size_t len,
                   const char *const *inputs, size_t ninputs)
{
    cli_out o;
    int rc;
    if (strcmp(path, "-") == 0) {
        if (fwrite(text, 1, len, stdout) != len || fflush(stdout) != 0) {
            cli_error("stdout", "%s", strerror(errno));
            return CLI_FAIL;
        }
        return CLI_OK;
    }
    rc = cli_out_check(&o, path);
    if (rc == CLI_OK)
        rc = cli_not_an_input(&o, inputs, ninputs);
    if (rc == CLI_OK)
        rc = cli_out_write(&o, text, len);
    if (rc == CLI_OK)
        rc = cli_outs_commit(&o, 1);
    cli_out_discard(&o);
    return rc;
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
