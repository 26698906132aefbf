/* status.c - status codes as text. */
#include "brk_internal.h"

static const struct status_row {
    brk_status status;
    const char *name;
    const char *text;
} statuses[] = {
    {BRK_OK, "ok", "success"},
    {BRK_E_INVALID_ARGUMENT, "invalid_argument", "invalid argument"},
    {BRK_E_NO_MEMORY, "no_memory", "out of memory"},
    {BRK_E_IO, "io", "input/output error"},
    {BRK_E_FORMAT, "format", "malformed or unsupported file"},
    {BRK_E_SIZE_MISMATCH, "size_mismatch", "sizes do not match"},
    {BRK_E_NOT_SUPPORTED, "not_supported", "not supported"},
    {BRK_E_REJECTED, "rejected", "registration rejected as unreliable"},
    {BRK_E_INTERNAL, "internal", "internal error"},
    {BRK_E_TOO_LARGE, "too_large", "grid larger than the max_cells limit"},
    {BRK_E_UNKNOWN_PARAM, "unknown_param", "unknown parameter"},
    {BRK_E_OUT_OF_RANGE, "out_of_range", "value out of range"},
    {BRK_E_EMPTY, "empty", "grid has no occupied cell"},
    {BRK_E_RESOLUTION, "resolution", "resolutions differ"},
};

/* The row of the table for status, NULL when there is none. */
static const struct status_row *row_of(brk_status status)
{
    size_t i;
    for (i = 0; i < sizeof statuses / sizeof statuses[0]; i++)
        if (statuses[i].status == status)
            return &statuses[i];
    return NULL;
}

const char *brk_strerror(brk_status status)
{
    const struct status_row *r = row_of(status);
    return r ? r->text : "unknown status";
}

const char *brk_status_name(brk_status status)
{
    const struct status_row *r = row_of(status);
    return r ? r->name : "unknown";
}
