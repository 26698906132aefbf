/* cmd_analyze.c - brk analyze: the degree of brokenness of a map against a
 * reference, as a table like the paper's Table 1, JSON, a CSV row, a labels
 * image and an overlay. */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE
#include "cli.h"

#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

static void analyze_usage(FILE *f)
{
    fprintf(f,
            "usage: brk analyze [-ht] [-s N] [-P name=value] [-j FILE]\n"
            "                   [-c FILE] [-l OUT.png] [-O OUT.png]\n"
            "                   reference map\n"
            "\n"
            "Splits the map into the partitions that are each consistent with\n"
            "the reference but turned or shifted against each other (Birk's\n"
            "Algorithm 1) and prints the degree of brokenness n_BN, the global\n"
            "norm T_G, and for every partition its size ||L_i|| and rotation\n"
            "norm ||T_i|| in per cent, as the paper's Table 1, and the\n"
            "verdict: ok, partial (the partitions that pass their test of\n"
            "significance hold less than min_explained of the map) or\n"
            "no_match (none passes; n_BN is undefined, exit status 3).\n"
            "\n"
            "  -j, --json FILE     write the result as JSON (- = stdout,\n"
            "                      which replaces the table)\n"
            "  -t, --times         put wall-clock times into the JSON\n"
            "  -c, --csv FILE      append one row (header when the file is\n"
            "                      new or empty), for tables over many maps\n"
            "  -l, --labels FILE   16-bit grey PNG of the map's size: 0 free\n"
            "                      or unknown, k partition k-1, 65535\n"
            "                      occupied but in no partition\n"
            "  -O, --overlay FILE  colour PNG: the map's partitions over the\n"
            "                      reference in grey, and beside it the\n"
            "                      corrected map, every partition moved back\n"
            "  -s, --seed N        seed of the registrations (default 0)\n"
            "  -P name=value       set a parameter (brk params lists them)\n"
            "  -h, --help          this help\n");
}

/* ---- outputs ------------------------------------------------------------ */

static void print_table(const brk_report *rep, const char *map)
{
    size_t n = brk_report_partition_count(rep), i;
    printf("map: %s\n", map);
    printf("verdict: %s\n", brk_verdict_name(brk_report_verdict(rep)));
    if (n == 0) {
        printf("n_BN undefined: no partition passes its test\n");
        printf("unassigned: %zu of %zu occupied cells (100.0%%)\n",
               brk_report_occupied_cells(rep),
               brk_report_occupied_cells(rep));
        return;
    }
    printf("%-6s %-8s", "n_BN", "T_G (%)");
    for (i = 1; i < n; i++)
        printf(" ||T_%zu|| (%%)", i);
    for (i = 0; i < n; i++)
        printf(" ||L_%zu|| (%%)", i);
    printf(" %-8s\n", "t (s)");
    printf("%-6u %-8.1f", brk_report_n_bn(rep),
           100.0 * brk_report_t_global(rep));
    for (i = 1; i < n; i++)
        printf(" %12.1f",
               100.0 * brk_report_partition(rep, i, BRK_PART_NORM));
    for (i = 0; i < n; i++)
        printf(" %12.1f",
               100.0 * brk_report_partition(rep, i, BRK_PART_FRACTION));
    printf(" %-8.2f\n\n", brk_report_time(rep));
    printf("%-4s %8s %8s %8s %10s %8s %8s %10s %9s %9s %6s %8s %6s\n",
           "part", "cells", "L (%)", "T (%)", "rel (deg)", "rel tx", "rel ty",
           "abs (deg)", "abs tx", "abs ty", "conf", "conflict", "chance");
    for (i = 0; i < n; i++)
        printf("%-4zu %8.0f %8.1f %8.1f %10.2f %8.1f %8.1f %10.2f %9.1f "
               "%9.1f %6.2f %8.3f %6.3f\n",
               i, brk_report_partition(rep, i, BRK_PART_CELLS),
               100.0 * brk_report_partition(rep, i, BRK_PART_FRACTION),
               100.0 * brk_report_partition(rep, i, BRK_PART_NORM),
               brki_degrees(brk_report_partition(rep, i, BRK_PART_REL_THETA)),
               brk_report_partition(rep, i, BRK_PART_REL_TX),
               brk_report_partition(rep, i, BRK_PART_REL_TY),
               brki_degrees(brk_report_partition(rep, i, BRK_PART_THETA)),
               brk_report_partition(rep, i, BRK_PART_TX),
               brk_report_partition(rep, i, BRK_PART_TY),
               brk_report_partition(rep, i, BRK_PART_CONFIDENCE),
               brk_report_partition(rep, i, BRK_PART_CONFLICT),
               brk_report_partition(rep, i, BRK_PART_CHANCE));
    printf("unassigned: %.0f of %zu occupied cells (%.1f%%)\n",
           brk_report_unassigned_fraction(rep) *
               (double)brk_report_occupied_cells(rep),
           brk_report_occupied_cells(rep),
           100.0 * brk_report_unassigned_fraction(rep));
}

