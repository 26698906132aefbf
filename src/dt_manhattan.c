/*
 * dt_manhattan.c - the L1 (taxicab, Manhattan) distance transforms of the
 * library (dt.h), each for the shape of its input and output:
 *
 *  - brki_dt_l1: exact distance to the nearest target of a byte mask, 32
 *    bits a cell, optionally truncated; brk_dt_manhattan() and the cost
 *    image of the reference (similarity.c) are built on it. Banded and
 *    vectorised, for large grids: described below.
 *  - brki_dt_l1_u16, brki_dt_l1_u8: the same, capped, from a mask of a bit
 *    a cell into 16 or 8 bits: rows first, then two passes across them.
 *    For small, sparse windows with a small cap (the map side of a
 *    registration), where the bit mask is already there.
 *  - brki_dt_l1_seeded: the seeded transform of a float image, c[i] =
 *    min over j of c[j] + |i - j|_1, by two raster passes with the
 *    4-neighbourhood (Rosenfeld and Pfaltz 1966, exact for L1): targets
 *    may start above 0 (similarity.c's weighted cost image, where a
 *    down-weighted reference cell attracts less).
 *  - brki_dt_l1_u8_label: the same two passes on 8-bit distances, each
 *    cell also taking the label of the cell its distance comes from
 *    (mask.c: the wall direction of the nearest occupied reference cell).
 *
 * brki_dt_l1. The L1 distance transform is separable: the distance from
 * (x, y) to the nearest target is min over rows y' of (r(x, y') +
 * |y - y'|), where r is the distance along row y' to the nearest target of
 * that row. The column part is the 1-D recurrence d[y] = min(d[y],
 * d[y-1] + 1) run down and then up.
 *
 * Memory traffic decides the speed, so the work is done in bands of rows
 * that fit in the L2 cache:
 *   A. For each band, top to bottom: the row pass of every row (written
 *      straight into the output), fused with the downward recurrence; then
 *      the upward recurrence inside the band; then the upward recurrence
 *      continued into the band above (still in cache) until a row no longer
 *      changes. If that reaches the top row of the band above, the band
 *      above that is marked pending.
 *   B. Bottom to top, each pending band gets the upward recurrence from the
 *      band below, again stopping at the first row that does not change, and
 *      marks the band above it when it reaches its own top row.
 * The upward corrections of A and B run per strip of columns (columns are
 * independent there), so that one long-range change does not drag whole
 * rows along. Every band is corrected at most twice, so the time is linear;
 * on real maps phase B does little and the output is written once.
 * Stopping early is exact: when row y does not change, row y-1 already
 * satisfies d[y-1] <= d[y] + 1 from an earlier pass, and so does
 * everything above.
 *
 * The row pass (dt_row_pos) first collects the positions of the row's
 * targets, eight mask bytes at a time, and then fills each stretch between
 * two targets a < b with min(x - a, b - x, above + 1) in straight-line,
 * vectorisable code; the positions live in the next output row, not yet
 * written, so nothing is allocated. The last row, which has no next row,
 * takes two sweeps instead (dt_row). Both give the same values.
 *
 * Values are clamped to cap = min(max_dist, width + height) when that
 * truncates; otherwise cap, larger than any finite distance, only stands
 * for "no target yet", and rows above the first target may hold up to
 * cap + height until the upward passes repair them. Nothing overflows (see
 * DT_MAX_EXTENT), min(d, max_dist) is exact, and a grid without targets is
 * filled with max_dist at the end. Integer arithmetic only: the result is
 * the same bits on every platform.
 */
#include "brk_internal.h"
#include "dt.h"
#include "simd.h"
#include "strided.h"

#include <string.h>

/* Bytes of output per band (about half the L2 of current CPUs: the band
 * and the part of the band above that the corrections reach stay in
 * cache), and the number of pending flags. */
#define DT_BAND_BYTES (1024u * 1024u)
#define DT_MAX_BANDS 2048u
/* Columns per strip of the upward corrections (at most 64 strips). */
#define DT_STRIP 512u
/* Largest width + height: every intermediate value, at most
 * cap + 2 (width + height), stays below 2^31. */
#define DT_MAX_EXTENT ((size_t)1 << 29)
/* Inner loops run over fixed chunks so that compilers vectorise them
 * without runtime checks (gcc -O2 "very cheap" model). */
#define DT_CHUNK 16

/* Where the rows of the (possibly transposed) problem come from: byte x
 * of virtual row r is base[r * rs + x]; rows are contiguous (grids whose
 * layout does not give that are gathered first, see dt_gather()). */
typedef struct dt_src {
    const uint8_t *base;
    ptrdiff_t rs;
    int codes; /* 1: target is byte == 1; 0: target is byte != 0 */
} dt_src;

static const uint8_t *dt_fetch(const dt_src *s, size_t r)
{
    return s->base + (ptrdiff_t)r * s->rs;
}

/* dst[r * vw + x] = base[r * rs + x * cs], in 64 x 64 tiles so that a
 * strided walk through a large grid stays within a few cache lines and
 * pages at a time. */
static void dt_gather(uint8_t *dst, const uint8_t *base, ptrdiff_t rs,
                      ptrdiff_t cs, size_t vw, size_t vh)
{
    size_t r0, x0, r, x;
    for (r0 = 0; r0 < vh; r0 += 64)
        for (x0 = 0; x0 < vw; x0 += 64) {
            size_t r1 = r0 + 64 < vh ? r0 + 64 : vh;
            size_t x1 = x0 + 64 < vw ? x0 + 64 : vw;
            for (r = r0; r < r1; r++) {
                const uint8_t *p = base + (ptrdiff_t)r * rs;
                for (x = x0; x < x1; x++)
                    dst[r * vw + x] = p[(ptrdiff_t)x * cs];
            }
        }
}

/* Eight bytes with no target, judged conservatively: for codes the low bit
 * (1 has it, 0 and 2 do not), for masks any bit. */
static int dt_word_empty(const uint8_t *m, int codes)
{
    uint64_t v;
    memcpy(&v, m, 8);
    if (codes)
        v &= UINT64_C(0x0101010101010101);
    return v == 0;
}

static inline int dt_is_target(uint8_t v, int codes)
{
    return codes ? v == 1 : v != 0;
}

