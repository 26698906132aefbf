/* test_io.c - map files: PNG, PGM, map_server YAML, atomic writers.
 *
 * Test PNGs are built here byte by byte (stored deflate blocks, CRC and
 * Adler-32 computed here), so every colour type, bit depth, interlacing,
 * truncation and forged header is exact and needs no fixture or libpng. */
#define _POSIX_C_SOURCE 200809L
#include "brk_test.h"

#include <dirent.h>
#include <locale.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- per-test state: a context and a private temporary directory ------- */

typedef struct io_state {
    brk_ctx *ctx;
    char dir[64];
    char path[4][320];
} io_state;

static int io_setup(void **state)
{
    io_state *s = calloc(1, sizeof *s);
    if (!s || brk_ctx_new(&s->ctx, 42) != BRK_OK)
        return -1;
    strcpy(s->dir, "/tmp/brk_test_io_XXXXXX");
    if (!mkdtemp(s->dir))
        return -1;
    *state = s;
    return 0;
}

static void remove_tree(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    char p[512];
    if (!d)
        return;
    while ((e = readdir(d)) != NULL) {
        struct stat st;
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        if (stat(p, &st) == 0 && S_ISDIR(st.st_mode))
            remove_tree(p);
        else
            remove(p);
    }
    closedir(d);
    rmdir(dir);
}

static int io_teardown(void **state)
{
    io_state *s = *state;
    remove_tree(s->dir);
    brk_ctx_free(s->ctx);
    free(s);
    return 0;
}

/* s->path[i] = dir/name */
static const char *tmp_path(io_state *s, int i, const char *name)
{
    snprintf(s->path[i], sizeof s->path[i], "%s/%s", s->dir, name);
    return s->path[i];
}

static size_t dir_entries(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    size_t n = 0;
    if (!d)
        return 0;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
            n++;
    closedir(d);
    return n;
}

static void write_bytes(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

static void write_text(const char *path, const char *text)
{
    write_bytes(path, text, strlen(text));
}

static char *read_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    char *t;
    long n;
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    t = malloc((size_t)n + 1);
    assert_non_null(t);
    assert_int_equal(fread(t, 1, (size_t)n, f), (size_t)n);
    t[n] = '\0';
    fclose(f);
    return t;
}

/* ---- a byte buffer and a minimal PNG encoder ------------------------- */

typedef struct bytes {
    uint8_t *d;
    size_t n, cap;
} bytes;

static void put(bytes *b, const void *p, size_t n)
{
    if (b->n + n > b->cap) {
        b->cap = (b->n + n) * 2 + 64;
        b->d = realloc(b->d, b->cap);
        assert_non_null(b->d);
    }
    memcpy(b->d + b->n, p, n);
    b->n += n;
}

static void put8(bytes *b, unsigned v)
{
    uint8_t c = (uint8_t)v;
    put(b, &c, 1);
}

static void put32(bytes *b, uint32_t v)
{
    uint8_t c[4] = {(uint8_t)(v >> 24), (uint8_t)(v >> 16), (uint8_t)(v >> 8),
                    (uint8_t)v};
    put(b, c, 4);
}

static uint32_t crc32_update(uint32_t c, const uint8_t *p, size_t n)
{
    size_t i;
    int k;
    c = ~c;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return ~c;
}

static void chunk(bytes *b, const char *type, const uint8_t *data, size_t n)
{
    uint32_t c;
    put32(b, (uint32_t)n);
    put(b, type, 4);
    if (n)
        put(b, data, n);
    c = crc32_update(0, (const uint8_t *)type, 4);
    c = crc32_update(c, data, n);
    put32(b, c);
}

/* zlib stream of stored (uncompressed) deflate blocks. */
static void zlib_stored(bytes *z, const uint8_t *raw, size_t n)
{
    uint32_t a = 1, bsum = 0;
    size_t i, off = 0;
    put8(z, 0x78);
    put8(z, 0x01);
    do {
        size_t len = n - off > 65535 ? 65535 : n - off;
        put8(z, off + len == n ? 1 : 0);
        put8(z, (unsigned)(len & 0xff));
        put8(z, (unsigned)(len >> 8));
        put8(z, (unsigned)(~len & 0xff));
        put8(z, (unsigned)((~len >> 8) & 0xff));
        put(z, raw + off, len);
        off += len;
    } while (off < n);
    for (i = 0; i < n; i++) {
        a = (a + raw[i]) % 65521u;
        bsum = (bsum + a) % 65521u;
    }
    put32(z, (bsum << 16) | a);
}

static int png_channels(int ctype)
{
    switch (ctype) {
    case 0: return 1;
    case 2: return 3;
    case 3: return 1;
    case 4: return 2;
    default: return 4;
    }
}

/* One filtered (type 0) row of the pixels x0, x0+dx, ... of row y. */
static void png_row(bytes *raw, const uint16_t *s, int w, int ch, int depth,
                    int y, int x0, int dx)
{
    int x, k, bits = 0;
    unsigned acc = 0;
    put8(raw, 0);
    for (x = x0; x < w; x += dx)
        for (k = 0; k < ch; k++) {
            unsigned v = s[((size_t)y * (size_t)w + (size_t)x) * (size_t)ch +
                           (size_t)k];
            if (depth == 16) {
                put8(raw, v >> 8);
                put8(raw, v & 0xff);
            } else if (depth == 8) {
                put8(raw, v);
            } else {
                acc = (acc << depth) | v;
                bits += depth;
                if (bits == 8) {
                    put8(raw, acc);
                    acc = 0;
                    bits = 0;
                }
            }
        }
    if (bits)
        put8(raw, acc << (8 - bits));
}

/* A PNG of w x h samples (channels of ctype each), optional PLTE/tRNS. */
static bytes png_make(int w, int h, int depth, int ctype, int interlace,
                      const uint16_t *s, const uint8_t *plte, size_t nplte,
                      const uint8_t *trns, size_t ntrns)
{
    static const int a7[7][4] = {{0, 0, 8, 8}, {4, 0, 8, 8}, {0, 4, 4, 8},
                                 {2, 0, 4, 4}, {0, 2, 2, 4}, {1, 0, 2, 2},
                                 {0, 1, 1, 2}};
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a,
                                   '\n'};
    bytes b = {0}, ihdr = {0}, raw = {0}, z = {0};
    int ch = png_channels(ctype), y, p;
    put(&b, sig, 8);
    put32(&ihdr, (uint32_t)w);
    put32(&ihdr, (uint32_t)h);
    put8(&ihdr, (unsigned)depth);
    put8(&ihdr, (unsigned)ctype);
    put8(&ihdr, 0);
    put8(&ihdr, 0);
    put8(&ihdr, (unsigned)interlace);
    chunk(&b, "IHDR", ihdr.d, ihdr.n);
    if (plte)
        chunk(&b, "PLTE", plte, nplte);
    if (trns)
        chunk(&b, "tRNS", trns, ntrns);
    if (!interlace) {
        for (y = 0; y < h; y++)
            png_row(&raw, s, w, ch, depth, y, 0, 1);
    } else {
        for (p = 0; p < 7; p++) {
            if (a7[p][0] >= w || a7[p][1] >= h)
                continue;
            for (y = a7[p][1]; y < h; y += a7[p][3])
                png_row(&raw, s, w, ch, depth, y, a7[p][0], a7[p][2]);
        }
    }
    zlib_stored(&z, raw.d, raw.n);
    chunk(&b, "IDAT", z.d, z.n);
    chunk(&b, "IEND", NULL, 0);
    free(ihdr.d);
    free(raw.d);
    free(z.d);
    return b;
}

