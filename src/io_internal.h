/*
 * io_internal.h - what the map-file sources share. Not installed;
 * included only by the io_*.c files (and the fuzz harness of the YAML
 * reader), so that <png.h> stays confined to io_png.c.
 *
 * The files call one another in one direction only, each only files above
 * it in this list; the sections below follow the same order:
 *
 *   io_util.c   number text, whole-file reading, atomic output, the grid
 *               a decoder fills, classification of pixels into cells, the
 *               decoder front ends; calls no other io file
 *   io_png.c    PNG decoder and encoder (libpng), brk_grid_read_png*
 *   io_pgm.c    PGM decoder, brk_grid_read_pgm*
 *   io_write.c  brk_image_write (PNG through io_png.c, PGM, PPM) and the
 *               grid images, brk_grid_write_pgm / brk_grid_write_png
 *   io_yaml.c   map_server YAML: brk_grid_read_yaml, brk_grid_write_yaml
 *               (the image through io_png.c / io_pgm.c / io_write.c)
 *   io_read.c   brk_grid_read: the format by content
 */
#ifndef BRK_IO_INTERNAL_H
#define BRK_IO_INTERNAL_H

#include "brk_internal.h"

/* ---- io_util.c -------------------------------------------------------- */

/* Locale-independent number formatting and parsing for text formats:
 * shortest "%g"-like text that reads back to v, always with '.'; and a
 * parser of decimal numbers (sign, digits, '.', exponent) that needs the
 * whole string s[0..len) to be the number. 0 on success. */
void brki_format_double(char *buf, size_t cap, double v);
int brki_parse_double(const char *s, size_t len, double *out);

/* Reads a whole file into memory from the context allocator, refusing
 * (BRK_E_TOO_LARGE) a file of more than max bytes without reading past
 * max + 1 (a device such as /dev/zero, or a forged size).
 * brki_image_file_max() is the bound for images of max_cells cells,
 * BRKI_YAML_MAX the one for map_server YAML text. */
brk_status brki_read_file_max(brk_ctx *ctx, const char *path, size_t max,
                              uint8_t **data, size_t *size);
size_t brki_image_file_max(const brk_ctx *ctx);
/* brki_read_file_max() of a PNG or PGM image, within
 * brki_image_file_max(); a file that is no regular file (a device, a pipe:
 * its size is not known before the read) is refused (BRK_E_FORMAT) after
 * its first block unless that starts with a PNG or PGM magic. */
brk_status brki_read_image_file(brk_ctx *ctx, const char *path,
                                uint8_t **data, size_t *size);
#define BRKI_YAML_MAX ((size_t)16 << 20)

/* Atomic output: brki_out_open() creates a temporary file exclusively
 * beside `path` (never through a link planted there; a device or FIFO is
 * written in place, a directory refused); brki_out_commit() closes it and
 * renames it into place with the old file's mode, brki_out_abort() closes
 * and removes it. brki_out_commit_all() commits several together: when
 * one rename fails, the files the earlier ones replaced are put back.
 * Errors name `path`. */
typedef struct brki_out {
    void *file; /* FILE* */
    char *tmp_path; /* NULL: written in place */
    const char *path;
    char *target; /* malloc(): the file a symbolic link `path` names */
    const brk_allocator *alloc;
} brki_out;
brk_status brki_out_open(brk_ctx *ctx, brki_out *o, const char *path);
brk_status brki_out_commit(brk_ctx *ctx, brki_out *o);
brk_status brki_out_commit_all(brk_ctx *ctx, brki_out *const *outs,
                               size_t n);
void brki_out_abort(brki_out *o);

/* A new owned grid for a decoder, after brki_check_size(); names `name`
 * in errors. */
brk_status brki_grid_for_image(brk_ctx *ctx, size_t width, size_t height,
                               const char *name, brk_grid **out);
/* The owned cells of a grid made by brki_grid_for_image / brk_grid_new. */
uint8_t *brki_grid_cells(brk_grid *grid);

/* map_server "mode". */
enum { BRKI_MODE_TRINARY = 0, BRKI_MODE_SCALE = 1, BRKI_MODE_RAW = 2 };

/* How image values become cells (docs/design.md, decision 1). */
typedef struct brki_classify {
    double occupied_thresh;
    double free_thresh;
    int negate;
    int mode;         /* BRKI_MODE_* */
    const char *name; /* file name for messages */
} brki_classify;

/* Pixel counts gathered while classifying, for the nav2 205 warning. */
typedef struct brki_classify_stats {
    size_t grey205; /* cells whose colour average is exactly 205 (8-bit) */
    int eight_bit;  /* 1 when maxval was 255 */
    int lut_ready;  /* lut holds the cells of the 256 8-bit grey values */
    uint8_t lut[256];
    /* lut as runs, when it has at most three: values up to run_end[0] are
     * run_code[0], up to run_end[1] run_code[1], the rest run_code[2] (a
     * comparison a cell, which vectorizes where a table lookup does not) */
    int runs_ok;
    uint8_t run_end[2], run_code[3];
} brki_classify_stats;