/* The hot loops are compiled twice where the toolchain can pick the
 * version at load time (brk_internal.h): plain, for any x86-64, and AVX2,
 * whose wider vectors and native 32-bit min make them about a fifth
 * faster. The source is the same integer code, so the results are the
 * same bits. */
#ifdef BRKI_CLONES
#define DT_HOT __attribute__((target_clones("avx2", "default")))
#else
#define DT_HOT
#endif

/* Arguments of the row pass that stay fixed for a whole transform. */
typedef struct dt_par {
    int32_t cap;  /* min(max_dist, width + height)                     */
    int trunc;    /* cap < width + height: values are clamped to cap   */
} dt_par;

static inline int32_t dt_min(int32_t a, int32_t b) { return a < b ? a : b; }

/* A row without targets: only the row above counts. */
DT_HOT static void dt_row_empty(size_t w, dt_par par,
                                const int32_t *restrict prev,
                                int32_t *restrict o)
{
    const int32_t cap = par.cap;
    size_t x, j;
    if (!prev) {
        for (x = 0; x < w; x++)
            o[x] = cap;
    } else if (par.trunc) {
        for (x = 0; x + DT_CHUNK <= w; x += DT_CHUNK)
            for (j = 0; j < DT_CHUNK; j++)
                o[x + j] = dt_min(prev[x + j] + 1, cap);
        for (; x < w; x++)
            o[x] = dt_min(prev[x] + 1, cap);
    } else {
        for (x = 0; x + DT_CHUNK <= w; x += DT_CHUNK)
            for (j = 0; j < DT_CHUNK; j++)
                o[x + j] = prev[x + j] + 1;
        for (; x < w; x++)
            o[x] = prev[x] + 1;
    }
}

/* o[x] = min(distance along the row to its nearest target, prev[x] + 1),
 * clamped to cap when truncating; prev is the finished row above, or NULL.
 * Returns 1 if the row has a target. The forward sweep carries the
 * position p of the last target seen (a one-cycle dependency) and skips
 * eight empty bytes at a time; the backward sweep does the same with q and
 * folds in the row above. Values are int32_t and stay below 2^31 (so that
 * SSE2-class vector units can compare them); without truncation rows above
 * the first target may exceed cap, which the upward passes then repair. */
DT_HOT static int dt_row(const uint8_t *restrict m, size_t w, dt_par par,
                         const int32_t *restrict prev, int32_t *restrict o,
                         int codes)
{
    /* With no target to the left, p = -cap - 1 gives x - p > cap; p can
     * never equal a real position. */
    const int32_t none = -par.cap - 1, cap = par.cap;
    const int trunc = par.trunc;
    int32_t p = none, q;
    size_t x, j;

    for (x = 0; x + 8 <= w; x += 8) {
        if (dt_word_empty(m + x, codes)) {
            for (j = 0; j < 8; j++)
                o[x + j] = (int32_t)(x + j) - p;
        } else {
            for (j = 0; j < 8; j++) {
                if (dt_is_target(m[x + j], codes))
                    p = (int32_t)(x + j);
                o[x + j] = (int32_t)(x + j) - p;
            }
        }
    }
    for (; x < w; x++) {
        if (dt_is_target(m[x], codes))
            p = (int32_t)x;
        o[x] = (int32_t)x - p;
    }
    if (p == none) {
        dt_row_empty(w, par, prev, o);
        return 0;
    }

    /* q - x >= cap until a target is seen from the right. */
    q = (int32_t)w - 1 + cap;
    x = w;
    while (x % 8 != 0) {
        int32_t v;
        x--;
        if (dt_is_target(m[x], codes))
            q = (int32_t)x;
        v = dt_min(o[x], q - (int32_t)x);
        if (prev)
            v = dt_min(v, prev[x] + 1);
        o[x] = trunc ? dt_min(v, cap) : v;
    }
    while (x >= 8) {
        x -= 8;
        if (dt_word_empty(m + x, codes)) {
            /* The common case: straight-line code over eight cells. */
            if (!prev) {
                for (j = 0; j < 8; j++)
                    o[x + j] = dt_min(o[x + j], q - (int32_t)(x + j));
            } else {
                for (j = 0; j < 8; j++)
                    o[x + j] = dt_min(dt_min(o[x + j], q - (int32_t)(x + j)),
                                      prev[x + j] + 1);
            }
            if (trunc)
                for (j = 0; j < 8; j++)
                    o[x + j] = dt_min(o[x + j], cap);
        } else {
            for (j = 8; j-- > 0;) {
                int32_t v;
                if (dt_is_target(m[x + j], codes))
                    q = (int32_t)(x + j);
                v = dt_min(o[x + j], q - (int32_t)(x + j));
                if (prev)
                    v = dt_min(v, prev[x + j] + 1);
                o[x + j] = trunc ? dt_min(v, cap) : v;
            }
        }
    }
    return 1;
}

/* The target bytes of m[0..7] as bits 0..7, whatever the byte order: the
 * word is assembled explicitly (compilers make it one load) and each
 * byte tested exactly with carry-free SWAR arithmetic. */
static inline unsigned dt_mask8(const uint8_t *m, int codes)
{
    const uint64_t lo7 = UINT64_C(0x7f7f7f7f7f7f7f7f);
    uint64_t v = (uint64_t)m[0] | (uint64_t)m[1] << 8 |
                 (uint64_t)m[2] << 16 | (uint64_t)m[3] << 24 |
                 (uint64_t)m[4] << 32 | (uint64_t)m[5] << 40 |
                 (uint64_t)m[6] << 48 | (uint64_t)m[7] << 56;
    uint64_t z;
    if (codes) {
        /* bytes equal to 1 become 0; high bit set in exactly those */
        uint64_t t = v ^ UINT64_C(0x0101010101010101);
        z = ~(((t & lo7) + lo7) | t | lo7);
    } else {
        /* high bit set in exactly the nonzero bytes */
        z = (((v & lo7) + lo7) | v) & ~lo7;
    }
    /* gather bit 7 of byte i into bit i */
    return (unsigned)(((z >> 7) * UINT64_C(0x0102040810204080)) >> 56);
}

/* dt_idx[m]: the positions of the set bits of m, lowest first, padded
 * with 0; dt_cnt[m]: their number. */
