/* cli.h - shared pieces of the brk tool. The tool uses only <brk.h>, and
 * the angles and transforms of src/pose.h (all static inline), so that it
 * turns and prints poses with the library's arithmetic. */
#ifndef BRK_CLI_H
#define BRK_CLI_H

#include <brk.h>
#include "../pose.h"
#include <stdint.h>
#include <stdio.h>
#include <sys/types.h>

/* Exit statuses, documented in brk(1). */
#define CLI_OK 0
#define CLI_FAIL 1
#define CLI_USAGE 2
#define CLI_NO_MATCH 3 /* brk analyze: no part of the map matches */

/* Commands: argv[0] is the command name; getopt state is reset before. */
int cmd_info(int argc, char **argv);
int cmd_dt(int argc, char **argv);
int cmd_register(int argc, char **argv);
int cmd_analyze(int argc, char **argv);
int cmd_perturb(int argc, char **argv);
int cmd_params(int argc, char **argv);

/* "brk: FILE: message" (FILE may be NULL) on stderr. */
void cli_error(const char *file, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Whether cli_error() has reported a failure of standard output (named
 * "stdout", with its error indicator set): main's check at exit then
 * fails the run without a second message. */
int cli_stdout_reported(void);
/* A usage error of COMMAND: message, then a hint to -h; returns CLI_USAGE. */
int cli_usage(const char *command, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* The usage error for what getopt_long returned as ':' (a missing value)
 * or '?' (an unknown option), short or long; returns CLI_USAGE. */
int cli_bad_option(const char *command, int ch, char **argv);

/* Reports a library failure on FILE: "brk: FILE: <last error or strerror>".
 * Returns CLI_FAIL. */
int cli_fail(brk_ctx *ctx, const char *file, brk_status st);

/* A context with the given seed whose warnings go to stderr as
 * "brk: warning: ..." and whose progress goes to stderr when it is a
 * terminal. NULL (after a message) if it cannot be made. */
brk_ctx *cli_context(uint64_t seed);

/* cli_context() and then every "name=value" of params[0..np-1] through
 * cli_param(); frees params in every case. CLI_OK with *ctx set, or
 * CLI_FAIL / CLI_USAGE (after the message) with *ctx NULL. */
int cli_open(const char *command, uint64_t seed, char **params, size_t np,
             brk_ctx **ctx);

/* ---- the options every command shares ----------------------------------
 * -h, -s N (in the commands with a seed), -P name=value (collected until
 * the context exists) and getopt's usage errors, the count of operands and
 * the refusal of "-" for files. A command sets up a cli_opts, handles its
 * own options in its switch and passes every other one to cli_option in
 * the default branch:
 *
 *     if (cli_opts_init(&o, "dt", dt_usage, argc) != CLI_OK)
 *         return CLI_FAIL;
 *     while ((ch = getopt_long(argc, argv, ":ho:P:", longopts, NULL)) != -1)
 *         switch (ch) {
 *         case 'o': output = optarg; break;
 *         default:
 *             if ((rc = cli_option(&o, ch, argv)) != CLI_MORE)
 *                 return rc;
 *         }
 *     if ((rc = cli_operands(&o, argc, 1, "takes one map file",
 *                            "needs a map file")) != CLI_OK)
 *         return rc;
 *     rc = cli_opts_open(&o, &ctx);
 *
 * Every function that returns a usage error (or the CLI_OK of -h) frees
 * the parameters first, so that the command can just return it. */

/* cli_option took the option and parsing goes on. */
#define CLI_MORE (-1)

typedef struct cli_opts {
    const char *command;    /* "brk COMMAND: ..." in the messages          */
    void (*usage)(FILE *);  /* the help that -h prints on stdout           */
    const char *seed_wants; /* for a bad -s: "SEED_WANTS, not 'VALUE'";    */
                            /* NULL: the command has no -s                 */
    uint64_t seed;          /* -s N; 0 unless the command sets a default   */
    char **params;          /* the -P assignments, np of them              */
    size_t np;
} cli_opts;

/* Sets up o for a command given argc arguments: no seed option, seed 0.
 * CLI_OK, or CLI_FAIL after "out of memory". */
int cli_opts_init(cli_opts *o, const char *command, void (*usage)(FILE *),
                  int argc);
/* Frees the parameters (safe to repeat). */
void cli_opts_free(cli_opts *o);
/* What getopt_long returned, when it is none of the command's own
 * options: -h prints the help and returns CLI_OK; -s (with seed_wants)
 * and -P are stored and return CLI_MORE; a bad seed, ':', '?' and anything
 * else are a usage error (cli_bad_option) and return CLI_USAGE. */
int cli_option(cli_opts *o, int ch, char **argv);
/* A usage error of o->command (as cli_usage); returns CLI_USAGE. */
int cli_opts_usage(cli_opts *o, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Whether exactly `want` operands follow the options: CLI_OK, or the
 * usage error `wrong` (`none` instead when there is no operand at all and
 * `none` is not NULL). */
int cli_operands(cli_opts *o, int argc, int want, const char *wrong,
                 const char *none);
/* Whether none of paths[0 .. n-1] (NULL: not given) is "-": CLI_OK, or
 * the usage error `msg`. */
int cli_no_stdout(cli_opts *o, const char *const *paths, size_t n,
                  const char *msg);
/* cli_open() with o's seed and parameters, which it frees. */
int cli_opts_open(cli_opts *o, brk_ctx **ctx);

/* Parses "name=value" and sets the parameter; CLI_OK or CLI_USAGE. */
int cli_param(brk_ctx *ctx, const char *command, const char *assignment);
/* Number parsing with full checks; 0 on success, -1 otherwise. */
int cli_parse_u64(const char *s, uint64_t *out);
int cli_parse_double(const char *s, double *out);

/* Reads a map; CLI_OK or CLI_FAIL after the message. */
int cli_read_map(brk_ctx *ctx, const char *path, brk_grid **out);

/* Writes text to PATH ("-" = stdout) as one cli_out (below), refusing a
 * PATH that is one of inputs[0..ninputs-1] (cli_not_an_input); CLI_OK or
 * CLI_FAIL after the message. */
int cli_write_text(const char *path, const char *text, size_t len,
                   const char *const *inputs, size_t ninputs);

/* ---- outputs -------------------------------------------------------------
 * Every file a command writes is first checked (cli_out_check: before
 * anything is written, so that a bad target fails the run while no file
 * has changed), then staged under a fresh name beside its target, created
 * exclusively (never through a planted link), and at the end all are
 * renamed into place together (cli_outs_commit), keeping an existing
 * file's mode. A device or FIFO (/dev/null, /dev/stdout) is written in
 * place; a symbolic link to a file is replaced where it points. */
typedef struct cli_out {
    const char *path; /* the user's name, in every message            */
    char *target;     /* where it goes (path, or what a link names)   */
    char *tmp;        /* the staged file, NULL before cli_out_stage   */
    int inplace;      /* a device or FIFO                              */
    int exists;       /* the target exists: dev, ino, mode are its     */
    dev_t dev;
    ino_t ino;
    mode_t mode;
} cli_out;

/* Whether PATH can take an output (not a directory, its directory
 * writable); sets up o. CLI_OK, or CLI_FAIL after the message. */
int cli_out_check(cli_out *o, const char *path);
/* Creates the staged file (nothing for a device); CLI_OK or CLI_FAIL. */
int cli_out_stage(cli_out *o);
/* The name to write to: the staged file, or the device itself. */
const char *cli_out_name(const cli_out *o);
/* Stages o and writes text to it; CLI_OK or CLI_FAIL after the message. */
int cli_out_write(cli_out *o, const char *text, size_t len);
/* Renames every staged outs[0..n-1] into place; when one fails, the
 * files the earlier ones replaced are put back. CLI_OK or CLI_FAIL. */
int cli_outs_commit(cli_out *outs, size_t n);
/* Removes what is still staged and frees o (safe to repeat). */
void cli_out_discard(cli_out *o);
/* Whether output o is none of inputs[0..n-1] (NULL entries skipped) nor
 * the image a YAML among them names: CLI_OK, or CLI_FAIL after a message
 * that names both. */
int cli_not_an_input(const cli_out *o, const char *const *inputs, size_t n);
/* cli_fail() for a library error about o's staged file: the message
 * names o->path instead. */
int cli_out_fail(brk_ctx *ctx, const cli_out *o, brk_status st);
/* cli_fail() with every `from` of the message replaced by `to`. */
int cli_fail_as(brk_ctx *ctx, const char *from, const char *to,
                brk_status st);

/* A string that grows as it is printed to. After an allocation failure
 * `failed` is set and further additions are ignored; free `s` with free(). */
typedef struct cli_text {
    char *s;
    size_t len, cap;
    int failed;
} cli_text;
#define CLI_TEXT_INIT {NULL, 0, 0, 0}
void cli_text_add(cli_text *t, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Whether stderr is a terminal (progress output). */
int cli_stderr_is_tty(void);

#endif