/* Resets the counts (and the table) before a decoder's first row. */
void brki_classify_begin(brki_classify_stats *stats);

/* Classifies one row of `width` pixels of `channels` samples (1 grey,
 * 2 grey+alpha, 3 RGB, 4 RGBA), each `bytes` (1, or 2 big-endian) wide,
 * with maximum sample value `maxval`, into cell codes out[0..width). */
void brki_classify_row(const brki_classify *c, const uint8_t *row,
                       size_t width, int channels, int bytes, unsigned maxval,
                       uint8_t *out, brki_classify_stats *stats);

/* Warns (brki_log) about the nav2 signature when it applies. */
void brki_classify_warn(brk_ctx *ctx, const brki_classify *c,
                        const brki_classify_stats *stats);

/* An image decoder: memory in, classified grid out. `c->name` names the
 * data in messages. Sizes are checked before any pixel memory is taken. */
typedef brk_status (*brki_decode_fn)(brk_ctx *ctx, const void *data,
                                     size_t size, const brki_classify *c,
                                     brk_grid **out,
                                     brki_classify_stats *stats);

/* The front ends of brk_grid_read_{png,pgm}{,_mem}: argument checks
 * (messages name `api`), the file read within brki_image_file_max(), the
 * default classification (ctx's occupied_thresh / free_thresh, negate 0,
 * trinary: what images without a YAML use), the decoder, and the warnings
 * of a good read. */
brk_status brki_decode_mem(brk_ctx *ctx, const char *api,
                           brki_decode_fn decode, const void *data,
                           size_t size, brk_grid **out);
brk_status brki_decode_file(brk_ctx *ctx, const char *api,
                            brki_decode_fn decode, const char *path,
                            brk_grid **out);

/* ---- io_png.c, io_pgm.c ----------------------------------------------- */

/* Whether data starts with the PNG signature / "P2" or "P5". */
int brki_is_png(const void *data, size_t size);
int brki_is_pgm(const void *data, size_t size);

/* The decoders (brki_decode_fn). */
brk_status brki_png_decode(brk_ctx *ctx, const void *data, size_t size,
                           const brki_classify *c, brk_grid **out,
                           brki_classify_stats *stats);
brk_status brki_pgm_decode(brk_ctx *ctx, const void *data, size_t size,
                           const brki_classify *c, brk_grid **out,
                           brki_classify_stats *stats);

/* The PNG encoder into an open atomic output. Pixels as in
 * brk_image_write(); row_stride already resolved. `flat`: the image is a
 * few grey values in long runs (a grid's map_saver image), written
 * without PNG's row filters, which there make the file larger and its
 * decoding up to twice as slow; else libpng chooses them row by row. */
brk_status brki_png_encode(brk_ctx *ctx, brki_out *o, const void *pixels,
                           size_t width, size_t height, int channels,
                           int bit_depth, size_t row_stride, int flat);

#if !defined(BRK_HAVE_PNG)
/* BRK_E_NOT_SUPPORTED, "<name>: PNG support is not built in ...". */
brk_status brki_png_unsupported(brk_ctx *ctx, const char *name);
#endif

/* ---- io_write.c ------------------------------------------------------- */

/* Image formats for brki_grid_write_grey() (brk_image_write() picks one
 * by the file name: BRKI_IMG_AUTO); BRKI_IMG_FLAT may be or-ed in
 * (brki_png_encode's flat). */
enum { BRKI_IMG_AUTO = 0, BRKI_IMG_PNG = 1, BRKI_IMG_PNM = 2,
       BRKI_IMG_FLAT = 16 };

/* The map_saver image of a grid (occupied 0, free 254, unknown 205, 8-bit
 * grey) written to `path` in `format`, as brk_image_write() would; with
 * `staged` not NULL it is left there uncommitted (brki_out_commit_all). */
brk_status brki_grid_write_grey(brk_ctx *ctx, const brk_grid *grid,
                                const char *path, int format,
                                brki_out *staged);

/* ---- io_yaml.c -------------------------------------------------------- */

/* The map_server YAML reader on text in memory (brk_grid_read_yaml reads
 * the file and calls it; the fuzz harness tests/fuzz/fuzz_yaml.c calls it
 * directly, which is why it is declared here). `name` names the YAML in
 * messages; a relative image path is looked up in `dir` (NULL or "": as
 * given, i.e. from the current directory). */
brk_status brki_grid_read_yaml_text(brk_ctx *ctx, const char *name,
                                    const char *text, size_t len,
                                    const char *dir, brk_grid **out);

#endif /* BRK_IO_INTERNAL_H */