static const uint8_t dt_idx[256][8] = {
    {0,0,0,0,0,0,0,0}, {0,0,0,0,0,0,0,0}, {1,0,0,0,0,0,0,0}, {0,1,0,0,0,0,0,0},
    {2,0,0,0,0,0,0,0}, {0,2,0,0,0,0,0,0}, {1,2,0,0,0,0,0,0}, {0,1,2,0,0,0,0,0},
    {3,0,0,0,0,0,0,0}, {0,3,0,0,0,0,0,0}, {1,3,0,0,0,0,0,0}, {0,1,3,0,0,0,0,0},
    {2,3,0,0,0,0,0,0}, {0,2,3,0,0,0,0,0}, {1,2,3,0,0,0,0,0}, {0,1,2,3,0,0,0,0},
    {4,0,0,0,0,0,0,0}, {0,4,0,0,0,0,0,0}, {1,4,0,0,0,0,0,0}, {0,1,4,0,0,0,0,0},
    {2,4,0,0,0,0,0,0}, {0,2,4,0,0,0,0,0}, {1,2,4,0,0,0,0,0}, {0,1,2,4,0,0,0,0},
    {3,4,0,0,0,0,0,0}, {0,3,4,0,0,0,0,0}, {1,3,4,0,0,0,0,0}, {0,1,3,4,0,0,0,0},
    {2,3,4,0,0,0,0,0}, {0,2,3,4,0,0,0,0}, {1,2,3,4,0,0,0,0}, {0,1,2,3,4,0,0,0},
    {5,0,0,0,0,0,0,0}, {0,5,0,0,0,0,0,0}, {1,5,0,0,0,0,0,0}, {0,1,5,0,0,0,0,0},
    {2,5,0,0,0,0,0,0}, {0,2,5,0,0,0,0,0}, {1,2,5,0,0,0,0,0}, {0,1,2,5,0,0,0,0},
    {3,5,0,0,0,0,0,0}, {0,3,5,0,0,0,0,0}, {1,3,5,0,0,0,0,0}, {0,1,3,5,0,0,0,0},
    {2,3,5,0,0,0,0,0}, {0,2,3,5,0,0,0,0}, {1,2,3,5,0,0,0,0}, {0,1,2,3,5,0,0,0},
    {4,5,0,0,0,0,0,0}, {0,4,5,0,0,0,0,0}, {1,4,5,0,0,0,0,0}, {0,1,4,5,0,0,0,0},
    {2,4,5,0,0,0,0,0}, {0,2,4,5,0,0,0,0}, {1,2,4,5,0,0,0,0}, {0,1,2,4,5,0,0,0},
    {3,4,5,0,0,0,0,0}, {0,3,4,5,0,0,0,0}, {1,3,4,5,0,0,0,0}, {0,1,3,4,5,0,0,0},
    {2,3,4,5,0,0,0,0}, {0,2,3,4,5,0,0,0}, {1,2,3,4,5,0,0,0}, {0,1,2,3,4,5,0,0},
    {6,0,0,0,0,0,0,0}, {0,6,0,0,0,0,0,0}, {1,6,0,0,0,0,0,0}, {0,1,6,0,0,0,0,0},
    {2,6,0,0,0,0,0,0}, {0,2,6,0,0,0,0,0}, {1,2,6,0,0,0,0,0}, {0,1,2,6,0,0,0,0},
    {3,6,0,0,0,0,0,0}, {0,3,6,0,0,0,0,0}, {1,3,6,0,0,0,0,0}, {0,1,3,6,0,0,0,0},
    {2,3,6,0,0,0,0,0}, {0,2,3,6,0,0,0,0}, {1,2,3,6,0,0,0,0}, {0,1,2,3,6,0,0,0},
    {4,6,0,0,0,0,0,0}, {0,4,6,0,0,0,0,0}, {1,4,6,0,0,0,0,0}, {0,1,4,6,0,0,0,0},
    {2,4,6,0,0,0,0,0}, {0,2,4,6,0,0,0,0}, {1,2,4,6,0,0,0,0}, {0,1,2,4,6,0,0,0},
    {3,4,6,0,0,0,0,0}, {0,3,4,6,0,0,0,0}, {1,3,4,6,0,0,0,0}, {0,1,3,4,6,0,0,0},
    {2,3,4,6,0,0,0,0}, {0,2,3,4,6,0,0,0}, {1,2,3,4,6,0,0,0}, {0,1,2,3,4,6,0,0},
    {5,6,0,0,0,0,0,0}, {0,5,6,0,0,0,0,0}, {1,5,6,0,0,0,0,0}, {0,1,5,6,0,0,0,0},
    {2,5,6,0,0,0,0,0}, {0,2,5,6,0,0,0,0}, {1,2,5,6,0,0,0,0}, {0,1,2,5,6,0,0,0},
    {3,5,6,0,0,0,0,0}, {0,3,5,6,0,0,0,0}, {1,3,5,6,0,0,0,0}, {0,1,3,5,6,0,0,0},
    {2,3,5,6,0,0,0,0}, {0,2,3,5,6,0,0,0}, {1,2,3,5,6,0,0,0}, {0,1,2,3,5,6,0,0},
    {4,5,6,0,0,0,0,0}, {0,4,5,6,0,0,0,0}, {1,4,5,6,0,0,0,0}, {0,1,4,5,6,0,0,0},
    {2,4,5,6,0,0,0,0}, {0,2,4,5,6,0,0,0}, {1,2,4,5,6,0,0,0}, {0,1,2,4,5,6,0,0},
    {3,4,5,6,0,0,0,0}, {0,3,4,5,6,0,0,0}, {1,3,4,5,6,0,0,0}, {0,1,3,4,5,6,0,0},
    {2,3,4,5,6,0,0,0}, {0,2,3,4,5,6,0,0}, {1,2,3,4,5,6,0,0}, {0,1,2,3,4,5,6,0},
    {7,0,0,0,0,0,0,0}, {0,7,0,0,0,0,0,0}, {1,7,0,0,0,0,0,0}, {0,1,7,0,0,0,0,0},
    {2,7,0,0,0,0,0,0}, {0,2,7,0,0,0,0,0}, {1,2,7,0,0,0,0,0}, {0,1,2,7,0,0,0,0},
    {3,7,0,0,0,0,0,0}, {0,3,7,0,0,0,0,0}, {1,3,7,0,0,0,0,0}, {0,1,3,7,0,0,0,0},
    {2,3,7,0,0,0,0,0}, {0,2,3,7,0,0,0,0}, {1,2,3,7,0,0,0,0}, {0,1,2,3,7,0,0,0},
    {4,7,0,0,0,0,0,0}, {0,4,7,0,0,0,0,0}, {1,4,7,0,0,0,0,0}, {0,1,4,7,0,0,0,0},
    {2,4,7,0,0,0,0,0}, {0,2,4,7,0,0,0,0}, {1,2,4,7,0,0,0,0}, {0,1,2,4,7,0,0,0},
    {3,4,7,0,0,0,0,0}, {0,3,4,7,0,0,0,0}, {1,3,4,7,0,0,0,0}, {0,1,3,4,7,0,0,0},
    {2,3,4,7,0,0,0,0}, {0,2,3,4,7,0,0,0}, {1,2,3,4,7,0,0,0}, {0,1,2,3,4,7,0,0},
    {5,7,0,0,0,0,0,0}, {0,5,7,0,0,0,0,0}, {1,5,7,0,0,0,0,0}, {0,1,5,7,0,0,0,0},
    {2,5,7,0,0,0,0,0}, {0,2,5,7,0,0,0,0}, {1,2,5,7,0,0,0,0}, {0,1,2,5,7,0,0,0},
    {3,5,7,0,0,0,0,0}, {0,3,5,7,0,0,0,0}, {1,3,5,7,0,0,0,0}, {0,1,3,5,7,0,0,0},
    {2,3,5,7,0,0,0,0}, {0,2,3,5,7,0,0,0}, {1,2,3,5,7,0,0,0}, {0,1,2,3,5,7,0,0},
    {4,5,7,0,0,0,0,0}, {0,4,5,7,0,0,0,0}, {1,4,5,7,0,0,0,0}, {0,1,4,5,7,0,0,0},
    {2,4,5,7,0,0,0,0}, {0,2,4,5,7,0,0,0}, {1,2,4,5,7,0,0,0}, {0,1,2,4,5,7,0,0},
    {3,4,5,7,0,0,0,0}, {0,3,4,5,7,0,0,0}, {1,3,4,5,7,0,0,0}, {0,1,3,4,5,7,0,0},
    {2,3,4,5,7,0,0,0}, {0,2,3,4,5,7,0,0}, {1,2,3,4,5,7,0,0}, {0,1,2,3,4,5,7,0},
    {6,7,0,0,0,0,0,0}, {0,6,7,0,0,0,0,0}, {1,6,7,0,0,0,0,0}, {0,1,6,7,0,0,0,0},
    {2,6,7,0,0,0,0,0}, {0,2,6,7,0,0,0,0}, {1,2,6,7,0,0,0,0}, {0,1,2,6,7,0,0,0},
    {3,6,7,0,0,0,0,0}, {0,3,6,7,0,0,0,0}, {1,3,6,7,0,0,0,0}, {0,1,3,6,7,0,0,0},
    {2,3,6,7,0,0,0,0}, {0,2,3,6,7,0,0,0}, {1,2,3,6,7,0,0,0}, {0,1,2,3,6,7,0,0},
    {4,6,7,0,0,0,0,0}, {0,4,6,7,0,0,0,0}, {1,4,6,7,0,0,0,0}, {0,1,4,6,7,0,0,0},
    {2,4,6,7,0,0,0,0}, {0,2,4,6,7,0,0,0}, {1,2,4,6,7,0,0,0}, {0,1,2,4,6,7,0,0},
    {3,4,6,7,0,0,0,0}, {0,3,4,6,7,0,0,0}, {1,3,4,6,7,0,0,0}, {0,1,3,4,6,7,0,0},
    {2,3,4,6,7,0,0,0}, {0,2,3,4,6,7,0,0}, {1,2,3,4,6,7,0,0}, {0,1,2,3,4,6,7,0},
    {5,6,7,0,0,0,0,0}, {0,5,6,7,0,0,0,0}, {1,5,6,7,0,0,0,0}, {0,1,5,6,7,0,0,0},
    {2,5,6,7,0,0,0,0}, {0,2,5,6,7,0,0,0}, {1,2,5,6,7,0,0,0}, {0,1,2,5,6,7,0,0},
    {3,5,6,7,0,0,0,0}, {0,3,5,6,7,0,0,0}, {1,3,5,6,7,0,0,0}, {0,1,3,5,6,7,0,0},
    {2,3,5,6,7,0,0,0}, {0,2,3,5,6,7,0,0}, {1,2,3,5,6,7,0,0}, {0,1,2,3,5,6,7,0},
    {4,5,6,7,0,0,0,0}, {0,4,5,6,7,0,0,0}, {1,4,5,6,7,0,0,0}, {0,1,4,5,6,7,0,0},
    {2,4,5,6,7,0,0,0}, {0,2,4,5,6,7,0,0}, {1,2,4,5,6,7,0,0}, {0,1,2,4,5,6,7,0},
    {3,4,5,6,7,0,0,0}, {0,3,4,5,6,7,0,0}, {1,3,4,5,6,7,0,0}, {0,1,3,4,5,6,7,0},
    {2,3,4,5,6,7,0,0}, {0,2,3,4,5,6,7,0}, {1,2,3,4,5,6,7,0}, {0,1,2,3,4,5,6,7},
};
static const uint8_t dt_cnt[256] = {
    0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4,
    1, 2, 2, 3, 2, 3, 3, 4, 2, 3, 3, 4, 3, 4, 4, 5,
    1, 2, 2, 3, 2, 3, 3, 4, 2, 3, 3, 4, 3, 4, 4, 5,
    2, 3, 3, 4, 3, 4, 4, 5, 3, 4, 4, 5, 4, 5, 5, 6,
    1, 2, 2, 3, 2, 3, 3, 4, 2, 3, 3, 4, 3, 4, 4, 5,
    2, 3, 3, 4, 3, 4, 4, 5, 3, 4, 4, 5, 4, 5, 5, 6,
    2, 3, 3, 4, 3, 4, 4, 5, 3, 4, 4, 5, 4, 5, 5, 6,
    3, 4, 4, 5, 4, 5, 5, 6, 4, 5, 5, 6, 5, 6, 6, 7,
    1, 2, 2, 3, 2, 3, 3, 4, 2, 3, 3, 4, 3, 4, 4, 5,
    2, 3, 3, 4, 3, 4, 4, 5, 3, 4, 4, 5, 4, 5, 5, 6,
    2, 3, 3, 4, 3, 4, 4, 5, 3, 4, 4, 5, 4, 5, 5, 6,
    3, 4, 4, 5, 4, 5, 5, 6, 4, 5, 5, 6, 5, 6, 6, 7,
    2, 3, 3, 4, 3, 4, 4, 5, 3, 4, 4, 5, 4, 5, 5, 6,
    3, 4, 4, 5, 4, 5, 5, 6, 4, 5, 5, 6, 5, 6, 6, 7,
    3, 4, 4, 5, 4, 5, 5, 6, 4, 5, 5, 6, 5, 6, 6, 7,
    4, 5, 5, 6, 5, 6, 6, 7, 5, 6, 6, 7, 6, 7, 7, 8,
};

