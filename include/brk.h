/*
 * brk.h - libbrk, map brokenness of 2D occupancy grid maps.
 *
 * The only public header of libbrk. C99, no dependencies beyond <stddef.h>
 * and <stdint.h>. Everything declared here with BRK_API is part of the
 * stable ABI described in ABI.md and libbrk(3); nothing else is.
 *
 * Conventions (see libbrk(3)):
 *  - Every call that can fail returns brk_status; BRK_OK is 0.
 *  - Objects are returned through an out-parameter and freed with the
 *    matching _free(), which accepts NULL.
 *  - Coordinates: x = column, y = row, cell (0,0) is the top-left cell and its
 *    centre is at (0,0). A transform (theta, tx, ty) maps map cells onto
 *    reference cells: x' = cos(theta) x - sin(theta) y + tx,
 *                     y' = sin(theta) x + cos(theta) y + ty.
 *    Angles are radians and translations cells in the C API.
 *  - Output buffers (brk_grid_export, brk_dt_manhattan, brk_report_labels,
 *    brk_scenario_labels): cell (x, y) of a width x height output goes to
 *    element y * row_stride + x * col_stride of a buffer of `count`
 *    elements (bytes for brk_grid_export); strides 0, 0 mean row-major and
 *    contiguous (width, 1). Every such offset must lie in [0, count) and
 *    be at most PTRDIFF_MAX, so a stride may be negative only along a
 *    dimension of one cell (point the buffer at its lowest element
 *    instead). Strides that break this, or whose offsets overflow, give
 *    BRK_E_SIZE_MISMATCH and nothing is written.
 *  - A brk_ctx and the objects made with it must not be used by two threads
 *    at once; distinct contexts share nothing.
 */
#ifndef BRK_H
#define BRK_H

#include <stddef.h>
#include <stdint.h>

/* ---- version ----------------------------------------------------------- */
/* MAJOR: incremented when the ABI breaks (soname libbrk.so.MAJOR).
 * MINOR: incremented when symbols or parameters are added (new map node).
 * PATCH: incremented for fixes that change neither ABI nor API.           */
#define BRK_VERSION_MAJOR 1
#define BRK_VERSION_MINOR 0
#define BRK_VERSION_PATCH 0
#define BRK_VERSION_NUMBER \
    (BRK_VERSION_MAJOR * 10000 + BRK_VERSION_MINOR * 100 + BRK_VERSION_PATCH)
#define BRK_VERSION_STR_(x) #x
#define BRK_VERSION_STR(x) BRK_VERSION_STR_(x)
#define BRK_VERSION_STRING                                         \
    BRK_VERSION_STR(BRK_VERSION_MAJOR) "." BRK_VERSION_STR(        \
        BRK_VERSION_MINOR) "." BRK_VERSION_STR(BRK_VERSION_PATCH)

/* ---- export macros ----------------------------------------------------- */
#if defined(_WIN32)
#  if defined(BRK_BUILDING_DLL)
#    define BRK_API __declspec(dllexport)
#  elif defined(BRK_USING_DLL)
#    define BRK_API __declspec(dllimport)
#  else
#    define BRK_API
#  endif
#elif defined(__GNUC__) && __GNUC__ >= 4
#  define BRK_API __attribute__((visibility("default")))
#else
#  define BRK_API
#endif

#if defined(__GNUC__) || defined(__clang__)
#  define BRK_DEPRECATED(msg) __attribute__((deprecated(msg)))
#else
#  define BRK_DEPRECATED(msg)
#endif

