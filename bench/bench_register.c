/* bench_register.c - success rate and time of brk_register_arw() on pairs
 * made from real maps: the reference is a map of /work/shared/maps (or the
 * files given), the map a window of it turned by a random angle over the
 * full circle, shifted at random, often cropped to part of the building and
 * sprinkled with salt noise.
 *
 *   bench_register [-n PAIRS] [-s SEED] [-w DIR] [-v] [-p] [-S SIDE] [MAP ...]
 *
 * -n pairs per map (default 20), -s generator seed, -w DIR writes every pair
 * as PNG (map_server colours) plus DIR/pairs.tsv with the truth and
 * libbrk's answer, for bench_register_peers.py; -p also registers a part of
 * every other map - 3% of its occupied cells around a random one, through
 * map_mask - as brk_analyze does; -S SIDE makes every reference the
 * SIDE x SIDE square about its map's centre and every map a SIDE x SIDE
 * window of it (turned, shifted, salted as above) - e.g. -S 1000 for the
 * 1000 x 1000 timing. A registration succeeds when
 * its angle error is at most 1 degree and the mean displacement of the map's
 * occupied cells at most 2 cells. Prints one line per map and a total. */
#define _POSIX_C_SOURCE 200809L
#include <brk.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define PI 3.14159265358979323846

static const char *const default_maps[] = {
    "tb3-world/map.yaml",
    "aws-bookstore/map.yaml",
    "aws-small-house/map.yaml",
    "nav2-depot/depot.yaml",
    "hbrs-c069/map.yaml",
    "willow-full-stage/willow-full.pgm",
    "willow-2010-turtlebot/willow-2010-02-18-0.10.yaml",
    "upenn-levine-lobby/levinelobby.yaml",
    "intel-gondsm/intel.pgm",
    "sri-aic-kwing-stage/SRI-AIC-kwing.png",
    "aces-gondsm/aces.pgm",
    "mit-stata-basement/basement_fixed.map.yaml",
    "csail-gondsm/csail.pgm",
    "nav2-warehouse/warehouse.yaml",
    "aws-small-warehouse/map.yaml",
};

/* The generator's own PCG32, so pairs do not depend on libbrk. */
typedef struct gen {
    uint64_t state, inc;
} gen;
static uint32_t gen_u32(gen *g)
{
    uint64_t old = g->state;
    uint32_t xs, rot;
    g->state = old * 6364136223846793005ULL + g->inc;
    xs = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    rot = (uint32_t)(old >> 59u);
    return (xs >> rot) | (xs << ((32u - rot) & 31u));
}
static double gen_uniform(gen *g) { return gen_u32(g) / 4294967296.0; }

/* CPU time of this thread: the figure does not depend on what else the
 * machine runs (wall-clock time is printed beside it). */
static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double angle_err(double a, double b)
{
    double d = fmod(a - b, 2 * PI);
    if (d > PI) d -= 2 * PI;
    if (d < -PI) d += 2 * PI;
    return fabs(d) * 180.0 / PI;
}

static double mean_cell_err_mask(const brk_grid *m, const uint8_t *mask,
                                 brk_pose2 a, brk_pose2 b);
static double mean_cell_err(const brk_grid *m, brk_pose2 a, brk_pose2 b)
{
    return mean_cell_err_mask(m, NULL, a, b);
}

/* Mean displacement between the two transforms over the occupied cells of
 * m (those of mask when given). */
static double mean_cell_err_mask(const brk_grid *m, const uint8_t *mask,
                                 brk_pose2 a, brk_pose2 b)
{
    size_t x, y, n = 0;
    double sum = 0.0;
    for (y = 0; y < brk_grid_height(m); y++)
        for (x = 0; x < brk_grid_width(m); x++)
            if (brk_grid_get(m, x, y) == BRK_CELL_OCCUPIED &&
                (!mask || mask[y * brk_grid_width(m) + x])) {
                double ax = cos(a.theta) * x - sin(a.theta) * y + a.tx;
                double ay = sin(a.theta) * x + cos(a.theta) * y + a.ty;
                double bx = cos(b.theta) * x - sin(b.theta) * y + b.tx;
                double by = sin(b.theta) * x + cos(b.theta) * y + b.ty;
                sum += hypot(ax - bx, ay - by);
                n++;
            }
    return n ? sum / (double)n : 1e9;
}