/* ---- the reference layout: '#' occupied, '.' free, '?' unknown -------- */

#define LW 9
#define LH 6
static const char *const layout[LH] = {
    "#########",
    "#...?...#",
    "#..###..#",
    "#.??#...#",
    "#...#..?#",
    "####?####",
};

static int layout_cell(int x, int y)
{
    char c = layout[y][x];
    return c == '#' ? BRK_CELL_OCCUPIED
                    : c == '.' ? BRK_CELL_FREE : BRK_CELL_UNKNOWN;
}

static void assert_layout(const brk_grid *g)
{
    int x, y;
    assert_non_null(g);
    assert_int_equal(brk_grid_width(g), LW);
    assert_int_equal(brk_grid_height(g), LH);
    for (y = 0; y < LH; y++)
        for (x = 0; x < LW; x++)
            if (brk_grid_get(g, (size_t)x, (size_t)y) != layout_cell(x, y))
                fail_msg("cell (%d, %d) is %d, want %d", x, y,
                         brk_grid_get(g, (size_t)x, (size_t)y),
                         layout_cell(x, y));
}

static brk_grid *layout_grid(brk_ctx *ctx)
{
    brk_grid *g = NULL;
    int x, y;
    assert_status_ok(ctx, brk_grid_new(ctx, LW, LH, &g));
    for (y = 0; y < LH; y++)
        for (x = 0; x < LW; x++)
            assert_status_ok(ctx, brk_grid_set(g, (size_t)x, (size_t)y,
                                               (brk_cell)layout_cell(x, y)));
    return g;
}

static brk_grid *read_png_bytes(brk_ctx *ctx, bytes b)
{
    brk_grid *g = NULL;
    assert_status_ok(ctx, brk_grid_read_png_mem(ctx, b.d, b.n, &g));
    free(b.d);
    return g;
}

/* ---- PNG --------------------------------------------------------------- */

static void test_io_png_round_trip(void **state)
{
    io_state *s = *state;
    brk_grid *g = layout_grid(s->ctx), *r = NULL;
    const char *p = tmp_path(s, 0, "map.png");
    if (!brk_has_feature(BRK_FEATURE_PNG)) {
        assert_status(BRK_E_NOT_SUPPORTED,
                      brk_grid_write_png(s->ctx, g, p));
        brk_grid_free(g);
        skip();
    }
    assert_status_ok(s->ctx, brk_grid_write_png(s->ctx, g, p));
    assert_status_ok(s->ctx, brk_grid_read_png(s->ctx, p, &r));
    assert_layout(r);
    brk_grid_free(r);
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, p, &r));
    assert_layout(r);
    assert_true(brk_grid_resolution(r) == 0.0);
    brk_grid_free(r);
    brk_grid_free(g);
    /* Only the file itself is left. */
    assert_int_equal(dir_entries(s->dir), 1);
}


/* Layout pixels with one sample tuple per class. */
static uint16_t *layout_px(int ch, const unsigned *occ, const unsigned *fre,
                           const unsigned *unk)
{
    uint16_t *s = malloc(sizeof *s * LW * LH * (size_t)ch);
    int x, y, k;
    assert_non_null(s);
    for (y = 0; y < LH; y++)
        for (x = 0; x < LW; x++) {
            int c = layout_cell(x, y);
            const unsigned *v = c == BRK_CELL_OCCUPIED ? occ
                                : c == BRK_CELL_FREE   ? fre
                                                       : unk;
            for (k = 0; k < ch; k++)
                s[(y * LW + x) * ch + k] = (uint16_t)v[k];
        }
    return s;
}

static brk_grid *png_variant(brk_ctx *ctx, int depth, int ctype,
                             int interlace, const unsigned *occ,
                             const unsigned *fre, const unsigned *unk,
                             const uint8_t *plte, size_t nplte,
                             const uint8_t *trns, size_t ntrns)
{
    uint16_t *sm = layout_px(png_channels(ctype), occ, fre, unk);
    bytes b = png_make(LW, LH, depth, ctype, interlace, sm, plte, nplte,
                       trns, ntrns);
    free(sm);
    return read_png_bytes(ctx, b);
}

static void test_io_png_grey_8_16_and_low_depths(void **state)
{
    io_state *s = *state;
    static const unsigned o[] = {0}, f8[] = {254}, u8[] = {205};
    static const unsigned f16[] = {65535}, u16[] = {205 * 257};
    static const unsigned f2[] = {3}, u2[] = {2};  /* 255, 170 */
    static const unsigned f4[] = {15}, u4[] = {8}; /* 255, 136 */
    static const unsigned f1[] = {1};
    brk_grid *g;
    int il;
    if (!brk_has_feature(BRK_FEATURE_PNG))
        skip();
    for (il = 0; il <= 1; il++) {
        g = png_variant(s->ctx, 8, 0, il, o, f8, u8, NULL, 0, NULL, 0);
        assert_layout(g);
        brk_grid_free(g);
        g = png_variant(s->ctx, 16, 0, il, o, f16, u16, NULL, 0, NULL, 0);
        assert_layout(g);
        brk_grid_free(g);
        g = png_variant(s->ctx, 2, 0, il, o, f2, u2, NULL, 0, NULL, 0);
        assert_layout(g);
        brk_grid_free(g);
        g = png_variant(s->ctx, 4, 0, il, o, f4, u4, NULL, 0, NULL, 0);
        assert_layout(g);
        brk_grid_free(g);
    }
    /* 1 bit has no room for unknown: those cells come out free. */
    g = png_variant(s->ctx, 1, 0, 0, o, f1, f1, NULL, 0, NULL, 0);
    {
        size_t x, y;
        for (y = 0; y < LH; y++)
            for (x = 0; x < LW; x++)
                assert_int_equal(brk_grid_get(g, x, y),
                                 layout_cell((int)x, (int)y) ==
                                         BRK_CELL_OCCUPIED
                                     ? BRK_CELL_OCCUPIED
                                     : BRK_CELL_FREE);
    }
    brk_grid_free(g);
}

static void test_io_png_palette_rgb_alpha(void **state)
{
    io_state *s = *state;
    /* palette: black, near white, map_saver grey, pure red */
    static const uint8_t plte[12] = {0, 0, 0, 254, 254, 254,
                                     205, 205, 205, 255, 0, 0};
    static const uint8_t trns[3] = {255, 0, 255};
    static const unsigned i_occ[] = {0}, i_red[] = {3}, i_fre[] = {1},
                          i_unk[] = {2};
    /* RGB: red averages to 85, p = 0.667 > 0.65 -> occupied */
    static const unsigned rgb_o[] = {255, 0, 0}, rgb_f[] = {254, 254, 254},
                          rgb_u[] = {205, 205, 205};
    static const unsigned rgba_o[] = {0, 0, 0, 65535},
                          rgba_f[] = {65535, 65535, 65535, 65535},
                          rgba_u[] = {205 * 257, 205 * 257, 205 * 257, 0};
    static const unsigned ga_o[] = {0, 255}, ga_f[] = {254, 0},
                          ga_u[] = {205, 128};
    brk_grid *g;
    int il;
    if (!brk_has_feature(BRK_FEATURE_PNG))
        skip();
    for (il = 0; il <= 1; il++) {
        g = png_variant(s->ctx, 4, 3, il, i_occ, i_fre, i_unk, plte, 12,
                        NULL, 0);
        assert_layout(g);
        brk_grid_free(g);
        /* with tRNS (free index transparent): trinary ignores alpha */
        g = png_variant(s->ctx, 8, 3, il, i_red, i_fre, i_unk, plte, 12,
                        trns, 3);
        assert_layout(g);
        brk_grid_free(g);
        g = png_variant(s->ctx, 8, 2, il, rgb_o, rgb_f, rgb_u, NULL, 0, NULL,
                        0);
        assert_layout(g);
        brk_grid_free(g);
        g = png_variant(s->ctx, 16, 6, il, rgba_o, rgba_f, rgba_u, NULL, 0,
                        NULL, 0);
        assert_layout(g);
        brk_grid_free(g);
        g = png_variant(s->ctx, 8, 4, il, ga_o, ga_f, ga_u, NULL, 0, NULL,
                        0);
        assert_layout(g);
        brk_grid_free(g);
    }
}

