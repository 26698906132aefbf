/* bench_analyze.c - time and accuracy of brk_analyze on generated broken
 * maps of the paper's kind: a simulated lidar robot with bump noise
 * (brk_perturb) through synthetic buildings of 500^2 to 2000^2 cells, with
 * n = 0..5 bumps; plus the target case of a 2000 x 2700 building.
 *
 *   bench_analyze [-s SEEDS] [-f FIRST] [-z SIZES] [-n MAXBUMPS] [-q]
 *     -s 3          seeds per case (default 2)
 *     -f 9          the first seed (default 1): -f 9 -s 4 runs seeds 9..12,
 *                   cases none of the tables above has seen
 *     -z 500,1000   building sides in cells (default 500,1000,1500,2000)
 *     -n 5          largest number of bumps (default 5)
 *     -q            no row per case, only the summaries
 *     -T            only the targets: the 1000^2 building of the default
 *                   table with n = 5, and 2000 x 2700 with n = 3
 *     -v            the library's log (debug included) on stderr
 *     -w DIR        also write each case as DIR/<case>-ref.yaml,
 *                   DIR/<case>-map.yaml (images beside),
 *                   DIR/<case>-labels.png (the true partition of each
 *                   cell, as `brk perturb` writes it) and
 *                   DIR/<case>-truth.json, for `brk analyze` (DIR is
 *                   made when missing)
 *
 * Prints one row per case (size, bumps, true and found n_BN, the share of
 * the smallest true partition, how close the closest pair of true
 * partitions lies (the largest distance, in cells, between where the
 * transforms of one and of another put a cell of the one; the smallest
 * such), largest error of a partition size
 * in points, unassigned share, occupied cells, seconds of brk_analyze,
 * wall and CPU), then the mean time by n and by size, seconds per
 * thousand occupied cells, and the cases with n_BN exact: all of them,
 * those whose partitions are all at least 3 % of the occupied cells (the
 * paper's smallest, its Table 1) and all more than 5 cells apart, and
 * apart those with a smaller partition and those with a closer pair. */
#define _POSIX_C_SOURCE 200809L
#include <brk.h>
#include "../tests/building.h" /* dense_building(): the maps */

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU seconds of this process (brk_analyze runs on one thread): the
 * figure that a shared machine does not inflate. */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void log_stderr(void *ud, brk_log_level level, const char *msg)
{
    (void)ud;
    (void)level;
    fprintf(stderr, "%s\n", msg);
}

typedef struct row {
    size_t side, bumps;
    unsigned true_n, found_n;
    double maxerr, unassigned, seconds, cpu;
    double smallest; /* share of the smallest true partition */
    double apart;    /* closest_pair(): cells (HUGE_VAL: one partition) */
    size_t occupied;
} row;

/* The paper's smallest partition, 3 % (its Table 1): cases with a true
 * partition under it are counted apart. */
#define PAPER_SMALLEST 0.03
/* A true partition whose cells another partition's transform puts no
 * more than this many cells from where its own puts them is at the edge
 * of what the analysis can tell apart: bench_near_turns finds a turn once
 * it moves the far wall by about 5 cells (twice the masking tolerance),
 * and none under 3.5 cells. Such cases are counted apart as well. */
#define NEAR_CELLS 5.0

/* How close the closest pair of true partitions lies: for each true
 * partition i and each other j, the largest distance between where the
 * transforms of i and of j put a cell of i; the smallest of those, in
 * cells. HUGE_VAL for fewer than two partitions, or when the labels
 * cannot be had. */
