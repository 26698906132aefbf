/* test_dt_manhattan.c - the exact L1 distance transform against brute force
 * and an independent raster reference, with strides, truncation, wrapped
 * grids and argument checks; the capped and the seeded variants (dt.h)
 * against brute force. */
#include "brk_test.h"

#include "brk_internal.h"
/* White box: the source itself, for dt_l1_tuned() (brki_dt_l1 with the
 * band and strip sizes given). Its functions then come from here, not
 * from libbrk.a. */
#include "dt_manhattan.c"

#include "rng.h" /* random masks */

#define INF BRK_DT_INFINITY

/* Brute force: min over target cells of |dx| + |dy|, then min(d, max). */
static void brute(const uint8_t *t, size_t w, size_t h, uint32_t max_dist,
                  uint32_t *out)
{
    size_t n = w * h, i, k, cnt = 0;
    size_t *tx = malloc((n ? n : 1) * sizeof *tx);
    size_t *ty = malloc((n ? n : 1) * sizeof *ty);
    assert_non_null(tx);
    assert_non_null(ty);
    for (i = 0; i < n; i++)
        if (t[i]) {
            tx[cnt] = i % w;
            ty[cnt] = i / w;
            cnt++;
        }
    for (i = 0; i < n; i++) {
        size_t x = i % w, y = i / w;
        uint32_t best = INF;
        for (k = 0; k < cnt; k++) {
            size_t dx = tx[k] > x ? tx[k] - x : x - tx[k];
            size_t dy = ty[k] > y ? ty[k] - y : y - ty[k];
            if (dx + dy < best)
                best = (uint32_t)(dx + dy);
        }
        out[i] = best < max_dist ? best : max_dist;
    }
    free(tx);
    free(ty);
}

/* Independent linear reference for larger grids: Rosenfeld and Pfaltz's
 * two raster scans with 64-bit saturating sums. */
static void raster(const uint8_t *t, size_t w, size_t h, uint32_t max_dist,
                   uint32_t *out)
{
    size_t x, y, n = w * h;
    uint64_t *d = malloc(n * sizeof *d);
    const uint64_t big = (uint64_t)1 << 40;
    assert_non_null(d);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            uint64_t v = t[y * w + x] ? 0 : big;
            if (x && d[y * w + x - 1] + 1 < v)
                v = d[y * w + x - 1] + 1;
            if (y && d[(y - 1) * w + x] + 1 < v)
                v = d[(y - 1) * w + x] + 1;
            d[y * w + x] = v;
        }
    for (y = h; y-- > 0;)
        for (x = w; x-- > 0;) {
            uint64_t v = d[y * w + x];
            if (x + 1 < w && d[y * w + x + 1] + 1 < v)
                v = d[y * w + x + 1] + 1;
            if (y + 1 < h && d[(y + 1) * w + x] + 1 < v)
                v = d[(y + 1) * w + x] + 1;
            d[y * w + x] = v;
        }
    for (x = 0; x < n; x++) {
        uint64_t v = d[x] >= big ? INF : d[x];
        out[x] = v < max_dist ? (uint32_t)v : max_dist;
    }
    free(d);
}

/* A random grid: codes 0/1/2 with `permille` occupied, a third of the rest
 * unknown (never a target); `targets` gets 1 where occupied. */
static void random_codes(brki_rng *rng, uint8_t *codes, uint8_t *targets,
                         size_t n, uint32_t permille)
{
    size_t i;
    for (i = 0; i < n; i++) {
        int occ = brki_rng_below(rng, 1000) < permille;
        codes[i] = occ ? BRK_CELL_OCCUPIED
                       : (brki_rng_below(rng, 3) == 0 ? BRK_CELL_UNKNOWN
                                                      : BRK_CELL_FREE);
        targets[i] = (uint8_t)occ;
    }
}

static brk_grid *grid_from_codes(brk_ctx *ctx, const uint8_t *codes,
                                 size_t w, size_t h)
{
    brk_grid *g = NULL;
    size_t x, y;
    assert_status_ok(ctx, brk_grid_new(ctx, w, h, &g));
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            assert_status_ok(ctx, brk_grid_set(g, x, y,
                                               (brk_cell)codes[y * w + x]));
    return g;
}

