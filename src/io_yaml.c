/* io_yaml.c - ROS map_server YAML maps: reader and writer.
 *
 * The reader understands the subset of YAML that map files use: top-level
 * "key: value" lines, plain, 'single' or "double" quoted scalars, flow
 * ([x, y, yaw]) or block ("- x" lines) sequences for origin, comments,
 * blank lines, "---", and CRLF line ends. Unknown keys are ignored; a
 * flow-style mapping ({key: value, ...}) is refused with a message. */
#include "io_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* ---- reader ------------------------------------------------------------ */

typedef struct yaml_map {
    char *image;
    double resolution;
    double origin[3];
    int have_image, have_resolution, have_origin;
    int negate;
    double occupied_thresh, free_thresh;
    int mode;
    int seen[8];
} yaml_map;

enum { K_IMAGE, K_RES, K_ORIGIN, K_NEGATE, K_OCC, K_FREE, K_MODE };

static int is_blank(char c) { return c == ' ' || c == '\t'; }

static void trim(const char **b, const char **e)
{
    while (*b < *e && is_blank(**b))
        (*b)++;
    while (*e > *b && (is_blank((*e)[-1]) || (*e)[-1] == '\r'))
        (*e)--;
}

/* Where a comment starts on [b, e): '#' at the start or after a blank,
 * outside quotes. */
static const char *comment_start(const char *b, const char *e)
{
    const char *p;
    char q = 0;
    for (p = b; p < e; p++) {
        if (q) {
            if (*p == q)
                q = 0;
        } else if (*p == '\'' || *p == '"') {
            q = *p;
        } else if (*p == '#' && (p == b || is_blank(p[-1]))) {
            return p;
        }
    }
    return e;
}

/* Unquotes [b, e) into a new string from the context allocator. */
static brk_status scalar(brk_ctx *ctx, const char *name, const char *b,
                         const char *e, char **out)
{
    size_t n = (size_t)(e - b), i, k = 0;
    char *s = brki_malloc(&ctx->alloc, n + 1);
    *out = NULL;
    if (!s)
        return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory", name);
    if (n >= 2 && (*b == '"' || *b == '\'') && e[-1] == *b) {
        char q = *b;
        for (i = 1; i + 1 < n; i++) {
            char c = b[i];
            if (q == '\'' && c == '\'' && i + 2 < n && b[i + 1] == '\'')
                i++;
            else if (q == '"' && c == '\\' && i + 2 < n) {
                c = b[++i];
                if (c == 'n')
                    c = '\n';
                else if (c == 't')
                    c = '\t';
            }
            s[k++] = c;
        }
    } else if (n >= 1 && (*b == '"' || *b == '\'')) {
        brki_free(&ctx->alloc, s);
        return brki_error(ctx, BRK_E_FORMAT, "%s: unterminated quote", name);
    } else {
        memcpy(s, b, n);
        k = n;
    }
    s[k] = '\0';
    *out = s;
    return BRK_OK;
}

static brk_status number(brk_ctx *ctx, const char *name, const char *key,
                         const char *b, const char *e, double *out)
{
    char *s;
    brk_status st = scalar(ctx, name, b, e, &s);
    if (st != BRK_OK)
        return st;
    if (brki_parse_double(s, strlen(s), out) != 0) {
        st = brki_error(ctx, BRK_E_FORMAT, "%s: %s: '%s' is not a number",
                        name, key, s);
    } else if (!isfinite(*out)) {
        st = brki_error(ctx, BRK_E_FORMAT, "%s: %s: '%s' is not finite",
                        name, key, s);
    }
    brki_free(&ctx->alloc, s);
    return st;
}

static int ieq(const char *a, const char *b)
{
    for (; *a && *b; a++, b++) {
        char x = *a, y = *b;
        if (x >= 'A' && x <= 'Z')
            x = (char)(x - 'A' + 'a');
        if (y >= 'A' && y <= 'Z')
            y = (char)(y - 'A' + 'a');
        if (x != y)
            return 0;
    }
    return *a == *b;
}

