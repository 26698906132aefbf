/* cmd_analyze.c - brk analyze (placeholder until the command lands). */
#include "cli.h"

int cmd_analyze(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    cli_error(NULL, "analyze: not built yet");
    return CLI_FAIL;
}