static double closest_pair(const brk_scenario *sc)
{
    const brk_grid *m = brk_scenario_map(sc);
    size_t w = brk_grid_width(m), h = brk_grid_height(m), n, x, y, i, j;
    size_t np = brk_scenario_partition_count(sc);
    double best = HUGE_VAL, c[64], sn[64], tx[64], ty[64];
    double far[64][64];
    uint16_t *lab;
    if (np < 2 || np > 64)
        return HUGE_VAL;
    n = w * h;
    lab = malloc(n * sizeof *lab + 1);
    if (!lab || brk_scenario_labels(sc, lab, n, 0, 0) != BRK_OK) {
        free(lab);
        return HUGE_VAL;
    }
    for (i = 0; i < np; i++) {
        double th = brk_scenario_partition(sc, i, BRK_PART_THETA);
        c[i] = cos(th);
        sn[i] = sin(th);
        tx[i] = brk_scenario_partition(sc, i, BRK_PART_TX);
        ty[i] = brk_scenario_partition(sc, i, BRK_PART_TY);
        for (j = 0; j < np; j++)
            far[i][j] = 0.0;
    }
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            size_t k = lab[y * w + x];
            if (k == 0 || k > np)
                continue; /* free, unknown or in no partition */
            k--;
            for (j = 0; j < np; j++) {
                double dx, dy, d;
                if (j == k)
                    continue;
                dx = (c[k] - c[j]) * (double)x - (sn[k] - sn[j]) * (double)y +
                     tx[k] - tx[j];
                dy = (sn[k] - sn[j]) * (double)x + (c[k] - c[j]) * (double)y +
                     ty[k] - ty[j];
                d = sqrt(dx * dx + dy * dy);
                if (d > far[k][j])
                    far[k][j] = d;
            }
        }
    for (i = 0; i < np; i++)
        for (j = 0; j < np; j++)
            if (j != i && far[i][j] < best)
                best = far[i][j];
    free(lab);
    return best;
}

static int cmp_desc(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? 1 : x > y ? -1 : 0;
}

static const char *write_dir; /* -w */

static void write_case(brk_ctx *ctx, const brk_scenario *sc, size_t side,
                       size_t bumps, uint64_t seed)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%zu-n%zu-s%llu-ref.yaml", write_dir,
             side, bumps, (unsigned long long)seed);
    if (brk_grid_write_yaml(ctx, brk_scenario_reference(sc), path, NULL) !=
        BRK_OK)
        fprintf(stderr, "write: %s\n", brk_ctx_last_error(ctx));
    snprintf(path, sizeof path, "%s/%zu-n%zu-s%llu-map.yaml", write_dir,
             side, bumps, (unsigned long long)seed);
    if (brk_grid_write_yaml(ctx, brk_scenario_map(sc), path, NULL) != BRK_OK)
        fprintf(stderr, "write: %s\n", brk_ctx_last_error(ctx));
    snprintf(path, sizeof path, "%s/%zu-n%zu-s%llu-labels.png", write_dir,
             side, bumps, (unsigned long long)seed);
    {
        const brk_grid *m = brk_scenario_map(sc);
        size_t w = brk_grid_width(m), h = brk_grid_height(m);
        uint16_t *lab = malloc(w * h * sizeof *lab + 1);
        if (!lab || brk_scenario_labels(sc, lab, w * h, 0, 0) != BRK_OK ||
            brk_image_write(ctx, path, lab, w, h, 1, 16, 0) != BRK_OK)
            fprintf(stderr, "write: %s failed\n", path);
        free(lab);
    }
    snprintf(path, sizeof path, "%s/%zu-n%zu-s%llu-truth.json", write_dir,
             side, bumps, (unsigned long long)seed);
    {
        size_t n = brk_scenario_json(sc, NULL, 0);
        char *buf = malloc(n + 1);
        FILE *f = fopen(path, "w");
        if (buf && f) {
            brk_scenario_json(sc, buf, n + 1);
            fputs(buf, f);
        }
        if (!buf || !f || fclose(f) != 0)
            fprintf(stderr, "write: %s failed\n", path);
        free(buf);
    }
}

static int run_case(brk_ctx *ctx, const brk_grid *env, size_t bumps,
                    uint64_t seed, row *r)
{
    brk_scenario *sc = NULL;
    brk_report *rep = NULL;
    double t0, c0, f[64], tr[64];
    size_t n, nt, i;
    brk_ctx_seed(ctx, seed);
    brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, (double)bumps);
    if (brk_perturb(ctx, env, &sc) != BRK_OK) {
        fprintf(stderr, "perturb: %s\n", brk_ctx_last_error(ctx));
        return -1;
    }
    if (write_dir)
        write_case(ctx, sc, r->side, bumps, seed);
    t0 = now();
    c0 = cpu_now();
    if (brk_analyze(ctx, brk_scenario_reference(sc), brk_scenario_map(sc),
                    &rep) != BRK_OK) {
        fprintf(stderr, "analyze: %s\n", brk_ctx_last_error(ctx));
        brk_scenario_free(sc);
        return -1;
    }
    r->seconds = now() - t0;
    r->cpu = cpu_now() - c0;
    r->bumps = bumps;
    r->true_n = brk_scenario_n_bn(sc);
    r->found_n = brk_report_n_bn(rep);
    r->unassigned = brk_report_unassigned_fraction(rep);
    r->occupied = brk_report_occupied_cells(rep);
    n = brk_report_partition_count(rep);
    nt = brk_scenario_partition_count(sc);
    for (i = 0; i < n && i < 64; i++)
        f[i] = brk_report_partition(rep, i, BRK_PART_FRACTION);
    for (i = 0; i < nt && i < 64; i++)
        tr[i] = brk_scenario_partition(sc, i, BRK_PART_FRACTION);
    qsort(f, n < 64 ? n : 64, sizeof *f, cmp_desc);
    qsort(tr, nt < 64 ? nt : 64, sizeof *tr, cmp_desc);
    r->smallest = nt > 0 ? tr[(nt < 64 ? nt : 64) - 1] : 1.0;
    r->apart = closest_pair(sc);
    r->maxerr = 0.0;
    for (i = 0; i < 64 && (i < n || i < nt); i++) {
        double e = fabs((i < n ? f[i] : 0.0) - (i < nt ? tr[i] : 0.0));
        if (e > r->maxerr)
            r->maxerr = e;
    }
    brk_report_free(rep);
    brk_scenario_free(sc);
    return 0;
}