#ifdef __cplusplus
extern "C" {
#endif

/*! brk_version_number() : BRK_VERSION_NUMBER of the library that runs.
 *  brk_version_string() : "MAJOR.MINOR.PATCH" of the library that runs. */
BRK_API unsigned brk_version_number(void);
BRK_API const char *brk_version_string(void);

/* ---- status ------------------------------------------------------------ */
/* Append-only; values never change. Callers must accept unknown codes. */
typedef enum brk_status {
    BRK_OK = 0,
    BRK_E_INVALID_ARGUMENT = 1, /* NULL where not allowed, bad value      */
    BRK_E_NO_MEMORY = 2,        /* an allocation failed                   */
    BRK_E_IO = 3,               /* a file could not be opened/read/written*/
    BRK_E_FORMAT = 4,           /* a file is malformed, truncated, forged */
    BRK_E_SIZE_MISMATCH = 5,    /* buffer or grid sizes do not fit        */
    BRK_E_NOT_SUPPORTED = 6,    /* feature not built in / not applicable  */
    BRK_E_REJECTED = 7,         /* a registration was judged unreliable   */
    BRK_E_INTERNAL = 8,         /* a bug in libbrk                        */
    BRK_E_TOO_LARGE = 9,        /* over the max_cells limit               */
    BRK_E_UNKNOWN_PARAM = 10,   /* no parameter of that name or value     */
    BRK_E_OUT_OF_RANGE = 11,    /* value outside its bounds, NaN, index   */
    BRK_E_EMPTY = 12,           /* a grid has no occupied cell            */
    BRK_E_RESOLUTION = 13       /* reference and map resolutions differ   */
} brk_status;

/*! brk_strerror() : a static English sentence for a status. Never NULL,
 *  also for unknown codes.
 *  brk_status_name() : a static short identifier ("io", "format", ...),
 *  used for MATLAB error ids "libbrk:<name>"; "unknown" for unknown codes. */
BRK_API const char *brk_strerror(brk_status status);
BRK_API const char *brk_status_name(brk_status status);

/* ---- features ---------------------------------------------------------- */
typedef enum brk_feature {
    BRK_FEATURE_PNG = 1 /* PNG reading and writing (libpng) */
} brk_feature;
/*! brk_has_feature() : 1 if built in, 0 if not or unknown. */
BRK_API int brk_has_feature(brk_feature feature);

/* ---- context ----------------------------------------------------------- */
typedef struct brk_ctx brk_ctx;

/* Frozen: never grows. All three functions must be given. */
typedef struct brk_allocator {
    void *(*malloc_fn)(void *userdata, size_t size);
    void *(*realloc_fn)(void *userdata, void *ptr, size_t size);
    void (*free_fn)(void *userdata, void *ptr);
    void *userdata;
} brk_allocator;

typedef enum brk_log_level {
    BRK_LOG_WARNING = 1, /* suspicious input, e.g. the nav2 205/0.25 trap */
    BRK_LOG_INFO = 2,    /* progress of long runs                          */
    BRK_LOG_DEBUG = 3
} brk_log_level;
typedef void (*brk_log_fn)(void *userdata, brk_log_level level,
                           const char *message);

/*! brk_ctx_new() : a context whose PRNG (PCG32, see libbrk(3)) is seeded
 *  with `seed`. Parameters start at their defaults.
 *  brk_ctx_new_with_allocator() : the same, with every allocation of the
 *  context and of objects made with it routed through `allocator` (copied).
 *  brk_ctx_free() : frees the context; NULL is accepted. Objects made with
 *  the context must be freed before it. */
BRK_API brk_status brk_ctx_new(brk_ctx **out, uint64_t seed);
BRK_API brk_status brk_ctx_new_with_allocator(brk_ctx **out, uint64_t seed,
                                              const brk_allocator *allocator);
BRK_API void brk_ctx_free(brk_ctx *ctx);
/*! brk_ctx_seed() : sets the seed. Every randomized operation
 *  (brk_register_arw, brk_analyze, brk_perturb) starts its own stream from
 *  the seed, so results never depend on earlier calls. */
BRK_API void brk_ctx_seed(brk_ctx *ctx, uint64_t seed);
BRK_API uint64_t brk_ctx_get_seed(const brk_ctx *ctx);
/*! brk_ctx_last_error() : details of the last failure on this context,
 *  "" if none; valid until the next call on the context. Never NULL. */
BRK_API const char *brk_ctx_last_error(const brk_ctx *ctx);
/*! brk_ctx_set_log() : receives warnings and progress; NULL turns it off. */
BRK_API void brk_ctx_set_log(brk_ctx *ctx, brk_log_fn fn, void *userdata);

/* ---- parameters -------------------------------------------------------- */
/* Append-only. Every parameter is a double; integer parameters must hold an
 * integral value. Names are what the CLI (-P name=value), Python (keyword
 * arguments) and MATLAB (name/value pairs) accept. */
typedef enum brk_param {
    /* grids and files */
    BRK_PARAM_MAX_CELLS = 100,       /* "max_cells": refuse larger grids   */
    BRK_PARAM_OCCUPIED_THRESH = 101, /* "occupied_thresh": images w/o YAML */
    BRK_PARAM_FREE_THRESH = 102,     /* "free_thresh": images w/o YAML     */
    BRK_PARAM_WALLS = 103,           /* "walls": 1 = free-space edges too  */
    /* registration (brk_register_arw) */
    BRK_PARAM_C_LOCK = 200,          /* "c_lock"                           */
    BRK_PARAM_DIST_MAX = 201,        /* "dist_max": distance truncation    */
    BRK_PARAM_ARW_ITERATIONS = 202,  /* "arw_iterations"                   */
    BRK_PARAM_ARW_RESTARTS = 203,    /* "arw_restarts"                     */
    BRK_PARAM_ARW_HISTORY = 204,     /* "arw_history"                      */
    BRK_PARAM_ANGLE_STEP = 205,      /* "angle_step" (degrees)             */
    BRK_PARAM_LEVELS = 206,          /* "levels" (0 = automatic)           */
    BRK_PARAM_HYPOTHESES = 207,      /* "hypotheses"                       */
    BRK_PARAM_MIN_CONFIDENCE = 208,  /* "min_confidence"                   */
    BRK_PARAM_MIN_OVERLAP = 209,     /* "min_overlap"                      */
    BRK_PARAM_MAX_EVALUATIONS = 210, /* "max_evaluations"                  */
    BRK_PARAM_ANGLE_RANGE = 211,     /* "angle_range" (degrees, 180 = all) */
    BRK_PARAM_SHIFT_RANGE = 212,     /* "shift_range" (cells, 0 = all)     */
    BRK_PARAM_SCALE_RANGE = 213,     /* "scale_range" (0 = rigid)          */
    /* analysis (brk_analyze) */
    BRK_PARAM_MIN_PARTITION = 300,       /* "min_partition" (fraction)     */
    BRK_PARAM_MIN_PARTITION_CELLS = 301, /* "min_partition_cells"          */
    BRK_PARAM_MAX_PARTITIONS = 302,      /* "max_partitions"               */
    BRK_PARAM_EXPLAINED_WEIGHT = 303,    /* "explained_weight"             */
    BRK_PARAM_MASK_DIST = 304,           /* "mask_dist" (0 = automatic)    */
    BRK_PARAM_DIRECTION_TOL = 305,       /* "direction_tol" (degrees)      */
    BRK_PARAM_MAX_CONFLICT = 306,        /* "max_conflict" (fraction)      */
    BRK_PARAM_MAX_CHANCE = 307,          /* "max_chance" (fraction)        */
    BRK_PARAM_MIN_EXPLAINED = 308,       /* "min_explained" (fraction)     */
    /* generator (brk_perturb) */
    BRK_PARAM_PERTURB_BUMPS = 400,       /* "bumps"                        */
    BRK_PARAM_PERTURB_PB = 401,          /* "pb"                           */
    BRK_PARAM_PERTURB_THETA_MAX = 402,   /* "theta_max" (degrees)          */
    BRK_PARAM_PERTURB_SHIFT_MAX = 403,   /* "shift_max" (cells)            */
    BRK_PARAM_PERTURB_RANGE = 404,       /* "range" (cells)                */
    BRK_PARAM_PERTURB_BEAMS = 405,       /* "beams"                        */
    BRK_PARAM_PERTURB_STEP = 406,        /* "step" (cells)                 */
    BRK_PARAM_PERTURB_FRAME_THETA = 407, /* "frame_theta" (degrees)        */
    BRK_PARAM_PERTURB_FRAME_TX = 408,    /* "frame_tx" (cells)             */
    BRK_PARAM_PERTURB_FRAME_TY = 409,    /* "frame_ty" (cells)             */
    BRK_PARAM_PERTURB_SALT = 410         /* "salt" (fraction of cells)     */
} brk_param;

/* Frozen. */
typedef struct brk_bounds {
    double lower;
    double upper;
} brk_bounds;

/*! brk_param_set() : BRK_E_UNKNOWN_PARAM for an unknown parameter,
 *  BRK_E_OUT_OF_RANGE for NaN, a value outside the bounds, or a fraction
 *  given to an integer parameter; the value is then left unchanged. */
BRK_API brk_status brk_param_set(brk_ctx *ctx, brk_param param, double value);
BRK_API brk_status brk_param_get(const brk_ctx *ctx, brk_param param,
                                 double *value);
BRK_API brk_status brk_param_set_by_name(brk_ctx *ctx, const char *name,
                                         double value);
BRK_API brk_status brk_param_get_by_name(const brk_ctx *ctx, const char *name,
                                         double *value);
/*! brk_param_bounds() : bounds and default of a parameter. */
BRK_API brk_status brk_param_bounds(brk_param param, brk_bounds *bounds,
                                    double *default_value);
/*! brk_param_name() : the parameter's name, NULL if unknown.
 *  brk_param_description() : one line of help, NULL if unknown.
 *  brk_param_is_integer() : 1 for integer parameters, 0 otherwise. */
BRK_API const char *brk_param_name(brk_param param);
BRK_API const char *brk_param_description(brk_param param);
BRK_API int brk_param_is_integer(brk_param param);
BRK_API brk_status brk_param_from_name(const char *name, brk_param *param);
/*! brk_param_at() : the index-th parameter, in enum order, for listing;
 *  BRK_E_OUT_OF_RANGE past the last one. */
BRK_API brk_status brk_param_at(size_t index, brk_param *param);
/*! brk_param_reset() : every parameter back to its default. */
BRK_API void brk_param_reset(brk_ctx *ctx);

/* ---- occupancy grid ---------------------------------------------------- */
typedef struct brk_grid brk_grid;

typedef enum brk_cell {
    BRK_CELL_FREE = 0,
    BRK_CELL_OCCUPIED = 1,
    BRK_CELL_UNKNOWN = 2
} brk_cell;

/* Flags of brk_grid_wrap(). */
#define BRK_WRAP_CODES 0u   /* bytes are brk_cell codes 0, 1, 2          */
#define BRK_WRAP_NONZERO 1u /* any nonzero byte is occupied, 0 is free   */

/*! brk_grid_new() : an owned width x height grid, every cell FREE, no
 *  resolution (0) and origin (0,0,0). BRK_E_TOO_LARGE past max_cells. */
BRK_API brk_status brk_grid_new(brk_ctx *ctx, size_t width, size_t height,
                                brk_grid **out);
/*! brk_grid_wrap() : a read-only grid over caller memory, no copy. Cell
 *  (x, y) is the byte at data + y * row_stride + x * col_stride (strides in
 *  bytes, may be negative). Row-major numpy: (width, 1); column-major
 *  MATLAB H x W: (1, H). The memory must stay alive and unchanged for the
 *  grid's lifetime. With BRK_WRAP_CODES, bytes other than 0, 1, 2 give
 *  BRK_E_INVALID_ARGUMENT. */
BRK_API brk_status brk_grid_wrap(brk_ctx *ctx, const void *data, size_t width,
                                 size_t height, ptrdiff_t row_stride,
                                 ptrdiff_t col_stride, unsigned flags,
                                 brk_grid **out);
/*! brk_grid_copy() : an owned, writable copy (cells and metadata). */
BRK_API brk_status brk_grid_copy(brk_ctx *ctx, const brk_grid *src,
                                 brk_grid **out);
/*! brk_grid_walls() : an owned copy in which every cell that is not free
 *  but has a free 4-neighbour is occupied as well: the walls of maps that
 *  draw them only as the edge between free and unknown space (parameter
 *  walls = 1 of brk_analyze() and brk_register_arw() reads grids so). */
BRK_API brk_status brk_grid_walls(brk_ctx *ctx, const brk_grid *grid,
                                  brk_grid **out);
BRK_API void brk_grid_free(brk_grid *grid);

BRK_API size_t brk_grid_width(const brk_grid *grid);
BRK_API size_t brk_grid_height(const brk_grid *grid);
/*! brk_grid_count() : number of cells in state `cell` (0 for a value that
 *  is no brk_cell, and for a NULL grid). */
BRK_API size_t brk_grid_count(const brk_grid *grid, brk_cell cell);
/*! brk_grid_get() : the brk_cell at (x, y); -1 outside the grid. */
BRK_API int brk_grid_get(const brk_grid *grid, size_t x, size_t y);
/*! brk_grid_set() : BRK_E_NOT_SUPPORTED on wrapped (read-only) grids,
 *  BRK_E_OUT_OF_RANGE outside the grid or for a bad cell value. */
BRK_API brk_status brk_grid_set(brk_grid *grid, size_t x, size_t y,
                                brk_cell cell);
/*! brk_grid_export() : writes the brk_cell code of every cell into dst,
 *  cell (x,y) at dst[y * row_stride + x * col_stride] (strides in bytes;
 *  0, 0 means row-major contiguous). dst_size is the buffer size in bytes;
 *  strides and size follow the rule of output buffers (top of this file). */
BRK_API brk_status brk_grid_export(const brk_grid *grid, uint8_t *dst,
                                   size_t dst_size, ptrdiff_t row_stride,
                                   ptrdiff_t col_stride);

/*! Resolution in metres per cell (0 = unknown) and the ROS origin: the pose
 *  (x, y in metres, yaw in radians) of the bottom-left cell. */
BRK_API double brk_grid_resolution(const brk_grid *grid);
BRK_API void brk_grid_origin(const brk_grid *grid, double *x, double *y,
                             double *yaw);
BRK_API brk_status brk_grid_set_resolution(brk_grid *grid, double resolution);
BRK_API brk_status brk_grid_set_origin(brk_grid *grid, double x, double y,
                                       double yaw);
/*! brk_grid_pair_resolution() : the metres per cell of a reference and a
 *  map taken together, for every output of their registration or analysis
 *  in metres: the reference's resolution when it has one (> 0; the
 *  transforms' tx, ty are reference cells), else the map's, else 0 (also
 *  for NULL grids). brk_analyze and brk_register_arw refuse pairs whose
 *  resolutions are both known and differ (BRK_E_RESOLUTION). */
BRK_API double brk_grid_pair_resolution(const brk_grid *reference,
                                        const brk_grid *map);

/* Frozen: a rigid transform, radians and cells (see the conventions). */
typedef struct brk_pose2 {
    double theta;
    double tx;
    double ty;
} brk_pose2;

/*! brk_grid_transform() : resamples src into a new owned width x height grid
 *  in the target frame: target cell p takes src cell T^-1(p) (nearest
 *  cell); cells that fall outside src are UNKNOWN. Metadata is not copied. */
BRK_API brk_status brk_grid_transform(brk_ctx *ctx, const brk_grid *src,
                                      const brk_pose2 *transform, size_t width,
                                      size_t height, brk_grid **out);

/* ---- map files --------------------------------------------------------- */
/*! brk_grid_read() : reads a map file, chosen by content: a ROS map_server
 *  YAML (the image it names, its thresholds and mode), PNG, or PGM (P2/P5).
 *  Images without YAML use occupied_thresh and free_thresh. Failures name
 *  the file and the problem in brk_ctx_last_error(). */
BRK_API brk_status brk_grid_read(brk_ctx *ctx, const char *path,
                                 brk_grid **out);
BRK_API brk_status brk_grid_read_yaml(brk_ctx *ctx, const char *path,
                                      brk_grid **out);
BRK_API brk_status brk_grid_read_png(brk_ctx *ctx, const char *path,
                                     brk_grid **out);
BRK_API brk_status brk_grid_read_png_mem(brk_ctx *ctx, const void *data,
                                         size_t size, brk_grid **out);
BRK_API brk_status brk_grid_read_pgm(brk_ctx *ctx, const char *path,
                                     brk_grid **out);
BRK_API brk_status brk_grid_read_pgm_mem(brk_ctx *ctx, const void *data,
                                         size_t size, brk_grid **out);
/*! brk_grid_write_png(), brk_grid_write_pgm() : 8-bit grey, occupied 0,
 *  free 254, unknown 205 (map_saver). brk_grid_write_yaml() writes a
 *  map_server YAML at yaml_path naming image_path (relative paths are kept
 *  as given) and the image itself in the format of its extension. All
 *  writers go through a temporary file renamed into place. */
BRK_API brk_status brk_grid_write_png(brk_ctx *ctx, const brk_grid *grid,
                                      const char *path);
BRK_API brk_status brk_grid_write_pgm(brk_ctx *ctx, const brk_grid *grid,
                                      const char *path);
BRK_API brk_status brk_grid_write_yaml(brk_ctx *ctx, const brk_grid *grid,
                                       const char *yaml_path,
                                       const char *image_path);
/*! brk_image_write() : writes raw pixels as PNG (.png) or PGM/PPM
 *  (.pgm/.ppm) by the path's extension. channels 1 (grey) or 3 (RGB),
 *  bit_depth 8 or 16; 16-bit samples are native uint16_t. row_stride in
 *  bytes (0 = packed). Atomic: a temporary file renamed into place. */
BRK_API brk_status brk_image_write(brk_ctx *ctx, const char *path,
                                   const void *pixels, size_t width,
                                   size_t height, int channels, int bit_depth,
                                   size_t row_stride);

/* ---- distance transform ------------------------------------------------ */
#define BRK_DT_INFINITY UINT32_MAX

/*! brk_dt_manhattan() : the exact L1 (taxicab) distance in cells from every
 *  cell to the nearest OCCUPIED cell, min(d, max_dist); BRK_DT_INFINITY
 *  where the grid has no occupied cell and max_dist is BRK_DT_INFINITY.
 *  Cell (x,y) goes to out[y * row_stride + x * col_stride] (strides in
 *  elements; 0, 0 means row-major contiguous); out_count is the buffer's
 *  length in elements (the rule of output buffers, top of this file; here
 *  a negative stride along more than one cell, and strides that make cells
 *  share an element, are BRK_E_INVALID_ARGUMENT). Linear time, integer
 *  arithmetic, bit-identical on every platform. */
BRK_API brk_status brk_dt_manhattan(brk_ctx *ctx, const brk_grid *grid,
                                    uint32_t max_dist, uint32_t *out,
                                    size_t out_count, ptrdiff_t row_stride,
                                    ptrdiff_t col_stride);

/* ---- registration ------------------------------------------------------ */
typedef struct brk_registration brk_registration;

/* Values of a registration result (append-only). */
typedef enum brk_reg_value {
    BRK_REG_SCORE = 0,       /* Psi_1 = -D_psi + c_lock (agr - dis)         */
    BRK_REG_D_PSI = 1,       /* the distance part                           */
    BRK_REG_AGREE = 2,       /* agr                                         */
    BRK_REG_DISAGREE = 3,    /* dis                                         */
    BRK_REG_OVERLAP = 4,     /* share of the map's cells that overlap R     */
    BRK_REG_CONFIDENCE = 5,  /* in [0, 1], see brk_register_arw(3)          */
    BRK_REG_EVALUATIONS = 6, /* objective evaluations spent                 */
    BRK_REG_MAP_CELLS = 7,   /* occupied map cells taken into account       */
    BRK_REG_INLIER_FRACTION = 8, /* share of map cells within 1 cell of R   */
    BRK_REG_SCALE = 9        /* the map's scale s (1 unless scale_range > 0) */
} brk_reg_value;

/*! brk_register_arw() : the rigid transform that best lays `map` onto
 *  `reference` (Birk and Carpin's map merging with an Adaptive Random
 *  Walk). `initial` may be NULL (search the full circle and every shift).
 *  Returns BRK_OK, or BRK_E_REJECTED when the result is judged unreliable:
 *  *out is then still set (with the reason in brk_registration_reason())
 *  and must be freed. Other errors leave *out NULL.
 *  brk_register_arw_masked() : the same with `ref_weight` (NULL, or one byte
 *  per reference cell, row-major: 255 full weight, 0 ignored) and `map_mask`
 *  (NULL, or one byte per map cell, row-major: nonzero takes part). */
BRK_API brk_status brk_register_arw(brk_ctx *ctx, const brk_grid *reference,
                                    const brk_grid *map,
                                    const brk_pose2 *initial,
                                    brk_registration **out);
BRK_API brk_status brk_register_arw_masked(
    brk_ctx *ctx, const brk_grid *reference, const uint8_t *ref_weight,
    const brk_grid *map, const uint8_t *map_mask, const brk_pose2 *initial,
    brk_registration **out);
BRK_API void brk_registration_free(brk_registration *reg);
BRK_API void brk_registration_pose(const brk_registration *reg,
                                   brk_pose2 *pose);
/*! brk_registration_get() : a value of the result; NaN if unknown. */
BRK_API double brk_registration_get(const brk_registration *reg,
                                    brk_reg_value what);
/*! brk_registration_accepted() : 1 if accepted, 0 if rejected.
 *  brk_registration_reason() : why it was rejected, "" if accepted. */
BRK_API int brk_registration_accepted(const brk_registration *reg);
BRK_API const char *brk_registration_reason(const brk_registration *reg);
/*! Ranked distinct hypotheses; index 0 is the result itself. */
BRK_API size_t brk_registration_hypothesis_count(const brk_registration *reg);
BRK_API brk_status brk_registration_hypothesis(const brk_registration *reg,
                                               size_t index, brk_pose2 *pose,
                                               double *score);
/*! brk_registration_json() : the result as JSON (theta_deg, tx, ty, ...:
 *  docs/design.md, decision 2), snprintf-style: writes at most `capacity`
 *  bytes including the NUL and returns the length the full text needs,
 *  excluding the NUL. Metres are added when `resolution` > 0. */
BRK_API size_t brk_registration_json(const brk_registration *reg,
                                     double resolution, char *buffer,
                                     size_t capacity);

/* ---- analysis ---------------------------------------------------------- */
typedef struct brk_report brk_report;

/* Label values of brk_report_labels() and the labels image. */
#define BRK_LABEL_NONE 0u            /* not an occupied cell of the map */
#define BRK_LABEL_UNASSIGNED 65535u  /* occupied, in no partition       */

/* Per-partition values (append-only). Angles in radians. */
typedef enum brk_part_value {
    BRK_PART_CELLS = 0,     /* #L_i                                       */
    BRK_PART_FRACTION = 1,  /* ||L_i|| = #L_i / #L^M                       */
    BRK_PART_THETA = 2,     /* absolute transform onto R                  */
    BRK_PART_TX = 3,
    BRK_PART_TY = 4,
    BRK_PART_REL_THETA = 5, /* transform relative to partition 0          */
    BRK_PART_REL_TX = 6,
    BRK_PART_REL_TY = 7,
    BRK_PART_NORM = 8,      /* ||T_i|| = |wrap(rel_theta)| / pi           */
    BRK_PART_SCORE = 9,     /* Psi of the partition's registration        */
    BRK_PART_CONFIDENCE = 10,
    BRK_PART_CONFLICT = 11, /* its significance test (brk_analyze(3)): the
                               share of the known cells around it that
                               contradict R; at most max_conflict        */
    BRK_PART_CHANCE = 12    /* the mean share of its cells that agree at
                               poses chosen by chance; at most max_chance */
} brk_part_value;

/* What an analysis found (append-only). */
typedef enum brk_verdict {
    BRK_VERDICT_OK = 0,       /* partitions that pass their test explain
                                 at least min_explained of the map        */
    BRK_VERDICT_PARTIAL = 1,  /* partitions pass, but explain less        */
    BRK_VERDICT_NO_MATCH = 2  /* no partition passes: n_BN is undefined   */
} brk_verdict;

/* brk_report_n_bn() of a report whose verdict is BRK_VERDICT_NO_MATCH. */
#define BRK_N_BN_UNDEFINED 0xffffffffu

/* Per-round trace values (append-only). */
typedef enum brk_round_value {
    BRK_ROUND_SCORE = 0,        /* registration score                     */
    BRK_ROUND_REGION_CELLS = 1, /* size of the grown region               */
    BRK_ROUND_TIME = 2,         /* seconds                                */
    BRK_ROUND_CONFIDENCE = 3,
    BRK_ROUND_ACCEPTED = 4      /* 1 if the region became a partition     */
} brk_round_value;

/*! brk_analyze() : the partitions L_0..L_n of `map` against `reference`
 *  (Birk's Algorithm 1: register, mask, count). The report is
 *  deterministic given inputs, parameters and seed (times aside). */
BRK_API brk_status brk_analyze(brk_ctx *ctx, const brk_grid *reference,
                               const brk_grid *map, brk_report **out);
BRK_API void brk_report_free(brk_report *report);
/*! n_BN = partitions - 1; BRK_N_BN_UNDEFINED when no partition passed its
 *  test (verdict BRK_VERDICT_NO_MATCH) or report is NULL. */
BRK_API unsigned brk_report_n_bn(const brk_report *report);
/*! T_G = sum of ||T_i|| for i >= 1, as a fraction; NaN when n_BN is
 *  undefined. */
BRK_API double brk_report_t_global(const brk_report *report);
/*! The map's scale the analysis found (parameter scale_range): the factor
 *  that takes map cells to reference cells, under which every partition's
 *  transform is (x' = scale * R(theta) x + t); 1 when rigid, NaN for
 *  NULL. */
BRK_API double brk_report_scale(const brk_report *report);
/*! The verdict of the analysis; BRK_VERDICT_NO_MATCH for NULL. */
BRK_API brk_verdict brk_report_verdict(const brk_report *report);
/*! "ok", "partial", "no_match"; "unknown" for any other value. Static. */
BRK_API const char *brk_verdict_name(brk_verdict verdict);
BRK_API size_t brk_report_partition_count(const brk_report *report);
BRK_API size_t brk_report_occupied_cells(const brk_report *report);
BRK_API double brk_report_unassigned_fraction(const brk_report *report);
BRK_API double brk_report_time(const brk_report *report);
/*! brk_report_partition() : NaN for a bad index or value. */
BRK_API double brk_report_partition(const brk_report *report, size_t index,
                                    brk_part_value what);
BRK_API size_t brk_report_round_count(const brk_report *report);
BRK_API double brk_report_round(const brk_report *report, size_t index,
                                brk_round_value what);
/*! brk_report_labels() : the label of every map cell (BRK_LABEL_NONE,
 *  k >= 1 for partition k-1, BRK_LABEL_UNASSIGNED) into out, cell (x,y) at
 *  out[y * row_stride + x * col_stride] (elements; 0, 0 = row-major; the
 *  rule of output buffers, top of this file). */
BRK_API brk_status brk_report_labels(const brk_report *report, uint16_t *out,
                                     size_t out_count, ptrdiff_t row_stride,
                                     ptrdiff_t col_stride);
BRK_API size_t brk_report_width(const brk_report *report);
BRK_API size_t brk_report_height(const brk_report *report);
/*! brk_report_json() : the JSON of docs/design.md, Interfaces (n_bn,
 *  t_global, unassigned_fraction, partitions[...]), snprintf-style as
 *  brk_registration_json(). `with_times` adds wall-clock times (which make
 *  the bytes differ between runs). */
BRK_API size_t brk_report_json(const brk_report *report, double resolution,
                               int with_times, char *buffer, size_t capacity);

/* ---- generator: broken maps with ground truth -------------------------- */
typedef struct brk_scenario brk_scenario;

/*! brk_perturb() : drives a simulated robot with a range sensor through the
 *  free space of `environment`, ray-casts its scans, and builds the
 *  reference from the true poses and the map from poses that suffer bump
 *  noise (parameters bumps, pb, theta_max, shift_max, range, beams, step,
 *  frame_*, salt). brk_perturb_carmen() takes the poses and scans of a
 *  CARMEN log (FLASER lines) instead; `resolution` is metres per cell. */
BRK_API brk_status brk_perturb(brk_ctx *ctx, const brk_grid *environment,
                               brk_scenario **out);
BRK_API brk_status brk_perturb_carmen(brk_ctx *ctx, const char *log_path,
                                      double resolution, brk_scenario **out);
BRK_API void brk_scenario_free(brk_scenario *scenario);
/*! Borrowed grids, valid until brk_scenario_free(). */
BRK_API const brk_grid *brk_scenario_reference(const brk_scenario *scenario);
BRK_API const brk_grid *brk_scenario_map(const brk_scenario *scenario);
/*! brk_scenario_labels() : the segment (k >= 1 for partition k-1) that made
 *  each occupied cell of the map, as brk_report_labels(). */
BRK_API brk_status brk_scenario_labels(const brk_scenario *scenario,
                                       uint16_t *out, size_t out_count,
                                       ptrdiff_t row_stride,
                                       ptrdiff_t col_stride);
/*! The true partitions, largest first (brk_report's come in the order
 *  found, which is mostly but not always by size): n_bn,
 *  count, and per partition BRK_PART_CELLS, _FRACTION, _THETA, _TX, _TY
 *  (absolute: map cells onto reference cells), _REL_THETA, _REL_TX,
 *  _REL_TY, _NORM (others NaN). */
BRK_API unsigned brk_scenario_n_bn(const brk_scenario *scenario);
BRK_API size_t brk_scenario_partition_count(const brk_scenario *scenario);
BRK_API double brk_scenario_partition(const brk_scenario *scenario,
                                      size_t index, brk_part_value what);
/*! brk_scenario_json() : truth.json (n_bn, partitions, bumps), snprintf-
 *  style as brk_registration_json(). */
BRK_API size_t brk_scenario_json(const brk_scenario *scenario, char *buffer,
                                 size_t capacity);

#ifdef __cplusplus
}
#endif
#endif /* BRK_H */