static void test_io_png_truncated_and_corrupt(void **state)
{
    io_state *s = *state;
    static const unsigned o[] = {0}, f[] = {254}, u[] = {205};
    uint16_t *sm = layout_px(1, o, f, u);
    bytes b = png_make(LW, LH, 8, 0, 0, sm, NULL, 0, NULL, 0);
    const char *p = tmp_path(s, 0, "bad.png");
    brk_grid *g = (brk_grid *)1;
    size_t cuts[3], i;
    free(sm);
    if (!brk_has_feature(BRK_FEATURE_PNG)) {
        free(b.d);
        skip();
    }
    cuts[0] = 20;         /* inside IHDR */
    cuts[1] = b.n / 2;    /* inside IDAT */
    cuts[2] = b.n - 12;   /* IEND missing: still a complete image */
    for (i = 0; i < 2; i++) {
        write_bytes(p, b.d, cuts[i]);
        assert_status(BRK_E_FORMAT, brk_grid_read(s->ctx, p, &g));
        assert_null(g);
        assert_non_null(strstr(brk_ctx_last_error(s->ctx), p));
    }
    write_bytes(p, b.d, cuts[2]);
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, p, &g));
    assert_layout(g);
    brk_grid_free(g);
    /* One flipped pixel byte: the IDAT CRC no longer matches. */
    b.d[b.n - 12 - 4 - 8] ^= 0x40;
    write_bytes(p, b.d, b.n);
    assert_status(BRK_E_FORMAT, brk_grid_read(s->ctx, p, &g));
    assert_non_null(strstr(brk_ctx_last_error(s->ctx), p));
    /* Not a PNG at all through the PNG reader. */
    assert_status(BRK_E_FORMAT, brk_grid_read_png_mem(s->ctx, "P5 1 1", 6,
                                                      &g));
    free(b.d);
}

/* An allocator that records the largest single request. */
typedef struct track {
    size_t max;
} track;
static void *t_malloc(void *ud, size_t n)
{
    track *t = ud;
    if (n > t->max)
        t->max = n;
    return malloc(n);
}
static void *t_realloc(void *ud, void *p, size_t n)
{
    track *t = ud;
    if (n > t->max)
        t->max = n;
    return realloc(p, n);
}
static void t_free(void *ud, void *p)
{
    (void)ud;
    free(p);
}

/* A PNG header claiming w x h with a tiny IDAT. */
static bytes png_forged(uint32_t w, uint32_t h)
{
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a,
                                   '\n'};
    bytes b = {0}, ihdr = {0}, z = {0};
    uint8_t raw[4] = {0, 0, 0, 0};
    put(&b, sig, 8);
    put32(&ihdr, w);
    put32(&ihdr, h);
    put8(&ihdr, 8);
    put8(&ihdr, 0);
    put8(&ihdr, 0);
    put8(&ihdr, 0);
    put8(&ihdr, 0);
    chunk(&b, "IHDR", ihdr.d, ihdr.n);
    zlib_stored(&z, raw, sizeof raw);
    chunk(&b, "IDAT", z.d, z.n);
    chunk(&b, "IEND", NULL, 0);
    free(ihdr.d);
    free(z.d);
    return b;
}

static void test_io_forged_huge_refused_before_allocating(void **state)
{
    io_state *s = *state;
    track t = {0};
    brk_allocator a = {t_malloc, t_realloc, t_free, NULL};
    brk_ctx *ctx = NULL;
    brk_grid *g = (brk_grid *)1;
    const char *pgm = tmp_path(s, 0, "huge.pgm");
    const char *png = tmp_path(s, 1, "huge.png");
    static const char hdr[] = "P5\n100000 100000\n255\n\x01\x02\x03";
    bytes b;
    a.userdata = &t;
    assert_status_ok(ctx, brk_ctx_new_with_allocator(&ctx, 1, &a));
    write_bytes(pgm, hdr, sizeof hdr - 1);
    assert_status(BRK_E_TOO_LARGE, brk_grid_read(ctx, pgm, &g));
    assert_null(g);
    assert_non_null(strstr(brk_ctx_last_error(ctx), pgm));
    assert_true(t.max < (1u << 20));
    if (brk_has_feature(BRK_FEATURE_PNG)) {
        b = png_forged(100000, 100000);
        write_bytes(png, b.d, b.n);
        t.max = 0;
        assert_status(BRK_E_TOO_LARGE, brk_grid_read(ctx, png, &g));
        assert_null(g);
        assert_non_null(strstr(brk_ctx_last_error(ctx), png));
        assert_true(t.max < (1u << 20));
        /* libpng's own limit (2^31 - 1) is not what refuses it */
        free(b.d);
        b = png_forged(0x7fffffffu, 3);
        t.max = 0;
        assert_status(BRK_E_TOO_LARGE,
                      brk_grid_read_png_mem(ctx, b.d, b.n, &g));
        assert_true(t.max < (1u << 20));
        free(b.d);
        b = png_forged(0, 3);
        assert_status(BRK_E_FORMAT, brk_grid_read_png_mem(ctx, b.d, b.n, &g));
        free(b.d);
    }
    brk_ctx_free(ctx);
}

/* ---- PGM --------------------------------------------------------------- */

static void test_io_pgm_round_trip(void **state)
{
    io_state *s = *state;
    brk_grid *g = layout_grid(s->ctx), *r = NULL, *w = NULL;
    const char *p = tmp_path(s, 0, "map.pgm");
    uint8_t cm[LW * LH];
    char *t;
    assert_status_ok(s->ctx, brk_grid_write_pgm(s->ctx, g, p));
    t = read_text(p);
    assert_memory_equal(t, "P5\n9 6\n255\n", 11);
    assert_int_equal((uint8_t)t[11], 0);        /* (0,0) occupied */
    assert_int_equal((uint8_t)t[11 + 10], 254); /* (1,1) free */
    assert_int_equal((uint8_t)t[11 + 13], 205); /* (4,1) unknown */
    free(t);
    assert_status_ok(s->ctx, brk_grid_read_pgm(s->ctx, p, &r));
    assert_layout(r);
    brk_grid_free(r);
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, p, &r));
    assert_layout(r);
    brk_grid_free(r);
    /* A wrapped column-major grid writes the same file. */
    assert_status_ok(s->ctx, brk_grid_export(g, cm, sizeof cm, 1, LH));
    assert_status_ok(s->ctx, brk_grid_wrap(s->ctx, cm, LW, LH, 1, LH,
                                           BRK_WRAP_CODES, &w));
    p = tmp_path(s, 1, "wrapped.pgm");
    assert_status_ok(s->ctx, brk_grid_write_pgm(s->ctx, w, p));
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, p, &r));
    assert_layout(r);
    brk_grid_free(r);
    brk_grid_free(w);
    brk_grid_free(g);
    assert_int_equal(dir_entries(s->dir), 2);
}

