/* cmd_info.c - brk info: size, resolution, origin and cell counts of a map. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <getopt.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

static void info_usage(FILE *f)
{
    fprintf(f,
            "usage: brk info [-h] [--json] [-o file] [-P name=value] map\n"
            "\n"
            "Prints the size, resolution, origin and the occupied, free and\n"
            "unknown cell counts of a map (ROS map_server YAML, PNG or PGM).\n"
            "\n"
            "  -j, --json         JSON instead of text\n"
            "  -o, --output FILE  write to FILE instead of standard output\n"
            "  -P name=value      set a parameter (occupied_thresh and\n"
            "                     free_thresh apply to images without YAML)\n"
            "  -h, --help         this help\n");
}

/* The shortest text of v that reads back to v, with '.' whatever the
 * locale, without an exponent for ordinary magnitudes. */
static void num(char *buf, size_t cap, double v)
{
    int prec;
    char *p;
    double a = fabs(v);
    int fixed = a == 0.0 || (a >= 1e-5 && a < 1e15);
    for (prec = fixed ? 0 : 1; prec <= (fixed ? 25 : 17); prec++) {
        snprintf(buf, cap, fixed ? "%.*f" : "%.*g", prec, v);
        for (p = buf; *p; p++)
            if (*p == ',')
                *p = '.';
        if (strtod(buf, NULL) == v)
            break;
    }
}

/* num() for JSON: null for a value that is not finite (a resolution of
 * 1.7e308 makes an extent of inf), which JSON cannot write. */
static void jnum(char *buf, size_t cap, double v)
{
    if (isfinite(v))
        num(buf, cap, v);
    else
        snprintf(buf, cap, "null");
}

/* The length of the well-formed UTF-8 sequence at s (1 to 4), 0 when the
 * bytes there are none (a stray continuation byte, an overlong form, a
 * surrogate, a code point over U+10FFFF, a sequence cut short). */
static size_t utf8_len(const unsigned char *s)
{
    size_t n, k;
    unsigned long cp;
    if (s[0] < 0x80)
        return 1;
    if (s[0] >= 0xc2 && s[0] <= 0xdf)
        n = 2, cp = s[0] & 0x1f;
    else if (s[0] >= 0xe0 && s[0] <= 0xef)
        n = 3, cp = s[0] & 0x0f;
    else if (s[0] >= 0xf0 && s[0] <= 0xf4)
        n = 4, cp = s[0] & 0x07;
    else
        return 0;
    for (k = 1; k < n; k++) {
        if ((s[k] & 0xc0) != 0x80) /* also the terminating NUL */
            return 0;
        cp = cp << 6 | (s[k] & 0x3f);
    }
    if ((n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000) ||
        (cp >= 0xd800 && cp <= 0xdfff) || cp > 0x10ffff)
        return 0;
    return n;
}

/* s as a JSON string. A file name is bytes, not always UTF-8: a byte that
 * is not part of a well-formed UTF-8 sequence is written as \u00XX, the
 * code point of the same value (as if the byte were Latin-1), so that the
 * output is always valid JSON and the byte can be told back. */
static void add_json_string(cli_text *t, const char *str)
{
    const unsigned char *s = (const unsigned char *)str;
    cli_text_add(t, "\"");
    while (*s) {
        unsigned char c = *s;
        size_t n = utf8_len(s);
        if (c == '"' || c == '\\')
            cli_text_add(t, "\\%c", c);
        else if (c < 0x20 || c == 0x7f || n == 0)
            cli_text_add(t, "\\u%04x", c);
        else {
            cli_text_add(t, "%.*s", (int)n, (const char *)s);
            s += n;
            continue;
        }
        s++;
    }
    cli_text_add(t, "\"");
}

static double pct(size_t n, size_t total)
{
    return total ? 100.0 * (double)n / (double)total : 0.0;
}

