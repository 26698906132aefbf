#!/bin/sh
# man-links.sh - prints "LINK PAGE" for every function a man page names in
# its NAME section besides the page itself (brk_ctx_free.3 brk_ctx_new.3),
# so that `man brk_ctx_free` finds its family's page. Both builds install
# LINK as a symbolic link to PAGE in man3.
set -eu
cd "$(dirname "$0")/.."
for p in man/*.3; do
    page=${p#man/}
    awk '/^\.Sh NAME/ {n = 1; next} /^\.Sh / {n = 0}
         n && /^\.Nm / {sub(/^\.Nm +/, ""); sub(/ +,$/, ""); print $1}' "$p" |
    while read -r name; do
        [ "$name.3" = "$page" ] || [ -e "man/$name.3" ] || echo "$name.3 $page"
    done
done | sort -u