static void test_io_pgm_ascii_comments_and_16_bit(void **state)
{
    io_state *s = *state;
    brk_grid *g = NULL;
    static const char p2[] = "P2\n# a comment\n3 2 # trailing\n#x\n255\n"
                             "0 254 205\n205\n0 254\n";
    static const char p2_16[] = "P2 3 1 1000\n0 1000 500\n";
    uint8_t p5[32];
    size_t n;
    assert_status_ok(s->ctx, brk_grid_read_pgm_mem(s->ctx, p2, sizeof p2 - 1,
                                                   &g));
    assert_int_equal(brk_grid_width(g), 3);
    assert_int_equal(brk_grid_get(g, 0, 0), BRK_CELL_OCCUPIED);
    assert_int_equal(brk_grid_get(g, 1, 0), BRK_CELL_FREE);
    assert_int_equal(brk_grid_get(g, 2, 0), BRK_CELL_UNKNOWN);
    assert_int_equal(brk_grid_get(g, 0, 1), BRK_CELL_UNKNOWN);
    assert_int_equal(brk_grid_get(g, 1, 1), BRK_CELL_OCCUPIED);
    assert_int_equal(brk_grid_get(g, 2, 1), BRK_CELL_FREE);
    brk_grid_free(g);
    /* 16-bit ASCII, maxval 1000: p = (1000 - v) / 1000 */
    assert_status_ok(s->ctx, brk_grid_read_pgm_mem(s->ctx, p2_16,
                                                   sizeof p2_16 - 1, &g));
    assert_int_equal(brk_grid_get(g, 0, 0), BRK_CELL_OCCUPIED);
    assert_int_equal(brk_grid_get(g, 1, 0), BRK_CELL_FREE);
    assert_int_equal(brk_grid_get(g, 2, 0), BRK_CELL_UNKNOWN);
    brk_grid_free(g);
    /* 16-bit binary, big-endian samples: 0, 65535, 205*257, 60000 */
    n = (size_t)sprintf((char *)p5, "P5\n4 1\n65535\n");
    p5[n++] = 0x00; p5[n++] = 0x00;
    p5[n++] = 0xff; p5[n++] = 0xff;
    p5[n++] = 0xcd; p5[n++] = 0xcd;
    p5[n++] = 0xea; p5[n++] = 0x60; /* 60000: p = 0.0845 -> free */
    assert_status_ok(s->ctx, brk_grid_read_pgm_mem(s->ctx, p5, n, &g));
    assert_int_equal(brk_grid_get(g, 0, 0), BRK_CELL_OCCUPIED);
    assert_int_equal(brk_grid_get(g, 1, 0), BRK_CELL_FREE);
    assert_int_equal(brk_grid_get(g, 2, 0), BRK_CELL_UNKNOWN);
    assert_int_equal(brk_grid_get(g, 3, 0), BRK_CELL_FREE);
    brk_grid_free(g);
}

static void test_io_pgm_truncated_and_forged(void **state)
{
    io_state *s = *state;
    brk_grid *g = (brk_grid *)1;
    const char *p = tmp_path(s, 0, "bad.pgm");
    char want[400];
    static const char *const bad[] = {
        "P5\n4 4\n0\n0123456789abcdef",      /* maxval 0 */
        "P5\n4 4\n70000\n0123456789abcdef",  /* maxval too big */
        "P5\nabc 4\n255\n0123456789abcdef",  /* junk width */
        "P5\n4",                             /* header ends */
        "P2\n2 1\n255\n0 256\n",             /* sample over maxval */
        "P2\n2 2\n255\n0 1 2\n",             /* too few samples */
        "P5\n99999999999 1\n255\n",          /* over 2^32 */
    };
    size_t i;
    write_text(p, "P5\n4 4\n255\n0123456789");
    assert_status(BRK_E_FORMAT, brk_grid_read(s->ctx, p, &g));
    assert_null(g);
    snprintf(want, sizeof want, "%s: truncated: expected 16 bytes, got 10",
             p);
    assert_string_equal(brk_ctx_last_error(s->ctx), want);
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        write_text(p, bad[i]);
        g = (brk_grid *)1;
        if (brk_grid_read_pgm(s->ctx, p, &g) != BRK_E_FORMAT)
            fail_msg("case %zu: not BRK_E_FORMAT (%s)", i,
                     brk_ctx_last_error(s->ctx));
        assert_null(g);
        assert_non_null(strstr(brk_ctx_last_error(s->ctx), p));
    }
    /* A zero width is an empty grid, not a format. */
    write_text(p, "P5\n0 4\n255\n");
    assert_int_not_equal(brk_grid_read(s->ctx, p, &g), BRK_OK);
}

static void test_io_missing_file(void **state)
{
    io_state *s = *state;
    brk_grid *g = (brk_grid *)1;
    const char *p = tmp_path(s, 0, "nothing-here.yaml");
    assert_status(BRK_E_IO, brk_grid_read(s->ctx, p, &g));
    assert_null(g);
    assert_non_null(strstr(brk_ctx_last_error(s->ctx), p));
    assert_status(BRK_E_IO, brk_grid_read_pgm(s->ctx, p, &g));
    assert_status(BRK_E_IO, brk_grid_read_yaml(s->ctx, p, &g));
    if (brk_has_feature(BRK_FEATURE_PNG))
        assert_status(BRK_E_IO, brk_grid_read_png(s->ctx, p, &g));
    else
        assert_status(BRK_E_NOT_SUPPORTED, brk_grid_read_png(s->ctx, p, &g));
}

/* ---- YAML -------------------------------------------------------------- */

/* Writes a one-row 8-bit PGM of the given values as dir/name. */
static void write_row_pgm(io_state *s, int slot, const char *name,
                          const unsigned char *v, size_t n)
{
    bytes b = {0};
    char hdr[64];
    int k = sprintf(hdr, "P5\n%zu 1\n255\n", n);
    put(&b, hdr, (size_t)k);
    put(&b, v, n);
    write_bytes(tmp_path(s, slot, name), b.d, b.n);
    free(b.d);
}

static brk_grid *read_yaml_text(io_state *s, const char *text)
{
    brk_grid *g = NULL;
    const char *y = tmp_path(s, 3, "map.yaml");
    write_text(y, text);
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, y, &g));
    return g;
}

static void expect_row(const brk_grid *g, const char *want)
{
    size_t x, n = strlen(want);
    assert_int_equal(brk_grid_width(g), n);
    for (x = 0; x < n; x++) {
        int c = want[x] == '#' ? BRK_CELL_OCCUPIED
                : want[x] == '.' ? BRK_CELL_FREE : BRK_CELL_UNKNOWN;
        if (brk_grid_get(g, x, 0) != c)
            fail_msg("cell %zu is %d, want '%c' (row %s)", x,
                     brk_grid_get(g, x, 0), want[x], want);
    }
}

