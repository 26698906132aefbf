/* _cdef.h - the declarations of include/brk.h as cffi reads them (cdef
 * only: no macros with bodies, no attributes). Constants and enum values
 * are "..." so the C compiler fills them in from the real header; keep the
 * names in step with brk.h (append-only, like the header). */

#define BRK_VERSION_MAJOR ...
#define BRK_VERSION_MINOR ...
#define BRK_VERSION_PATCH ...
#define BRK_VERSION_NUMBER ...

unsigned brk_version_number(void);
const char *brk_version_string(void);

typedef enum brk_status {
    BRK_OK,
    BRK_E_INVALID_ARGUMENT,
    BRK_E_NO_MEMORY,
    BRK_E_IO,
    BRK_E_FORMAT,
    BRK_E_SIZE_MISMATCH,
    BRK_E_NOT_SUPPORTED,
    BRK_E_REJECTED,
    BRK_E_INTERNAL,
    BRK_E_TOO_LARGE,
    BRK_E_UNKNOWN_PARAM,
    BRK_E_OUT_OF_RANGE,
    BRK_E_EMPTY,
    BRK_E_RESOLUTION,
    ...
} brk_status;

const char *brk_strerror(brk_status status);
const char *brk_status_name(brk_status status);

typedef enum brk_feature {
    BRK_FEATURE_PNG,
    ...
} brk_feature;
int brk_has_feature(brk_feature feature);

typedef struct brk_ctx brk_ctx;

typedef struct brk_allocator {
    void *(*malloc_fn)(void *userdata, size_t size);
    void *(*realloc_fn)(void *userdata, void *ptr, size_t size);
    void (*free_fn)(void *userdata, void *ptr);
    void *userdata;
} brk_allocator;

typedef enum brk_log_level {
    BRK_LOG_WARNING,
    BRK_LOG_INFO,
    BRK_LOG_DEBUG,
    ...
} brk_log_level;
typedef void (*brk_log_fn)(void *userdata, brk_log_level level,
                           const char *message);

brk_status brk_ctx_new(brk_ctx **out, uint64_t seed);
brk_status brk_ctx_new_with_allocator(brk_ctx **out, uint64_t seed,
                                      const brk_allocator *allocator);
void brk_ctx_free(brk_ctx *ctx);
void brk_ctx_seed(brk_ctx *ctx, uint64_t seed);
uint64_t brk_ctx_get_seed(const brk_ctx *ctx);
const char *brk_ctx_last_error(const brk_ctx *ctx);
void brk_ctx_set_log(brk_ctx *ctx, brk_log_fn fn, void *userdata);

typedef enum brk_param {
    BRK_PARAM_MAX_CELLS,
    BRK_PARAM_OCCUPIED_THRESH,
    BRK_PARAM_FREE_THRESH,
    BRK_PARAM_WALLS,
    BRK_PARAM_C_LOCK,
    BRK_PARAM_DIST_MAX,
    BRK_PARAM_ARW_ITERATIONS,
    BRK_PARAM_ARW_RESTARTS,
    BRK_PARAM_ARW_HISTORY,
    BRK_PARAM_ANGLE_STEP,
    BRK_PARAM_LEVELS,
    BRK_PARAM_HYPOTHESES,
    BRK_PARAM_MIN_CONFIDENCE,
    BRK_PARAM_MIN_OVERLAP,
    BRK_PARAM_MAX_EVALUATIONS,
    BRK_PARAM_ANGLE_RANGE,
    BRK_PARAM_SHIFT_RANGE,
    BRK_PARAM_SCALE_RANGE,
    BRK_PARAM_MIN_PARTITION,
    BRK_PARAM_MIN_PARTITION_CELLS,
    BRK_PARAM_MAX_PARTITIONS,
    BRK_PARAM_EXPLAINED_WEIGHT,
    BRK_PARAM_MASK_DIST,
    BRK_PARAM_DIRECTION_TOL,
    BRK_PARAM_MAX_CONFLICT,
    BRK_PARAM_MAX_CHANCE,
    BRK_PARAM_MIN_EXPLAINED,
    BRK_PARAM_PERTURB_BUMPS,
    BRK_PARAM_PERTURB_PB,
    BRK_PARAM_PERTURB_THETA_MAX,
    BRK_PARAM_PERTURB_SHIFT_MAX,
    BRK_PARAM_PERTURB_RANGE,
    BRK_PARAM_PERTURB_BEAMS,
    BRK_PARAM_PERTURB_STEP,
    BRK_PARAM_PERTURB_FRAME_THETA,
    BRK_PARAM_PERTURB_FRAME_TX,
    BRK_PARAM_PERTURB_FRAME_TY,
    BRK_PARAM_PERTURB_SALT,
    ...
} brk_param;

typedef struct brk_bounds {
    double lower;
    double upper;
} brk_bounds;