/* The same result as dt_row(), computed differently: first the positions
 * of the row's targets, eight bytes at a time without branches, into pos
 * (w elements of scratch); then every stretch between two targets a < b is
 * filled with min(x - a, b - x, prev[x] + 1) by straight-line code over
 * eight cells, which may run up to seven cells past b: those belong to
 * the stretches on the right, which are filled afterwards. */
DT_HOT static int dt_row_pos(const uint8_t *restrict m, size_t w, dt_par par,
                             const int32_t *restrict prev,
                             int32_t *restrict o, int32_t *restrict pos,
                             int codes)
{
    const int32_t cap = par.cap;
    const int trunc = par.trunc;
    size_t x, n = 0, i, k;
    int32_t a, b;
    int j;

    x = 0;
    while (x + 8 <= w) {
        unsigned mk;
        /* Skip 32 bytes without a target at a time (the common case). */
        if (x + 32 <= w && dt_word_empty(m + x, codes) &&
            dt_word_empty(m + x + 8, codes) &&
            dt_word_empty(m + x + 16, codes) &&
            dt_word_empty(m + x + 24, codes)) {
            x += 32;
            continue;
        }
        mk = dt_mask8(m + x, codes);
        if (mk) {
            const uint8_t *ix = dt_idx[mk];
            for (k = 0; k < 8; k++)
                pos[n + k] = (int32_t)x + ix[k];
            n += dt_cnt[mk];
        }
        x += 8;
    }
    for (; x < w; x++) {
        pos[n] = (int32_t)x;
        n += (size_t)dt_is_target(m[x], codes);
    }
    if (n == 0) {
        dt_row_empty(w, par, prev, o);
        return 0;
    }
    /* No target on the left: a = -cap - 1; none on the right: b = w + cap;
     * both give distances above cap. */
    a = -cap - 1;
    x = 0;
    for (i = 0; i <= n; i++) {
        size_t end;
        b = i < n ? pos[i] : (int32_t)w + cap;
        end = i < n ? (size_t)b : w;
        /* The common case first: a row above, no truncation. */
        if (prev && !trunc) {
            for (; x < end && x + 8 <= w; x += 8) {
                const int32_t l0 = (int32_t)x - a, r0 = b - (int32_t)x;
                for (j = 0; j < 8; j++)
                    o[x + (size_t)j] = dt_min(dt_min(l0 + j, r0 - j),
                                              prev[x + (size_t)j] + 1);
            }
        } else if (prev) {
            for (; x < end && x + 8 <= w; x += 8) {
                const int32_t l0 = (int32_t)x - a, r0 = b - (int32_t)x;
                for (j = 0; j < 8; j++)
                    o[x + (size_t)j] = dt_min(
                        dt_min(dt_min(l0 + j, r0 - j),
                               prev[x + (size_t)j] + 1),
                        cap);
            }
        } else {
            for (; x < end && x + 8 <= w; x += 8) {
                const int32_t l0 = (int32_t)x - a, r0 = b - (int32_t)x;
                for (j = 0; j < 8; j++)
                    o[x + (size_t)j] = dt_min(dt_min(l0 + j, r0 - j), cap);
            }
        }
        for (; x < end; x++) {
            int32_t v = dt_min((int32_t)x - a, b - (int32_t)x);
            if (prev)
                v = dt_min(v, prev[x] + 1);
            o[x] = trunc ? dt_min(v, cap) : v;
        }
        if (i < n) {
            o[b] = 0;
            x = (size_t)b + 1;
        }
        a = b;
    }
    return 1;
}