/* walls: the occupied cells of brk_grid_walls(g), the walls of walls=1. */
static void describe(cli_text *t, const char *path, const brk_grid *g,
                     size_t walls, int json)
{
    size_t w = brk_grid_width(g), h = brk_grid_height(g), total = w * h;
    size_t occ = brk_grid_count(g, BRK_CELL_OCCUPIED);
    size_t fre = brk_grid_count(g, BRK_CELL_FREE);
    size_t unk = brk_grid_count(g, BRK_CELL_UNKNOWN);
    double res = brk_grid_resolution(g), ox, oy, oyaw;
    char a[64], b[64], c[64];
    brk_grid_origin(g, &ox, &oy, &oyaw);
    if (json) {
        cli_text_add(t, "{\"file\": ");
        add_json_string(t, path);
        cli_text_add(t, ", \"width\": %zu, \"height\": %zu, \"cells\": %zu", w, h,
            total);
        if (res > 0) {
            jnum(a, sizeof a, res);
            cli_text_add(t, ", \"resolution\": %s", a);
            jnum(a, sizeof a, (double)w * res);
            jnum(b, sizeof b, (double)h * res);
            cli_text_add(t, ", \"extent_m\": [%s, %s]", a, b);
        } else {
            cli_text_add(t, ", \"resolution\": null, \"extent_m\": null");
        }
        jnum(a, sizeof a, ox);
        jnum(b, sizeof b, oy);
        jnum(c, sizeof c, oyaw);
        cli_text_add(t, ", \"origin\": {\"x\": %s, \"y\": %s, \"yaw\": %s}", a, b, c);
        cli_text_add(t, ", \"occupied\": %zu, \"free\": %zu, \"unknown\": %zu", occ,
            fre, unk);
        cli_text_add(t, ", \"walls\": {\"0\": %zu, \"1\": %zu}", occ, walls);
        jnum(a, sizeof a, total ? (double)occ / (double)total : 0.0);
        jnum(b, sizeof b, total ? (double)fre / (double)total : 0.0);
        jnum(c, sizeof c, total ? (double)unk / (double)total : 0.0);
        cli_text_add(t,
            ", \"occupied_fraction\": %s, \"free_fraction\": %s, "
            "\"unknown_fraction\": %s}\n",
            a, b, c);
        return;
    }
    cli_text_add(t, "%s\n", path);
    cli_text_add(t, "  size        %zu x %zu cells", w, h);
    if (res > 0)
        cli_text_add(t, " (%.2f x %.2f m)", (double)w * res, (double)h * res);
    cli_text_add(t, "\n");
    if (res > 0) {
        num(a, sizeof a, res);
        cli_text_add(t, "  resolution  %s m/cell\n", a);
        num(a, sizeof a, ox);
        num(b, sizeof b, oy);
        cli_text_add(t, "  origin      x %s m, y %s m, yaw %.2f deg"
               " (pose of the bottom-left cell)\n",
            a, b, brki_degrees(oyaw));
    } else {
        cli_text_add(t, "  resolution  unknown (no YAML)\n");
    }
    cli_text_add(t, "  occupied    %zu (%.2f%%)\n", occ, pct(occ, total));
    cli_text_add(t, "  free        %zu (%.2f%%)\n", fre, pct(fre, total));
    cli_text_add(t, "  unknown     %zu (%.2f%%)\n", unk, pct(unk, total));
    cli_text_add(t, "  walls       %zu with walls=0 (occupied cells), %zu with "
                    "walls=1 (and the edges of free space)\n", occ, walls);
    /* walls drawn as the edge of free space: few occupied cells against
     * that edge */
    if (walls > occ && 4 * occ < walls - occ)
        cli_text_add(t, "  hint        few occupied cells against the edge "
                        "of free space: try -P walls=1\n");
}

int cmd_info(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        {"json", no_argument, NULL, 'j'},
        {"output", required_argument, NULL, 'o'},
        {NULL, 0, NULL, 0},
    };
    const char *output = "-";
    int json = 0, ch, rc;
    brk_ctx *ctx;
    brk_grid *g = NULL;
    cli_text t = CLI_TEXT_INIT;
    cli_opts o;

    if (cli_opts_init(&o, "info", info_usage, argc) != CLI_OK)
        return CLI_FAIL;
    while ((ch = getopt_long(argc, argv, ":hjo:P:", longopts, NULL)) != -1) {
        switch (ch) {
        case 'j':
            json = 1;
            break;
        case 'o':
            output = optarg;
            break;
        default:
            if ((rc = cli_option(&o, ch, argv)) != CLI_MORE)
                return rc;
        }
    }
    rc = cli_operands(&o, argc, 1, "takes one map file", "needs a map file");
    if (rc != CLI_OK)
        return rc;
    rc = cli_opts_open(&o, &ctx);
    if (rc != CLI_OK)
        return rc;
    rc = cli_read_map(ctx, argv[optind], &g);
    if (rc == CLI_OK) {
        brk_grid *wg = NULL;
        brk_status st = brk_grid_walls(ctx, g, &wg);
        if (st != BRK_OK) {
            rc = cli_fail(ctx, argv[optind], st);
            brk_grid_free(g);
            brk_ctx_free(ctx);
            return rc;
        }
        describe(&t, argv[optind], g, brk_grid_count(wg, BRK_CELL_OCCUPIED),
                 json);
        brk_grid_free(wg);
        if (t.failed) {
            cli_error(NULL, "out of memory");
            rc = CLI_FAIL;
        } else {
            const char *in = argv[optind];
            rc = cli_write_text(output, t.s, t.len, &in, 1);
        }
    }
    free(t.s);
    brk_grid_free(g);
    brk_ctx_free(ctx);
    return rc;
}
