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

/* The options that set a parameter: code, long name, parameter. Their
 * codes run from 256 in this order. */
#define PARAM_OPTIONS(X)                                                    \
    X(O_BUMPS, "bumps", BRK_PARAM_PERTURB_BUMPS)                            \
    X(O_PB, "pb", BRK_PARAM_PERTURB_PB)                                     \
    X(O_THETA_MAX, "theta-max", BRK_PARAM_PERTURB_THETA_MAX)                \
    X(O_SHIFT_MAX, "shift-max", BRK_PARAM_PERTURB_SHIFT_MAX)                \
    X(O_RANGE, "range", BRK_PARAM_PERTURB_RANGE)                            \
    X(O_BEAMS, "beams", BRK_PARAM_PERTURB_BEAMS)                            \
    X(O_STEP, "step", BRK_PARAM_PERTURB_STEP)                               \
    X(O_FRAME_THETA, "frame-theta", BRK_PARAM_PERTURB_FRAME_THETA)          \
    X(O_FRAME_TX, "frame-tx", BRK_PARAM_PERTURB_FRAME_TX)                   \
    X(O_FRAME_TY, "frame-ty", BRK_PARAM_PERTURB_FRAME_TY)                   \
    X(O_SALT, "salt", BRK_PARAM_PERTURB_SALT)

enum {
    O_BEFORE = 255,
#define OPTION_CODE(code, name, param) code,
    PARAM_OPTIONS(OPTION_CODE)
#undef OPTION_CODE
    O_CARMEN,
    O_RESOLUTION
};

static const struct option longopts[] = {
#define LONG_OPTION(code, name, param) {name, required_argument, NULL, code},
    PARAM_OPTIONS(LONG_OPTION)
#undef LONG_OPTION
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
#define OPTION_PARAM(code, name, param) {code, param, "--" name},
    PARAM_OPTIONS(OPTION_PARAM)
#undef OPTION_PARAM
};
#define N_OPTION_PARAMS (sizeof option_params / sizeof option_params[0])

/* The files written, in the order written. */
static const char *const outputs[] = {"ref.yaml", "ref.pgm", "map.yaml",
                                      "map.pgm", "labels.png", "labels.pgm",
                                      "truth.json", "log.txt"};
#define N_OUTPUTS (sizeof outputs / sizeof outputs[0])

/* OUTDIR, for messages about the files of the temporary directory. */
static const char *tmp_outdir = "";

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

static int out_of_memory(const char *tmp)
{
    (void)tmp;
    cli_error(NULL, "out of memory");
    return CLI_FAIL;
}

/* TMP/NAME: the YAML of g, and its image IMAGE beside it. */
static int write_yaml(brk_ctx *ctx, const char *tmp, const char *name,
                      const brk_grid *g, const char *image)
{
    char *path = join(tmp, name);
    brk_status st;
    int rc = CLI_OK;
    if (!path)
        return out_of_memory(tmp);
    st = brk_grid_write_yaml(ctx, g, path, image);
    if (st != BRK_OK)
        rc = cli_fail_as(ctx, tmp, tmp_outdir, st);
    free(path);
    return rc;
}

/* TMP/labels.png (labels.pgm without PNG support, its name in
 * *labels_name): the label of every map cell, 16 bits. */
static int write_labels(brk_ctx *ctx, const brk_scenario *sc,
                        const char *tmp, const char **labels_name)
{
    const brk_grid *map = brk_scenario_map(sc);
    size_t w = brk_grid_width(map), h = brk_grid_height(map);
    uint16_t *labels;
    char *path;
    brk_status st;
    int rc = CLI_OK;

    path = join(tmp, *labels_name);
    labels = malloc(w * h * sizeof *labels + 1);
    if (!path || !labels) {
        rc = out_of_memory(tmp);
    } else {
        st = brk_scenario_labels(sc, labels, w * h, 0, 0);
        if (st == BRK_OK)
            st = brk_image_write(ctx, path, labels, w, h, 1, 16, 0);
        if (st != BRK_OK)
            rc = cli_fail_as(ctx, tmp, tmp_outdir, st);
    }
    free(labels);
    free(path);
    return rc;
}

/* TMP/truth.json. */
static int write_truth(const brk_scenario *sc, const char *tmp)
{
    char *path = join(tmp, "truth.json"), *text;
    size_t n = brk_scenario_json(sc, NULL, 0);
    int rc;

    text = malloc(n + 1);
    if (!path || !text) {
        rc = out_of_memory(tmp);
    } else {
        brk_scenario_json(sc, text, n + 1);
        rc = cli_write_text(path, text, n, NULL, 0);
    }
    free(text);
    free(path);
    return rc;
}