static void print_row(const row *r, const char *what)
{
    char apart[16];
    if (r->apart == HUGE_VAL)
        snprintf(apart, sizeof apart, "-");
    else
        snprintf(apart, sizeof apart, "%.1f", r->apart);
    printf("%-10s %5zu %5zu %6u %6u %7.1f %7s %7.1f %7.1f %9zu %8.3f %8.3f "
           "%s\n",
           what, r->side, r->bumps, r->true_n, r->found_n,
           100.0 * r->smallest, apart, 100.0 * r->maxerr,
           100.0 * r->unassigned, r->occupied, r->seconds, r->cpu,
           r->true_n == r->found_n ? "" : "  <- n_BN wrong");
}

int main(int argc, char **argv)
{
    size_t sides[16] = {500, 1000, 1500, 2000}, nsides = 4, maxb = 5;
    size_t seeds = 2, i, b, k, nrows = 0, exact = 0;
    size_t small = 0, small_exact = 0; /* cases under PAPER_SMALLEST */
    size_t near = 0, near_exact = 0;   /* a pair within NEAR_CELLS    */
    size_t edge = 0, edge_exact = 0;   /* either                      */
    uint64_t first = 1;
    int quiet = 0, targets = 0, verbose = 0;
    brk_ctx *ctx;
    row *rows;
    double by_n[16] = {0}, cnt_n[16] = {0}, sum_cells = 0, sum_t = 0;
    for (i = 1; i < (size_t)argc; i++) {
        if (strcmp(argv[i], "-s") == 0 && i + 1 < (size_t)argc)
            seeds = (size_t)atoi(argv[++i]);
        else if (strcmp(argv[i], "-f") == 0 && i + 1 < (size_t)argc)
            first = strtoull(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "-n") == 0 && i + 1 < (size_t)argc)
            maxb = (size_t)atoi(argv[++i]);
        else if (strcmp(argv[i], "-q") == 0)
            quiet = 1;
        else if (strcmp(argv[i], "-T") == 0)
            targets = 1;
        else if (strcmp(argv[i], "-v") == 0)
            verbose = 1;
        else if (strcmp(argv[i], "-w") == 0 && i + 1 < (size_t)argc)
            write_dir = argv[++i];
        else if (strcmp(argv[i], "-z") == 0 && i + 1 < (size_t)argc) {
            char *p = argv[++i];
            nsides = 0;
            while (*p && nsides < 16) {
                sides[nsides++] = (size_t)strtoul(p, &p, 10);
                if (*p == ',')
                    p++;
            }
        } else {
            fprintf(stderr, "usage: bench_analyze [-s SEEDS] [-f FIRST] "
                            "[-z SIDES] [-n MAXBUMPS] [-q] [-T] [-v] "
                            "[-w DIR]\n");
            return 2;
        }
    }
    if (maxb > 15)
        maxb = 15;
    if (write_dir && mkdir(write_dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "bench_analyze: -w %s: %s\n", write_dir,
                strerror(errno));
        return 1;
    }
    if (brk_ctx_new(&ctx, 1) != BRK_OK)
        return 1;
    if (verbose)
        brk_ctx_set_log(ctx, log_stderr, NULL);
    rows = calloc((nsides + 1) * (maxb + 1) * seeds + 8, sizeof *rows);
    if (!rows)
        return 1;
    printf("libbrk %s: brk_analyze on brk_perturb maps of synthetic "
           "buildings\n",
           brk_version_string());
    printf("%-10s %5s %5s %6s %6s %7s %7s %7s %7s %9s %8s %8s\n", "case",
           "side", "bumps", "true_n", "found", "min_%", "apart", "err_pt",
           "unas_%",
           "occupied", "seconds", "cpu_s");
    if (targets) {
        /* the 1000^2 building of the default table, n = 5 only */
        brk_grid *env = dense_building(ctx, 1000, 1000, 8);
        for (k = 0; env && k < seeds; k++) {
            row *r = &rows[nrows];
            r->side = 1000;
            if (run_case(ctx, env, 5, first + k, r) != 0)
                continue;
            print_row(r, "1000^2");
            nrows++;
        }
        brk_grid_free(env);
        nsides = 0;
    }
    for (i = 0; i < nsides; i++) {
        brk_grid *env =
            dense_building(ctx, sides[i], sides[i], 7u + (uint32_t)i);
        if (!env)
            return 1;
        for (b = 0; b <= maxb; b++)
            for (k = 0; k < seeds; k++) {
                row *r = &rows[nrows];
                char what[32];
                r->side = sides[i];
                if (run_case(ctx, env, b, first + k, r) != 0)
                    continue;
                snprintf(what, sizeof what, "s%llu",
                         (unsigned long long)(first + k));
                if (!quiet)
                    print_row(r, what);
                fflush(stdout);
                nrows++;
            }
        brk_grid_free(env);
    }
    /* the target case: 2000 x 2700 with n = 3 */
    {
        brk_grid *env = dense_building(ctx, 2000, 2700, 99);
        for (k = 0; env && k < seeds; k++) {
            row *r = &rows[nrows];
            r->side = 2700;
            if (run_case(ctx, env, 3, first + k, r) != 0)
                continue;
            print_row(r, "2000x2700");
            nrows++;
        }
        brk_grid_free(env);
    }
    for (i = 0; i < nrows; i++) {
        exact += rows[i].true_n == rows[i].found_n;
        if (rows[i].smallest < PAPER_SMALLEST) {
            small++;
            small_exact += rows[i].true_n == rows[i].found_n;
        }
        if (rows[i].apart <= NEAR_CELLS) {
            near++;
            near_exact += rows[i].true_n == rows[i].found_n;
        }
        if (rows[i].smallest < PAPER_SMALLEST ||
            rows[i].apart <= NEAR_CELLS) {
            edge++;
            edge_exact += rows[i].true_n == rows[i].found_n;
        }
        if (rows[i].bumps < 16) {
            by_n[rows[i].bumps] += rows[i].seconds;
            cnt_n[rows[i].bumps] += 1;
        }
        sum_cells += (double)rows[i].occupied;
        sum_t += rows[i].seconds;
    }
    printf("\nmean seconds by bumps:");
    for (b = 0; b <= maxb; b++)
        if (cnt_n[b] > 0)
            printf("  n=%zu %.3f", b, by_n[b] / cnt_n[b]);
    printf("\nmean seconds by side:");
    for (i = 0; i < nsides; i++) {
        double t = 0, c = 0, cells = 0;
        for (k = 0; k < nrows; k++)
            if (rows[k].side == sides[i]) {
                t += rows[k].seconds;
                c += 1;
                cells += (double)rows[k].occupied;
            }
        if (c > 0)
            printf("  %zu^2 %.3f (%.0f occupied)", sides[i], t / c, cells / c);
    }
    printf("\nseconds per 1000 occupied cells: %.4f\n",
           sum_cells > 0 ? 1000.0 * sum_t / sum_cells : 0.0);
    printf("n_BN exact: %zu of %zu cases\n", exact, nrows);
    printf("  every partition at least %.0f %% (the paper's smallest) and "
           "every pair more than %.0f cells apart: %zu of %zu\n"
           "  a partition under %.0f %%: %zu of %zu\n"
           "  two partitions within %.0f cells of each other: %zu of %zu\n",
           100.0 * PAPER_SMALLEST, NEAR_CELLS, exact - edge_exact,
           nrows - edge, 100.0 * PAPER_SMALLEST, small_exact, small,
           NEAR_CELLS, near_exact, near);
    free(rows);
    brk_ctx_free(ctx);
    return 0;
}
