#!/bin/sh
# install-deps.sh - installs what building and testing libbrk needs, on
# Debian 12 / Ubuntu (apt-get; through sudo when not root), then the Python
# packages of the binding's tests. Does nothing for what is already there.
#
#   scripts/install-deps.sh        build + every test (make check-all)
#   scripts/install-deps.sh --ci   also meson, ninja, clang, abigail-tools
#
# Octave (for bindings/matlab) is the large one: several minutes on a new
# machine; skip it with BRK_NO_OCTAVE=1 (make check-matlab then skips).
set -eu
cd "$(dirname "$0")/.."
ci=0
[ "${1:-}" = "--ci" ] && ci=1
SUDO=
[ "$(id -u)" -eq 0 ] || SUDO=sudo
PYTHON=${PYTHON:-python3}

pkgs="gcc make pkg-config libpng-dev libcmocka-dev mandoc"
[ $ci -eq 1 ] && pkgs="$pkgs meson ninja-build clang abigail-tools valgrind"
if [ -d bindings/matlab ] && [ -z "${BRK_NO_OCTAVE:-}" ]; then
    pkgs="$pkgs octave liboctave-dev"
fi
# Python: venv for make check-python; numpy, cffi, pytest from pip unless
# the interpreter is Debian's own (externally managed), then from apt.
py_managed=0
if command -v "$PYTHON" >/dev/null 2>&1; then
    stdlib=$("$PYTHON" -c 'import sysconfig; print(sysconfig.get_path("stdlib"))')
    [ -f "$stdlib/EXTERNALLY-MANAGED" ] && py_managed=1
    "$PYTHON" -c 'import venv, ensurepip' 2>/dev/null || pkgs="$pkgs python3-venv"
else
    pkgs="$pkgs python3 python3-venv python3-dev"
    py_managed=1
fi
[ $py_managed -eq 1 ] && pkgs="$pkgs python3-numpy python3-cffi python3-pytest python3-dev"

missing=
for p in $pkgs; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep 'ok installed' >/dev/null ||
        missing="$missing $p"
done
if [ -n "$missing" ]; then
    echo "install-deps: apt-get install$missing"
    t0=$(date +%s)
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -q
    $SUDO apt-get install -y -q --no-install-recommends $missing
    echo "install-deps: apt-get took $(( $(date +%s) - t0 )) s"
fi

if [ $py_managed -eq 0 ] && [ -d bindings/python ]; then
    if ! "$PYTHON" -c 'import numpy, cffi, pytest' 2>/dev/null; then
        echo "install-deps: $PYTHON -m pip install numpy cffi pytest"
        "$PYTHON" -m pip install -q numpy cffi pytest
    fi
fi
echo "install-deps: all there"