static void test_io_yaml_thresholds_negate_modes(void **state)
{
    io_state *s = *state;
    static const unsigned char v[] = {0, 89, 90, 127, 128, 204, 205, 206,
                                      254, 255};
    static const unsigned char raw[] = {0, 19, 20, 64, 65, 66, 100, 101, 255};
    brk_grid *g;
    double x, y, yaw;
    write_row_pgm(s, 0, "row.pgm", v, sizeof v);
    /* p = (255 - v) / 255: 89 -> 0.651, 90 -> 0.647, 205 -> 0.19608,
     * 206 -> 0.192 */
    g = read_yaml_text(s, "image: row.pgm\nresolution: 0.05\n"
                          "origin: [-1.5, 2.25, 0.5]\nnegate: 0\n"
                          "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
    expect_row(g, "##?????...");
    assert_true(brk_grid_resolution(g) == 0.05);
    brk_grid_origin(g, &x, &y, &yaw);
    assert_true(x == -1.5 && y == 2.25 && yaw == 0.5);
    brk_grid_free(g);
    g = read_yaml_text(s, "image: row.pgm\nresolution: 1\n"
                          "occupied_thresh: 0.9\nfree_thresh: 0.5\n");
    expect_row(g, "#???......");
    brk_grid_origin(g, &x, &y, &yaw);
    assert_true(x == 0.0 && y == 0.0 && yaw == 0.0);
    brk_grid_free(g);
    /* negate: p = v / 255 */
    g = read_yaml_text(s, "image: row.pgm\nresolution: 1\nnegate: 1\n");
    expect_row(g, ".????#####");
    brk_grid_free(g);
    g = read_yaml_text(s, "image: row.pgm\nresolution: 1\nmode: trinary\n");
    expect_row(g, "##?????...");
    brk_grid_free(g);
    /* raw: v is the occupancy in per cent; over 100 is unknown */
    write_row_pgm(s, 0, "row.pgm", raw, sizeof raw);
    g = read_yaml_text(s, "image: row.pgm\nresolution: 1\nmode: raw\n"
                          "negate: 1\n");
    expect_row(g, "..???##??");
    brk_grid_free(g);
    /* Images without YAML take the context's thresholds. */
    write_row_pgm(s, 0, "row.pgm", v, sizeof v);
    assert_status_ok(s->ctx,
                     brk_param_set(s->ctx, BRK_PARAM_OCCUPIED_THRESH, 0.9));
    assert_status_ok(s->ctx, brk_param_set(s->ctx, BRK_PARAM_FREE_THRESH, 0.5));
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, s->path[0], &g));
    expect_row(g, "#???......");
    brk_grid_free(g);
}

/* Rows of 256 cells or more are classified by runs of the 256 grey
 * values (io_read.c): every value, under thresholds, negate and raw, as
 * the formula of each mode gives it. */
static void test_io_yaml_wide_rows_every_grey(void **state)
{
    io_state *s = *state;
    static const struct {
        const char *yaml;
        int negate, raw;
        double occ, fr;
    } cases[] = {
        {"occupied_thresh: 0.65\nfree_thresh: 0.196\n", 0, 0, 0.65, 0.196},
        {"occupied_thresh: 0.9\nfree_thresh: 0.5\n", 0, 0, 0.9, 0.5},
        {"negate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", 1, 0,
         0.65, 0.196},
        {"occupied_thresh: 0.5\nfree_thresh: 0.5\n", 0, 0, 0.5, 0.5},
        {"mode: raw\nnegate: 1\noccupied_thresh: 0.65\n"
         "free_thresh: 0.196\n", 1, 1, 0.65, 0.196},
    };
    unsigned char v[600];
    char text[256];
    size_t x, k;
    for (x = 0; x < sizeof v; x++)
        v[x] = (unsigned char)(x * 7 % 256);
    write_row_pgm(s, 0, "row.pgm", v, sizeof v);
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        brk_grid *g;
        snprintf(text, sizeof text, "image: row.pgm\nresolution: 1\n%s",
                 cases[k].yaml);
        g = read_yaml_text(s, text);
        for (x = 0; x < sizeof v; x++) {
            double p = cases[k].negate ? v[x] / 255.0 : (255 - v[x]) / 255.0;
            int want = BRK_CELL_UNKNOWN;
            if (cases[k].raw) {
                if (v[x] <= 100 && v[x] > cases[k].occ * 100.0)
                    want = BRK_CELL_OCCUPIED;
                else if (v[x] < cases[k].fr * 100.0)
                    want = BRK_CELL_FREE;
            } else if (p > cases[k].occ) {
                want = BRK_CELL_OCCUPIED;
            } else if (p < cases[k].fr) {
                want = BRK_CELL_FREE;
            }
            if (brk_grid_get(g, x, 0) != want)
                fail_msg("case %zu: grey %d is %d, want %d", k, v[x],
                         brk_grid_get(g, x, 0), want);
        }
        brk_grid_free(g);
    }
}

static void test_io_yaml_scale_mode_alpha(void **state)
{
    io_state *s = *state;
    /* grey + alpha: free cells fully transparent, unknown half */
    static const unsigned ga_o[] = {0, 255}, ga_f[] = {254, 0},
                          ga_u[] = {205, 128};
    uint16_t *sm;
    bytes b;
    brk_grid *g;
    char yaml[600];
    size_t x, yy;
    if (!brk_has_feature(BRK_FEATURE_PNG))
        skip();
    sm = layout_px(2, ga_o, ga_f, ga_u);
    b = png_make(LW, LH, 8, 4, 0, sm, NULL, 0, NULL, 0);
    free(sm);
    write_bytes(tmp_path(s, 0, "alpha.png"), b.d, b.n);
    free(b.d);
    /* absolute image path this time */
    snprintf(yaml, sizeof yaml,
             "image: %s\nresolution: 0.1\nmode: scale\n", s->path[0]);
    g = read_yaml_text(s, yaml);
    for (yy = 0; yy < LH; yy++)
        for (x = 0; x < LW; x++)
            assert_int_equal(brk_grid_get(g, x, yy),
                             layout_cell((int)x, (int)yy) == BRK_CELL_OCCUPIED
                                 ? BRK_CELL_OCCUPIED
                                 : BRK_CELL_UNKNOWN);
    brk_grid_free(g);
    /* trinary ignores alpha */
    snprintf(yaml, sizeof yaml,
             "image: %s\nresolution: 0.1\nmode: trinary\n", s->path[0]);
    g = read_yaml_text(s, yaml);
    assert_layout(g);
    brk_grid_free(g);
}

static void test_io_yaml_tolerates_syntax(void **state)
{
    io_state *s = *state;
    static const unsigned char v[] = {0, 205, 254};
    static const char *const ok[] = {
        /* comments, quotes, blank lines, CRLF */
        ("# a map\r\n\r\nimage: \"row.pgm\"  # the image\r\n"
         "resolution: '0.050'\r\norigin: [ -1.0 , 2 ,0 ]\r\n"
         "negate: false\r\noccupied_thresh: 0.65\r\nfree_thresh: 0.196\r\n"),
        /* document marker, block sequence, unknown keys */
        ("---\nimage: row.pgm\nunknown_key: [1, 2]\nresolution: 5e-2\n"
         "origin:\n  - -1.0\n  - 2\n  - 0\nmode: \"trinary\"\n...\n"),
        /* no final newline, old-style CR, spaces around the colon */
        "'image' : row.pgm\rresolution :  0.05\rorigin: [-1, 2.0, 0.0]",
    };
    size_t i;
    write_row_pgm(s, 0, "row.pgm", v, sizeof v);
    for (i = 0; i < sizeof ok / sizeof ok[0]; i++) {
        brk_grid *g = read_yaml_text(s, ok[i]);
        double x, y, yaw;
        expect_row(g, "#?.");
        assert_true(brk_grid_resolution(g) == 0.05);
        brk_grid_origin(g, &x, &y, &yaw);
        assert_true(x == -1.0 && y == 2.0 && yaw == 0.0);
        brk_grid_free(g);
    }
}

