/* cmd_dt.c - brk dt (placeholder until the command lands). */
#include "cli.h"

int cmd_dt(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    cli_error(NULL, "dt: not built yet");
    return CLI_FAIL;
}
