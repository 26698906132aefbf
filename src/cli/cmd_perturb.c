/* cmd_perturb.c - brk perturb: a broken map with ground truth.
 *
 * Writes OUTDIR/ref.pgm, ref.yaml, map.pgm, map.yaml, labels.png and
 * truth.json. Everything is written into a fresh temporary directory beside
 * OUTDIR first; only when all files are complete is that directory renamed
 * to OUTDIR (when OUTDIR does not exist) or its files renamed one by one
 * into OUTDIR. On failure the temporary directory is removed: OUTDIR never
 * holds a half-written file. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <getopt.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

static void usage(FILE *f)
{
    fprintf(f,
        "usage: brk perturb [options] ENV OUTDIR\n"
        "       brk perturb [options] --carmen LOG --resolution R OUTDIR\n"
        "\n"
        "Drives a simulated robot with a range sensor through the free space\n"
        "of the map ENV (or replays the scans of a CARMEN log) and writes the\n"
        "reference, a map broken by bump noise and its ground truth:\n"
        "OUTDIR/ref.pgm ref.yaml map.pgm map.yaml labels.png truth.json.\n"
        "\n"
        "options:\n"
        "  --bumps K           exactly K bumps at random poses (when --pb is 0)\n"
        "  --pb P              a bump at each pose with probability P\n"
        "  --theta-max DEG     bump rotations from U[-DEG/2, DEG/2] (360: any)\n"
        "  --shift-max CELLS   bump shifts from U[0, CELLS]\n"
        "  --range CELLS       sensor range\n"
        "  --beams N           beams of each scan over 180 degrees\n"
        "  --step CELLS        path length between poses\n"
        "  --frame-theta DEG   turn the whole broken map\n"
        "  --frame-tx CELLS    shift the whole broken map in x\n"
        "  --frame-ty CELLS    shift the whole broken map in y\n"
        "  --salt FRACTION     share of the map's free cells set occupied\n"
        "  --carmen LOG        take poses and scans from a CARMEN log (plain or\n"
        "                      gzip-compressed; gzip -dc must be installed)\n"
        "  --resolution R      metres per cell of the log's grid; with ENV, of\n"
        "                      the outputs (default: ENV's, else 0.05)\n"
        "  -s, --seed N        seed (default 1)\n"
        "  -P name=value       any parameter (brk params lists them)\n"
        "  -q, --quiet         no summary line on stdout\n"
        "  -h, --help          this help\n");
}

enum {
    O_BUMPS = 256, O_PB, O_THETA_MAX, O_SHIFT_MAX, O_RANGE, O_BEAMS, O_STEP,
    O_FRAME_THETA, O_FRAME_TX, O_FRAME_TY, O_SALT, O_CARMEN, O_RESOLUTION
};

static const struct option longopts[] = {
    {"bumps", required_argument, NULL, O_BUMPS},
    {"pb", required_argument, NULL, O_PB},
    {"theta-max", required_argument, NULL, O_THETA_MAX},
    {"shift-max", required_argument, NULL, O_SHIFT_MAX},
    {"range", required_argument, NULL, O_RANGE},
    {"beams", required_argument, NULL, O_BEAMS},
    {"step", required_argument, NULL, O_STEP},
    {"frame-theta", required_argument, NULL, O_FRAME_THETA},
    {"frame-tx", required_argument, NULL, O_FRAME_TX},
    {"frame-ty", required_argument, NULL, O_FRAME_TY},
    {"salt", required_argument, NULL, O_SALT},
    {"carmen", required_argument, NULL, O_CARMEN},
    {"resolution", required_argument, NULL, O_RESOLUTION},
    {"seed", required_argument, NULL, 's'},
    {"quiet", no_argument, NULL, 'q'},
    {"help", no_argument, NULL, 'h'},
    {NULL, 0, NULL, 0}};

static const struct {
    int opt;
    brk_param param;
    const char *name;
} option_params[] = {
    {O_BUMPS, BRK_PARAM_PERTURB_BUMPS, "--bumps"},
    {O_PB, BRK_PARAM_PERTURB_PB, "--pb"},
    {O_THETA_MAX, BRK_PARAM_PERTURB_THETA_MAX, "--theta-max"},
    {O_SHIFT_MAX, BRK_PARAM_PERTURB_SHIFT_MAX, "--shift-max"},
    {O_RANGE, BRK_PARAM_PERTURB_RANGE, "--range"},
    {O_BEAMS, BRK_PARAM_PERTURB_BEAMS, "--beams"},
    {O_STEP, BRK_PARAM_PERTURB_STEP, "--step"},
    {O_FRAME_THETA, BRK_PARAM_PERTURB_FRAME_THETA, "--frame-theta"},
    {O_FRAME_TX, BRK_PARAM_PERTURB_FRAME_TX, "--frame-tx"},
    {O_FRAME_TY, BRK_PARAM_PERTURB_FRAME_TY, "--frame-ty"},
    {O_SALT, BRK_PARAM_PERTURB_SALT, "--salt"},
};
#define N_OPTION_PARAMS (sizeof option_params / sizeof option_params[0])

/* The files written, in the order written. */
static const char *const outputs[] = {"ref.yaml", "ref.pgm", "map.yaml",
                                      "map.pgm", "labels.png", "labels.pgm",
                                      "truth.json", "log.txt"};