/* Parses "[a, b, c]" into origin. */
static brk_status flow_origin(brk_ctx *ctx, const char *name, const char *b,
                              const char *e, yaml_map *m)
{
    int n = 0;
    const char *p;
    if (e - b < 2 || *b != '[' || e[-1] != ']')
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: origin must be a list [x, y, yaw]", name);
    b++;
    e--;
    while (b <= e) {
        const char *ib, *ie;
        brk_status st;
        p = b;
        while (p < e && *p != ',')
            p++;
        ib = b;
        ie = p;
        trim(&ib, &ie);
        if (ib == ie)
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s: origin must be a list [x, y, yaw]", name);
        if (n == 3)
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s: origin has more than 3 values", name);
        st = number(ctx, name, "origin", ib, ie, &m->origin[n++]);
        if (st != BRK_OK)
            return st;
        if (p == e)
            break;
        b = p + 1;
    }
    if (n != 3)
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: origin has %d values, not 3 [x, y, yaw]", name,
                          n);
    return BRK_OK;
}

static brk_status key_value(brk_ctx *ctx, const char *name, const char *key,
                            const char *vb, const char *ve, yaml_map *m,
                            int *want_block)
{
    static const char *const keys[] = {"image", "resolution", "origin",
                                       "negate", "occupied_thresh",
                                       "free_thresh", "mode"};
    int k;
    brk_status st;
    char *s;
    for (k = 0; k < 7; k++)
        if (strcmp(key, keys[k]) == 0)
            break;
    if (k == 7)
        return BRK_OK; /* not ours */
    if (m->seen[k]++)
        return brki_error(ctx, BRK_E_FORMAT, "%s: '%s' is given twice", name,
                          key);
    if (vb == ve) {
        if (k == K_ORIGIN) {
            *want_block = 1;
            return BRK_OK;
        }
        return brki_error(ctx, BRK_E_FORMAT, "%s: '%s' has no value", name,
                          key);
    }
    switch (k) {
    case K_IMAGE:
        st = scalar(ctx, name, vb, ve, &m->image);
        if (st == BRK_OK && !m->image[0])
            st = brki_error(ctx, BRK_E_FORMAT, "%s: image is empty", name);
        m->have_image = st == BRK_OK;
        return st;
    case K_RES:
        st = number(ctx, name, "resolution", vb, ve, &m->resolution);
        m->have_resolution = st == BRK_OK;
        return st;
    case K_ORIGIN:
        st = flow_origin(ctx, name, vb, ve, m);
        m->have_origin = st == BRK_OK;
        return st;
    case K_OCC:
        return number(ctx, name, "occupied_thresh", vb, ve,
                      &m->occupied_thresh);
    case K_FREE:
        return number(ctx, name, "free_thresh", vb, ve, &m->free_thresh);
    case K_NEGATE:
    case K_MODE:
        st = scalar(ctx, name, vb, ve, &s);
        if (st != BRK_OK)
            return st;
        if (k == K_NEGATE) {
            if (ieq(s, "0") || ieq(s, "false") || ieq(s, "no"))
                m->negate = 0;
            else if (ieq(s, "1") || ieq(s, "true") || ieq(s, "yes"))
                m->negate = 1;
            else
                st = brki_error(ctx, BRK_E_FORMAT,
                                "%s: negate must be 0 or 1, not '%s'", name,
                                s);
        } else {
            if (ieq(s, "trinary"))
                m->mode = BRKI_MODE_TRINARY;
            else if (ieq(s, "scale"))
                m->mode = BRKI_MODE_SCALE;
            else if (ieq(s, "raw"))
                m->mode = BRKI_MODE_RAW;
            else
                st = brki_error(ctx, BRK_E_FORMAT,
                                "%s: unknown mode '%s' (trinary, scale or "
                                "raw)",
                                name, s);
        }
        brki_free(&ctx->alloc, s);
        return st;
    default:
        return BRK_OK;
    }
}