static void test_io_yaml_refuses_absurd(void **state)
{
    io_state *s = *state;
    static const unsigned char v[] = {0, 205, 254};
    static const struct {
        const char *text, *why;
    } bad[] = {
        {"resolution: 0.05\n", "image"},
        {"image: row.pgm\n", "resolution"},
        {"image: row.pgm\nresolution: 0\n", "resolution"},
        {"image: row.pgm\nresolution: -0.05\n", "resolution"},
        {"image: row.pgm\nresolution: .nan\n", "resolution"},
        {"image: row.pgm\nresolution: nan\n", "resolution"},
        {"image: row.pgm\nresolution: 0.05x\n", "resolution"},
        {"image: row.pgm\nresolution: 0.05\noccupied_thresh: 1.5\n",
         "occupied_thresh"},
        {"image: row.pgm\nresolution: 0.05\nfree_thresh: -0.1\n",
         "free_thresh"},
        {"image: row.pgm\nresolution: 0.05\nfree_thresh: 0.7\n",
         "free_thresh"},
        {"image: row.pgm\nresolution: 0.05\nmode: fuzzy\n", "mode"},
        {"image: row.pgm\nresolution: 0.05\nnegate: maybe\n", "negate"},
        {"image: row.pgm\nresolution: 0.05\norigin: [1, 2]\n", "origin"},
        {"image: row.pgm\nresolution: 0.05\norigin: [1, 2, 3, 4]\n",
         "origin"},
        {"image: row.pgm\nresolution: 0.05\nresolution: 0.1\n", "twice"},
        {"image: \"row.pgm\nresolution: 0.05\n", "quote"},
        {"", "empty"},
        {"just some text\n", "key: value"},
    };
    size_t i;
    const char *y = tmp_path(s, 3, "bad.yaml");
    write_row_pgm(s, 0, "row.pgm", v, sizeof v);
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        brk_grid *g = (brk_grid *)1;
        brk_status st;
        const char *msg;
        write_text(y, bad[i].text);
        st = brk_grid_read(s->ctx, y, &g);
        msg = brk_ctx_last_error(s->ctx);
        if (st != BRK_E_FORMAT || strncmp(msg, y, strlen(y)) != 0 ||
            !strstr(msg, bad[i].why))
            fail_msg("case %zu: status %d, message '%s'", i, (int)st, msg);
        assert_null(g);
    }
}

static void test_io_yaml_image_relative_to_yaml_dir(void **state)
{
    io_state *s = *state;
    static const unsigned char v[] = {0, 205, 254};
    char sub[80], yaml[100], img[100];
    brk_grid *g = (brk_grid *)1;
    snprintf(sub, sizeof sub, "%s/sub", s->dir);
    assert_int_equal(mkdir(sub, 0700), 0);
    snprintf(img, sizeof img, "%s/m.pgm", sub);
    write_bytes(img, "P5\n3 1\n255\n", 11);
    {
        FILE *f = fopen(img, "ab");
        assert_non_null(f);
        fwrite(v, 1, 3, f);
        fclose(f);
    }
    snprintf(yaml, sizeof yaml, "%s/m.yaml", sub);
    write_text(yaml, "image: m.pgm\nresolution: 0.05\n");
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, yaml, &g));
    expect_row(g, "#?.");
    brk_grid_free(g);
    /* an image that does not exist: BRK_E_IO naming both files */
    write_text(yaml, "image: gone.pgm\nresolution: 0.05\n");
    assert_status(BRK_E_IO, brk_grid_read(s->ctx, yaml, &g));
    assert_null(g);
    assert_non_null(strstr(brk_ctx_last_error(s->ctx), yaml));
    assert_non_null(strstr(brk_ctx_last_error(s->ctx), "gone.pgm"));
    /* an image that is neither PNG nor PGM */
    write_text(img, "hello");
    write_text(yaml, "image: m.pgm\nresolution: 0.05\n");
    assert_status(BRK_E_FORMAT, brk_grid_read(s->ctx, yaml, &g));
}

typedef struct log_capture {
    int warnings;
    char last[600];
} log_capture;

static void capture(void *ud, brk_log_level level, const char *msg)
{
    log_capture *c = ud;
    if (level == BRK_LOG_WARNING) {
        c->warnings++;
        snprintf(c->last, sizeof c->last, "%s", msg);
    }
}

static void test_io_yaml_nav2_205_warning(void **state)
{
    io_state *s = *state;
    static const unsigned char v[] = {0, 205, 205, 205, 254, 100};
    static const unsigned char no205[] = {0, 254, 100};
    log_capture c = {0, ""};
    brk_grid *g;
    const char *y = tmp_path(s, 3, "map.yaml");
    brk_ctx_set_log(s->ctx, capture, &c);
    write_row_pgm(s, 0, "row.pgm", v, sizeof v);
    /* the nav2 signature: the 205 cells turn free */
    g = read_yaml_text(s, "image: row.pgm\nresolution: 0.05\n"
                          "mode: trinary\nfree_thresh: 0.25\n");
    expect_row(g, "#....?");
    brk_grid_free(g);
    assert_int_equal(c.warnings, 1);
    assert_non_null(strstr(c.last, y));
    assert_non_null(strstr(c.last, "3 cells"));
    assert_non_null(strstr(c.last, "free_thresh"));
    assert_non_null(strstr(c.last, "0.196"));
    /* the map_saver thresholds keep 205 unknown: no warning */
    g = read_yaml_text(s, "image: row.pgm\nresolution: 0.05\n"
                          "free_thresh: 0.196\n");
    expect_row(g, "#???.?");
    brk_grid_free(g);
    assert_int_equal(c.warnings, 1);
    /* no 205 in the image, or not trinary: no warning */
    g = read_yaml_text(s, "image: row.pgm\nresolution: 0.05\nmode: raw\n"
                          "free_thresh: 0.25\n");
    brk_grid_free(g);
    write_row_pgm(s, 0, "row.pgm", no205, sizeof no205);
    g = read_yaml_text(s, "image: row.pgm\nresolution: 0.05\n"
                          "free_thresh: 0.25\n");
    brk_grid_free(g);
    assert_int_equal(c.warnings, 1);
    /* a plain image read with free_thresh 0.25 warns too */
    write_row_pgm(s, 0, "row.pgm", v, sizeof v);
    assert_status_ok(s->ctx, brk_param_set(s->ctx, BRK_PARAM_FREE_THRESH,
                                           0.25));
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, s->path[0], &g));
    brk_grid_free(g);
    assert_int_equal(c.warnings, 2);
    assert_non_null(strstr(c.last, s->path[0]));
    brk_ctx_set_log(s->ctx, NULL, NULL);
}

/* ---- writers ------------------------------------------------------------ */