static void assert_same(const uint32_t *got, const uint32_t *want, size_t w,
                        size_t h, const char *what)
{
    size_t i;
    for (i = 0; i < w * h; i++)
        if (got[i] != want[i])
            fail_msg("%s: %zu x %zu grid, cell (%zu, %zu): got %u, want %u",
                     what, w, h, i % w, i / w, got[i], want[i]);
}

static uint32_t pick_density(brki_rng *rng, unsigned i)
{
    static const uint32_t fixed[] = {0, 1000, 1, 10, 50, 200, 500, 900};
    if (i < sizeof fixed / sizeof fixed[0])
        return fixed[i];
    return brki_rng_below(rng, 1001);
}

static size_t pick_size(brki_rng *rng)
{
    uint32_t r = brki_rng_below(rng, 10);
    if (r == 0)
        return 1;
    if (r == 1)
        return 2;
    return 1 + brki_rng_below(rng, 60);
}

static void test_dt_manhattan_brute_random(void **state)
{
    brk_ctx *ctx = *state;
    brki_rng rng;
    unsigned it;
    brki_rng_seed(&rng, 1, BRKI_RNG_STREAM);
    for (it = 0; it < 400; it++) {
        size_t w = pick_size(&rng), h = pick_size(&rng), n = w * h;
        uint32_t dens = pick_density(&rng, it % 40);
        uint8_t *codes = malloc(n), *t = malloc(n);
        uint32_t *got = malloc(n * 4), *want = malloc(n * 4);
        brk_grid *g;
        if (it == 0)
            w = h = n = 1;
        random_codes(&rng, codes, t, n, dens);
        g = grid_from_codes(ctx, codes, w, h);
        brute(t, w, h, INF, want);
        assert_status_ok(ctx,
                         brk_dt_manhattan(ctx, g, INF, got, n, 0, 0));
        assert_same(got, want, w, h, "row-major");
        brk_grid_free(g);
        free(codes);
        free(t);
        free(got);
        free(want);
    }
}

static void test_dt_manhattan_lines(void **state)
{
    /* 1 x N and N x 1 grids, the purely 1-D cases. */
    brk_ctx *ctx = *state;
    brki_rng rng;
    size_t len;
    brki_rng_seed(&rng, 2, BRKI_RNG_STREAM);
    for (len = 1; len <= 70; len++) {
        int dir;
        for (dir = 0; dir < 2; dir++) {
            size_t w = dir ? 1 : len, h = dir ? len : 1;
            uint8_t *codes = malloc(len), *t = malloc(len);
            uint32_t *got = malloc(len * 4), *want = malloc(len * 4);
            brk_grid *g;
            random_codes(&rng, codes, t, len, 60);
            g = grid_from_codes(ctx, codes, w, h);
            brute(t, w, h, INF, want);
            assert_status_ok(ctx,
                             brk_dt_manhattan(ctx, g, INF, got, len, 0, 0));
            assert_same(got, want, w, h, "line");
            brk_grid_free(g);
            free(codes);
            free(t);
            free(got);
            free(want);
        }
    }
}

static void test_dt_manhattan_single_obstacle(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = NULL;
    uint32_t out[13 * 9];
    size_t x, y;
    assert_status_ok(ctx, brk_grid_new(ctx, 13, 9, &g));
    assert_status_ok(ctx, brk_grid_set(g, 4, 6, BRK_CELL_OCCUPIED));
    assert_status_ok(ctx, brk_grid_set(g, 0, 0, BRK_CELL_UNKNOWN));
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, out, 13 * 9, 0, 0));
    for (y = 0; y < 9; y++)
        for (x = 0; x < 13; x++)
            assert_int_equal(out[y * 13 + x], (x > 4 ? x - 4 : 4 - x) +
                                                  (y > 6 ? y - 6 : 6 - y));
    brk_grid_free(g);
}

static void test_dt_manhattan_empty_and_full(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = NULL;
    uint32_t out[7 * 5];
    size_t i, x, y;
    assert_status_ok(ctx, brk_grid_new(ctx, 7, 5, &g));
    assert_status_ok(ctx, brk_grid_set(g, 3, 3, BRK_CELL_UNKNOWN));
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, out, 35, 0, 0));
    for (i = 0; i < 35; i++)
        assert_int_equal(out[i], INF);
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, 17, out, 35, 0, 0));
    for (i = 0; i < 35; i++)
        assert_int_equal(out[i], 17);
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, 0, out, 35, 0, 0));
    for (i = 0; i < 35; i++)
        assert_int_equal(out[i], 0);
    for (y = 0; y < 5; y++)
        for (x = 0; x < 7; x++)
            assert_status_ok(ctx, brk_grid_set(g, x, y, BRK_CELL_OCCUPIED));
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, out, 35, 0, 0));
    for (i = 0; i < 35; i++)
        assert_int_equal(out[i], 0);
    brk_grid_free(g);
}