/* A CSV field (RFC 4180 quoting when needed). */
static void put_field(cli_text *t, const char *v)
{
    const char *c;
    if (!strpbrk(v, ",\"\r\n")) {
        cli_text_add(t, "%s", v);
        return;
    }
    cli_text_add(t, "\"");
    for (c = v; *c; c++) {
        if (*c == '"')
            cli_text_add(t, "\"\"");
        else
            cli_text_add(t, "%c", *c);
    }
    cli_text_add(t, "\"");
}

#define CSV_HEADER                                                        \
    "reference,map,seed,verdict,n_bn,t_global,unassigned_fraction,"        \
    "occupied_cells,time_s,fractions,norms\n"

/* Builds the row first and appends it (with the header when the file is
 * empty) in one write, so that a failure never leaves half a row. */
static int append_csv(const cli_out *out, const char *reference,
                      const char *map, uint64_t seed, const brk_report *rep)
{
    cli_text t = CLI_TEXT_INIT;
    size_t n = brk_report_partition_count(rep), i;
    const char *path = out->path;
    struct stat sb;
    int fd, rc = CLI_OK, created = 0;
    off_t size0 = 0;
    ssize_t w;
    put_field(&t, reference);
    cli_text_add(&t, ",");
    put_field(&t, map);
    cli_text_add(&t, ",%llu,%s,", (unsigned long long)seed,
                 brk_verdict_name(brk_report_verdict(rep)));
    if (n > 0) /* n_BN and T_G are empty fields when undefined */
        cli_text_add(&t, "%u,%.6f", brk_report_n_bn(rep),
                     brk_report_t_global(rep));
    else
        cli_text_add(&t, ",");
    cli_text_add(&t, ",%.6f,%zu,%.3f,", brk_report_unassigned_fraction(rep),
                 brk_report_occupied_cells(rep), brk_report_time(rep));
    for (i = 0; i < n; i++)
        cli_text_add(&t, "%s%.6f", i ? " " : "",
            brk_report_partition(rep, i, BRK_PART_FRACTION));
    cli_text_add(&t, ",");
    for (i = 1; i < n; i++)
        cli_text_add(&t, "%s%.6f", i > 1 ? " " : "",
            brk_report_partition(rep, i, BRK_PART_NORM));
    cli_text_add(&t, "\n");
    if (t.failed) {
        free(t.s);
        cli_error(path, "out of memory");
        return CLI_FAIL;
    }
    /* Created here (so removed again if the row cannot be written), or
     * appended to; the lock makes "is it empty, then the header" one step
     * among concurrent writers of one file. */
    fd = out->inplace ? -1
                      : open(path, O_WRONLY | O_APPEND | O_CREAT | O_EXCL |
                                       O_NOFOLLOW | O_NOCTTY,
                             0666);
    if (fd >= 0)
        created = 1;
    else if (out->inplace || errno == EEXIST)
        fd = open(path, O_WRONLY | O_APPEND | O_NOCTTY);
    if (fd < 0) {
        cli_error(path, "cannot open: %s", strerror(errno));
        free(t.s);
        return CLI_FAIL;
    }
    if (!out->inplace && flock(fd, LOCK_EX) != 0) {
        cli_error(path, "cannot lock: %s", strerror(errno));
        close(fd);
        if (created)
            remove(path);
        free(t.s);
        return CLI_FAIL;
    }
    if (fstat(fd, &sb) == 0 && S_ISREG(sb.st_mode))
        size0 = sb.st_size;
    if (size0 == 0) {
        /* a new file: header and row in the same write */
        cli_text h = CLI_TEXT_INIT;
        cli_text_add(&h, "%s%s", CSV_HEADER, t.s);
        if (h.failed) {
            free(h.s);
            free(t.s);
            close(fd);
            if (created)
                remove(path);
            cli_error(path, "out of memory");
            return CLI_FAIL;
        }
        free(t.s);
        t = h;
    }
    w = write(fd, t.s, t.len);
    if (w < 0 || (size_t)w != t.len) {
        cli_error(path, "cannot append: %s",
                  w < 0 ? strerror(errno) : strerror(ENOSPC));
        rc = CLI_FAIL;
    }
    if (rc == CLI_OK && !out->inplace && fsync(fd) != 0 && errno != EINVAL) {
        cli_error(path, "cannot append: %s", strerror(errno));
        rc = CLI_FAIL;
    }
    if (rc != CLI_OK && !out->inplace) {
        /* no half row; no new file that holds nothing */
        if (ftruncate(fd, size0) != 0) { /* best effort */
        }
        if (created && size0 == 0)
            remove(path);
    }
    if (close(fd) != 0 && rc == CLI_OK) {
        cli_error(path, "cannot append: %s", strerror(errno));
        rc = CLI_FAIL;
    }
    free(t.s);
    return rc;
}

