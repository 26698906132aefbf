/* cmd_register.c - brk register: the rigid transform that lays MAP onto
 * REFERENCE (brk_register_arw), as text or JSON, with the aligned map and an
 * overlay image on request. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static void register_usage(FILE *f)
{
    fprintf(f,
            "usage: brk register [-h] [-s N] [-P name=value] [--json FILE]\n"
            "                    [-o ALIGNED.png] [--overlay OUT.png]\n"
            "                    [--initial THETA_DEG,TX,TY] REFERENCE MAP\n"
            "\n"
            "Finds the rotation and shift that lay MAP onto REFERENCE\n"
            "(Adaptive Random Walk on the similarity Psi_1, over the full\n"
            "circle) and prints it: theta in degrees, tx and ty in cells\n"
            "(and metres when the maps have a resolution), the score and the\n"
            "confidence. The transform maps MAP cells onto REFERENCE cells.\n"
            "Exits 1 when the registration is rejected, with the reason.\n"
            "\n"
            "  -s, --seed N          seed of the random walk (default 0)\n"
            "  -P name=value         set a parameter (see brk params)\n"
            "  -j, --json FILE       write the result as JSON ('-' = stdout)\n"
            "  -o, --output FILE     MAP resampled into REFERENCE's frame\n"
            "                        (PNG, or PGM by the extension)\n"
            "      --overlay FILE    RGB image: REFERENCE blue, aligned MAP\n"
            "                        red, both green (PNG or PPM)\n"
            "  -i, --initial T,X,Y   initial guess (degrees, cells); with\n"
            "                        -P angle_range=... -P shift_range=...\n"
            "                        the search stays near it\n"
            "  -h, --help            this help\n");
}

static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && strcmp(s + a - b, suffix) == 0;
}

static int parse_initial(const char *s, brk_pose2 *p)
{
    char buf[256], *a, *b;
    double v[3];
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    a = strchr(buf, ',');
    if (!a)
        return -1;
    *a++ = '\0';
    b = strchr(a, ',');
    if (!b)
        return -1;
    *b++ = '\0';
    if (cli_parse_double(buf, &v[0]) || cli_parse_double(a, &v[1]) ||
        cli_parse_double(b, &v[2]))
        return -1;
    p->theta = brki_radians(v[0]);
    p->tx = v[1];
    p->ty = v[2];
    return 0;
}

static int write_aligned(brk_ctx *ctx, const brk_grid *ref,
                         const brk_grid *map, const brk_pose2 *pose,
                         cli_out *out)
{
    const char *path = out->path;
    brk_grid *al = NULL;
    brk_status st;
    double ox, oy, oyaw;
    st = brk_grid_transform(ctx, map, pose, brk_grid_width(ref),
                            brk_grid_height(ref), &al);
    if (st != BRK_OK)
        return cli_fail(ctx, path, st);
    brk_grid_origin(ref, &ox, &oy, &oyaw);
    brk_grid_set_resolution(al, brk_grid_resolution(ref));
    brk_grid_set_origin(al, ox, oy, oyaw);
    if (cli_out_stage(out) != CLI_OK) {
        brk_grid_free(al);
        return CLI_FAIL;
    }
    if (ends_with(path, ".pgm"))
        st = brk_grid_write_pgm(ctx, al, cli_out_name(out));
    else
        st = brk_grid_write_png(ctx, al, cli_out_name(out));
    brk_grid_free(al);
    return st == BRK_OK ? CLI_OK : cli_out_fail(ctx, out, st);
}

/* REFERENCE occupied blue, aligned MAP occupied red, both green; free in
 * either white, unknown in both grey. */
static int write_overlay(brk_ctx *ctx, const brk_grid *ref,
                         const brk_grid *map, const brk_pose2 *pose,
                         cli_out *out)
{
    const char *path = out->path;
    brk_grid *al = NULL;
    brk_status st;
    size_t w = brk_grid_width(ref), h = brk_grid_height(ref), x, y;
    unsigned char *px;
    st = brk_grid_transform(ctx, map, pose, w, h, &al);
    if (st != BRK_OK)
        return cli_fail(ctx, path, st);
    px = malloc(w * h > 0 ? 3 * w * h : 3);
    if (!px) {
        brk_grid_free(al);
        cli_error(path, "out of memory");
        return CLI_FAIL;
    }
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int r = brk_grid_get(ref, x, y), m = brk_grid_get(al, x, y);
            unsigned char *p = px + 3 * (y * w + x);
            static const unsigned char white[3] = {255, 255, 255},
                                       grey[3] = {205, 205, 205},
                                       blue[3] = {40, 90, 230},
                                       red[3] = {225, 40, 40},
                                       green[3] = {20, 150, 40};
            const unsigned char *c = grey;
            if (r == BRK_CELL_OCCUPIED && m == BRK_CELL_OCCUPIED)
                c = green;
            else if (r == BRK_CELL_OCCUPIED)
                c = blue;
            else if (m == BRK_CELL_OCCUPIED)
                c = red;
            else if (r == BRK_CELL_FREE || m == BRK_CELL_FREE)
                c = white;
            memcpy(p, c, 3);
        }
    brk_grid_free(al);
    if (cli_out_stage(out) != CLI_OK) {
        free(px);
        return CLI_FAIL;
    }
    st = brk_image_write(ctx, cli_out_name(out), px, w, h, 3, 8, 0);
    free(px);
    return st == BRK_OK ? CLI_OK : cli_out_fail(ctx, out, st);
}