static void test_io_yaml_write_round_trip(void **state)
{
    io_state *s = *state;
    brk_grid *g = layout_grid(s->ctx), *r = NULL;
    const char *y = tmp_path(s, 0, "out.yaml");
    double x, yy, yaw;
    char *t;
    int k;
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_grid_write_yaml(s->ctx, g, y, "out.pgm"));
    assert_int_equal(dir_entries(s->dir), 0);
    assert_status_ok(s->ctx, brk_grid_set_resolution(g, 0.05));
    assert_status_ok(s->ctx, brk_grid_set_origin(g, -12.5, 3.1, 0.1));
    for (k = 0; k < 3; k++) {
        const char *img = k == 0 ? "out.pgm" : k == 1 ? "out.png" : NULL;
        if (k == 1 && !brk_has_feature(BRK_FEATURE_PNG))
            continue;
        assert_status_ok(s->ctx, brk_grid_write_yaml(s->ctx, g, y, img));
        t = read_text(y);
        assert_non_null(strstr(t, "resolution: 0.05\n"));
        assert_non_null(strstr(t, "origin: [-12.5, 3.1, 0.1]\n"));
        assert_non_null(strstr(t, "mode: trinary\n"));
        assert_non_null(strstr(t, "negate: 0\n"));
        assert_non_null(strstr(t, "occupied_thresh: 0.65\n"));
        assert_non_null(strstr(t, "free_thresh: 0.196\n"));
        if (img) {
            char want[64];
            snprintf(want, sizeof want, "image: %s\n", img);
            assert_non_null(strstr(t, want));
        }
        free(t);
        assert_status_ok(s->ctx, brk_grid_read(s->ctx, y, &r));
        assert_layout(r);
        assert_true(brk_grid_resolution(r) == 0.05);
        brk_grid_origin(r, &x, &yy, &yaw);
        assert_true(x == -12.5 && yy == 3.1 && yaw == 0.1);
        brk_grid_free(r);
    }
    /* out.yaml, out.pgm, out.png (derived name = out.png or out.pgm) */
    assert_int_equal(dir_entries(s->dir),
                     brk_has_feature(BRK_FEATURE_PNG) ? 3 : 2);
    brk_grid_free(g);
}

static void test_io_failed_write_leaves_nothing(void **state)
{
    io_state *s = *state;
    brk_grid *g = layout_grid(s->ctx);
    const char *p;
    uint8_t px[4] = {1, 2, 3, 4};
    assert_status_ok(s->ctx, brk_grid_set_resolution(g, 0.1));
    /* a directory that does not exist */
    p = tmp_path(s, 0, "no/such/dir/map.pgm");
    assert_status(BRK_E_IO, brk_grid_write_pgm(s->ctx, g, p));
    assert_non_null(strstr(brk_ctx_last_error(s->ctx), p));
    p = tmp_path(s, 0, "no/such/dir/map.png");
    assert_int_not_equal(brk_grid_write_png(s->ctx, g, p), BRK_OK);
    /* the YAML's temporary file exists when the image fails */
    p = tmp_path(s, 0, "map.yaml");
    assert_status(BRK_E_IO,
                  brk_grid_write_yaml(s->ctx, g, p, "no/such/dir/map.pgm"));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_grid_write_yaml(s->ctx, g, p, "map.jpeg"));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_image_write(s->ctx, tmp_path(s, 1, "x.gif"), px, 2, 2,
                                  1, 8, 0));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_image_write(s->ctx, tmp_path(s, 1, "x.pgm"), px, 2, 2,
                                  3, 8, 0));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_image_write(s->ctx, tmp_path(s, 1, "x.pgm"), px, 2, 2,
                                  1, 12, 0));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_image_write(s->ctx, tmp_path(s, 1, "x.pgm"), px, 2, 2,
                                  1, 8, 1));
    assert_int_equal(dir_entries(s->dir), 0);
    /* writing over a directory is refused before a temp is made */
    assert_int_equal(mkdir(tmp_path(s, 2, "adir.pgm"), 0700), 0);
    assert_status(BRK_E_IO, brk_grid_write_pgm(s->ctx, g, s->path[2]));
    assert_int_equal(dir_entries(s->dir), 1);
    brk_grid_free(g);
}

/* Issue 29: a failed YAML leaves the old image; modes and links are kept;
 * temporary names fit beside a 250-byte name. */
static size_t file_bytes(const char *path, char *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    size_t n;
    if (!f)
        return 0;
    n = fread(buf, 1, cap, f);
    fclose(f);
    return n;
}

static void test_io_outputs_keep_files(void **state)
{
    io_state *s = *state;
    brk_grid *g = layout_grid(s->ctx);
    char before[4096], after[4096], name[251];
    size_t nb, na;
    struct stat sb;
    assert_status_ok(s->ctx, brk_grid_set_resolution(g, 0.1));
    /* the old image stays when the YAML cannot be written */
    tmp_path(s, 0, "x.pgm");
    assert_status_ok(s->ctx, brk_grid_write_pgm(s->ctx, g, s->path[0]));
    nb = file_bytes(s->path[0], before, sizeof before);
    assert_true(nb > 0);
    brk_grid_set(g, 0, 0, BRK_CELL_OCCUPIED == brk_grid_get(g, 0, 0)
                              ? BRK_CELL_FREE
                              : BRK_CELL_OCCUPIED);
    assert_int_equal(mkdir(tmp_path(s, 1, "x.yaml"), 0700), 0);
    assert_status(BRK_E_IO, brk_grid_write_yaml(s->ctx, g, s->path[1],
                                                "x.pgm"));
    assert_non_null(strstr(brk_ctx_last_error(s->ctx), s->path[1]));
    na = file_bytes(s->path[0], after, sizeof after);
    assert_int_equal(na, nb);
    assert_memory_equal(before, after, nb);
    assert_int_equal(dir_entries(s->dir), 2);
    assert_int_equal(rmdir(s->path[1]), 0);
    /* an existing file keeps its mode; a link to it stays a link */
    assert_int_equal(chmod(s->path[0], 0600), 0);
    assert_status_ok(s->ctx, brk_grid_write_pgm(s->ctx, g, s->path[0]));
    assert_int_equal(stat(s->path[0], &sb), 0);
    assert_int_equal(sb.st_mode & 07777, 0600);
    assert_int_equal(symlink("x.pgm", tmp_path(s, 1, "l.pgm")), 0);
    assert_status_ok(s->ctx, brk_grid_write_pgm(s->ctx, g, s->path[1]));
    assert_int_equal(lstat(s->path[1], &sb), 0);
    assert_true(S_ISLNK(sb.st_mode));
    assert_int_equal(dir_entries(s->dir), 2);
    /* a 250-byte name */
    memset(name, 'a', 246);
    strcpy(name + 246, ".pgm");
    assert_status_ok(s->ctx,
                     brk_grid_write_pgm(s->ctx, g, tmp_path(s, 2, name)));
    assert_int_equal(dir_entries(s->dir), 3);
    brk_grid_free(g);
}