static brk_status parse_yaml(brk_ctx *ctx, const char *name,
                             const char *text, size_t size, yaml_map *m)
{
    const char *p = text, *end = text + size;
    int block = 0, nblock = 0;
    size_t i;
    for (i = 0; i < size; i++)
        if (text[i] == '\0')
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s: not a map file (PNG, PGM or map_server "
                              "YAML)",
                              name);
    /* A UTF-8 byte order mark. */
    if (size >= 3 && (uint8_t)p[0] == 0xef && (uint8_t)p[1] == 0xbb &&
        (uint8_t)p[2] == 0xbf)
        p += 3;
    while (p < end) {
        const char *lb = p, *le, *colon, *kb, *ke, *vb, *ve;
        char key[64];
        brk_status st;
        int indented;
        while (p < end && *p != '\n' && *p != '\r')
            p++;
        le = p;
        if (p < end && *p == '\r')
            p++;
        if (p < end && *p == '\n')
            p++;
        le = comment_start(lb, le);
        indented = lb < le && is_blank(*lb);
        trim(&lb, &le);
        if (lb == le || (le - lb == 3 && (memcmp(lb, "---", 3) == 0 ||
                                          memcmp(lb, "...", 3) == 0)))
            continue;
        if (*lb == '-' && (le - lb == 1 || is_blank(lb[1]))) {
            /* A block sequence item: only after "origin:". */
            const char *ib = lb + 1, *ie = le;
            if (!block)
                continue; /* belongs to a key we ignore */
            trim(&ib, &ie);
            if (nblock == 3)
                return brki_error(ctx, BRK_E_FORMAT,
                                  "%s: origin has more than 3 values", name);
            st = number(ctx, name, "origin", ib, ie, &m->origin[nblock++]);
            if (st != BRK_OK)
                return st;
            continue;
        }
        if (block) {
            if (nblock != 3)
                return brki_error(ctx, BRK_E_FORMAT,
                                  "%s: origin has %d values, not 3 [x, y, "
                                  "yaw]",
                                  name, nblock);
            m->have_origin = 1;
            block = 0;
        }
        if (indented)
            continue; /* nested under a key we ignore */
        if (*lb == '{')
            /* {image: m.pgm, resolution: 0.05, ...}: its keys would go
             * unseen, and "missing 'image'" mislead */
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s: flow style ({key: value, ...}) is not "
                              "supported: write one 'key: value' a line",
                              name);
        /* key: value, the key possibly quoted */
        kb = lb;
        if (*kb == '"' || *kb == '\'') {
            const char *q = kb + 1;
            while (q < le && *q != *kb)
                q++;
            if (q == le)
                return brki_error(ctx, BRK_E_FORMAT,
                                  "%s: unterminated quote", name);
            kb++;
            ke = q;
            colon = q + 1;
            while (colon < le && is_blank(*colon))
                colon++;
            if (colon == le || *colon != ':')
                return brki_error(ctx, BRK_E_FORMAT,
                                  "%s: expected 'key: value', got '%.*s'",
                                  name, (int)(le - lb), lb);
        } else {
            colon = kb;
            while (colon < le &&
                   !(*colon == ':' && (colon + 1 == le || is_blank(colon[1]))))
                colon++;
            if (colon == le)
                return brki_error(ctx, BRK_E_FORMAT,
                                  "%s: expected 'key: value', got '%.*s'",
                                  name, (int)(le - lb) > 60 ? 60 : (int)(le - lb),
                                  lb);
            ke = colon;
            trim(&kb, &ke);
        }
        if ((size_t)(ke - kb) >= sizeof key)
            continue;
        memcpy(key, kb, (size_t)(ke - kb));
        key[ke - kb] = '\0';
        vb = colon + 1;
        ve = le;
        trim(&vb, &ve);
        st = key_value(ctx, name, key, vb, ve, m, &block);
        if (st != BRK_OK)
            return st;
        nblock = 0;
    }
    if (block) {
        if (nblock != 3)
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s: origin has %d values, not 3 [x, y, yaw]",
                              name, nblock);
        m->have_origin = 1;
    }
    return BRK_OK;
}

static brk_status check_map(brk_ctx *ctx, const char *name, yaml_map *m)
{
    char a[64], b[64];
    if (!m->have_image)
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: missing 'image' (not a map_server YAML?)",
                          name);
    if (!m->have_resolution)
        return brki_error(ctx, BRK_E_FORMAT, "%s: missing 'resolution'",
                          name);
    if (!(m->resolution > 0.0)) {
        brki_format_double(a, sizeof a, m->resolution);
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: resolution %s is not a positive number of "
                          "metres per cell",
                          name, a);
    }
    if (!(m->occupied_thresh >= 0.0 && m->occupied_thresh <= 1.0)) {
        brki_format_double(a, sizeof a, m->occupied_thresh);
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: occupied_thresh %s is outside [0, 1]", name, a);
    }
    if (!(m->free_thresh >= 0.0 && m->free_thresh <= 1.0)) {
        brki_format_double(a, sizeof a, m->free_thresh);
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: free_thresh %s is outside [0, 1]", name, a);
    }
    if (m->free_thresh > m->occupied_thresh) {
        brki_format_double(a, sizeof a, m->free_thresh);
        brki_format_double(b, sizeof b, m->occupied_thresh);
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: free_thresh %s is above occupied_thresh %s",
                          name, a, b);
    }
    return BRK_OK;
}