/* One pair: map = window of ref seen through `truth`, cropped or not,
 * salted or not, by kind = index % 4. */
static brk_grid *make_pair(brk_ctx *ctx, const brk_grid *ref, gen *g,
                           int kind, size_t side, brk_pose2 *truth)
{
    size_t x, y, x0 = (size_t)-1, y0 = (size_t)-1, x1 = 0, y1 = 0;
    size_t rocc = brk_grid_count(ref, BRK_CELL_OCCUPIED);
    int tries;
    for (y = 0; y < brk_grid_height(ref); y++)
        for (x = 0; x < brk_grid_width(ref); x++)
            if (brk_grid_get(ref, x, y) == BRK_CELL_OCCUPIED) {
                if (x < x0) x0 = x;
                if (x > x1) x1 = x;
                if (y < y0) y0 = y;
                if (y > y1) y1 = y;
            }
    for (tries = 0; tries < 20; tries++) {
        double bw = (double)(x1 - x0 + 1), bh = (double)(y1 - y0 + 1);
        double th = 2 * PI * gen_uniform(g), c = cos(th), s = sin(th);
        double frac = 1.0, cxr, cyr, cxm, cym;
        size_t mw, mh;
        brk_pose2 inv;
        brk_grid *m = NULL;
        if (side) {
            /* a side x side window about the reference's centre */
            mw = mh = side;
            x0 = y0 = 0;
            x1 = brk_grid_width(ref) - 1;
            y1 = brk_grid_height(ref) - 1;
            bw = (double)brk_grid_width(ref);
            bh = (double)brk_grid_height(ref);
            frac = 0.8;
        } else if (kind & 1) {
            frac = 0.5 + 0.3 * gen_uniform(g);
            mw = (size_t)(frac * bw) + 1;
            mh = (size_t)(frac * bh) + 1;
        } else {
            mw = mh = (size_t)hypot(bw, bh) + 10;
        }
        cxr = x0 + bw / 2 + (1 - frac) * bw * (gen_uniform(g) - 0.5);
        cyr = y0 + bh / 2 + (1 - frac) * bh * (gen_uniform(g) - 0.5);
        if (!(kind & 1) && !side) {
            cxr += 20 * (gen_uniform(g) - 0.5);
            cyr += 20 * (gen_uniform(g) - 0.5);
        }
        cxm = (double)(mw - 1) / 2;
        cym = (double)(mh - 1) / 2;
        truth->theta = th;
        truth->tx = cxr - (c * cxm - s * cym);
        truth->ty = cyr - (s * cxm + c * cym);
        inv.theta = -th;
        inv.tx = -(c * truth->tx + s * truth->ty);
        inv.ty = -(-s * truth->tx + c * truth->ty);
        if (brk_grid_transform(ctx, ref, &inv, mw, mh, &m) != BRK_OK)
            return NULL;
        brk_grid_set_resolution(m, brk_grid_resolution(ref));
        if (kind & 2) {
            for (y = 0; y < mh; y++)
                for (x = 0; x < mw; x++)
                    if (brk_grid_get(m, x, y) == BRK_CELL_FREE &&
                        gen_uniform(g) < 0.01)
                        brk_grid_set(m, x, y, BRK_CELL_OCCUPIED);
        }
        if (brk_grid_count(m, BRK_CELL_OCCUPIED) >= rocc / 5)
            return m;
        brk_grid_free(m);
    }
    return NULL;
}

/* A mask that keeps the map's occupied cells nearest to a random occupied
 * cell, about `share` of them (a disc grown until it holds enough), the way
 * brk_analyze calls the registration for what is left of a map. */