static void test_dt_manhattan_truncation(void **state)
{
    brk_ctx *ctx = *state;
    brki_rng rng;
    unsigned it;
    brki_rng_seed(&rng, 3, BRKI_RNG_STREAM);
    for (it = 0; it < 150; it++) {
        size_t w = pick_size(&rng), h = pick_size(&rng), n = w * h;
        uint32_t dens = pick_density(&rng, it % 20);
        uint32_t maxd = it % 5 == 0 ? 0 : brki_rng_below(&rng, 40);
        uint8_t *codes = malloc(n), *t = malloc(n);
        uint32_t *got = malloc(n * 4), *want = malloc(n * 4);
        brk_grid *g;
        if (it % 7 == 1)
            maxd = (uint32_t)(w + h); /* the cap itself */
        if (it % 7 == 2)
            maxd = INF - 1;
        random_codes(&rng, codes, t, n, dens);
        g = grid_from_codes(ctx, codes, w, h);
        brute(t, w, h, maxd, want);
        assert_status_ok(ctx, brk_dt_manhattan(ctx, g, maxd, got, n, 0, 0));
        assert_same(got, want, w, h, "truncated");
        brk_grid_free(g);
        free(codes);
        free(t);
        free(got);
        free(want);
    }
}

/* The 16-bit transform of the registration's map side: what brute force
 * gives, truncated, for caps from 0 to the largest a uint16_t holds. */
static void test_dt_l1_small_brute(void **state)
{
    brk_ctx *ctx = *state;
    brki_rng rng;
    unsigned it;
    (void)ctx;
    brki_rng_seed(&rng, 5, BRKI_RNG_STREAM);
    for (it = 0; it < 300; it++) {
        size_t w = pick_size(&rng), h = pick_size(&rng), n = w * h, i;
        uint32_t dens = pick_density(&rng, it % 40);
        uint32_t maxd = it % 6 == 0   ? 65535
                        : it % 6 == 1 ? (uint32_t)(w + h)
                        : it % 11 == 2 ? 0
                        : it % 13 == 3 ? 255 /* the 8-bit cap */
                                       : 1 + brki_rng_below(&rng, 30);
        uint8_t *codes = malloc(n), *t = malloc(n);
        uint16_t *got16 = malloc(n * 2);
        uint32_t *got = malloc(n * 4), *want = malloc(n * 4);
        assert_non_null(got16);
        random_codes(&rng, codes, t, n, dens);
        brute(t, w, h, maxd > 65535 ? 65535 : maxd, want);
        {
            size_t words = (w + 63) / 64, x, y;
            uint64_t *bits = calloc(words * h + 1, sizeof *bits);
            assert_non_null(bits);
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++)
                    if (t[y * w + x])
                        bits[y * words + x / 64] |= (uint64_t)1 << (x % 64);
            brki_dt_l1_u16(bits, words, w, h,
                           (uint16_t)(maxd > 65535 ? 65535 : maxd), got16);
            for (i = 0; i < n; i++)
                got[i] = got16[i];
            assert_same(got, want, w, h, "16 bits");
            if (maxd <= 255) { /* the 8-bit transform */
                uint8_t *got8 = malloc(n);
                assert_non_null(got8);
                brki_dt_l1_u8(bits, words, w, h, (uint8_t)maxd, got8);
                for (i = 0; i < n; i++)
                    got[i] = got8[i];
                assert_same(got, want, w, h, "8 bits");
                free(got8);
            }
            free(bits);
        }
        free(codes);
        free(t);
        free(got16);
        free(got);
        free(want);
    }
}

/* |i - j|_1 of cells i and j of a grid w cells wide. */
static size_t l1_between(size_t i, size_t j, size_t w)
{
    size_t dx = i % w > j % w ? i % w - j % w : j % w - i % w;
    size_t dy = i / w > j / w ? i / w - j / w : j / w - i / w;
    return dx + dy;
}