#define N_OUTPUTS (sizeof outputs / sizeof outputs[0])

static char *join(const char *dir, const char *name)
{
    size_t a = strlen(dir), b = strlen(name);
    char *s = malloc(a + b + 2);
    if (!s)
        return NULL;
    memcpy(s, dir, a);
    s[a] = '/';
    memcpy(s + a + 1, name, b + 1);
    return s;
}

static void remove_tmpdir(const char *tmp)
{
    size_t i;
    for (i = 0; i < N_OUTPUTS; i++) {
        char *p = join(tmp, outputs[i]);
        if (p) {
            remove(p);
            free(p);
        }
    }
    rmdir(tmp);
}

static int is_gzip(const char *path)
{
    FILE *f = fopen(path, "rb");
    int a, b;
    if (!f)
        return 0;
    a = getc(f);
    b = getc(f);
    fclose(f);
    return a == 0x1f && b == 0x8b;
}

/* gzip -dc LOG > dst, without a shell. */
static int gunzip_to(const char *log, const char *dst)
{
    pid_t pid;
    int status, fd = open(dst, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd < 0) {
        cli_error(dst, "cannot create: %s", strerror(errno));
        return CLI_FAIL;
    }
    fflush(NULL);
    pid = fork();
    if (pid < 0) {
        close(fd);
        cli_error(log, "cannot run gzip: %s", strerror(errno));
        return CLI_FAIL;
    }
    if (pid == 0) {
        if (dup2(fd, 1) < 0)
            _exit(127);
        close(fd);
        execlp("gzip", "gzip", "-dc", "--", log, (char *)NULL);
        _exit(127);
    }
    close(fd);
    if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) ||
        WEXITSTATUS(status) != 0) {
        cli_error(log, "gzip -dc failed (status %d)",
                  WIFEXITED(status) ? WEXITSTATUS(status) : -1);
        return CLI_FAIL;
    }
    return CLI_OK;
}

static int write_outputs(brk_ctx *ctx, const brk_scenario *sc,
                         const char *tmp, const char **labels_name)
{
    const brk_grid *ref = brk_scenario_reference(sc);
    const brk_grid *map = brk_scenario_map(sc);
    size_t w = brk_grid_width(map), h = brk_grid_height(map), n;
    uint16_t *labels = NULL;
    char *text = NULL, *path = NULL;
    brk_status st;
    int rc = CLI_FAIL;

    path = join(tmp, "ref.yaml");
    if (!path)
        goto oom;
    st = brk_grid_write_yaml(ctx, ref, path, "ref.pgm");
    if (st != BRK_OK) {
        rc = cli_fail(ctx, path, st);
        goto done;
    }
    free(path);
    path = join(tmp, "map.yaml");
    if (!path)
        goto oom;
    st = brk_grid_write_yaml(ctx, map, path, "map.pgm");
    if (st != BRK_OK) {
        rc = cli_fail(ctx, path, st);
        goto done;
    }
    free(path);
    *labels_name =
        brk_has_feature(BRK_FEATURE_PNG) ? "labels.png" : "labels.pgm";
    path = join(tmp, *labels_name);
    labels = malloc(w * h * sizeof *labels + 1);
    if (!path || !labels)
        goto oom;
    st = brk_scenario_labels(sc, labels, w * h, 0, 0);
    if (st == BRK_OK)
        st = brk_image_write(ctx, path, labels, w, h, 1, 16, 0);
    if (st != BRK_OK) {
        rc = cli_fail(ctx, path, st);
        goto done;
    }
    free(path);
    path = join(tmp, "truth.json");
    n = brk_scenario_json(sc, NULL, 0);
    text = malloc(n + 1);
    if (!path || !text)
        goto oom;
    brk_scenario_json(sc, text, n + 1);
    rc = cli_write_text(path, text, n);
    goto done;
oom:
    cli_error(tmp, "out of memory");
    rc = CLI_FAIL;
done:
    free(labels);
    free(text);
    free(path);
    return rc;
}