static const uint8_t palette[][3] = {
    {230, 25, 75},  {60, 180, 75},   {0, 130, 200},  {245, 130, 48},
    {145, 30, 180}, {70, 200, 200},  {240, 50, 230}, {170, 170, 0},
    {0, 128, 128},  {170, 110, 40},  {128, 0, 0},    {0, 0, 128},
};
#define NPALETTE (sizeof palette / sizeof palette[0])

static void plot(uint8_t *img, size_t iw, size_t ih, size_t ox, size_t pw,
                 size_t ph, double x, double y, const uint8_t *c)
{
    double fx = floor(x + 0.5), fy = floor(y + 0.5);
    uint8_t *p;
    if (fx < 0 || fy < 0 || fx >= (double)pw || fy >= (double)ph)
        return;
    if ((size_t)fy >= ih || ox + (size_t)fx >= iw)
        return;
    p = img + 3 * ((size_t)fy * iw + ox + (size_t)fx);
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
}

static brk_pose2 part_pose(const brk_report *rep, size_t i)
{
    brk_pose2 p;
    p.theta = brk_report_partition(rep, i, BRK_PART_THETA);
    p.tx = brk_report_partition(rep, i, BRK_PART_TX);
    p.ty = brk_report_partition(rep, i, BRK_PART_TY);
    return p;
}

/* Left: the map, each partition in its colour, unassigned cells black,
 * over the reference in grey placed by partition 0. Right: the reference in
 * grey with every partition moved onto it by its own transform. */