/* Brute force of the seeded transforms: out[i] = min over j of
 * seed[j] + |i - j|_1. */
static void brute_seeded(const double *seed, size_t w, size_t h, double *out)
{
    size_t i, j, n = w * h;
    for (i = 0; i < n; i++) {
        double best = seed[0] + (double)l1_between(i, 0, w);
        for (j = 1; j < n; j++) {
            double v = seed[j] + (double)l1_between(i, j, w);
            if (v < best)
                best = v;
        }
        out[i] = best;
    }
}

/* brki_dt_l1_seeded (the weighted cost image): seeds of any value, the
 * cap applied at the end. */
static void test_dt_l1_seeded_brute(void **state)
{
    brki_rng rng;
    unsigned it;
    (void)state;
    brki_rng_seed(&rng, 6, BRKI_RNG_STREAM);
    for (it = 0; it < 200; it++) {
        size_t w = 1 + brki_rng_below(&rng, 17);
        size_t h = 1 + brki_rng_below(&rng, 13), n = w * h, i;
        float cap = (float)(1 + brki_rng_below(&rng, 25)) + 0.5f;
        float *c = malloc(n * sizeof *c);
        double *seed = malloc(n * sizeof *seed);
        double *want = malloc(n * sizeof *want);
        assert_non_null(c);
        assert_non_null(seed);
        assert_non_null(want);
        for (i = 0; i < n; i++) {
            /* few seeds, in quarter cells from 0 up; the rest at the cap */
            c[i] = brki_rng_below(&rng, 10) == 0
                       ? 0.25f * (float)brki_rng_below(&rng, 40)
                       : cap;
            seed[i] = c[i];
        }
        brute_seeded(seed, w, h, want);
        brki_dt_l1_seeded(c, w, h, cap);
        for (i = 0; i < n; i++) {
            double v = want[i] < (double)cap ? want[i] : (double)cap;
            if ((double)c[i] != v)
                fail_msg("%zu x %zu, cell %zu: %g, brute force %g", w, h, i,
                         (double)c[i], v);
        }
        free(c);
        free(seed);
        free(want);
    }
}

/* brki_dt_l1_u8_label (mask.c's distance and direction of the nearest
 * reference cell): min(255, distance), and each cell's label is that of a
 * target at that distance. */
static void test_dt_l1_u8_label_brute(void **state)
{
    brki_rng rng;
    unsigned it;
    (void)state;
    brki_rng_seed(&rng, 7, BRKI_RNG_STREAM);
    for (it = 0; it < 200; it++) {
        size_t w = 1 + brki_rng_below(&rng, 40);
        size_t h = 1 + brki_rng_below(&rng, 30), n = w * h, i, any = 0;
        uint8_t *d = malloc(n), *lab = malloc(n);
        double *seed = malloc(n * sizeof *seed);
        double *want = malloc(n * sizeof *want);
        assert_non_null(d);
        assert_non_null(lab);
        assert_non_null(seed);
        assert_non_null(want);
        for (i = 0; i < n; i++) {
            int target = brki_rng_below(&rng, 1000) < (it % 5 == 0 ? 2u : 40u);
            d[i] = target ? 0 : 255;
            lab[i] = target ? (uint8_t)(i % 180) : 255;
            seed[i] = target ? 0.0 : 255.0;
            any += (size_t)target;
        }
        brute_seeded(seed, w, h, want);
        brki_dt_l1_u8_label(d, lab, w, h);
        for (i = 0; i < n; i++) {
            double v = want[i] < 255.0 ? want[i] : 255.0;
            size_t j;
            int found = 0;
            assert_int_equal(d[i], (int)v);
            if (!any || d[i] == 255) {
                if (!any)
                    assert_int_equal(lab[i], 255);
                continue;
            }
            /* some target at distance d[i] carries the label */
            for (j = 0; j < n && !found; j++)
                found = seed[j] == 0.0 && l1_between(i, j, w) == d[i] &&
                        lab[i] == (uint8_t)(j % 180);
            if (!found)
                fail_msg("%zu x %zu, cell %zu: label %d of no target at "
                         "distance %d", w, h, i, lab[i], d[i]);
        }
        free(d);
        free(lab);
        free(seed);
        free(want);
    }
}

