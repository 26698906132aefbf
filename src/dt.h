/*
 * dt.h - the library's L1 (Manhattan) distance transforms, dt_manhattan.c:
 * which one serves what is written down at the top of that file. Not
 * installed; brk_dt_manhattan() (brk.h) is built on brki_dt_l1().
 */
#ifndef BRK_DT_H
#define BRK_DT_H

#include <stddef.h>
#include <stdint.h>

/* Exact L1 distance transform on a raw row-major byte mask (nonzero =
 * target) of w x h, min(d, max_dist), into out[w*h]; BRK_DT_INFINITY
 * everywhere when no byte is set and max_dist is BRK_DT_INFINITY. No
 * allocation; w + h <= 2^29. */
void brki_dt_l1(const uint8_t *mask, size_t w, size_t h, uint32_t max_dist,
                uint32_t *out);

/* The same, min(d, max_dist), into 16 bits a cell, for a mask of a bit a
 * cell (bit x & 63 of word x >> 6 of the row; rows of `words` words, bits
 * past w clear): rows first, then columns, which suits sparse masks and
 * small max_dist (the map side of a registration: brki_sim's mdt). */
void brki_dt_l1_u16(const uint64_t *bits, size_t words, size_t w, size_t h,
                    uint16_t max_dist, uint16_t *out);
/* The same into 8 bits a cell, for max_dist <= 255. */
void brki_dt_l1_u8(const uint64_t *bits, size_t words, size_t w, size_t h,
                   uint8_t max_dist, uint8_t *out);

/* Seeded transform of c (w x h, row-major): every c[i] becomes
 * min(cap, min over j of c[j] + |i - j|_1), c as it was on entry: the
 * distance to seeds that start above 0 (the weighted cost image of
 * similarity.c). */
void brki_dt_l1_seeded(float *c, size_t w, size_t h, float cap);

/* Seeded transform of d (w x h, 8 bits a cell) that carries a label:
 * every d[i] becomes min over j of d[j] + |i - j|_1 (0 on the targets and
 * 255 elsewhere give min(255, L1 distance)), and lab[i] the label lab[j]
 * of a cell j where the minimum is reached (of ties, the one the raster
 * passes meet first): in mask.c the wall direction of the nearest
 * occupied reference cell. */
void brki_dt_l1_u8_label(uint8_t *d, uint8_t *lab, size_t w, size_t h);

#endif
