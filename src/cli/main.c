/* main.c - brk: map brokenness from the command line; the commands and
 * the dispatch to them. The shared pieces are in cli.c. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <getopt.h>
#include <string.h>
#include <unistd.h>

static const struct {
    const char *name;
    int (*fn)(int, char **);
    const char *summary;
} commands[] = {
    {"info", cmd_info, "size, resolution, origin and cell counts of a map"},
    {"dt", cmd_dt, "Manhattan distance transform as a 16-bit PNG"},
    {"register", cmd_register, "register a map onto a reference"},
    {"analyze", cmd_analyze, "degree of brokenness of a map"},
    {"perturb", cmd_perturb, "make a broken map with ground truth"},
    {"params", cmd_params, "list the parameters accepted by -P"},
};
#define NCOMMANDS (sizeof commands / sizeof commands[0])

static void usage(FILE *f)
{
    size_t i;
    fprintf(f, "usage: brk [-hV] command [options] file ...\n\ncommands:\n");
    for (i = 0; i < NCOMMANDS; i++)
        fprintf(f, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\nRun 'brk command -h' for the options of a command; "
               "see brk(1).\n");
}

int cmd_params(int argc, char **argv)
{
    size_t i;
    brk_param p;
    (void)argv;
    if (argc > 1 && (strcmp(argv[1], "-h") == 0 ||
                     strcmp(argv[1], "--help") == 0)) {
        printf("usage: brk params\n\nLists every parameter that -P "
               "name=value accepts, with bounds and default.\n");
        return CLI_OK;
    }
    if (argc > 1)
        return cli_usage("params", "takes no arguments");
    printf("%-20s %-10s %-22s %s\n", "name", "default", "bounds",
           "description");
    for (i = 0; brk_param_at(i, &p) == BRK_OK; i++) {
        brk_bounds b;
        double def;
        char bounds[64];
        brk_param_bounds(p, &b, &def);
        snprintf(bounds, sizeof bounds, "[%.15g, %.15g]", b.lower, b.upper);
        printf("%-20s %-10.10g %-22s %s%s\n", brk_param_name(p), def, bounds,
               brk_param_description(p),
               brk_param_is_integer(p) ? " (integer)" : "");
    }
    return CLI_OK;
}

/* Output lost on a full disk or a closed pipe is a failure, whatever the
 * command printed; reported once (not again when the command did). */
static int finish(int status)
{
    if (fflush(stdout) != 0 || ferror(stdout)) {
        if (!cli_stdout_reported())
            cli_error("stdout", "%s", strerror(errno ? errno : EIO));
        return status == CLI_OK ? CLI_FAIL : status;
    }
    return status;
}

int main(int argc, char **argv)
{
    size_t i;
    const char *cmd;
    if (argc < 2) {
        usage(stderr);
        return CLI_USAGE;
    }
    cmd = argv[1];
    if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0) {
        usage(stdout);
        return finish(CLI_OK);
    }
    if (strcmp(cmd, "-V") == 0 || strcmp(cmd, "--version") == 0) {
        printf("brk %s (libbrk %s)\n", BRK_VERSION_STRING,
               brk_version_string());
        return finish(CLI_OK);
    }
    if (cmd[0] == '-') {
        fprintf(stderr, "brk: unknown option '%s'\n", cmd);
        usage(stderr);
        return CLI_USAGE;
    }
    for (i = 0; i < NCOMMANDS; i++)
        if (strcmp(cmd, commands[i].name) == 0) {
            optind = 1;
            opterr = 0;
            return finish(commands[i].fn(argc - 1, argv + 1));
        }
    fprintf(stderr, "brk: unknown command '%s'\n", cmd);
    usage(stderr);
    return CLI_USAGE;
}