static void test_dt_manhattan_bands(void **state)
{
    /* The banded passes with tiny bands and strips, so that every path of
     * the deferred upward correction runs, against brute force. */
    brki_rng rng;
    unsigned it;
    (void)state;
    brki_rng_seed(&rng, 4, BRKI_RNG_STREAM);
    for (it = 0; it < 600; it++) {
        size_t w = 1 + brki_rng_below(&rng, 40);
        size_t h = 1 + brki_rng_below(&rng, 90), n = w * h, i;
        size_t band = 1 + brki_rng_below(&rng, 12);
        size_t strip = 1 + brki_rng_below(&rng, 9);
        uint32_t dens = pick_density(&rng, it % 30);
        uint32_t maxd = it % 4 == 0 ? brki_rng_below(&rng, 30) : INF;
        uint8_t *t = malloc(n);
        uint32_t *got = malloc(n * 4), *want = malloc(n * 4);
        /* Sparse rows and a few dense ones, nonzero bytes of any value. */
        for (i = 0; i < n; i++)
            t[i] = brki_rng_below(&rng, 1000) < dens / 8
                       ? (uint8_t)(1 + brki_rng_below(&rng, 255))
                       : 0;
        if (it % 3 == 0)
            for (i = 0; i < w; i++)
                t[(h - 1) * w + i] = (uint8_t)(i % 5 == 0);
        brute(t, w, h, maxd, want);
        dt_l1_tuned(t, w, h, maxd, got, band, strip);
        assert_same(got, want, w, h, "bands");
        brki_dt_l1(t, w, h, maxd, got);
        assert_same(got, want, w, h, "brki_dt_l1");
        free(t);
        free(got);
        free(want);
    }
}

static void test_dt_manhattan_large(void **state)
{
    /* Grids wide enough for several automatic bands, sparse (the upward
     * correction crosses bands) and map-like, against the raster scans. */
    brk_ctx *ctx = *state;
    brki_rng rng;
    static const size_t ws[] = {2048, 4099, 1000};
    static const size_t hs[] = {300, 257, 700};
    static const uint32_t ppm[] = {3, 100, 20000};
    unsigned c, d;
    brki_rng_seed(&rng, 5, BRKI_RNG_STREAM);
    for (c = 0; c < 3; c++)
        for (d = 0; d < 3; d++) {
            size_t w = ws[c], h = hs[c], n = w * h, i;
            uint8_t *codes = malloc(n), *t = malloc(n);
            uint32_t *got = malloc(n * 4), *want = malloc(n * 4);
            brk_grid *g = NULL;
            for (i = 0; i < n; i++) {
                int occ = brki_rng_below(&rng, 1000000) < ppm[d];
                codes[i] = occ ? BRK_CELL_OCCUPIED : BRK_CELL_FREE;
            }
            /* A wall, a column and a diagonal. */
            for (i = 0; i < w / 2; i++)
                codes[(h / 3) * w + w / 4 + i] = BRK_CELL_OCCUPIED;
            for (i = 0; i < h / 2; i++)
                codes[(h / 4 + i) * w + w / 5] = BRK_CELL_OCCUPIED;
            for (i = 0; i < h / 3 && i < w; i++)
                codes[(h / 2 + i) * w + w / 2 + i] = BRK_CELL_OCCUPIED;
            for (i = 0; i < n; i++)
                t[i] = codes[i] == BRK_CELL_OCCUPIED;
            assert_status_ok(ctx, brk_grid_wrap(ctx, codes, w, h,
                                                (ptrdiff_t)w, 1,
                                                BRK_WRAP_CODES, &g));
            raster(t, w, h, INF, want);
            assert_status_ok(ctx,
                             brk_dt_manhattan(ctx, g, INF, got, n, 0, 0));
            assert_same(got, want, w, h, "large");
            raster(t, w, h, 25, want);
            assert_status_ok(ctx,
                             brk_dt_manhattan(ctx, g, 25, got, n, 0, 0));
            assert_same(got, want, w, h, "large truncated");
            brk_grid_free(g);
            free(codes);
            free(t);
            free(got);
            free(want);
        }
}