/* The image path: `dir` (NULL or "" for none) joined with `image` unless
 * that is absolute. */
static char *join_dir(brk_ctx *ctx, const char *dir, const char *image)
{
    size_t dl = dir ? strlen(dir) : 0, il = strlen(image);
    int sep = dl > 0 && dir[dl - 1] != '/';
    char *p;
    if (image[0] == '/')
        dl = 0, sep = 0;
    p = brki_malloc(&ctx->alloc, dl + (size_t)sep + il + 1);
    if (!p)
        return NULL;
    memcpy(p, dir, dl);
    if (sep)
        p[dl] = '/';
    memcpy(p + dl + (size_t)sep, image, il + 1);
    return p;
}

/* The image path, relative to the YAML's directory unless absolute. */
static char *image_path(brk_ctx *ctx, const char *yaml, const char *image)
{
    const char *slash = strrchr(yaml, '/');
    size_t dl = slash ? (size_t)(slash - yaml) + 1 : 0;
    char *dir, *p;
    dir = brki_malloc(&ctx->alloc, dl + 1);
    if (!dir)
        return NULL;
    memcpy(dir, yaml, dl);
    dir[dl] = '\0';
    p = join_dir(ctx, dir, image);
    brki_free(&ctx->alloc, dir);
    return p;
}

brk_status brki_grid_read_yaml_text(brk_ctx *ctx, const char *name,
                                    const char *text, size_t len,
                                    const char *dir, brk_grid **out)
{
    uint8_t *img = NULL;
    size_t isize = 0;
    yaml_map m;
    brk_status st;
    char *ipath = NULL;
    brki_classify c;
    brki_classify_stats stats;
    *out = NULL;
    memset(&m, 0, sizeof m);
    memset(&stats, 0, sizeof stats);
    m.occupied_thresh = 0.65;
    m.free_thresh = 0.196;
    m.mode = BRKI_MODE_TRINARY;
    if (len == 0)
        st = brki_error(ctx, BRK_E_FORMAT, "%s: empty file", name);
    else
        st = parse_yaml(ctx, name, text, len, &m);
    if (st == BRK_OK)
        st = check_map(ctx, name, &m);
    if (st != BRK_OK)
        goto done;
    ipath = join_dir(ctx, dir, m.image);
    if (!ipath) {
        st = brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory", name);
        goto done;
    }
    st = brki_read_image_file(ctx, ipath, &img, &isize);
    if (st != BRK_OK) {
        char why[BRKI_ERR_LEN];
        snprintf(why, sizeof why, "%s", brk_ctx_last_error(ctx));
        st = brki_error(ctx, st, "%s: its image: %s", name, why);
        goto done;
    }
    c.occupied_thresh = m.occupied_thresh;
    c.free_thresh = m.free_thresh;
    c.negate = m.negate;
    c.mode = m.mode;
    c.name = ipath;
    if (isize == 0)
        st = brki_error(ctx, BRK_E_FORMAT, "%s: its image %s is empty", name,
                        ipath);
    else if (brki_is_png(img, isize))
        st = brki_png_decode(ctx, img, isize, &c, out, &stats);
    else if (brki_is_pgm(img, isize))
        st = brki_pgm_decode(ctx, img, isize, &c, out, &stats);
    else
        st = brki_error(ctx, BRK_E_FORMAT,
                        "%s: its image %s is neither PNG nor PGM", name,
                        ipath);
    if (st == BRK_OK) {
        c.name = name;
        brki_classify_warn(ctx, &c, &stats);
        (*out)->resolution = m.resolution;
        if (m.have_origin) {
            (*out)->origin_x = m.origin[0];
            (*out)->origin_y = m.origin[1];
            (*out)->origin_yaw = m.origin[2];
        }
    }
done:
    brki_free(&ctx->alloc, img);
    brki_free(&ctx->alloc, ipath);
    brki_free(&ctx->alloc, m.image);
    return st;
}