/* a[x] = min(a[x], b[x] + 1). */
DT_HOT static void dt_up_all(int32_t *restrict a, const int32_t *restrict b,
                              size_t w)
{
    size_t x, j;
    for (x = 0; x + DT_CHUNK <= w; x += DT_CHUNK)
        for (j = 0; j < DT_CHUNK; j++)
            a[x + j] = dt_min(a[x + j], b[x + j] + 1);
    for (; x < w; x++)
        a[x] = dt_min(a[x], b[x] + 1);
}

/* a[x] = min(a[x], b[x] + 1); returns nonzero if some a[x] changed. */
DT_HOT static int32_t dt_up(int32_t *restrict a, const int32_t *restrict b,
                     size_t w)
{
    int32_t acc[DT_CHUNK], changed = 0;
    size_t x, j;
    for (j = 0; j < DT_CHUNK; j++)
        acc[j] = 0;
    for (x = 0; x + DT_CHUNK <= w; x += DT_CHUNK)
        for (j = 0; j < DT_CHUNK; j++) {
            int32_t u = a[x + j], nv = dt_min(u, b[x + j] + 1);
            acc[j] |= nv ^ u;
            a[x + j] = nv;
        }
    for (j = 0; j < DT_CHUNK; j++)
        changed |= acc[j];
    for (; x < w; x++) {
        int32_t u = a[x], nv = dt_min(u, b[x] + 1);
        changed |= nv ^ u;
        a[x] = nv;
    }
    return changed;
}

#define DT_ROW(r) (out + (ptrdiff_t)(r) * pitch)

