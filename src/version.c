/* version.c - the library's run-time version. */
#include "brk_internal.h"

unsigned brk_version_number(void) { return BRK_VERSION_NUMBER; }

const char *brk_version_string(void) { return BRK_VERSION_STRING; }

int brk_has_feature(brk_feature feature)
{
    switch (feature) {
    case BRK_FEATURE_PNG:
#ifdef BRK_HAVE_PNG
        return 1;
#else
        return 0;
#endif
    }
    return 0;
}
