/* fuzz_file.h - the readers that take a path get their input as a file, in
 * a per-process scratch directory $TMPDIR/brk-fuzz-<pid> (TMPDIR=/dev/shm
 * keeps it in memory), removed at exit. */
#ifndef FUZZ_FILE_H
#define FUZZ_FILE_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char fuzz_dir_path[480];
static const char *fuzz_stems[4];
static size_t fuzz_n_stems;

static void fuzz_cleanup(void)
{
    char buf[512];
    size_t i;
    for (i = 0; i < fuzz_n_stems; i++) {
        snprintf(buf, sizeof buf, "%s/%s", fuzz_dir_path, fuzz_stems[i]);
        remove(buf);
    }
    rmdir(fuzz_dir_path);
}

/* The scratch directory (made on first use) into buf; NULL on failure. */
static const char *fuzz_scratch_dir(char *buf, size_t cap)
{
    if (!fuzz_dir_path[0]) {
        const char *t = getenv("TMPDIR");
        snprintf(fuzz_dir_path, sizeof fuzz_dir_path, "%s/brk-fuzz-%ld",
                 t && *t ? t : "/tmp", (long)getpid());
        if (mkdir(fuzz_dir_path, 0700) != 0) {
            struct stat sb;
            if (stat(fuzz_dir_path, &sb) != 0 || !S_ISDIR(sb.st_mode)) {
                fuzz_dir_path[0] = '\0';
                return NULL;
            }
        }
        atexit(fuzz_cleanup);
    }
    snprintf(buf, cap, "%s", fuzz_dir_path);
    return buf;
}

/* Writes data to <scratch>/<stem>; returns its path in buf, or NULL. */
static const char *fuzz_write_file(const char *stem, const uint8_t *data,
                                   size_t size, char *buf, size_t cap)
{
    char dir[480];
    FILE *f;
    size_t i;
    if (!fuzz_scratch_dir(dir, sizeof dir))
        return NULL;
    for (i = 0; i < fuzz_n_stems && strcmp(fuzz_stems[i], stem) != 0; i++)
        ;
    if (i == fuzz_n_stems && fuzz_n_stems < 4)
        fuzz_stems[fuzz_n_stems++] = stem;
    snprintf(buf, cap, "%s/%s", dir, stem);
    f = fopen(buf, "wb");
    if (!f)
        return NULL;
    if (size && fwrite(data, 1, size, f) != size) {
        fclose(f);
        return NULL;
    }
    fclose(f);
    return buf;
}

#endif