brk_status brk_grid_read_yaml(brk_ctx *ctx, const char *path, brk_grid **out)
{
    uint8_t *text = NULL;
    size_t size = 0;
    brk_status st;
    char *dir;
    const char *slash;
    size_t dl;
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_read_yaml: out is NULL");
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!path)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_read_yaml: path is NULL");
    /* The image is looked up beside the YAML. */
    slash = strrchr(path, '/');
    dl = slash ? (size_t)(slash - path) + 1 : 0;
    dir = brki_malloc(&ctx->alloc, dl + 1);
    if (!dir)
        return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory", path);
    memcpy(dir, path, dl);
    dir[dl] = '\0';
    st = brki_read_file_max(ctx, path, BRKI_YAML_MAX, &text, &size);
    if (st == BRK_OK)
        st = brki_grid_read_yaml_text(ctx, path, (const char *)text, size,
                                      dir, out);
    brki_free(&ctx->alloc, text);
    brki_free(&ctx->alloc, dir);
    return st;
}

/* ---- writer ------------------------------------------------------------ */

/* Whether an image path must be quoted in YAML. */
static int needs_quotes(const char *s)
{
    const char *p;
    if (!*s || is_blank(*s) || is_blank(s[strlen(s) - 1]))
        return 1;
    if (strchr("-?:,[]{}#&*!|>'\"%@`", *s))
        return 1;
    for (p = s; *p; p++)
        if ((*p == ':' || *p == '#') || (unsigned char)*p < 0x20)
            return 1;
    return 0;
}

brk_status brk_grid_write_yaml(brk_ctx *ctx, const brk_grid *grid,
                               const char *yaml_path, const char *image_path_)
{
    brki_out o, img;
    brki_out *both[2];
    brk_status st;
    char *ipath = NULL, *derived = NULL, *px_path = NULL;
    char res[64], ox[64], oy[64], oyaw[64];
    FILE *f;
    const char *p;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!grid || !yaml_path || !*yaml_path)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_write_yaml: %s is NULL",
                          grid ? "yaml_path" : "grid");
    if (!(grid->resolution > 0.0))
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "%s: the grid has no resolution (map_server needs "
                          "one; see brk_grid_set_resolution)",
                          yaml_path);
    if (!image_path_) {
        /* "<dir>/name.yaml" -> "name.png" (or .pgm without libpng). */
        const char *base = strrchr(yaml_path, '/');
        const char *dot;
        size_t n;
        base = base ? base + 1 : yaml_path;
        dot = strrchr(base, '.');
        n = dot && dot != base ? (size_t)(dot - base) : strlen(base);
        derived = brki_malloc(&ctx->alloc, n + 5);
        if (!derived)
            return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory",
                              yaml_path);
        memcpy(derived, base, n);
        memcpy(derived + n,
               brk_has_feature(BRK_FEATURE_PNG) ? ".png" : ".pgm", 5);
        image_path_ = derived;
    }
    for (p = image_path_; *p; p++)
        if (*p == '\n' || *p == '\r') {
            brki_free(&ctx->alloc, derived);
            return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                              "%s: image path contains a line break",
                              yaml_path);
        }
    /* The image goes where a reader of the YAML will look for it. */
    px_path = image_path(ctx, yaml_path, image_path_);
    ipath = px_path;
    if (!px_path) {
        brki_free(&ctx->alloc, derived);
        return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory",
                          yaml_path);
    }
    st = brki_out_open(ctx, &o, yaml_path);
    if (st != BRK_OK)
        goto done;
    st = brki_grid_write_grey(ctx, grid, ipath,
                              BRKI_IMG_AUTO | BRKI_IMG_FLAT, &img);
    if (st != BRK_OK) {
        brki_out_abort(&o);
        goto done;
    }
    brki_format_double(res, sizeof res, grid->resolution);
    brki_format_double(ox, sizeof ox, grid->origin_x);
    brki_format_double(oy, sizeof oy, grid->origin_y);
    brki_format_double(oyaw, sizeof oyaw, grid->origin_yaw);
    f = (FILE *)o.file;
    if (needs_quotes(image_path_)) {
        fputs("image: \"", f);
        for (p = image_path_; *p; p++) {
            if (*p == '"' || *p == '\\')
                fputc('\\', f);
            fputc(*p, f);
        }
        fputs("\"\n", f);
    } else {
        fprintf(f, "image: %s\n", image_path_);
    }
    fprintf(f,
            "mode: trinary\nresolution: %s\norigin: [%s, %s, %s]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
            res, ox, oy, oyaw);
    /* both or neither: a failed rename puts the old image back */
    both[0] = &img;
    both[1] = &o;
    st = brki_out_commit_all(ctx, both, 2);
done:
    brki_free(&ctx->alloc, px_path);
    brki_free(&ctx->alloc, derived);
    return st;
}
