#!/bin/sh
# version.sh - prints MAJOR.MINOR.PATCH from include/brk.h, the only place
# the version is written (meson.build calls this; the Makefile uses sed).
# Usage: scripts/version.sh [path/to/brk.h]
set -eu
h=${1:-$(dirname "$0")/../include/brk.h}
v() { sed -n "s/^#define BRK_VERSION_$1 \([0-9][0-9]*\).*/\1/p" "$h"; }
major=$(v MAJOR) minor=$(v MINOR) patch=$(v PATCH)
if [ -z "$major" ] || [ -z "$minor" ] || [ -z "$patch" ]; then
    echo "version.sh: $h: no BRK_VERSION_MAJOR/MINOR/PATCH" >&2
    exit 1
fi
echo "$major.$minor.$patch"