/* Every output into TMP, in the order of `outputs`. */
static int write_outputs(brk_ctx *ctx, const brk_scenario *sc,
                         const char *tmp, const char **labels_name)
{
    int rc = write_yaml(ctx, tmp, "ref.yaml", brk_scenario_reference(sc),
                        "ref.pgm");
    if (rc == CLI_OK)
        rc = write_yaml(ctx, tmp, "map.yaml", brk_scenario_map(sc),
                        "map.pgm");
    if (rc == CLI_OK)
        rc = write_labels(ctx, sc, tmp, labels_name);
    if (rc == CLI_OK)
        rc = write_truth(sc, tmp);
    return rc;
}

/* The files of OUTDIR, in the order they are moved into place. */
#define N_PUBLISHED 6
static void published(const char **names, const char *labels_name)
{
    names[0] = "ref.pgm";
    names[1] = "ref.yaml";
    names[2] = "map.pgm";
    names[3] = "map.yaml";
    names[4] = labels_name;
    names[5] = "truth.json";
}

/* When OUTDIR exists: checks each file it will get before anything is
 * written (no directory in the way, none of them an input). */
static int check_outdir(const char *outdir, const char *labels_name,
                        const char *const *inputs, size_t ninputs,
                        cli_out *outs)
{
    const char *names[N_PUBLISHED];
    size_t i;
    published(names, labels_name);
    for (i = 0; i < N_PUBLISHED; i++) {
        char *p = join(outdir, names[i]);
        int rc;
        if (!p) {
            cli_error(NULL, "out of memory");
            return CLI_FAIL;
        }
        rc = cli_out_check(&outs[i], p);
        outs[i].path = p; /* freed by outs_free */
        if (rc == CLI_OK)
            rc = cli_not_an_input(&outs[i], inputs, ninputs);
        if (rc != CLI_OK)
            return rc;
    }
    return CLI_OK;
}

static void outs_free(cli_out *outs)
{
    size_t i;
    for (i = 0; i < N_PUBLISHED; i++) {
        free(outs[i].tmp); /* in the temporary directory: removed with it */
        outs[i].tmp = NULL;
        cli_out_discard(&outs[i]);
        free((char *)outs[i].path);
        outs[i].path = NULL;
    }
}

/* Moves the finished files into OUTDIR: the directory itself when OUTDIR
 * did not exist, else its files, all together (cli_outs_commit). */
static int publish(const char *tmp, const char *outdir, int outdir_exists,
                   const char *labels_name, cli_out *outs)
{
    const char *names[N_PUBLISHED];
    size_t i;
    int rc;
    published(names, labels_name);
    if (!outdir_exists) {
        if (rename(tmp, outdir) == 0)
            return CLI_OK;
        cli_error(outdir, "cannot create: %s",
                  errno == EEXIST || errno == ENOTEMPTY
                      ? "it appeared while the files were written"
                      : strerror(errno));
        return CLI_FAIL;
    }
    for (i = 0; i < N_PUBLISHED; i++) {
        outs[i].tmp = join(tmp, names[i]);
        if (!outs[i].tmp) {
            cli_error(NULL, "out of memory");
            return CLI_FAIL;
        }
    }
    rc = cli_outs_commit(outs, N_PUBLISHED);
    for (i = 0; i < N_PUBLISHED; i++) {
        free(outs[i].tmp);
        outs[i].tmp = NULL;
    }
    if (rc == CLI_OK)
        rmdir(tmp);
    return rc;
}

/* What brk perturb was asked to do. */
typedef struct perturb_args {
    cli_opts o;
    const char *carmen, *envpath, *outdir;
    double resolution;                /* --resolution, 0 when not given  */
    double values[N_OPTION_PARAMS];   /* the options of option_params,   */
    int have[N_OPTION_PARAMS];        /* where given                     */
    int quiet;
} perturb_args;

/* The most -P options (the limit of an earlier fixed array, kept). */
#define MAX_ASSIGNMENTS 64

/* The option of option_params that getopt returned as ch: CLI_MORE after
 * taking its value, CLI_USAGE for a bad one, CLI_OK when ch is none. */
static int option_param(perturb_args *a, int ch)
{
    size_t i;
    for (i = 0; i < N_OPTION_PARAMS; i++)
        if (option_params[i].opt == ch)
            break;
    if (i == N_OPTION_PARAMS)
        return CLI_OK;
    if (cli_parse_double(optarg, &a->values[i]) != 0)
        return cli_opts_usage(&a->o, "%s wants a number, not '%s'",
                              option_params[i].name, optarg);
    a->have[i] = 1;
    return CLI_MORE;
}

