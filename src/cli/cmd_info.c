/* cmd_info.c - brk info (placeholder until the command lands). */
#include "cli.h"

int cmd_info(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    cli_error(NULL, "info: not built yet");
    return CLI_FAIL;
}