static uint8_t *part_mask(const brk_grid *m, gen *g, double share)
{
    size_t w = brk_grid_width(m), h = brk_grid_height(m), n = 0, x, y, k;
    size_t want, pick, cx = 0, cy = 0;
    uint8_t *mask = calloc(w * h + 1, 1);
    double r;
    if (!mask)
        return NULL;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            n += brk_grid_get(m, x, y) == BRK_CELL_OCCUPIED;
    want = (size_t)(share * (double)n) + 1;
    pick = (size_t)(gen_uniform(g) * (double)n);
    for (y = 0, k = 0; y < h; y++)
        for (x = 0; x < w; x++)
            if (brk_grid_get(m, x, y) == BRK_CELL_OCCUPIED && k++ == pick) {
                cx = x;
                cy = y;
            }
    for (r = 4; r < (double)(w + h); r *= 1.15) {
        size_t c = 0;
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                double dx = (double)x - (double)cx, dy = (double)y - (double)cy;
                int in = dx * dx + dy * dy <= r * r &&
                         brk_grid_get(m, x, y) == BRK_CELL_OCCUPIED;
                mask[y * w + x] = (uint8_t)in;
                c += (size_t)in;
            }
        if (c >= want)
            break;
    }
    return mask;
}

int main(int argc, char **argv)
{
    const char *maps_dir = getenv("BRK_SHARED_MAPS");
    const char *write_dir = NULL;
    long pairs = 20;
    unsigned long long seed = 1;
    int verbose = 0, i, nfiles, parts = 0;
    size_t side = 0;
    double *part_t = NULL;
    long part_n = 0, part_ok = 0, part_big_n = 0, part_big_ok = 0;
    long part_wrong_acc = 0;
    const char *const *files;
    char path[4096];
    FILE *tsv = NULL;
    double *all_t = NULL, *big_t = NULL;
    long all_n = 0, all_ok = 0, big_n = 0, big_ok = 0, pair_id = 0;
    long wrong_acc = 0;
    brk_ctx *ctx = NULL;

    for (i = 1; i < argc && argv[i][0] == '-'; i++) {
        if (!strcmp(argv[i], "-n") && i + 1 < argc)
            pairs = atol(argv[++i]);
        else if (!strcmp(argv[i], "-s") && i + 1 < argc)
            seed = strtoull(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "-w") && i + 1 < argc)
            write_dir = argv[++i];
        else if (!strcmp(argv[i], "-v"))
            verbose = 1;
        else if (!strcmp(argv[i], "-p"))
            parts = 1;
        else if (!strcmp(argv[i], "-S") && i + 1 < argc)
            side = (size_t)atol(argv[++i]);
        else {
            fprintf(stderr, "usage: bench_register [-n PAIRS] [-s SEED] "
                            "[-w DIR] [-v] [-p] [-S SIDE] [MAP ...]\n");
            return 2;
        }
    }
    if (!maps_dir)
        maps_dir = "/work/shared/maps";
    if (i < argc) {
        files = (const char *const *)(argv + i);
        nfiles = argc - i;
    } else {
        files = default_maps;
        nfiles = (int)(sizeof default_maps / sizeof default_maps[0]);
    }
    if (brk_ctx_new(&ctx, 42) != BRK_OK)
        return 1;
    all_t = malloc(sizeof *all_t * (size_t)(pairs * nfiles + 1));
    big_t = malloc(sizeof *big_t * (size_t)(pairs * nfiles + 1));
    part_t = malloc(sizeof *part_t * (size_t)(pairs * nfiles + 1));
    if (!all_t || !big_t || !part_t)
        return 1;
    if (write_dir) {
        snprintf(path, sizeof path, "%s/pairs.tsv", write_dir);
        tsv = fopen(path, "w");
        if (!tsv) {
            perror(path);
            return 1;
        }
        fprintf(tsv, "id\tmap\tref_png\tmap_png\ttheta\ttx\tty\tbrk_theta"
                     "\tbrk_tx\tbrk_ty\tbrk_ms\tbrk_ok\tbrk_accepted\n");
    }
    printf("%-34s %9s %5s %8s %8s %8s %9s\n", "map", "size", "pairs",
           "success", "median", "p90", "accepted");
    for (i = 0; i < nfiles; i++) {
        brk_grid *ref = NULL;
        gen g;
        long k, ok = 0, acc = 0, n = 0;
        double *t = malloc(sizeof *t * (size_t)(pairs + 1));
        char refpng[4096];
        int big;
        if (!t)
            return 1;
        if (files[i][0] == '/')
            snprintf(path, sizeof path, "%s", files[i]);
        else
            snprintf(path, sizeof path, "%s/%s", maps_dir, files[i]);
        if (brk_grid_read(ctx, path, &ref) != BRK_OK) {
            printf("%-34s skipped: %s\n", files[i], brk_ctx_last_error(ctx));
            free(t);
            continue;
        }
        if (side) {
            /* the reference becomes the side x side square about the map's
             * centre (unknown where the map is smaller) */
            brk_pose2 shift;
            brk_grid *sq = NULL;
            shift.theta = 0;
            shift.tx = -(double)(((long)brk_grid_width(ref) - (long)side) / 2);
            shift.ty = -(double)(((long)brk_grid_height(ref) - (long)side) / 2);
            if (brk_grid_transform(ctx, ref, &shift, side, side, &sq) !=
                BRK_OK) {
                free(t);
                brk_grid_free(ref);
                continue;
            }
            brk_grid_set_resolution(sq, brk_grid_resolution(ref));
            brk_grid_free(ref);
            ref = sq;
        }
        big = brk_grid_width(ref) * brk_grid_height(ref) >= 700000;
        g.state = seed * 0x9E3779B97F4A7C15ULL + (uint64_t)i;
        g.inc = ((uint64_t)i << 1) | 1u;
        gen_u32(&g);
        if (write_dir) {
            snprintf(refpng, sizeof refpng, "%s/ref_%02d.png", write_dir, i);
            brk_grid_write_png(ctx, ref, refpng);
        }
        for (k = 0; k < pairs; k++) {
            brk_pose2 truth, p;
            brk_registration *reg = NULL;
            brk_grid *m = make_pair(ctx, ref, &g, (int)(k % 4), side, &truth);
            double t0, dt, ae, ce;
            brk_status st;
            int success;
            if (!m)
                continue;
            brk_ctx_seed(ctx, (uint64_t)k + 1);
            t0 = now();
            st = brk_register_arw(ctx, ref, m, NULL, &reg);
            dt = now() - t0;
            if (!reg) {
                printf("  pair %ld: %s\n", k, brk_ctx_last_error(ctx));
                brk_grid_free(m);
                continue;
            }
            brk_registration_pose(reg, &p);
            ae = angle_err(p.theta, truth.theta);
            ce = mean_cell_err(m, p, truth);
            success = ae <= 1.0 && ce <= 2.0;
            ok += success;
            acc += st == BRK_OK;
            t[n++] = dt;
            all_t[all_n++] = dt;
            all_ok += success;
            wrong_acc += !success && st == BRK_OK;
            if (big) {
                big_t[big_n++] = dt;
                big_ok += success;
            }
            if (verbose || !success)
                printf("  %s pair %ld kind %ld: truth %.2f deg (%.1f, %.1f)"
                       " got %.2f deg (%.1f, %.1f) err %.3f deg %.2f cells "
                       "conf %.2f %s %.1f ms\n",
                       success ? "ok  " : "FAIL", k, k % 4,
                       truth.theta * 180 / PI, truth.tx, truth.ty,
                       p.theta * 180 / PI, p.tx, p.ty, ae, ce,
                       brk_registration_get(reg, BRK_REG_CONFIDENCE),
                       st == BRK_OK ? "accepted" : "rejected", dt * 1e3);
            if (tsv) {
                char mp[4096];
                snprintf(mp, sizeof mp, "%s/map_%04ld.png", write_dir,
                         pair_id);
                brk_grid_write_png(ctx, m, mp);
                fprintf(tsv, "%ld\t%s\t%s\t%s\t%.17g\t%.17g\t%.17g\t%.17g\t"
                             "%.17g\t%.17g\t%.3f\t%d\t%d\n",
                        pair_id, files[i], refpng, mp, truth.theta, truth.tx,
                        truth.ty, p.theta, p.tx, p.ty, dt * 1e3, success,
                        st == BRK_OK);
            }
            pair_id++;
            brk_registration_free(reg);
            if (parts && !(k & 1)) {
                /* a 3% part of the map, registered through map_mask */
                uint8_t *mask = part_mask(m, &g, 0.03);
                reg = NULL;
                if (mask) {
                    t0 = now();
                    st = brk_register_arw_masked(ctx, ref, NULL, m, mask,
                                                 NULL, &reg);
                    dt = now() - t0;
                }
                if (reg) {
                    brk_registration_pose(reg, &p);
                    ae = angle_err(p.theta, truth.theta);
                    ce = mean_cell_err_mask(m, mask, p, truth);
                    success = ae <= 1.0 && ce <= 2.0;
                    part_ok += success;
                    part_t[part_n++] = dt;
                    if (brk_registration_get(reg, BRK_REG_MAP_CELLS) >= 100) {
                        part_big_n++;
                        part_big_ok += success;
                    }
                    part_wrong_acc += !success && st == BRK_OK;
                    if (verbose || !success)
                        printf("  %s part of pair %ld: %.0f cells, err %.3f "
                               "deg %.2f cells conf %.2f %s %.1f ms\n",
                               success ? "ok  " : "FAIL", k,
                               brk_registration_get(reg, BRK_REG_MAP_CELLS),
                               ae, ce,
                               brk_registration_get(reg, BRK_REG_CONFIDENCE),
                               st == BRK_OK ? "accepted" : "rejected",
                               dt * 1e3);
                    brk_registration_free(reg);
                }
                free(mask);
            }
            brk_grid_free(m);
        }
        qsort(t, (size_t)n, sizeof *t, cmp_double);
        if (n) {
            char size[32];
            snprintf(size, sizeof size, "%zux%zu", brk_grid_width(ref),
                     brk_grid_height(ref));
            printf("%-34s %9s %5ld %7.1f%% %6.1fms %6.1fms %8.1f%%\n",
                   files[i], size, n, 100.0 * ok / n, 1e3 * t[n / 2],
                   1e3 * t[(n * 9) / 10 < n ? (n * 9) / 10 : n - 1],
                   100.0 * acc / n);
        }
        fflush(stdout);
        free(t);
        brk_grid_free(ref);
    }
    qsort(all_t, (size_t)all_n, sizeof *all_t, cmp_double);
    qsort(big_t, (size_t)big_n, sizeof *big_t, cmp_double);
    if (all_n)
        printf("%-34s %9s %5ld %7.1f%% %6.1fms   (%ld wrong but accepted)\n",
               "all", "", all_n, 100.0 * all_ok / all_n,
               1e3 * all_t[all_n / 2], wrong_acc);
    if (big_n)
        printf("%-34s %9s %5ld %7.1f%% %6.1fms\n", "maps of >= 0.7 Mcells",
               "", big_n, 100.0 * big_ok / big_n, 1e3 * big_t[big_n / 2]);
    qsort(part_t, (size_t)part_n, sizeof *part_t, cmp_double);
    if (part_n) {
        printf("%-34s %9s %5ld %7.1f%% %6.1fms   (%ld wrong but accepted)\n",
               "3% parts (map_mask)", "", part_n, 100.0 * part_ok / part_n,
               1e3 * part_t[part_n / 2], part_wrong_acc);
        if (part_big_n)
            printf("%-34s %9s %5ld %7.1f%%\n", "  of them >= 100 cells", "",
                   part_big_n, 100.0 * part_big_ok / part_big_n);
    }
    if (tsv)
        fclose(tsv);
    free(part_t);
    free(all_t);
    free(big_t);
    brk_ctx_free(ctx);
    return 0;
}