/* The options and operands: CLI_MORE when the generator is to run, else
 * the exit status. */
static int parse_args(perturb_args *a, int argc, char **argv)
{
    int c, rc;

    memset(a, 0, sizeof *a);
    if (cli_opts_init(&a->o, "perturb", usage, argc) != CLI_OK)
        return CLI_FAIL;
    a->o.seed = 1;
    a->o.seed_wants = "-s wants a seed";
    while ((c = getopt_long(argc, argv, ":hqs:P:", longopts, NULL)) != -1) {
        switch (c) {
        case 'q':
            a->quiet = 1;
            break;
        case 'P':
            if (a->o.np == MAX_ASSIGNMENTS)
                return cli_opts_usage(&a->o, "too many -P options");
            cli_option(&a->o, c, argv); /* takes it */
            break;
        case O_CARMEN:
            a->carmen = optarg;
            break;
        case O_RESOLUTION:
            if (cli_parse_double(optarg, &a->resolution) != 0 ||
                !(a->resolution > 0))
                return cli_opts_usage(&a->o,
                                      "--resolution wants metres per cell "
                                      "> 0, not '%s'",
                                      optarg);
            break;
        default:
            rc = option_param(a, c);
            if (rc == CLI_OK)
                rc = cli_option(&a->o, c, argv);
            if (rc != CLI_MORE)
                return rc;
        }
    }
    if (a->carmen) {
        rc = cli_operands(&a->o, argc, 1,
                          "with --carmen give exactly one OUTDIR", NULL);
        if (rc == CLI_OK && !(a->resolution > 0))
            rc = cli_opts_usage(&a->o, "--carmen needs --resolution R");
    } else {
        rc = cli_operands(&a->o, argc, 2, "give ENV and OUTDIR", NULL);
        if (rc == CLI_OK)
            a->envpath = argv[optind++];
    }
    if (rc != CLI_OK)
        return rc;
    a->outdir = argv[optind];
    return CLI_MORE;
}

/* The context with the seed, the -P assignments and then the options of
 * option_params; CLI_OK, or the exit status with *ctx NULL. */
static int open_context(perturb_args *a, brk_ctx **ctx)
{
    size_t i;
    int rc = cli_opts_open(&a->o, ctx);
    if (rc != CLI_OK)
        return rc;
    for (i = 0; i < N_OPTION_PARAMS; i++)
        if (a->have[i] && brk_param_set(*ctx, option_params[i].param,
                                        a->values[i]) != BRK_OK) {
            rc = cli_usage("perturb", "%s: %s", option_params[i].name,
                           brk_ctx_last_error(*ctx));
            brk_ctx_free(*ctx);
            *ctx = NULL;
            return rc;
        }
    return CLI_OK;
}

/* OUTDIR without trailing slashes; it may exist only as a directory.
 * NULL after the message when it cannot be used. */
static char *output_dir(const char *arg, int *exists)
{
    struct stat sb;
    size_t i;
    char *outdir = strdup(arg);

    *exists = 0;
    if (!outdir) {
        cli_error(NULL, "out of memory");
        return NULL;
    }
    for (i = strlen(outdir); i > 1 && outdir[i - 1] == '/'; i--)
        outdir[i - 1] = '\0';
    if (stat(outdir, &sb) == 0) {
        if (!S_ISDIR(sb.st_mode)) {
            cli_error(outdir, "exists and is not a directory");
            free(outdir);
            return NULL;
        }
        *exists = 1;
    }
    return outdir;
}

/* A fresh directory beside OUTDIR ("<parent>/.brkXXXXXX": short, so that
 * any name OUTDIR's files fit in fits) with the usual mode (mkdtemp makes
 * it 0700); NULL after the message. */
static char *make_tmpdir(const char *outdir)
{
    const char *slash = strrchr(outdir, '/');
    size_t dl = slash ? (size_t)(slash - outdir) + 1 : 0;
    char *tmp = malloc(dl + 16);
    mode_t um;

    if (!tmp) {
        cli_error(NULL, "out of memory");
        return NULL;
    }
    memcpy(tmp, outdir, dl);
    strcpy(tmp + dl, ".brkXXXXXX");
    if (!mkdtemp(tmp)) {
        cli_error(outdir, "cannot create a temporary directory beside it: %s",
                  strerror(errno));
        free(tmp);
        return NULL;
    }
    um = umask(0);
    umask(um);
    chmod(tmp, 0777 & ~um);
    return tmp;
}