static void test_dt_manhattan_every_byte_pattern(void **state)
{
    /* Rows holding every pattern of eight target bytes, at every
     * alignment, as codes (with unknown cells) and as nonzero masks. */
    brk_ctx *ctx = *state;
    const size_t w = 8 * 256 + 13, h = 5, n = w * h;
    uint8_t *codes = calloc(n, 1), *t = calloc(n, 1), *bytes = calloc(n, 1);
    uint32_t *got = malloc(n * 4), *want = malloc(n * 4);
    size_t shift, m, b, i;
    for (shift = 0; shift < 8; shift += 3) {
        brk_grid *g = NULL;
        memset(codes, 0, n);
        memset(t, 0, n);
        memset(bytes, 0, n);
        for (m = 0; m < 256; m++)
            for (b = 0; b < 8; b++) {
                size_t x = shift + 8 * m + b, y = 1 + (m % 3);
                int on = (int)(m >> b & 1);
                codes[y * w + x] = on ? BRK_CELL_OCCUPIED
                                      : (b % 3 == 0 ? BRK_CELL_UNKNOWN
                                                    : BRK_CELL_FREE);
                bytes[y * w + x] = on ? (uint8_t)(1 + (m + b) % 255) : 0;
                t[y * w + x] = (uint8_t)on;
            }
        raster(t, w, h, INF, want);
        assert_status_ok(ctx, brk_grid_wrap(ctx, codes, w, h, (ptrdiff_t)w,
                                            1, BRK_WRAP_CODES, &g));
        assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, got, n, 0, 0));
        assert_same(got, want, w, h, "codes");
        brk_grid_free(g);
        assert_status_ok(ctx, brk_grid_wrap(ctx, bytes, w, h, (ptrdiff_t)w,
                                            1, BRK_WRAP_NONZERO, &g));
        assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, got, n, 0, 0));
        assert_same(got, want, w, h, "nonzero");
        brk_grid_free(g);
        for (i = 0; i < n; i++)
            assert_true(got[i] <= w + h);
    }
    free(codes);
    free(t);
    free(bytes);
    free(got);
    free(want);
}

/* Every combination of grid layout (row-major, column-major, both
 * wrapped) and output layout (row-major, column-major, padded rows,
 * padded columns, interleaved) gives the same distances. */
static void test_dt_manhattan_strides(void **state)
{
    brk_ctx *ctx = *state;
    brki_rng rng;
    unsigned it;
    brki_rng_seed(&rng, 6, BRKI_RNG_STREAM);
    for (it = 0; it < 60; it++) {
        size_t w = pick_size(&rng), h = pick_size(&rng), n = w * h;
        size_t x, y, i;
        uint8_t *rm = malloc(n), *cm = malloc(n), *t = malloc(n);
        uint32_t *want = malloc(n * 4);
        size_t cap = 3 * n + 3 * (w + h) + 16;
        uint32_t *buf = malloc(cap * 4);
        int gl, ol;
        random_codes(&rng, rm, t, n, pick_density(&rng, it % 12));
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                cm[x * h + y] = rm[y * w + x];
        brute(t, w, h, INF, want);
        for (gl = 0; gl < 2; gl++) {
            brk_grid *g = NULL;
            if (gl == 0)
                assert_status_ok(ctx, brk_grid_wrap(ctx, rm, w, h,
                                                    (ptrdiff_t)w, 1,
                                                    BRK_WRAP_CODES, &g));
            else
                assert_status_ok(ctx, brk_grid_wrap(ctx, cm, w, h, 1,
                                                    (ptrdiff_t)h,
                                                    BRK_WRAP_CODES, &g));
            for (ol = 0; ol < 5; ol++) {
                ptrdiff_t rs, cs;
                size_t need;
                switch (ol) {
                case 0: rs = (ptrdiff_t)w; cs = 1; break;      /* numpy  */
                case 1: rs = 1; cs = (ptrdiff_t)h; break;      /* MATLAB */
                case 2: rs = (ptrdiff_t)w + 3; cs = 1; break;  /* padded */
                case 3: rs = 1; cs = (ptrdiff_t)h + 2; break;  /* padded */
                default: rs = 2; cs = (ptrdiff_t)(2 * h + 1); break;
                }
                need = (h - 1) * (size_t)rs + (w - 1) * (size_t)cs + 1;
                assert_true(need <= cap);
                for (i = 0; i < cap; i++)
                    buf[i] = 0xdeadbeefu;
                assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, buf,
                                                       need, rs, cs));
                for (y = 0; y < h; y++)
                    for (x = 0; x < w; x++) {
                        size_t off = y * (size_t)rs + x * (size_t)cs;
                        if (buf[off] != want[y * w + x])
                            fail_msg("grid layout %d, out layout %d, %zu x "
                                     "%zu, (%zu, %zu): got %u want %u",
                                     gl, ol, w, h, x, y, buf[off],
                                     want[y * w + x]);
                        buf[off] = 0xdeadbeefu;
                    }
                /* Nothing outside the cells was written. */
                for (i = 0; i < cap; i++)
                    assert_int_equal(buf[i], 0xdeadbeefu);
            }
            brk_grid_free(g);
        }
        free(rm);
        free(cm);
        free(t);
        free(want);
        free(buf);
    }
}

