/* cmd_dt.c - brk dt: the Manhattan distance transform of a map as a 16-bit
 * grey image. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <getopt.h>
#include <stdlib.h>
#include <string.h>

static void dt_usage(FILE *f)
{
    fprintf(f,
            "usage: brk dt [-h] [-m D] [-P name=value] -o out.png map\n"
            "\n"
            "Writes the exact Manhattan (taxicab) distance, in cells, from\n"
            "every cell of the map to the nearest occupied cell, as a 16-bit\n"
            "grey PNG (or PGM, by the extension) of the map's size. 65535\n"
            "means no occupied cell, or a distance of 65535 or more.\n"
            "\n"
            "  -o, --output FILE  the image to write (required)\n"
            "  -m, --max D        truncate: write min(distance, D)\n"
            "  -P name=value      set a parameter (occupied_thresh and\n"
            "                     free_thresh apply to images without YAML)\n"
            "  -h, --help         this help\n");
}

int cmd_dt(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        {"output", required_argument, NULL, 'o'},
        {"max", required_argument, NULL, 'm'},
        {NULL, 0, NULL, 0},
    };
    const char *output = NULL, *map;
    uint64_t maxd = BRK_DT_INFINITY;
    int ch, rc = CLI_OK;
    brk_ctx *ctx;
    brk_grid *g = NULL;
    uint32_t *dist = NULL;
    uint16_t *img = NULL;
    size_t w, h, n, i;
    brk_status st;
    cli_opts o;

    if (cli_opts_init(&o, "dt", dt_usage, argc) != CLI_OK)
        return CLI_FAIL;
    while ((ch = getopt_long(argc, argv, ":ho:m:P:", longopts, NULL)) !=
           -1) {
        switch (ch) {
        case 'o':
            output = optarg;
            break;
        case 'm':
            if (cli_parse_u64(optarg, &maxd) != 0 ||
                maxd > BRK_DT_INFINITY)
                return cli_opts_usage(&o,
                                      "--max wants a whole number of cells "
                                      "from 0 to %lu, not '%s'",
                                      (unsigned long)BRK_DT_INFINITY, optarg);
            break;
        default:
            if ((rc = cli_option(&o, ch, argv)) != CLI_MORE)
                return rc;
        }
    }
    rc = cli_operands(&o, argc, 1, "takes one map file", "needs a map file");
    if (rc != CLI_OK)
        return rc;
    if (!output)
        return cli_opts_usage(&o, "needs -o out.png");
    rc = cli_no_stdout(&o, &output, 1,
                       "writes an image file; -o - is not supported");
    if (rc != CLI_OK)
        return rc;
    map = argv[optind];
    rc = cli_opts_open(&o, &ctx);
    if (rc != CLI_OK)
        return rc;
    rc = cli_read_map(ctx, map, &g);
    if (rc != CLI_OK) {
        brk_ctx_free(ctx);
        return rc;
    }
    w = brk_grid_width(g);
    h = brk_grid_height(g);
    n = w * h;
    dist = malloc((n ? n : 1) * sizeof *dist);
    img = malloc((n ? n : 1) * sizeof *img);
    if (!dist || !img) {
        cli_error(map, "out of memory for %zu x %zu distances", w, h);
        rc = CLI_FAIL;
        goto done;
    }
    st = brk_dt_manhattan(ctx, g, (uint32_t)maxd, dist, n, 0, 0);
    if (st != BRK_OK) {
        rc = cli_fail(ctx, map, st);
        goto done;
    }
    if (brk_grid_count(g, BRK_CELL_OCCUPIED) == 0)
        fprintf(stderr, "brk: warning: %s: no occupied cell; every distance "
                        "is %u\n",
                map, maxd < 65535 ? (unsigned)maxd : 65535u);
    for (i = 0; i < n; i++)
        img[i] = dist[i] < 65535u ? (uint16_t)dist[i] : (uint16_t)65535u;
    {
        cli_out out;
        rc = cli_out_check(&out, output);
        if (rc == CLI_OK)
            rc = cli_not_an_input(&out, (const char *const *)&map, 1);
        if (rc == CLI_OK)
            rc = cli_out_stage(&out);
        if (rc == CLI_OK) {
            st = brk_image_write(ctx, cli_out_name(&out), img, w, h, 1, 16,
                                 0);
            if (st != BRK_OK)
                rc = cli_out_fail(ctx, &out, st);
        }
        if (rc == CLI_OK)
            rc = cli_outs_commit(&out, 1);
        cli_out_discard(&out);
    }
done:
    free(dist);
    free(img);
    brk_grid_free(g);
    brk_ctx_free(ctx);
    return rc;
}
