/* cmd_perturb.c - brk perturb (placeholder until the command lands). */
#include "cli.h"

int cmd_perturb(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    cli_error(NULL, "perturb: not built yet");
    return CLI_FAIL;
}