static void test_dt_manhattan_column_major_is_transpose(void **state)
{
    brk_ctx *ctx = *state;
    brki_rng rng;
    const size_t w = 37, h = 23, n = 37 * 23;
    uint8_t codes[37 * 23], t[37 * 23];
    uint32_t rowm[37 * 23], colm[37 * 23];
    brk_grid *g;
    size_t x, y;
    brki_rng_seed(&rng, 7, BRKI_RNG_STREAM);
    random_codes(&rng, codes, t, n, 30);
    g = grid_from_codes(ctx, codes, w, h);
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, rowm, n, 0, 0));
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, colm, n, 1,
                                           (ptrdiff_t)h));
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            assert_int_equal(colm[x * h + y], rowm[y * w + x]);
    brk_grid_free(g);
}

static void test_dt_manhattan_wrap_nonzero(void **state)
{
    brk_ctx *ctx = *state;
    brki_rng rng;
    unsigned it;
    brki_rng_seed(&rng, 8, BRKI_RNG_STREAM);
    for (it = 0; it < 80; it++) {
        size_t w = pick_size(&rng), h = pick_size(&rng), n = w * h, i;
        uint32_t dens = pick_density(&rng, it % 16);
        uint8_t *bytes = malloc(n), *t = malloc(n);
        uint32_t *got = malloc(n * 4), *want = malloc(n * 4);
        brk_grid *g = NULL;
        for (i = 0; i < n; i++) {
            bytes[i] = brki_rng_below(&rng, 1000) < dens
                           ? (uint8_t)(1 + brki_rng_below(&rng, 255))
                           : 0;
            t[i] = bytes[i] != 0;
        }
        assert_status_ok(ctx, brk_grid_wrap(ctx, bytes, w, h, (ptrdiff_t)w,
                                            1, BRK_WRAP_NONZERO, &g));
        brute(t, w, h, INF, want);
        assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, got, n, 0, 0));
        assert_same(got, want, w, h, "nonzero");
        brk_grid_free(g);
        /* Bottom-up view of the same bytes through a negative stride. */
        if (h > 1) {
            size_t x, y;
            uint32_t *flip = malloc(n * 4);
            assert_status_ok(ctx, brk_grid_wrap(ctx, bytes + (h - 1) * w, w,
                                                h, -(ptrdiff_t)w, 1,
                                                BRK_WRAP_NONZERO, &g));
            assert_status_ok(ctx,
                             brk_dt_manhattan(ctx, g, INF, flip, n, 0, 0));
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++)
                    assert_int_equal(flip[y * w + x],
                                     want[(h - 1 - y) * w + x]);
            brk_grid_free(g);
            free(flip);
        }
        free(bytes);
        free(t);
        free(got);
        free(want);
    }
}

static void test_dt_manhattan_out_count(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = NULL;
    uint32_t buf[64];
    size_t i;
    assert_status_ok(ctx, brk_grid_new(ctx, 5, 4, &g));
    assert_status_ok(ctx, brk_grid_set(g, 2, 2, BRK_CELL_OCCUPIED));
    for (i = 0; i < 64; i++)
        buf[i] = 7;
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_dt_manhattan(ctx, g, INF, buf, 19, 0, 0));
    assert_true(strstr(brk_ctx_last_error(ctx), "out_count") != NULL);
    for (i = 0; i < 64; i++)
        assert_int_equal(buf[i], 7);
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_dt_manhattan(ctx, g, INF, buf, 0, 0, 0));
    /* Column-major needs (W-1)*H + H = 20; padded rows 3*8 + 5 = 29. */
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_dt_manhattan(ctx, g, INF, buf, 19, 1, 4));
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, buf, 20, 1, 4));
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_dt_manhattan(ctx, g, INF, buf, 28, 8, 1));
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, buf, 29, 8, 1));
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, buf, 20, 0, 0));
    /* Huge strides overflow the offset computation: refused, not wrapped. */
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_dt_manhattan(ctx, g, INF, buf, 64, PTRDIFF_MAX / 2,
                                   1));
    brk_grid_free(g);
}