/* What brk register was asked to do. */
typedef struct register_args {
    cli_opts o;
    const char *json, *aligned, *overlay;
    const char *refpath, *mappath;
    brk_pose2 initial;
    int have_initial;
} register_args;

/* The options and operands: CLI_MORE when the registration is to run,
 * else the exit status. */
static int parse_args(register_args *a, int argc, char **argv)
{
    enum { OPT_OVERLAY = 256 };
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        {"seed", required_argument, NULL, 's'},
        {"json", required_argument, NULL, 'j'},
        {"output", required_argument, NULL, 'o'},
        {"overlay", required_argument, NULL, OPT_OVERLAY},
        {"initial", required_argument, NULL, 'i'},
        {NULL, 0, NULL, 0},
    };
    const char *images[2];
    int ch, rc;

    memset(a, 0, sizeof *a);
    if (cli_opts_init(&a->o, "register", register_usage, argc) != CLI_OK)
        return CLI_FAIL;
    a->o.seed_wants = "--seed wants a whole number from 0 to 2^64-1";
    while ((ch = getopt_long(argc, argv, ":hs:j:o:i:P:", longopts, NULL)) !=
           -1) {
        switch (ch) {
        case 'j':
            a->json = optarg;
            break;
        case 'o':
            a->aligned = optarg;
            break;
        case OPT_OVERLAY:
            a->overlay = optarg;
            break;
        case 'i':
            if (parse_initial(optarg, &a->initial) != 0)
                return cli_opts_usage(&a->o, "--initial wants THETA_DEG,TX,"
                                             "TY, not '%s'", optarg);
            a->have_initial = 1;
            break;
        default:
            if ((rc = cli_option(&a->o, ch, argv)) != CLI_MORE)
                return rc;
        }
    }
    rc = cli_operands(&a->o, argc, 2, "needs REFERENCE and MAP", NULL);
    if (rc != CLI_OK)
        return rc;
    images[0] = a->aligned;
    images[1] = a->overlay;
    rc = cli_no_stdout(&a->o, images, 2,
                       "images go to files; '-' is only for --json");
    if (rc != CLI_OK)
        return rc;
    a->refpath = argv[optind];
    a->mappath = argv[optind + 1];
    return CLI_MORE;
}

/* brk_register_arw; a failure without a result is named by the file it
 * is about. CLI_OK with *reg set (accepted or not), else CLI_FAIL. */
static int register_maps(brk_ctx *ctx, const register_args *a,
                         const brk_grid *ref, const brk_grid *map,
                         brk_registration **reg)
{
    brk_status st = brk_register_arw(ctx, ref, map,
                                     a->have_initial ? &a->initial : NULL,
                                     reg);
    if (*reg)
        return CLI_OK;
    if (st == BRK_E_RESOLUTION) {
        cli_error(a->mappath, "resolution %g m per cell differs from %g m "
                  "per cell of %s; resample one of them first",
                  brk_grid_resolution(map), brk_grid_resolution(ref),
                  a->refpath);
        return CLI_FAIL;
    }
    if (st == BRK_E_EMPTY) {
        int ref_empty = brk_grid_count(ref, BRK_CELL_OCCUPIED) == 0;
        cli_error(ref_empty ? a->refpath : a->mappath,
                  "no occupied cell to register (the %s is empty)",
                  ref_empty ? "reference" : "map");
        return CLI_FAIL;
    }
    return cli_fail(ctx, a->mappath, st);
}

static int write_json(const brk_registration *reg, double res,
                      const char *path, cli_out *out)
{
    size_t n = brk_registration_json(reg, res, NULL, 0);
    char *text = malloc(n + 1);
    int rc;
    if (!text) {
        cli_error(path, "out of memory");
        return CLI_FAIL;
    }
    brk_registration_json(reg, res, text, n + 1);
    rc = out ? cli_out_write(out, text, n)
             : cli_write_text(path, text, n, NULL, 0);
    free(text);
    return rc;
}