static int write_overlay(brk_ctx *ctx, const cli_out *out,
                         const brk_grid *ref, const brk_grid *map,
                         const brk_report *rep, const uint16_t *labels)
{
    static const uint8_t grey[3] = {180, 180, 180}, black[3] = {0, 0, 0};
    size_t mw = brk_grid_width(map), mh = brk_grid_height(map);
    size_t rw = brk_grid_width(ref), rh = brk_grid_height(ref);
    size_t gap = 8, iw = mw + gap + rw, ih = mh > rh ? mh : rh, x, y;
    size_t n = brk_report_partition_count(rep);
    brk_pose2 t0, inv0, id = {0.0, 0.0, 0.0};
    uint8_t *img = malloc(iw * ih * 3);
    brk_status st;
    if (!img) {
        cli_error(out->path, "out of memory for a %zu x %zu overlay", iw,
                  ih);
        return CLI_FAIL;
    }
    memset(img, 255, iw * ih * 3);
    for (y = 0; y < ih; y++)
        for (x = mw; x < mw + gap; x++)
            memset(img + 3 * (y * iw + x), 96, 3);
    t0 = n ? part_pose(rep, 0) : id;
    inv0 = brki_pose_inverse_unwrapped(&t0);
    for (y = 0; y < rh; y++)
        for (x = 0; x < rw; x++) {
            double qx, qy;
            if (brk_grid_get(ref, x, y) != BRK_CELL_OCCUPIED)
                continue;
            brki_pose_apply(&inv0, (double)x, (double)y, &qx, &qy);
            plot(img, iw, ih, 0, mw, mh, qx, qy, grey);
            plot(img, iw, ih, mw + gap, rw, rh, (double)x, (double)y, grey);
        }
    for (y = 0; y < mh; y++)
        for (x = 0; x < mw; x++) {
            uint16_t l = labels[y * mw + x];
            const uint8_t *c;
            brk_pose2 t;
            double qx, qy;
            if (l == BRK_LABEL_NONE)
                continue;
            if (l == BRK_LABEL_UNASSIGNED) {
                c = black;
                t = t0;
            } else {
                c = palette[(l - 1) % NPALETTE];
                t = part_pose(rep, l - 1);
            }
            plot(img, iw, ih, 0, mw, mh, (double)x, (double)y, c);
            brki_pose_apply(&t, (double)x, (double)y, &qx, &qy);
            plot(img, iw, ih, mw + gap, rw, rh, qx, qy, c);
        }
    st = brk_image_write(ctx, cli_out_name(out), img, iw, ih, 3, 8, 0);
    free(img);
    if (st != BRK_OK)
        return cli_out_fail(ctx, out, st);
    return CLI_OK;
}

/* ---- all outputs or none ----------------------------------------------- */

/* ---- the command -------------------------------------------------------- */

/* What the command line asks for. */
typedef struct analyze_opts {
    const char *json, *csv, *labels, *overlay, *refpath, *mappath;
    int times;
    cli_opts common; /* -h, -s, -P */
} analyze_opts;

/* Parses the command line into o; CLI_OK, or the exit status of a usage
 * error or of --help (*done set; o->common is freed then). */
static int parse_options(int argc, char **argv, analyze_opts *o, int *done)
{
    const char *files[3];
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        {"json", required_argument, NULL, 'j'},
        {"times", no_argument, NULL, 't'},
        {"csv", required_argument, NULL, 'c'},
        {"labels", required_argument, NULL, 'l'},
        {"overlay", required_argument, NULL, 'O'},
        {"seed", required_argument, NULL, 's'},
        {NULL, 0, NULL, 0},
    };
    int ch, rc;
    *done = 1;
    if (cli_opts_init(&o->common, "analyze", analyze_usage, argc) != CLI_OK)
        return CLI_FAIL;
    o->common.seed_wants = "--seed wants a whole number";
    while ((ch = getopt_long(argc, argv, ":hj:tc:l:O:s:P:", longopts,
                             NULL)) != -1) {
        switch (ch) {
        case 'j':
            o->json = optarg;
            break;
        case 't':
            o->times = 1;
            break;
        case 'c':
            o->csv = optarg;
            break;
        case 'l':
            o->labels = optarg;
            break;
        case 'O':
            o->overlay = optarg;
            break;
        default:
            if ((rc = cli_option(&o->common, ch, argv)) != CLI_MORE)
                return rc;
        }
    }
    rc = cli_operands(&o->common, argc, 2, "needs two files: reference map",
                      NULL);
    if (rc != CLI_OK)
        return rc;
    files[0] = o->labels;
    files[1] = o->overlay;
    files[2] = o->csv;
    rc = cli_no_stdout(&o->common, files, 3,
                       "--labels, --overlay and --csv write files; - is not "
                       "supported");
    if (rc != CLI_OK)
        return rc;
    o->refpath = argv[optind];
    o->mappath = argv[optind + 1];
    *done = 0;
    return CLI_OK;
}