/* Upward recurrence in columns [c0, c1) from row `from` into rows from-1
 * down to stop, stopping at the first row that does not change: rows above
 * it already satisfy d[y-1] <= d[y] + 1. Returns 1 if it reached row stop
 * and changed it. */
static int dt_propagate(int32_t *out, ptrdiff_t pitch, size_t c0, size_t c1,
                        size_t from, size_t stop)
{
    size_t y;
    for (y = from; y > stop; y--)
        if (!dt_up(DT_ROW(y - 1) + c0, DT_ROW(y) + c0, c1 - c0))
            return 0;
    return 1;
}

/* The transform of the virtual w x h problem into rows out + r * pitch
 * (|pitch| >= w). Returns 1 if some cell was a target.
 *
 * The upward corrections run per vertical strip of columns, which are
 * independent, so that a change in one place does not drag the whole row
 * along. pending[j] bit s means: strip s of band j may be inconsistent
 * with the top row of band j+1, which changed after they were reconciled. */
static int dt_run(const dt_src *src, size_t w, size_t h, dt_par par,
                  int32_t *out, ptrdiff_t pitch, size_t band_rows,
                  size_t strip_cols)
{
    uint64_t pending[DT_MAX_BANDS];
    size_t k, nb, b, y, y0, y1, sw, ns, s;
    int any = 0;

    k = band_rows ? band_rows : DT_BAND_BYTES / (w * sizeof(int32_t));
    if (k < 4 && !band_rows)
        k = 4;
    if (k > 1024 && !band_rows)
        k = 1024;
    if ((h + k - 1) / k > DT_MAX_BANDS)
        k = (h + DT_MAX_BANDS - 1) / DT_MAX_BANDS;
    nb = (h + k - 1) / k;
    sw = strip_cols ? strip_cols : DT_STRIP;
    if ((w + sw - 1) / sw > 64)
        sw = (w + 63) / 64;
    ns = (w + sw - 1) / sw;
    memset(pending, 0, nb * sizeof pending[0]);

    for (b = 0; b < nb; b++) {
        y0 = b * k;
        y1 = y0 + k < h ? y0 + k : h;
        for (y = y0; y < y1; y++) {
            const uint8_t *m = dt_fetch(src, y);
            const int32_t *prev = y ? DT_ROW(y - 1) : NULL;
            /* The next row, not written yet, is the scratch of the
             * position-based pass; the last row has none. */
            if (y + 1 < h) {
                int32_t *scratch = DT_ROW(y + 1);
                if (src->codes)
                    any |= dt_row_pos(m, w, par, prev, DT_ROW(y), scratch,
                                      1);
                else
                    any |= dt_row_pos(m, w, par, prev, DT_ROW(y), scratch,
                                      0);
            } else if (src->codes) {
                any |= dt_row(m, w, par, prev, DT_ROW(y), 1);
            } else {
                any |= dt_row(m, w, par, prev, DT_ROW(y), 0);
            }
        }
        for (y = y1 - 1; y > y0; y--)
            dt_up_all(DT_ROW(y - 1), DT_ROW(y), w);
        if (b == 0)
            continue;
        for (s = 0; s < ns; s++) {
            size_t c0 = s * sw, c1 = c0 + sw < w ? c0 + sw : w;
            if (dt_propagate(out, pitch, c0, c1, y0, y0 - k) && b > 1)
                pending[b - 2] |= (uint64_t)1 << s;
        }
    }
    for (b = nb; b-- > 0;) {
        if (!pending[b])
            continue;
        for (s = 0; s < ns; s++) {
            size_t c0 = s * sw, c1 = c0 + sw < w ? c0 + sw : w;
            if (!(pending[b] >> s & 1))
                continue;
            if (dt_propagate(out, pitch, c0, c1, (b + 1) * k, b * k) &&
                b > 0)
                pending[b - 1] |= (uint64_t)1 << s;
        }
    }
    return any;
}

static void dt_fill(uint32_t *out, ptrdiff_t pitch, size_t w, size_t h,
                    uint32_t value)
{
    size_t x, y;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            DT_ROW(y)[x] = value;
}

static dt_par dt_params(size_t w, size_t h, uint32_t max_dist)
{
    dt_par par;
    size_t e = w + h;
    par.trunc = (size_t)max_dist < e;
    par.cap = (int32_t)(par.trunc ? max_dist : e);
    return par;
}

/* brki_dt_l1 with the band height (rows) and the strip width (columns) of
 * the upward corrections given, 0 = automatic: tests/test_dt_manhattan.c,
 * which includes this file, runs it on small bands and strips. */
static void dt_l1_tuned(const uint8_t *mask, size_t w, size_t h,
                        uint32_t max_dist, uint32_t *out, size_t band_rows,
                        size_t strip_cols)
{
    dt_src src;
    if (!w || !h)
        return;
    src.base = mask;
    src.rs = (ptrdiff_t)w;
    src.codes = 0;
    if (!dt_run(&src, w, h, dt_params(w, h, max_dist), (int32_t *)out,
                (ptrdiff_t)w, band_rows, strip_cols))
        dt_fill(out, (ptrdiff_t)w, w, h, max_dist);
}

void brki_dt_l1(const uint8_t *mask, size_t w, size_t h, uint32_t max_dist,
                uint32_t *out)
{
    dt_l1_tuned(mask, w, h, max_dist, out, 0, 0);
}

/* The strides of out: (0, 0) is row-major, and a stride along a dimension
 * of one cell never matters. Negative strides are not supported. */
static brk_status dt_strides(brk_ctx *ctx, size_t w, size_t h,
                             ptrdiff_t *row_stride, ptrdiff_t *col_stride)
{
    if (*row_stride == 0 && *col_stride == 0) {
        *row_stride = (ptrdiff_t)w;
        *col_stride = 1;
    }
    if (w == 1)
        *col_stride = 1;
    if (h == 1)
        *row_stride = (ptrdiff_t)w * *col_stride;
    if (*row_stride < 0 || *col_stride < 0)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_dt_manhattan: negative strides (%td, %td) "
                          "are not supported",
                          *row_stride, *col_stride);
    return BRK_OK;
}

/* The strides must give every cell its own element - the smaller one must
 * step over the whole of its dimension within the larger - and out of
 * out_count elements must hold them (brki_strided_out). */
