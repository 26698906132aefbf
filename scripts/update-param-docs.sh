#!/bin/sh
# update-param-docs.sh - rewrites the entries of the PARAMETERS section of
# man/brk_param_set.3 (help line, default, bounds, integer) from the table
# in src/params.h (BRKI_PARAMS), after a parameter was added or its default changed.
# scripts/check-params-docs.sh (CI) fails until this has been run; a new
# parameter needs its ".It Cm name Pq Dv BRK_PARAM_... = N" line added by
# hand first, in its group. README.md's table is edited by hand.
set -eu
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
cat > "$tmp/gen.c" <<'C'
#include <stdio.h>
#include <brk.h>
int main(void)
{
    size_t i;
    brk_param p;
    for (i = 0; brk_param_at(i, &p) == BRK_OK; i++) {
        brk_bounds b;
        double d;
        const char *h = brk_param_description(p);
        brk_param_bounds(p, &b, &d);
        printf("%s\t%c%s.\tDefault %.15g; bounds [%.15g, %.15g]%s\n",
               brk_param_name(p),
               (h[0] >= 'a' && h[0] <= 'z') ? h[0] - 'a' + 'A' : h[0], h + 1,
               d, b.lower, b.upper,
               brk_param_is_integer(p) ? "; an integer." : ".");
    }
    return 0;
}
C
${CC:-cc} -std=c99 -Iinclude -Isrc -o "$tmp/gen" "$tmp/gen.c" src/params.c src/ctx.c src/tuning.c -lm
"$tmp/gen" > "$tmp/table"
awk -F '\t' 'NR == FNR {help[$1] = $2; def[$1] = $3; next}
     /^\.It Cm / {print; name = $0; sub(/^\.It Cm /, "", name); sub(/ .*/, "", name)
                  if (name in help) {print help[name]; print def[name]; skip = 2; next}}
     skip > 0 {skip--; next}
     {print}' "$tmp/table" man/brk_param_set.3 > "$tmp/page"
mv "$tmp/page" man/brk_param_set.3
echo "update-param-docs: man/brk_param_set.3 follows src/params.h"