static void test_dt_manhattan_bad_arguments(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = NULL;
    uint32_t buf[64];
    assert_status_ok(ctx, brk_grid_new(ctx, 5, 4, &g));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_dt_manhattan(NULL, g, INF, buf, 64, 0, 0));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_dt_manhattan(ctx, NULL, INF, buf, 64, 0, 0));
    assert_true(strstr(brk_ctx_last_error(ctx), "grid") != NULL);
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_dt_manhattan(ctx, g, INF, NULL, 64, 0, 0));
    assert_true(strstr(brk_ctx_last_error(ctx), "out") != NULL);
    /* Negative strides and strides that make cells share an element. */
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_dt_manhattan(ctx, g, INF, buf, 64, -5, 1));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_dt_manhattan(ctx, g, INF, buf, 64, 0, 1));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_dt_manhattan(ctx, g, INF, buf, 64, 4, 1));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_dt_manhattan(ctx, g, INF, buf, 64, 1, 3));
    assert_true(strstr(brk_ctx_last_error(ctx), "strides") != NULL);
    brk_grid_free(g);
}

/* An allocator that fails every request after the first `left`. */
static void *fail_malloc(void *ud, size_t n)
{
    int *left = ud;
    if (*left <= 0)
        return NULL;
    (*left)--;
    return malloc(n);
}
static void *fail_realloc(void *ud, void *p, size_t n)
{
    int *left = ud;
    if (*left <= 0)
        return NULL;
    (*left)--;
    return realloc(p, n);
}
static void fail_free(void *ud, void *p)
{
    (void)ud;
    free(p);
}

static void test_dt_manhattan_no_memory(void **state)
{
    /* The interleaved output layout needs a temporary: its allocation
     * failure is reported, and nothing leaks (checked under valgrind). */
    int left = 1000;
    brk_allocator a = {fail_malloc, fail_realloc, fail_free, NULL};
    brk_ctx *ctx = NULL;
    brk_grid *g = NULL;
    uint32_t buf[2 * 4 * 6];
    (void)state;
    a.userdata = &left;
    assert_int_equal(brk_ctx_new_with_allocator(&ctx, 1, &a), BRK_OK);
    assert_status_ok(ctx, brk_grid_new(ctx, 5, 4, &g));
    left = 0;
    assert_status(BRK_E_NO_MEMORY,
                  brk_dt_manhattan(ctx, g, INF, buf, 2 * 4 * 6, 2, 9));
    left = 1000;
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, buf, 2 * 4 * 6, 2,
                                           9));
    /* Row-major output of a row-major grid allocates nothing. */
    left = 0;
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, INF, buf, 20, 0, 0));
    left = 1000;
    brk_grid_free(g);
    brk_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dt_manhattan_brute_random),
        cmocka_unit_test(test_dt_manhattan_lines),
        cmocka_unit_test(test_dt_manhattan_single_obstacle),
        cmocka_unit_test(test_dt_manhattan_empty_and_full),
        cmocka_unit_test(test_dt_manhattan_truncation),
        cmocka_unit_test(test_dt_l1_small_brute),
        cmocka_unit_test(test_dt_l1_seeded_brute),
        cmocka_unit_test(test_dt_l1_u8_label_brute),
        cmocka_unit_test(test_dt_manhattan_bands),
        cmocka_unit_test(test_dt_manhattan_large),
        cmocka_unit_test(test_dt_manhattan_every_byte_pattern),
        cmocka_unit_test(test_dt_manhattan_strides),
        cmocka_unit_test(test_dt_manhattan_column_major_is_transpose),
        cmocka_unit_test(test_dt_manhattan_wrap_nonzero),
        cmocka_unit_test(test_dt_manhattan_out_count),
        cmocka_unit_test(test_dt_manhattan_bad_arguments),
        cmocka_unit_test(test_dt_manhattan_no_memory),
    };
    return cmocka_run_group_tests_name("dt_manhattan", tests,
                                       brk_test_ctx_setup,
                                       brk_test_ctx_teardown);
}