static brk_status dt_check_out(brk_ctx *ctx, size_t w, size_t h,
                               size_t out_count, ptrdiff_t *row_stride,
                               ptrdiff_t *col_stride)
{
    size_t inner, outer, n_in, n_out;
    if (*col_stride <= *row_stride) {
        inner = (size_t)*col_stride;
        n_in = w;
        outer = (size_t)*row_stride;
        n_out = h;
    } else {
        inner = (size_t)*row_stride;
        n_in = h;
        outer = (size_t)*col_stride;
        n_out = w;
    }
    if (inner == 0 || (n_out > 1 && (outer / inner < n_in)))
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_dt_manhattan: strides (%td, %td) make cells "
                          "of a %zu x %zu grid share elements",
                          *row_stride, *col_stride, w, h);
    return brki_strided_out(ctx, "brk_dt_manhattan", w, h, out_count,
                            row_stride, col_stride);
}

/* How brk_dt_manhattan lays the problem out: its rows (vw cells, vh of
 * them) contiguous in out when possible - row-major, or transposed for
 * column-major buffers - else following the grid's layout, into a
 * temporary scattered afterwards (direct 0). */
typedef struct dt_plan {
    int transposed, direct;
    size_t vw, vh;
    ptrdiff_t src_rs, src_cs; /* the grid's strides along the problem */
} dt_plan;

static dt_plan dt_layout(const brk_grid *grid, ptrdiff_t row_stride,
                         ptrdiff_t col_stride)
{
    dt_plan p;
    if (col_stride == 1) {
        p.transposed = 0;
        p.direct = 1;
    } else if (row_stride == 1) {
        p.transposed = 1;
        p.direct = 1;
    } else {
        p.transposed = grid->row_stride == 1 && grid->col_stride != 1;
        p.direct = 0;
    }
    p.vw = p.transposed ? grid->height : grid->width;
    p.vh = p.transposed ? grid->width : grid->height;
    p.src_rs = p.transposed ? grid->col_stride : grid->row_stride;
    p.src_cs = p.transposed ? grid->row_stride : grid->col_stride;
    return p;
}

/* The rows of the problem as dt_run reads them: the grid's own, or, when
 * the grid runs across them (a row-major grid into a column-major
 * buffer, or the reverse), a copy made once into *gathered, one byte a
 * cell, rather than striding through the grid row by row. */
static brk_status dt_source(brk_ctx *ctx, const brk_grid *grid,
                            const dt_plan *p, dt_src *src,
                            uint8_t **gathered)
{
    src->base = grid->data;
    src->rs = p->src_rs;
    src->codes = !(grid->flags & BRK_WRAP_NONZERO);
    if (p->src_cs == 1)
        return BRK_OK;
    *gathered = brki_alloc_n(&ctx->alloc, p->vw, p->vh);
    if (!*gathered)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_dt_manhattan: out of memory for a %zu x "
                          "%zu copy of the grid",
                          grid->width, grid->height);
    dt_gather(*gathered, grid->data, p->src_rs, p->src_cs, p->vw, p->vh);
    src->base = *gathered;
    src->rs = (ptrdiff_t)p->vw;
    return BRK_OK;
}

/* The temporary's distances into out, in the temporary's order. */
static void dt_scatter(const dt_plan *p, const uint32_t *tmp, size_t w,
                       size_t h, ptrdiff_t row_stride, ptrdiff_t col_stride,
                       uint32_t *out)
{
    size_t x, y;
    if (p->transposed) {
        for (x = 0; x < w; x++)
            for (y = 0; y < h; y++)
                out[y * (size_t)row_stride + x * (size_t)col_stride] =
                    tmp[x * p->vw + y];
    } else {
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                out[y * (size_t)row_stride + x * (size_t)col_stride] =
                    tmp[y * p->vw + x];
    }
}

brk_status brk_dt_manhattan(brk_ctx *ctx, const brk_grid *grid,
                            uint32_t max_dist, uint32_t *out,
                            size_t out_count, ptrdiff_t row_stride,
                            ptrdiff_t col_stride)
{
    size_t w, h;
    ptrdiff_t pitch;
    uint32_t *tmp = NULL, *dst = out;
    uint8_t *gathered = NULL;
    dt_src src;
    dt_plan p;
    brk_status st;

    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!grid)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_dt_manhattan: grid is NULL");
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_dt_manhattan: out is NULL");
    w = grid->width;
    h = grid->height;
    st = dt_strides(ctx, w, h, &row_stride, &col_stride);
    if (st != BRK_OK)
        return st;
    if (w == 0 || h == 0)
        return BRK_OK;
    if (w + h > DT_MAX_EXTENT)
        return brki_error(ctx, BRK_E_TOO_LARGE,
                          "brk_dt_manhattan: %zu x %zu cells: width + "
                          "height over 2^29",
                          w, h);
    st = dt_check_out(ctx, w, h, out_count, &row_stride, &col_stride);
    if (st != BRK_OK)
        return st;
    p = dt_layout(grid, row_stride, col_stride);
    st = dt_source(ctx, grid, &p, &src, &gathered);
    if (st != BRK_OK)
        return st;
    pitch = p.transposed ? col_stride : row_stride;
    if (!p.direct) {
        tmp = brki_alloc_n(&ctx->alloc, p.vw * p.vh, sizeof *tmp);
        if (!tmp) {
            brki_free(&ctx->alloc, gathered);
            return brki_error(ctx, BRK_E_NO_MEMORY,
                              "brk_dt_manhattan: out of memory for %zu x "
                              "%zu distances",
                              w, h);
        }
        dst = tmp;
        pitch = (ptrdiff_t)p.vw;
    }
    if (!dt_run(&src, p.vw, p.vh, dt_params(w, h, max_dist), (int32_t *)dst,
                pitch, 0, 0))
        dt_fill(dst, pitch, p.vw, p.vh, max_dist);
    if (!p.direct)
        dt_scatter(&p, tmp, w, h, row_stride, col_stride, out);
    brki_free(&ctx->alloc, tmp);
    brki_free(&ctx->alloc, gathered);
    brki_clear_error(ctx);
    return BRK_OK;
}

/* ---- small capped transforms into 8 and 16 bits ------------------------ */