brk_status brk_param_set(brk_ctx *ctx, brk_param param, double value);
brk_status brk_param_get(const brk_ctx *ctx, brk_param param, double *value);
brk_status brk_param_set_by_name(brk_ctx *ctx, const char *name,
                                 double value);
brk_status brk_param_get_by_name(const brk_ctx *ctx, const char *name,
                                 double *value);
brk_status brk_param_bounds(brk_param param, brk_bounds *bounds,
                            double *default_value);
const char *brk_param_name(brk_param param);
const char *brk_param_description(brk_param param);
int brk_param_is_integer(brk_param param);
brk_status brk_param_from_name(const char *name, brk_param *param);
brk_status brk_param_at(size_t index, brk_param *param);
void brk_param_reset(brk_ctx *ctx);

typedef struct brk_grid brk_grid;

typedef enum brk_cell {
    BRK_CELL_FREE,
    BRK_CELL_OCCUPIED,
    BRK_CELL_UNKNOWN,
    ...
} brk_cell;

#define BRK_WRAP_CODES ...
#define BRK_WRAP_NONZERO ...

brk_status brk_grid_new(brk_ctx *ctx, size_t width, size_t height,
                        brk_grid **out);
brk_status brk_grid_wrap(brk_ctx *ctx, const void *data, size_t width,
                         size_t height, ptrdiff_t row_stride,
                         ptrdiff_t col_stride, unsigned flags,
                         brk_grid **out);
brk_status brk_grid_copy(brk_ctx *ctx, const brk_grid *src, brk_grid **out);
brk_status brk_grid_walls(brk_ctx *ctx, const brk_grid *grid,
                          brk_grid **out);
void brk_grid_free(brk_grid *grid);
size_t brk_grid_width(const brk_grid *grid);
size_t brk_grid_height(const brk_grid *grid);
size_t brk_grid_count(const brk_grid *grid, brk_cell cell);
int brk_grid_get(const brk_grid *grid, size_t x, size_t y);
brk_status brk_grid_set(brk_grid *grid, size_t x, size_t y, brk_cell cell);
brk_status brk_grid_export(const brk_grid *grid, uint8_t *dst,
                           size_t dst_size, ptrdiff_t row_stride,
                           ptrdiff_t col_stride);
double brk_grid_resolution(const brk_grid *grid);
void brk_grid_origin(const brk_grid *grid, double *x, double *y,
                     double *yaw);
brk_status brk_grid_set_resolution(brk_grid *grid, double resolution);
brk_status brk_grid_set_origin(brk_grid *grid, double x, double y,
                               double yaw);
double brk_grid_pair_resolution(const brk_grid *reference,
                                const brk_grid *map);

typedef struct brk_pose2 {
    double theta;
    double tx;
    double ty;
} brk_pose2;

brk_status brk_grid_transform(brk_ctx *ctx, const brk_grid *src,
                              const brk_pose2 *transform, size_t width,
                              size_t height, brk_grid **out);

brk_status brk_grid_read(brk_ctx *ctx, const char *path, brk_grid **out);
brk_status brk_grid_read_yaml(brk_ctx *ctx, const char *path,
                              brk_grid **out);
brk_status brk_grid_read_png(brk_ctx *ctx, const char *path,
                             brk_grid **out);
brk_status brk_grid_read_png_mem(brk_ctx *ctx, const void *data, size_t size,
                                 brk_grid **out);
brk_status brk_grid_read_pgm(brk_ctx *ctx, const char *path,
                             brk_grid **out);
brk_status brk_grid_read_pgm_mem(brk_ctx *ctx, const void *data, size_t size,
                                 brk_grid **out);
brk_status brk_grid_write_png(brk_ctx *ctx, const brk_grid *grid,
                              const char *path);
brk_status brk_grid_write_pgm(brk_ctx *ctx, const brk_grid *grid,
                              const char *path);
brk_status brk_grid_write_yaml(brk_ctx *ctx, const brk_grid *grid,
                               const char *yaml_path,
                               const char *image_path);
brk_status brk_image_write(brk_ctx *ctx, const char *path,
                           const void *pixels, size_t width, size_t height,
                           int channels, int bit_depth, size_t row_stride);

#define BRK_DT_INFINITY ...

brk_status brk_dt_manhattan(brk_ctx *ctx, const brk_grid *grid,
                            uint32_t max_dist, uint32_t *out,
                            size_t out_count, ptrdiff_t row_stride,
                            ptrdiff_t col_stride);

typedef struct brk_registration brk_registration;

typedef enum brk_reg_value {
    BRK_REG_SCORE,
    BRK_REG_D_PSI,
    BRK_REG_AGREE,
    BRK_REG_DISAGREE,
    BRK_REG_OVERLAP,
    BRK_REG_CONFIDENCE,
    BRK_REG_EVALUATIONS,
    BRK_REG_MAP_CELLS,
    BRK_REG_INLIER_FRACTION,
    BRK_REG_SCALE,
    ...
} brk_reg_value;