/* The result as text on stdout (theta in (-180, 180] degrees). */
static int print_result(const brk_registration *reg, const brk_pose2 *pose,
                        double res)
{
    double deg = fmod(brki_degrees(pose->theta), 360.0);
    if (deg > 180.0)
        deg -= 360.0;
    if (deg <= -180.0)
        deg += 360.0;
    printf("theta      %.4f deg\n", deg);
    if (res > 0) {
        printf("tx         %.3f cells (%.4f m)\n", pose->tx, pose->tx * res);
        printf("ty         %.3f cells (%.4f m)\n", pose->ty, pose->ty * res);
    } else {
        printf("tx         %.3f cells\n", pose->tx);
        printf("ty         %.3f cells\n", pose->ty);
    }
    printf("score      %.6g\n", brk_registration_get(reg, BRK_REG_SCORE));
    printf("confidence %.3f\n", brk_registration_get(reg, BRK_REG_CONFIDENCE));
    printf("inliers    %.3f of %.0f map cells, overlap %.3f\n",
           brk_registration_get(reg, BRK_REG_INLIER_FRACTION),
           brk_registration_get(reg, BRK_REG_MAP_CELLS),
           brk_registration_get(reg, BRK_REG_OVERLAP));
    printf("accepted   %s\n", brk_registration_accepted(reg) ? "yes" : "no");
    if (fflush(stdout) != 0 || ferror(stdout)) {
        cli_error("stdout", "%s", strerror(errno ? errno : EIO));
        return CLI_FAIL;
    }
    return CLI_OK;
}

/* The outputs asked for, all or none: every target is checked first,
 * then the images and the JSON are staged and renamed into place
 * together, then the text goes out (unless the JSON went to stdout). */
static int write_results(brk_ctx *ctx, const register_args *a,
                         const brk_grid *ref, const brk_grid *map,
                         const brk_registration *reg)
{
    cli_out out[3];
    const char *paths[3], *inputs[2];
    size_t n = 0, i;
    int ial = -1, iov = -1, ijs = -1;
    brk_pose2 pose;
    double res;
    int rc = CLI_OK;

    brk_registration_pose(reg, &pose);
    res = brk_grid_pair_resolution(ref, map);
    if (a->aligned)
        ial = (int)n, paths[n++] = a->aligned;
    if (a->overlay)
        iov = (int)n, paths[n++] = a->overlay;
    if (a->json && strcmp(a->json, "-") != 0)
        ijs = (int)n, paths[n++] = a->json;
    inputs[0] = a->refpath;
    inputs[1] = a->mappath;
    memset(out, 0, sizeof out);
    for (i = 0; i < n && rc == CLI_OK; i++) {
        rc = cli_out_check(&out[i], paths[i]);
        if (rc == CLI_OK)
            rc = cli_not_an_input(&out[i], inputs, 2);
    }
    if (rc == CLI_OK && ial >= 0)
        rc = write_aligned(ctx, ref, map, &pose, &out[ial]);
    if (rc == CLI_OK && iov >= 0)
        rc = write_overlay(ctx, ref, map, &pose, &out[iov]);
    if (rc == CLI_OK && ijs >= 0)
        rc = write_json(reg, res, a->json, &out[ijs]);
    if (rc == CLI_OK)
        rc = cli_outs_commit(out, n);
    if (rc == CLI_OK && a->json && ijs < 0)
        rc = write_json(reg, res, a->json, NULL); /* stdout */
    for (i = 0; i < n; i++)
        cli_out_discard(&out[i]);
    if (rc == CLI_OK && (!a->json || strcmp(a->json, "-") != 0))
        rc = print_result(reg, &pose, res);
    return rc;
}

int cmd_register(int argc, char **argv)
{
    register_args a;
    brk_ctx *ctx = NULL;
    brk_grid *ref = NULL, *map = NULL;
    brk_registration *reg = NULL;
    int rc = parse_args(&a, argc, argv);

    if (rc != CLI_MORE)
        return rc;
    rc = cli_opts_open(&a.o, &ctx);
    if (rc == CLI_OK)
        rc = cli_read_map(ctx, a.refpath, &ref);
    if (rc == CLI_OK)
        rc = cli_read_map(ctx, a.mappath, &map);
    if (rc == CLI_OK)
        rc = register_maps(ctx, &a, ref, map, &reg);
    if (rc == CLI_OK)
        rc = write_results(ctx, &a, ref, map, reg);
    if (rc == CLI_OK && !brk_registration_accepted(reg)) {
        cli_error(a.mappath, "registration rejected: %s",
                  brk_registration_reason(reg));
        rc = CLI_FAIL;
    }
    brk_registration_free(reg);
    brk_grid_free(ref);
    brk_grid_free(map);
    brk_ctx_free(ctx);
    return rc;
}