/* Reads both maps and analyses them; errors name the file they are
 * about. */
static int run(brk_ctx *ctx, const analyze_opts *o, brk_grid **ref,
               brk_grid **map, brk_report **rep)
{
    brk_status st;
    int rc = cli_read_map(ctx, o->refpath, ref);
    if (rc == CLI_OK)
        rc = cli_read_map(ctx, o->mappath, map);
    if (rc != CLI_OK)
        return rc;
    st = brk_analyze(ctx, *ref, *map, rep);
    if (st == BRK_E_RESOLUTION) {
        cli_error(NULL, "%s, %s: %s", o->refpath, o->mappath,
                  brk_ctx_last_error(ctx));
        return CLI_FAIL;
    }
    if (st != BRK_OK)
        return cli_fail(ctx,
                        st == BRK_E_EMPTY &&
                                brk_grid_count(*ref, BRK_CELL_OCCUPIED) == 0
                            ? o->refpath
                            : o->mappath,
                        st);
    return CLI_OK;
}

/* The outputs of one run, staged beside their targets until all are
 * written: JSON, labels, overlay (those given) and the CSV, checked with
 * the others but appended in place at the end. */
enum { OUT_JSON, OUT_LABELS, OUT_OVERLAY, OUT_CSV, N_OUT };
typedef struct outputs {
    cli_out out[N_OUT];
    int used[N_OUT];
    char *json_text;
    size_t json_len;
    uint16_t *labels;
} outputs;

/* Checks every output's target before anything is written. */
static int check_outputs(const analyze_opts *o, outputs *os)
{
    const char *paths[N_OUT];
    const char *inputs[2];
    size_t i;
    paths[OUT_JSON] = o->json && strcmp(o->json, "-") != 0 ? o->json : NULL;
    paths[OUT_LABELS] = o->labels;
    paths[OUT_OVERLAY] = o->overlay;
    paths[OUT_CSV] = o->csv;
    inputs[0] = o->refpath;
    inputs[1] = o->mappath;
    for (i = 0; i < N_OUT; i++) {
        if (!paths[i])
            continue;
        os->used[i] = 1;
        if (cli_out_check(&os->out[i], paths[i]) != CLI_OK)
            return CLI_FAIL;
        if (cli_not_an_input(&os->out[i], inputs, 2) != CLI_OK)
            return CLI_FAIL;
    }
    return CLI_OK;
}

/* Writes the JSON, labels and overlay files under temporary names (the
 * JSON text for stdout is kept in os->json_text). */
static int stage_outputs(brk_ctx *ctx, const analyze_opts *o,
                         const brk_grid *ref, const brk_grid *map,
                         const brk_report *rep, outputs *os)
{
    size_t w = brk_report_width(rep), h = brk_report_height(rep);
    brk_status st;
    int rc = CLI_OK;
    if (o->json) {
        double res = brk_grid_pair_resolution(ref, map);
        size_t len = brk_report_json(rep, res, o->times, NULL, 0);
        os->json_text = malloc(len + 1);
        if (!os->json_text) {
            cli_error(o->json, "out of memory");
            return CLI_FAIL;
        }
        brk_report_json(rep, res, o->times, os->json_text, len + 1);
        os->json_len = len;
        if (os->used[OUT_JSON]) {
            rc = cli_out_write(&os->out[OUT_JSON], os->json_text,
                               os->json_len);
            if (rc != CLI_OK)
                return rc;
        }
    }
    if (o->labels || o->overlay) {
        os->labels = malloc(w * h * sizeof *os->labels);
        if (!os->labels) {
            cli_error(o->mappath, "out of memory for the labels");
            return CLI_FAIL;
        }
        brk_report_labels(rep, os->labels, w * h, 0, 0);
    }
    if (o->labels) {
        cli_out *out = &os->out[OUT_LABELS];
        rc = cli_out_stage(out);
        if (rc != CLI_OK)
            return rc;
        st = brk_image_write(ctx, cli_out_name(out), os->labels, w, h, 1,
                             16, 0);
        if (st != BRK_OK)
            return cli_out_fail(ctx, out, st);
    }
    if (o->overlay) {
        rc = cli_out_stage(&os->out[OUT_OVERLAY]);
        if (rc != CLI_OK)
            return rc;
        rc = write_overlay(ctx, &os->out[OUT_OVERLAY], ref, map, rep,
                           os->labels);
    }
    return rc;
}