/* Moves the finished files into OUTDIR. */
static int publish(const char *tmp, const char *outdir, int outdir_exists,
                   const char *labels_name)
{
    const char *names[6];
    size_t i;
    names[0] = "ref.pgm";
    names[1] = "ref.yaml";
    names[2] = "map.pgm";
    names[3] = "map.yaml";
    names[4] = labels_name;
    names[5] = "truth.json";
    if (!outdir_exists) {
        if (rename(tmp, outdir) == 0)
            return CLI_OK;
        if (errno != EEXIST && errno != ENOTEMPTY) {
            cli_error(outdir, "cannot create: %s", strerror(errno));
            return CLI_FAIL;
        }
    }
    for (i = 0; i < 6; i++) {
        char *a = join(tmp, names[i]), *b = join(outdir, names[i]);
        int ok = a && b && rename(a, b) == 0;
        if (!ok)
            cli_error(b ? b : outdir, "cannot move into place: %s",
                      strerror(errno));
        free(a);
        free(b);
        if (!ok)
            return CLI_FAIL;
    }
    rmdir(tmp);
    return CLI_OK;
}

int cmd_perturb(int argc, char **argv)
{
    brk_ctx *ctx = NULL;
    brk_grid *env = NULL;
    brk_scenario *sc = NULL;
    const char *carmen = NULL, *envpath = NULL, *labels_name = "labels.png";
    char *outdir = NULL, *tmp = NULL, *logtxt = NULL;
    double resolution = 0, values[N_OPTION_PARAMS];
    int have[N_OPTION_PARAMS];
    char *assign[64];
    size_t n_assign = 0, i;
    uint64_t seed = 1;
    int c, rc = CLI_FAIL, quiet = 0, outdir_exists = 0;
    struct stat sb;
    brk_status st;

    memset(have, 0, sizeof have);
    while ((c = getopt_long(argc, argv, ":hqs:P:", longopts, NULL)) != -1) {
        switch (c) {
        case 'h':
            usage(stdout);
            return CLI_OK;
        case 'q':
            quiet = 1;
            break;
        case 's':
            if (cli_parse_u64(optarg, &seed) != 0)
                return cli_usage("perturb", "-s wants a seed, not '%s'",
                                 optarg);
            break;
        case 'P':
            if (n_assign == sizeof assign / sizeof assign[0])
                return cli_usage("perturb", "too many -P options");
            assign[n_assign++] = optarg;
            break;
        case O_CARMEN:
            carmen = optarg;
            break;
        case O_RESOLUTION:
            if (cli_parse_double(optarg, &resolution) != 0 ||
                !(resolution > 0))
                return cli_usage("perturb",
                                 "--resolution wants metres per cell > 0, "
                                 "not '%s'",
                                 optarg);
            break;
        case ':':
        case '?':
            return cli_bad_option("perturb", c, argv);
        default:
            for (i = 0; i < N_OPTION_PARAMS; i++)
                if (option_params[i].opt == c)
                    break;
            if (i == N_OPTION_PARAMS)
                return cli_usage("perturb", "unknown option");
            if (cli_parse_double(optarg, &values[i]) != 0)
                return cli_usage("perturb", "%s wants a number, not '%s'",
                                 option_params[i].name, optarg);
            have[i] = 1;
            break;
        }
    }
    if (carmen) {
        if (argc - optind != 1)
            return cli_usage("perturb",
                             "with --carmen give exactly one OUTDIR");
        if (!(resolution > 0))
            return cli_usage("perturb", "--carmen needs --resolution R");
    } else {
        if (argc - optind != 2)
            return cli_usage("perturb", "give ENV and OUTDIR");
        envpath = argv[optind++];
    }

    ctx = cli_context(seed);
    if (!ctx)
        return CLI_FAIL;
    for (i = 0; i < n_assign; i++) {
        rc = cli_param(ctx, "perturb", assign[i]);
        if (rc != CLI_OK)
            goto done;
    }
    for (i = 0; i < N_OPTION_PARAMS; i++)
        if (have[i] && brk_param_set(ctx, option_params[i].param,
                                     values[i]) != BRK_OK) {
            rc = cli_usage("perturb", "%s: %s", option_params[i].name,
                           brk_ctx_last_error(ctx));
            goto done;
        }
    rc = CLI_FAIL;

    /* OUTDIR without trailing slashes; it may exist only as a directory. */
    outdir = strdup(argv[optind]);
    if (!outdir) {
        cli_error(NULL, "out of memory");
        goto done;
    }
    for (i = strlen(outdir); i > 1 && outdir[i - 1] == '/'; i--)
        outdir[i - 1] = '\0';
    if (stat(outdir, &sb) == 0) {
        if (!S_ISDIR(sb.st_mode)) {
            cli_error(outdir, "exists and is not a directory");
            goto done;
        }
        outdir_exists = 1;
    }

    if (!carmen) {
        rc = cli_read_map(ctx, envpath, &env);
        if (rc != CLI_OK)
            goto done;
        rc = CLI_FAIL;
        if (resolution > 0 || !(brk_grid_resolution(env) > 0))
            brk_grid_set_resolution(env, resolution > 0 ? resolution : 0.05);
    }

    tmp = malloc(strlen(outdir) + 16);
    if (!tmp) {
        cli_error(NULL, "out of memory");
        goto done;
    }
    sprintf(tmp, "%s.tmp-XXXXXX", outdir);
    if (!mkdtemp(tmp)) {
        cli_error(outdir, "cannot create a temporary directory beside it: %s",
                  strerror(errno));
        free(tmp);
        tmp = NULL;
        goto done;
    }
    {   /* mkdtemp makes it 0700; OUTDIR gets the usual mode */
        mode_t um = umask(0);
        umask(um);
        chmod(tmp, 0777 & ~um);
    }

    if (carmen) {
        const char *log = carmen;
        if (is_gzip(carmen)) {
            logtxt = join(tmp, "log.txt");
            if (!logtxt) {
                cli_error(NULL, "out of memory");
                goto done;
            }
            if (gunzip_to(carmen, logtxt) != CLI_OK)
                goto done;
            log = logtxt;
        }
        st = brk_perturb_carmen(ctx, log, resolution, &sc);
        if (logtxt)
            remove(logtxt);
        if (st != BRK_OK) {
            const char *msg = brk_ctx_last_error(ctx);
            /* Name the log the user gave, not the temporary copy. */
            if (logtxt && strncmp(msg, logtxt, strlen(logtxt)) == 0 &&
                msg[strlen(logtxt)] == ':')
                fprintf(stderr, "brk: %s%s\n", carmen,
                        msg + strlen(logtxt));
            else
                cli_fail(ctx, carmen, st);
            goto done;
        }
    } else {
        st = brk_perturb(ctx, env, &sc);
        if (st != BRK_OK) {
            cli_fail(ctx, envpath, st);
            goto done;
        }
    }

    if (write_outputs(ctx, sc, tmp, &labels_name) != CLI_OK)
        goto done;
    if (publish(tmp, outdir, outdir_exists, labels_name) != CLI_OK)
        goto done;
    free(tmp);
    tmp = NULL;
    if (!quiet) {
        printf("%s: n_bn %u, %zu partitions", outdir, brk_scenario_n_bn(sc),
               brk_scenario_partition_count(sc));
        for (i = 0; i < brk_scenario_partition_count(sc); i++)
            printf("%s%.1f%%", i ? " " : " (",
                   100.0 * brk_scenario_partition(sc, i, BRK_PART_FRACTION));
        printf("%s\n", brk_scenario_partition_count(sc) ? ")" : "");
    }
    rc = CLI_OK;
done:
    if (tmp) {
        remove_tmpdir(tmp);
        free(tmp);
    }
    free(logtxt);
    free(outdir);
    brk_scenario_free(sc);
    brk_grid_free(env);
    brk_ctx_free(ctx);
    return rc;
}
