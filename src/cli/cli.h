/* cli.h - shared pieces of the brk tool. The tool uses only <brk.h>, and
 * the angles and transforms of src/pose.h (all static inline), so that it
 * turns and prints poses with the library's arithmetic. */
#ifndef BRK_CLI_H
#define BRK_CLI_H

#include <brk.h>
#include "../pose.h"
#include <stdint.h>
#include <stdio.h>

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

/* Parses "name=value" and sets the parameter; CLI_OK or CLI_USAGE. */
int cli_param(brk_ctx *ctx, const char *command, const char *assignment);
/* Number parsing with full checks; 0 on success, -1 otherwise. */
int cli_parse_u64(const char *s, uint64_t *out);
int cli_parse_double(const char *s, double *out);

/* Reads a map; CLI_OK or CLI_FAIL after the message. */
int cli_read_map(brk_ctx *ctx, const char *path, brk_grid **out);

/* Writes text to PATH ("-" = stdout) through a temporary file renamed into
 * place; CLI_OK or CLI_FAIL after the message. */
int cli_write_text(const char *path, const char *text, size_t len);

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