/* The first set bit of row m at x or after it, end when none is. */
static size_t next_bit(const uint64_t *m, size_t x, size_t end)
{
    size_t i = x >> 6;
    uint64_t v;
    if (x >= end)
        return end;
    v = m[i] & (~(uint64_t)0 << (x & 63));
    while (!v) {
        if (++i << 6 >= end)
            return end;
        v = m[i];
    }
#if defined(__GNUC__) || defined(__clang__)
    x = (i << 6) + (size_t)__builtin_ctzll(v);
#else
    for (x = i << 6; !(v & 1u); v >>= 1)
        x++;
#endif
    return x < end ? x : end;
}

/* One transform for each cell type T (suffix N, largest value MAXV):
 *  - dtN_row: min(cap, d) where d is the distance along row `m` (w cells,
 *    a bit each) to its nearest set cell; cap everywhere when none is set.
 *    Each set cell writes the ramp to its right up to the next one, and to
 *    its left as long as that is below what the ramp of the one before
 *    wrote.
 *  - dtN_down: row = min(row, near + 1), element by element; row holds no
 *    more than the cap, so near + 1 need only saturate (at MAXV) to keep
 *    it there.
 *  - brki_dt_l1_uN: rows first, then two passes across them (L1 is
 *    separable). */
#define BRKI_DT_SMALL(T, N, MAXV)                                           \
    BRKI_HOT static void dt##N##_fill(T *restrict out, size_t w, T v)      \
    {                                                                       \
        size_t x;                                                           \
        for (x = 0; x < w; x++)                                             \
            out[x] = v;                                                     \
    }                                                                       \
    static void dt##N##_row(const uint64_t *m, size_t w, T cap, T *out)    \
    {                                                                       \
        size_t x = next_bit(m, 0, w), nx, d;                                \
        dt##N##_fill(out, w, cap);                                          \
        for (; x < w; x = nx) {                                             \
            out[x] = 0;                                                     \
            for (d = 1; d <= x && d < out[x - d]; d++)                      \
                out[x - d] = (T)d;                                          \
            nx = next_bit(m, x + 1, w);                                     \
            for (d = 1; d < cap && x + d < nx; d++)                         \
                out[x + d] = (T)d;                                          \
        }                                                                   \
    }                                                                       \
    BRKI_HOT static void dt##N##_down(T *restrict row,                     \
                                      const T *restrict near, size_t w)    \
    {                                                                       \
        size_t x;                                                           \
        for (x = 0; x < w; x++) {                                           \
            T v = (T)(near[x] + (near[x] != (MAXV)));                       \
            row[x] = row[x] < v ? row[x] : v;                               \
        }                                                                   \
    }                                                                       \
    void brki_dt_l1_u##N(const uint64_t *bits, size_t words, size_t w,      \
                         size_t h, T max_dist, T *out)                      \
    {                                                                       \
        size_t y;                                                           \
        if (!w || !h)                                                       \
            return;                                                         \
        for (y = 0; y < h; y++) {                                           \
            dt##N##_row(bits + y * words, w, max_dist, out + y * w);        \
            if (y > 0) /* while the row is in the cache */                  \
                dt##N##_down(out + y * w, out + (y - 1) * w, w);            \
        }                                                                   \
        for (y = h - 1; y-- > 0;)                                           \
            dt##N##_down(out + y * w, out + (y + 1) * w, w);                \
    }

BRKI_DT_SMALL(uint8_t, 8, 0xffu)
BRKI_DT_SMALL(uint16_t, 16, 0xffffu)

/* ---- seeded transforms by two raster passes ---------------------------- */

void brki_dt_l1_seeded(float *c, size_t w, size_t h, float cap)
{
    size_t x, y;
    for (y = 0; y < h; y++) {
        float *row = c + y * w;
        const float *up = y ? row - w : NULL;
        for (x = 0; x < w; x++) {
            float v = row[x];
            if (x && row[x - 1] + 1.0f < v)
                v = row[x - 1] + 1.0f;
            if (up && up[x] + 1.0f < v)
                v = up[x] + 1.0f;
            row[x] = v;
        }
    }
    for (y = h; y-- > 0;) {
        float *row = c + y * w;
        const float *down = y + 1 < h ? row + w : NULL;
        for (x = w; x-- > 0;) {
            float v = row[x];
            if (x + 1 < w && row[x + 1] + 1.0f < v)
                v = row[x + 1] + 1.0f;
            if (down && down[x] + 1.0f < v)
                v = down[x] + 1.0f;
            row[x] = v < cap ? v : cap;
        }
    }
}

/* One row d (labels r) of a pass of brki_dt_l1_u8_label: each cell takes
 * the distance of the neighbour just passed in the row plus one when that
 * is smaller, then that of the row done before (dn, rn; NULL for none).
 * Left to right, or right to left when `back`. The neighbour just written
 * is carried in a register. */
static void dt8_label_row(uint8_t *d, uint8_t *r, const uint8_t *dn,
                          const uint8_t *rn, size_t w, int back)
{
    unsigned dp = 0xffu; /* no neighbour yet: dp + 1 is never smaller */
    uint8_t rp = 0;
    size_t k;
    for (k = 0; k < w; k++) {
        size_t x = back ? w - 1 - k : k;
        unsigned v = d[x];
        uint8_t rv = r[x];
        if (dp + 1 < v) {
            v = dp + 1;
            rv = rp;
        }
        if (dn && dn[x] + 1u < v) {
            v = dn[x] + 1u;
            rv = rn[x];
        }
        d[x] = (uint8_t)v;
        r[x] = rv;
        dp = v;
        rp = rv;
    }
}

/* Forward, each cell takes the left neighbour's distance plus one when
 * that is smaller, then the upper one's; backward the right and the lower
 * one's. */
void brki_dt_l1_u8_label(uint8_t *d, uint8_t *lab, size_t w, size_t h)
{
    size_t y;
    for (y = 0; y < h; y++)
        dt8_label_row(d + y * w, lab + y * w,
                      y > 0 ? d + (y - 1) * w : NULL,
                      y > 0 ? lab + (y - 1) * w : NULL, w, 0);
    for (y = h; y-- > 0;)
        dt8_label_row(d + y * w, lab + y * w,
                      y + 1 < h ? d + (y + 1) * w : NULL,
                      y + 1 < h ? lab + (y + 1) * w : NULL, w, 1);
}
