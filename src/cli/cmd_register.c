/* cmd_register.c - brk register (placeholder until the command lands). */
#include "cli.h"

int cmd_register(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    cli_error(NULL, "register: not built yet");
    return CLI_FAIL;
}