brk_status brk_register_arw(brk_ctx *ctx, const brk_grid *reference,
                            const brk_grid *map, const brk_pose2 *initial,
                            brk_registration **out);
brk_status brk_register_arw_masked(brk_ctx *ctx, const brk_grid *reference,
                                   const uint8_t *ref_weight,
                                   const brk_grid *map,
                                   const uint8_t *map_mask,
                                   const brk_pose2 *initial,
                                   brk_registration **out);
void brk_registration_free(brk_registration *reg);
void brk_registration_pose(const brk_registration *reg, brk_pose2 *pose);
double brk_registration_get(const brk_registration *reg, brk_reg_value what);
int brk_registration_accepted(const brk_registration *reg);
const char *brk_registration_reason(const brk_registration *reg);
size_t brk_registration_hypothesis_count(const brk_registration *reg);
brk_status brk_registration_hypothesis(const brk_registration *reg,
                                       size_t index, brk_pose2 *pose,
                                       double *score);
size_t brk_registration_json(const brk_registration *reg, double resolution,
                             char *buffer, size_t capacity);

typedef struct brk_report brk_report;

#define BRK_LABEL_NONE ...
#define BRK_LABEL_UNASSIGNED ...

typedef enum brk_part_value {
    BRK_PART_CELLS,
    BRK_PART_FRACTION,
    BRK_PART_THETA,
    BRK_PART_TX,
    BRK_PART_TY,
    BRK_PART_REL_THETA,
    BRK_PART_REL_TX,
    BRK_PART_REL_TY,
    BRK_PART_NORM,
    BRK_PART_SCORE,
    BRK_PART_CONFIDENCE,
    BRK_PART_CONFLICT,
    BRK_PART_CHANCE,
    ...
} brk_part_value;

typedef enum brk_verdict {
    BRK_VERDICT_OK,
    BRK_VERDICT_PARTIAL,
    BRK_VERDICT_NO_MATCH,
    ...
} brk_verdict;

#define BRK_N_BN_UNDEFINED ...

typedef enum brk_round_value {
    BRK_ROUND_SCORE,
    BRK_ROUND_REGION_CELLS,
    BRK_ROUND_TIME,
    BRK_ROUND_CONFIDENCE,
    BRK_ROUND_ACCEPTED,
    ...
} brk_round_value;

brk_status brk_analyze(brk_ctx *ctx, const brk_grid *reference,
                       const brk_grid *map, brk_report **out);
void brk_report_free(brk_report *report);
unsigned brk_report_n_bn(const brk_report *report);
double brk_report_t_global(const brk_report *report);
double brk_report_scale(const brk_report *report);
brk_verdict brk_report_verdict(const brk_report *report);
const char *brk_verdict_name(brk_verdict verdict);
size_t brk_report_partition_count(const brk_report *report);
size_t brk_report_occupied_cells(const brk_report *report);
double brk_report_unassigned_fraction(const brk_report *report);
double brk_report_time(const brk_report *report);
double brk_report_partition(const brk_report *report, size_t index,
                            brk_part_value what);
size_t brk_report_round_count(const brk_report *report);
double brk_report_round(const brk_report *report, size_t index,
                        brk_round_value what);
brk_status brk_report_labels(const brk_report *report, uint16_t *out,
                             size_t out_count, ptrdiff_t row_stride,
                             ptrdiff_t col_stride);
size_t brk_report_width(const brk_report *report);
size_t brk_report_height(const brk_report *report);
size_t brk_report_json(const brk_report *report, double resolution,
                       int with_times, char *buffer, size_t capacity);

typedef struct brk_scenario brk_scenario;

brk_status brk_perturb(brk_ctx *ctx, const brk_grid *environment,
                       brk_scenario **out);
brk_status brk_perturb_carmen(brk_ctx *ctx, const char *log_path,
                              double resolution, brk_scenario **out);
void brk_scenario_free(brk_scenario *scenario);
const brk_grid *brk_scenario_reference(const brk_scenario *scenario);
const brk_grid *brk_scenario_map(const brk_scenario *scenario);
brk_status brk_scenario_labels(const brk_scenario *scenario, uint16_t *out,
                               size_t out_count, ptrdiff_t row_stride,
                               ptrdiff_t col_stride);
unsigned brk_scenario_n_bn(const brk_scenario *scenario);
size_t brk_scenario_partition_count(const brk_scenario *scenario);
double brk_scenario_partition(const brk_scenario *scenario, size_t index,
                              brk_part_value what);
size_t brk_scenario_json(const brk_scenario *scenario, char *buffer,
                         size_t capacity);

/* ---- binding-only (defined in the preamble of _build.py) ------------- */
/* How this extension was built: "system" (pkg-config libbrk) or
 * "vendored" (the C sources compiled in). */
const char *libbrk_py_build_mode(void);
/* The log callback: libbrk's warnings reach Python's warnings module. */
extern "Python" void libbrk_py_log(void *userdata, brk_log_level level,
                                   const char *message);