static void test_io_image_write_16_bit_and_rgb(void **state)
{
    io_state *s = *state;
    uint16_t px16[2][4] = {{0, 65535, 32768, 0}, {65535, 0, 0, 0}};
    uint8_t rgb[2 * 3 * 2] = {255, 0, 0, 0, 0, 0, 254, 254, 254,
                              205, 205, 205};
    const char *p = tmp_path(s, 0, "d16.pgm");
    brk_grid *g;
    char *t;
    /* 3 x 2 with a padded row stride of 8 bytes (4 samples) */
    assert_status_ok(s->ctx, brk_image_write(s->ctx, p, px16, 3, 2, 1, 16,
                                             sizeof px16[0]));
    t = read_text(p);
    assert_memory_equal(t, "P5\n3 2\n65535\n", 13);
    assert_int_equal((uint8_t)t[13 + 2], 0xff);  /* 65535 big-endian */
    assert_int_equal((uint8_t)t[13 + 4], 0x80);  /* 32768 */
    assert_int_equal((uint8_t)t[13 + 5], 0x00);
    free(t);
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, p, &g));
    expect_row(g, "#.?");
    assert_int_equal(brk_grid_get(g, 0, 1), BRK_CELL_FREE);
    brk_grid_free(g);
    p = tmp_path(s, 1, "c.ppm");
    assert_status_ok(s->ctx, brk_image_write(s->ctx, p, rgb, 2, 2, 3, 8, 0));
    t = read_text(p);
    assert_memory_equal(t, "P6\n2 2\n255\n\xff\x00\x00", 14);
    free(t);
    if (!brk_has_feature(BRK_FEATURE_PNG)) {
        assert_status(BRK_E_NOT_SUPPORTED,
                      brk_image_write(s->ctx, tmp_path(s, 2, "a.png"), rgb, 2,
                                      2, 3, 8, 0));
        return;
    }
    p = tmp_path(s, 2, "d16.png");
    assert_status_ok(s->ctx, brk_image_write(s->ctx, p, px16, 3, 2, 1, 16,
                                             sizeof px16[0]));
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, p, &g));
    expect_row(g, "#.?");
    brk_grid_free(g);
    p = tmp_path(s, 3, "c.png");
    assert_status_ok(s->ctx, brk_image_write(s->ctx, p, rgb, 2, 2, 3, 8, 0));
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, p, &g));
    expect_row(g, "##");
    assert_int_equal(brk_grid_get(g, 0, 1), BRK_CELL_FREE);
    assert_int_equal(brk_grid_get(g, 1, 1), BRK_CELL_UNKNOWN);
    brk_grid_free(g);
}

static void test_io_numbers_ignore_locale(void **state)
{
    io_state *s = *state;
    static const char *const names[] = {"de_DE.UTF-8", "de_DE.utf8",
                                        "fr_FR.UTF-8", "fr_FR.utf8", "de_DE",
                                        NULL};
    brk_grid *g = layout_grid(s->ctx), *r = NULL;
    const char *y = tmp_path(s, 0, "loc.yaml");
    char *t;
    int i, comma = 0;
    for (i = 0; names[i]; i++)
        if (setlocale(LC_NUMERIC, names[i])) {
            comma = 1;
            break;
        }
    assert_status_ok(s->ctx, brk_grid_set_resolution(g, 0.025));
    assert_status_ok(s->ctx, brk_grid_set_origin(g, -10, 1e-7, 0));
    assert_status_ok(s->ctx, brk_grid_write_yaml(s->ctx, g, y, "loc.pgm"));
    t = read_text(y);
    assert_non_null(strstr(t, "resolution: 0.025\n"));
    assert_non_null(strstr(t, "origin: [-10, 1.0e-07, 0]\n"));
    free(t);
    assert_status_ok(s->ctx, brk_grid_read(s->ctx, y, &r));
    assert_true(brk_grid_resolution(r) == 0.025);
    brk_grid_free(r);
    brk_grid_free(g);
    setlocale(LC_NUMERIC, "C");
    if (!comma)
        print_message("(no comma-decimal locale installed; C locale only)\n");
}

/* ---- the real maps in ../shared/maps, when present -------------------- */

static int has_ext(const char *name, const char *ext)
{
    size_t n = strlen(name), e = strlen(ext);
    return n > e && strcmp(name + n - e, ext) == 0;
}

static void test_io_shared_maps_plausible(void **state)
{
    io_state *s = *state;
    const char *root = brk_test_shared_maps();
    DIR *d;
    struct dirent *e;
    int maps = 0;
    if (!root)
        skip();
    d = opendir(root);
    assert_non_null(d);
    while ((e = readdir(d)) != NULL) {
        char sub[4400], pick[4700] = "";
        DIR *sd;
        struct dirent *f;
        brk_grid *g = NULL;
        brk_status st;
        size_t occ, fre, unk, total;
        if (e->d_name[0] == '.')
            continue;
        snprintf(sub, sizeof sub, "%s/%s", root, e->d_name);
        sd = opendir(sub);
        if (!sd)
            continue;
        while ((f = readdir(sd)) != NULL) {
            if (has_ext(f->d_name, ".yaml"))
                snprintf(pick, sizeof pick, "%s/%s", sub, f->d_name);
            else if (!pick[0] || !has_ext(pick, ".yaml")) {
                if (has_ext(f->d_name, ".pgm") ||
                    (has_ext(f->d_name, ".png") &&
                     brk_has_feature(BRK_FEATURE_PNG)))
                    snprintf(pick, sizeof pick, "%s/%s", sub, f->d_name);
            }
        }
        closedir(sd);
        if (!pick[0])
            continue;
        st = brk_grid_read(s->ctx, pick, &g);
        if (st == BRK_E_NOT_SUPPORTED && !brk_has_feature(BRK_FEATURE_PNG))
            continue; /* a YAML naming a PNG, without libpng */
        if (st != BRK_OK)
            fail_msg("%s: %s", pick, brk_ctx_last_error(s->ctx));
        occ = brk_grid_count(g, BRK_CELL_OCCUPIED);
        fre = brk_grid_count(g, BRK_CELL_FREE);
        unk = brk_grid_count(g, BRK_CELL_UNKNOWN);
        total = brk_grid_width(g) * brk_grid_height(g);
        assert_int_equal(occ + fre + unk, total);
        if (occ == 0 || fre == 0 || occ == total)
            fail_msg("%s: implausible counts occ %zu free %zu unknown %zu",
                     pick, occ, fre, unk);
        if (has_ext(pick, ".yaml"))
            assert_true(brk_grid_resolution(g) > 0.0);
        brk_grid_free(g);
        maps++;
    }
    closedir(d);
    print_message("read %d shared maps\n", maps);
    assert_true(maps > 0);
}

#define T(f) cmocka_unit_test_setup_teardown(f, io_setup, io_teardown)

int main(void)
{
    const struct CMUnitTest tests[] = {
        T(test_io_png_round_trip),
        T(test_io_png_grey_8_16_and_low_depths),
        T(test_io_png_palette_rgb_alpha),
        T(test_io_png_truncated_and_corrupt),
        T(test_io_forged_huge_refused_before_allocating),
        T(test_io_pgm_round_trip),
        T(test_io_pgm_ascii_comments_and_16_bit),
        T(test_io_pgm_truncated_and_forged),
        T(test_io_missing_file),
        T(test_io_yaml_thresholds_negate_modes),
        T(test_io_yaml_wide_rows_every_grey),
        T(test_io_yaml_scale_mode_alpha),
        T(test_io_yaml_tolerates_syntax),
        T(test_io_yaml_refuses_absurd),
        T(test_io_yaml_image_relative_to_yaml_dir),
        T(test_io_yaml_nav2_205_warning),
        T(test_io_yaml_write_round_trip),
        T(test_io_failed_write_leaves_nothing),
        T(test_io_outputs_keep_files),
        T(test_io_image_write_16_bit_and_rgb),
        T(test_io_numbers_ignore_locale),
        T(test_io_shared_maps_plausible),
    };
    return cmocka_run_group_tests_name("io", tests, NULL, NULL);
}
