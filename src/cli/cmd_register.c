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
                         const char *path)
{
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
    if (ends_with(path, ".pgm"))
        st = brk_grid_write_pgm(ctx, al, path);
    else
        st = brk_grid_write_png(ctx, al, path);
    brk_grid_free(al);
    return st == BRK_OK ? CLI_OK : cli_fail(ctx, path, st);
}

/* REFERENCE occupied blue, aligned MAP occupied red, both green; free in
 * either white, unknown in both grey. */
static int write_overlay(brk_ctx *ctx, const brk_grid *ref,
                         const brk_grid *map, const brk_pose2 *pose,
                         const char *path)
{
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
    st = brk_image_write(ctx, path, px, w, h, 3, 8, 0);
    free(px);
    return st == BRK_OK ? CLI_OK : cli_fail(ctx, path, st);
}

int cmd_register(int argc, char **argv)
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
    const char *json = NULL, *aligned = NULL, *overlay = NULL;
    const char *refpath, *mappath;
    uint64_t seed = 0;
    brk_pose2 initial, pose;
    int have_initial = 0, ch, rc = CLI_OK;
    brk_ctx *ctx = NULL;
    brk_grid *ref = NULL, *map = NULL;
    brk_registration *reg = NULL;
    brk_status st;
    double res;
    size_t np = 0, nwritten = 0;
    const char *written[2];
    char **params = calloc((size_t)argc + 1, sizeof *params);

    if (!params) {
        cli_error(NULL, "out of memory");
        return CLI_FAIL;
    }
    while ((ch = getopt_long(argc, argv, ":hs:j:o:i:P:", longopts, NULL)) !=
           -1) {
        switch (ch) {
        case 'h':
            free(params);
            register_usage(stdout);
            return CLI_OK;
        case 's':
            if (cli_parse_u64(optarg, &seed) != 0) {
                free(params);
                return cli_usage("register", "--seed wants a whole number "
                                             "from 0 to 2^64-1, not '%s'",
                                 optarg);
            }
            break;
        case 'j':
            json = optarg;
            break;
        case 'o':
            aligned = optarg;
            break;
        case OPT_OVERLAY:
            overlay = optarg;
            break;
        case 'i':
            if (parse_initial(optarg, &initial) != 0) {
                free(params);
                return cli_usage("register", "--initial wants THETA_DEG,TX,"
                                             "TY, not '%s'", optarg);
            }
            have_initial = 1;
            break;
        case 'P':
            params[np++] = optarg;
            break;
        case ':':
        default:
            free(params);
            return cli_bad_option("register", ch, argv);
        }
    }
    if (argc - optind != 2) {
        free(params);
        return cli_usage("register", "needs REFERENCE and MAP");
    }
    if ((aligned && strcmp(aligned, "-") == 0) ||
        (overlay && strcmp(overlay, "-") == 0)) {
        free(params);
        return cli_usage("register", "images go to files; '-' is only for "
                                     "--json");
    }
    refpath = argv[optind];
    mappath = argv[optind + 1];
    rc = cli_open("register", seed, params, np, &ctx);
    if (rc == CLI_OK)
        rc = cli_read_map(ctx, refpath, &ref);
    if (rc == CLI_OK)
        rc = cli_read_map(ctx, mappath, &map);
    if (rc != CLI_OK)
        goto done;

    st = brk_register_arw(ctx, ref, map, have_initial ? &initial : NULL,
                          &reg);
    if (!reg) {
        if (st == BRK_E_RESOLUTION) {
            cli_error(mappath, "resolution %g m per cell differs from %g m "
                      "per cell of %s; resample one of them first",
                      brk_grid_resolution(map), brk_grid_resolution(ref),
                      refpath);
            rc = CLI_FAIL;
        } else if (st == BRK_E_EMPTY) {
            int ref_empty = brk_grid_count(ref, BRK_CELL_OCCUPIED) == 0;
            cli_error(ref_empty ? refpath : mappath,
                      "no occupied cell to register (the %s is empty)",
                      ref_empty ? "reference" : "map");
            rc = CLI_FAIL;
        } else {
            rc = cli_fail(ctx, mappath, st);
        }
        goto done;
    }
    brk_registration_pose(reg, &pose);
    res = brk_grid_pair_resolution(ref, map);

    /* Images first, the JSON last: when one output cannot be written the
     * run fails and the outputs written before it are removed. */
    if (aligned && (rc = write_aligned(ctx, ref, map, &pose, aligned)) !=
                       CLI_OK)
        goto done;
    if (aligned)
        written[nwritten++] = aligned;
    if (overlay && (rc = write_overlay(ctx, ref, map, &pose, overlay)) !=
                       CLI_OK)
        goto done;
    if (overlay)
        written[nwritten++] = overlay;
    if (json) {
        size_t n = brk_registration_json(reg, res, NULL, 0);
        char *text = malloc(n + 1);
        if (!text) {
            cli_error(json, "out of memory");
            rc = CLI_FAIL;
            goto done;
        }
        brk_registration_json(reg, res, text, n + 1);
        rc = cli_write_text(json, text, n);
        free(text);
        if (rc != CLI_OK)
            goto done;
    }
    if (!json || strcmp(json, "-") != 0) {
        double deg = fmod(brki_degrees(pose.theta), 360.0);
        if (deg > 180.0)
            deg -= 360.0;
        if (deg <= -180.0)
            deg += 360.0;
        printf("theta      %.4f deg\n", deg);
        if (res > 0) {
            printf("tx         %.3f cells (%.4f m)\n", pose.tx, pose.tx * res);
            printf("ty         %.3f cells (%.4f m)\n", pose.ty, pose.ty * res);
        } else {
            printf("tx         %.3f cells\n", pose.tx);
            printf("ty         %.3f cells\n", pose.ty);
        }
        printf("score      %.6g\n", brk_registration_get(reg, BRK_REG_SCORE));
        printf("confidence %.3f\n",
               brk_registration_get(reg, BRK_REG_CONFIDENCE));
        printf("inliers    %.3f of %.0f map cells, overlap %.3f\n",
               brk_registration_get(reg, BRK_REG_INLIER_FRACTION),
               brk_registration_get(reg, BRK_REG_MAP_CELLS),
               brk_registration_get(reg, BRK_REG_OVERLAP));
        printf("accepted   %s\n", brk_registration_accepted(reg) ? "yes"
                                                                 : "no");
        if (fflush(stdout) != 0 || ferror(stdout)) {
            cli_error("stdout", "%s", strerror(errno ? errno : EIO));
            rc = CLI_FAIL;
            goto done;
        }
    }
    nwritten = 0; /* all written: they stay */
    if (!brk_registration_accepted(reg)) {
        cli_error(mappath, "registration rejected: %s",
                  brk_registration_reason(reg));
        rc = CLI_FAIL;
    }
done:
    while (nwritten > 0)
        remove(written[--nwritten]);
    brk_registration_free(reg);
    brk_grid_free(ref);
    brk_grid_free(map);
    brk_ctx_free(ctx);
    return rc;
}
