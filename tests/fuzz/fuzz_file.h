/* fuzz_file.h - the readers that take a path get the input as a file. */
#ifndef FUZZ_FILE_H
#define FUZZ_FILE_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Writes data to a per-process file in $TMPDIR (or /tmp); returns its path
 * in buf, or NULL. */
static const char *fuzz_write_file(const char *stem, const uint8_t *data,
                                   size_t size, char *buf, size_t cap)
{
    const char *dir = getenv("TMPDIR");
    FILE *f;
    snprintf(buf, cap, "%s/brk-fuzz-%ld-%s", dir ? dir : "/tmp",
             (long)getpid(), stem);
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