/* Renames the staged files into place (the CSV is appended after). */
static int commit_outputs(outputs *os)
{
    cli_out staged[OUT_CSV];
    size_t i, n = 0;
    int rc;
    for (i = 0; i < OUT_CSV; i++)
        if (os->used[i])
            staged[n++] = os->out[i];
    rc = cli_outs_commit(staged, n);
    for (i = 0, n = 0; i < OUT_CSV; i++)
        if (os->used[i])
            os->out[i] = staged[n++];
    return rc;
}

static void outputs_free(outputs *os)
{
    size_t i;
    for (i = 0; i < N_OUT; i++)
        if (os->used[i])
            cli_out_discard(&os->out[i]);
    free(os->json_text);
    free(os->labels);
}

/* The result on stdout: the JSON for --json -, else the table. */
static int print_result(const analyze_opts *o, const outputs *os,
                        const brk_report *rep)
{
    if (o->json && strcmp(o->json, "-") == 0)
        return cli_write_text("-", os->json_text, os->json_len, NULL, 0);
    print_table(rep, o->mappath);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        cli_error("stdout", "cannot write: %s", strerror(errno));
        return CLI_FAIL;
    }
    return CLI_OK;
}

/* The verdict on stderr when it is not ok, and the exit status it gives:
 * CLI_NO_MATCH (3) when no part of the map matches the reference. */
static int report_verdict(const analyze_opts *o, const brk_report *rep)
{
    switch (brk_report_verdict(rep)) {
    case BRK_VERDICT_NO_MATCH:
        cli_error(o->mappath, "no part of it matches %s", o->refpath);
        return CLI_NO_MATCH;
    case BRK_VERDICT_PARTIAL:
        cli_error(o->mappath,
                  "warning: its partitions explain only %.1f%% of its "
                  "occupied cells (verdict partial)",
                  100.0 * (1.0 - brk_report_unassigned_fraction(rep)));
        return CLI_OK;
    default:
        return CLI_OK;
    }
}

int cmd_analyze(int argc, char **argv)
{
    analyze_opts o;
    outputs os;
    brk_ctx *ctx = NULL;
    brk_grid *ref = NULL, *map = NULL;
    brk_report *rep = NULL;
    int rc, done;

    memset(&o, 0, sizeof o);
    memset(&os, 0, sizeof os);
    rc = parse_options(argc, argv, &o, &done);
    if (rc != CLI_OK || done)
        return rc;
    rc = cli_opts_open(&o.common, &ctx); /* frees the params */
    if (rc == CLI_OK)
        rc = run(ctx, &o, &ref, &map, &rep);
    /* Every output or none: check where they go, write them beside their
     * targets under temporary names, then rename them all into place and
     * append the CSV row last. */
    if (rc == CLI_OK)
        rc = check_outputs(&o, &os);
    if (rc == CLI_OK)
        rc = stage_outputs(ctx, &o, ref, map, rep, &os);
    if (rc == CLI_OK)
        rc = commit_outputs(&os);
    if (rc == CLI_OK && o.csv)
        rc = append_csv(&os.out[OUT_CSV], o.refpath, o.mappath, o.common.seed, rep);
    if (rc == CLI_OK)
        rc = print_result(&o, &os, rep);
    if (rc == CLI_OK)
        rc = report_verdict(&o, rep);
    outputs_free(&os);
    brk_report_free(rep);
    brk_grid_free(ref);
    brk_grid_free(map);
    brk_ctx_free(ctx);
    return rc;
}
