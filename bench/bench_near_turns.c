/* bench_near_turns.c - how small a turn brk_analyze() tells apart.
 *
 *   make bench && build/bench/bench_near_turns [--sizes 200,400]
 *       [--degrees 1,1.5,2,3,4,5,7,10]
 *
 * For each size W (a W x 3W/4 grid) a reference of one floor with a few
 * inner walls, and a map of the same floor whose right half (x >= W/2) is
 * turned by each of the angles about the floor's centre, as a bump of the
 * robot there would leave it: n_BN 1, partition 1 turned by -angle onto
 * the reference. A turn by d degrees moves the far wall d * pi / 180 * W/2
 * cells ("far"). Prints, per case, the share of partition 1 (about: the
 * map's cells at x >= W/2, where the turned half draws nearly all of
 * its cells), n_BN found, and each partition's share and turn (map onto
 * reference). Figures are printed, never asserted.
 */
#include <brk.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

static int wall_at(size_t x, size_t y, size_t w, size_t h)
{
    return x == 0 || y == 0 || x == w - 1 || y == h - 1 ||
           (x == w * 5 / 12 && y < h * 2 / 3) ||
           (y == h / 3 && x > w * 7 / 12) ||
           (x > w / 8 && x < w / 4 && y == h * 3 / 4) ||
           (x == w * 3 / 4 && y > h / 2) ||
           (y == h * 2 / 3 && x > w / 2 && x < w * 2 / 3);
}

static int run(brk_ctx *ctx, size_t w, double deg)
{
    size_t h = w * 3 / 4, x, y, i, n, turned;
    double c = cos(deg * PI / 180.0), s = sin(deg * PI / 180.0);
    double cx = (double)w / 2.0, cy = (double)h / 2.0;
    brk_grid *ref = NULL, *map = NULL;
    brk_report *rep = NULL;
    if (brk_grid_new(ctx, w, h, &ref) != BRK_OK ||
        brk_grid_new(ctx, w, h, &map) != BRK_OK)
        goto fail;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double dx = (double)x - cx, dy = (double)y - cy;
            long qx, qy;
            if (!wall_at(x, y, w, h))
                continue;
            brk_grid_set(ref, x, y, BRK_CELL_OCCUPIED);
            if (x < w / 2) {
                brk_grid_set(map, x, y, BRK_CELL_OCCUPIED);
                continue;
            }
            qx = lround(cx + c * dx - s * dy);
            qy = lround(cy + s * dx + c * dy);
            if (qx >= 0 && qy >= 0 && qx < (long)w && qy < (long)h)
                brk_grid_set(map, (size_t)qx, (size_t)qy, BRK_CELL_OCCUPIED);
        }
    /* the true share of partition 1: the map's cells right of the half */
    for (y = 0, turned = 0; y < h; y++)
        for (x = w / 2; x < w; x++)
            turned += brk_grid_get(map, x, y) == BRK_CELL_OCCUPIED;
    if (brk_analyze(ctx, ref, map, &rep) != BRK_OK)
        goto fail;
    n = brk_report_partition_count(rep);
    printf("%4zu x %-4zu %6.2f %6.1f %6.1f%% %5u ", w, h, deg,
           deg * PI / 180.0 * (double)w / 2.0,
           100.0 * (double)turned / (double)brk_grid_count(map,
                                                         BRK_CELL_OCCUPIED),
           brk_report_n_bn(rep));
    for (i = 0; i < n; i++)
        printf("  %5.1f%% %7.2f", 100.0 * brk_report_partition(
                                              rep, i, BRK_PART_FRACTION),
               brk_report_partition(rep, i, BRK_PART_THETA) * 180.0 / PI);
    printf("\n");
    brk_report_free(rep);
    brk_grid_free(map);
    brk_grid_free(ref);
    return 0;
fail:
    fprintf(stderr, "bench_near_turns: %s\n", brk_ctx_last_error(ctx));
    brk_grid_free(map);
    brk_grid_free(ref);
    return 1;
}

/* The numbers of a comma-separated list, at most max of them. */
static size_t parse_list(const char *s, double *out, size_t max)
{
    size_t n = 0;
    char *end;
    while (*s && n < max) {
        out[n++] = strtod(s, &end);
        if (end == s)
            return 0;
        s = *end == ',' ? end + 1 : end;
    }
    return n;
}

int main(int argc, char **argv)
{
    double sizes[16] = {200, 400}, degs[32] = {1, 1.5, 2, 3, 4, 5, 7, 10};
    size_t ns = 2, nd = 8, i, j;
    int a, bad = 0;
    brk_ctx *ctx;
    for (a = 1; a < argc; a++) {
        if (strcmp(argv[a], "--sizes") == 0 && a + 1 < argc)
            ns = parse_list(argv[++a], sizes, 16);
        else if (strcmp(argv[a], "--degrees") == 0 && a + 1 < argc)
            nd = parse_list(argv[++a], degs, 32);
        else {
            fprintf(stderr, "usage: bench_near_turns [--sizes W,...] "
                            "[--degrees D,...]\n");
            return 2;
        }
    }
    for (i = 0; i < ns; i++)
        if (sizes[i] < 16 || sizes[i] > 20000) {
            fprintf(stderr, "bench_near_turns: sizes from 16 to 20000\n");
            return 2;
        }
    if (ns == 0 || nd == 0 || brk_ctx_new(&ctx, 0) != BRK_OK) {
        fprintf(stderr, "bench_near_turns: bad list or no context\n");
        return 2;
    }
    printf("libbrk %s: a floor whose right half is turned about its centre "
           "(true n_BN 1, partition 1 at -angle)\n",
           brk_version_string());
    printf("%-11s %6s %6s %7s %5s   partitions: share, turn (deg)\n",
           "grid", "angle", "far", "true_1", "n_BN");
    for (i = 0; i < ns; i++)
        for (j = 0; j < nd; j++)
            bad |= run(ctx, (size_t)sizes[i], degs[j]);
    brk_ctx_free(ctx);
    return bad;
}