/* The scenario of the CARMEN log, decompressed into TMP/log.txt first
 * when it is gzipped; failures name the log the user gave. */
static int perturb_log(brk_ctx *ctx, const perturb_args *a, const char *tmp,
                       brk_scenario **sc)
{
    const char *log = a->carmen;
    char *logtxt = NULL;
    brk_status st;

    if (is_gzip(a->carmen)) {
        logtxt = join(tmp, "log.txt");
        if (!logtxt) {
            cli_error(NULL, "out of memory");
            return CLI_FAIL;
        }
        if (gunzip_to(a->carmen, logtxt) != CLI_OK) {
            free(logtxt);
            return CLI_FAIL;
        }
        log = logtxt;
    }
    st = brk_perturb_carmen(ctx, log, a->resolution, sc);
    if (logtxt)
        remove(logtxt);
    if (st != BRK_OK) {
        const char *msg = brk_ctx_last_error(ctx);
        /* Name the log the user gave, not the temporary copy. */
        if (logtxt && strncmp(msg, logtxt, strlen(logtxt)) == 0 &&
            msg[strlen(logtxt)] == ':')
            fprintf(stderr, "brk: %s%s\n", a->carmen, msg + strlen(logtxt));
        else
            cli_fail(ctx, a->carmen, st);
    }
    free(logtxt);
    return st == BRK_OK ? CLI_OK : CLI_FAIL;
}

/* The scenario of the environment ENV (read before, with the resolution
 * of the outputs set). */
static int perturb_env(brk_ctx *ctx, const brk_grid *env,
                       const char *envpath, brk_scenario **sc)
{
    brk_status st = brk_perturb(ctx, env, sc);
    return st == BRK_OK ? CLI_OK : cli_fail(ctx, envpath, st);
}

/* "OUTDIR: n_bn N, K partitions (F% ...)" on stdout. */
static void print_summary(const char *outdir, const brk_scenario *sc)
{
    size_t i, n = brk_scenario_partition_count(sc);
    printf("%s: n_bn %u, %zu partitions", outdir, brk_scenario_n_bn(sc), n);
    for (i = 0; i < n; i++)
        printf("%s%.1f%%", i ? " " : " (",
               100.0 * brk_scenario_partition(sc, i, BRK_PART_FRACTION));
    printf("%s\n", n ? ")" : "");
}

int cmd_perturb(int argc, char **argv)
{
    perturb_args a;
    brk_ctx *ctx = NULL;
    brk_grid *env = NULL;
    brk_scenario *sc = NULL;
    const char *labels_name =
        brk_has_feature(BRK_FEATURE_PNG) ? "labels.png" : "labels.pgm";
    const char *inputs[2];
    cli_out outs[N_PUBLISHED];
    char *outdir = NULL, *tmp = NULL;
    int rc = parse_args(&a, argc, argv), outdir_exists;

    if (rc != CLI_MORE)
        return rc;
    rc = open_context(&a, &ctx);
    if (rc != CLI_OK)
        return rc;
    rc = CLI_FAIL;
    memset(outs, 0, sizeof outs);
    outdir = output_dir(a.outdir, &outdir_exists);
    if (!outdir)
        goto done;
    tmp_outdir = outdir;
    inputs[0] = a.carmen ? a.carmen : a.envpath;
    inputs[1] = NULL;
    if (outdir_exists &&
        check_outdir(outdir, labels_name, inputs, 1, outs) != CLI_OK)
        goto done;
    if (!a.carmen) {
        if (cli_read_map(ctx, a.envpath, &env) != CLI_OK)
            goto done;
        if (a.resolution > 0 || !(brk_grid_resolution(env) > 0))
            brk_grid_set_resolution(env,
                                    a.resolution > 0 ? a.resolution : 0.05);
    }
    tmp = make_tmpdir(outdir);
    if (!tmp)
        goto done;
    rc = a.carmen ? perturb_log(ctx, &a, tmp, &sc)
                  : perturb_env(ctx, env, a.envpath, &sc);
    if (rc == CLI_OK)
        rc = write_outputs(ctx, sc, tmp, &labels_name);
    if (rc == CLI_OK)
        rc = publish(tmp, outdir, outdir_exists, labels_name, outs);
    if (rc != CLI_OK)
        goto done;
    free(tmp);
    tmp = NULL;
    if (!a.quiet)
        print_summary(outdir, sc);
done:
    if (tmp) {
        remove_tmpdir(tmp);
        free(tmp);
    }
    outs_free(outs);
    free(outdir);
    brk_scenario_free(sc);
    brk_grid_free(env);
    brk_ctx_free(ctx);
    return rc;
}
