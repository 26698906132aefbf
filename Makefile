# GNU Makefile for libbrk (modelled on zstd's lib/Makefile).
# meson.build gives the same installed tree; .ci/run compares the two.
#
#   make [all|lib|cli]      libbrk.a, libbrk.so.X.Y.Z (+ symlinks), brk, libbrk.pc
#   make check              every tests/test_* and tests/test_cli.sh
#   make check-all          check + check-python + check-matlab (where present)
#   make install            PREFIX=/usr/local DESTDIR= (LIBDIR, BINDIR, ... too)
#   make man-lint bench mex python example-maps uninstall clean
#
# Private build directory: make B=/tmp/build-me check

PREFIX ?= /usr/local
EXEC_PREFIX ?= $(PREFIX)
BINDIR ?= $(EXEC_PREFIX)/bin
LIBDIR ?= $(EXEC_PREFIX)/lib
INCLUDEDIR ?= $(PREFIX)/include
MANDIR ?= $(PREFIX)/share/man
PKGCONFIGDIR ?= $(LIBDIR)/pkgconfig
DESTDIR ?=

CC ?= cc
CFLAGS ?= -O2 -g
LDFLAGS ?=
AR ?= ar
INSTALL ?= install
PKG_CONFIG ?= pkg-config
PYTHON ?= python3
MANDOC ?= mandoc
PNG ?= auto
# Output format of cmocka in `make check` (meson sets TAP).
CMOCKA_MESSAGE_OUTPUT ?= STDOUT
WARN = -std=c99 -Wall -Wextra -Werror -pedantic

# The version lives in include/brk.h only (scripts/version.sh for meson).
VERSION_MAJOR := $(shell sed -n 's/^\#define BRK_VERSION_MAJOR \([0-9]*\).*/\1/p' include/brk.h)
VERSION_MINOR := $(shell sed -n 's/^\#define BRK_VERSION_MINOR \([0-9]*\).*/\1/p' include/brk.h)
VERSION_PATCH := $(shell sed -n 's/^\#define BRK_VERSION_PATCH \([0-9]*\).*/\1/p' include/brk.h)
VERSION := $(VERSION_MAJOR).$(VERSION_MINOR).$(VERSION_PATCH)

ifeq ($(PNG),auto)
PNG := $(shell $(PKG_CONFIG) --exists libpng && echo yes || echo no)
endif
ifeq ($(PNG),yes)
PNG_CFLAGS := -DBRK_HAVE_PNG $(shell $(PKG_CONFIG) --cflags libpng)
PNG_LIBS := $(shell $(PKG_CONFIG) --libs libpng)
REQUIRES_PRIVATE := libpng
endif

B := build
LIB_SRC := $(sort $(wildcard src/*.c))
LIB_HDR := $(wildcard src/*.h)
CLI_SRC := $(sort $(wildcard src/cli/*.c))
LIB_OBJ := $(LIB_SRC:src/%.c=$(B)/obj/%.o)
PIC_OBJ := $(LIB_SRC:src/%.c=$(B)/pic/%.o)
CLI_OBJ := $(CLI_SRC:src/cli/%.c=$(B)/cli/%.o)
# test_abi uses only brk.h and the shared library; the others link the
# static library, which also carries the internal brki_* functions.
TEST_SRC := $(sort $(wildcard tests/test_*.c))
TESTS := $(TEST_SRC:tests/%.c=$(B)/tests/%)
BENCH_SRC := $(sort $(wildcard bench/*.c))
BENCHES := $(BENCH_SRC:bench/%.c=$(B)/bench/%)
MAN1 := $(sort $(wildcard man/*.1))
MAN3 := $(sort $(wildcard man/*.3))

ALL_CFLAGS = $(WARN) $(CFLAGS) -Iinclude -Isrc -fvisibility=hidden $(PNG_CFLAGS)
LIBS = $(PNG_LIBS) -lm
SONAME := libbrk.so.$(VERSION_MAJOR)
SHLIB := $(B)/libbrk.so.$(VERSION)
CMOCKA_CFLAGS = $(shell $(PKG_CONFIG) --cflags cmocka)
CMOCKA_LIBS = $(shell $(PKG_CONFIG) --libs cmocka)
# Tests may use ../shared/maps when it is there, and skip without it.
BRK_SHARED_MAPS ?= $(abspath ../shared/maps)
TEST_ENV = BRK_TEST_DATA=$(CURDIR)/tests/data BRK_SHARED_MAPS=$(BRK_SHARED_MAPS) \
           CMOCKA_MESSAGE_OUTPUT=$(CMOCKA_MESSAGE_OUTPUT)

.PHONY: all lib cli tests check check-python check-matlab \
        check-all install uninstall clean man-lint bench mex mex-octave python \
        example-maps fuzz fuzz-regress sanitize
.DELETE_ON_ERROR:

all: lib cli $(B)/libbrk.pc

lib: $(B)/libbrk.a $(SHLIB)
cli: $(B)/brk

$(B)/obj/%.o: src/%.c include/brk.h $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -c $< -o $@
$(B)/pic/%.o: src/%.c include/brk.h $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -fPIC -c $< -o $@
$(B)/cli/%.o: src/cli/%.c src/cli/cli.h include/brk.h src/pose.h
	@mkdir -p $(@D)
	$(CC) $(WARN) $(CFLAGS) -Iinclude -c $< -o $@

$(B)/libbrk.a: $(LIB_OBJ)
	@rm -f $@
	$(AR) rcs $@ $^
$(SHLIB): $(PIC_OBJ) src/libbrk.map
	$(CC) -shared -Wl,-soname,$(SONAME) -Wl,--version-script=src/libbrk.map \
	  -Wl,--no-undefined $(CFLAGS) $(LDFLAGS) -o $@ $(PIC_OBJ) $(LIBS)
	ln -sf libbrk.so.$(VERSION) $(B)/$(SONAME)
	ln -sf $(SONAME) $(B)/libbrk.so

# The tool links the static library, so build/brk runs from the tree.
$(B)/brk: $(CLI_OBJ) $(B)/libbrk.a
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $(CLI_OBJ) $(B)/libbrk.a $(LIBS)

# Directories under PREFIX are written relative to ${prefix}, as meson does;
# an empty Requires.private line is dropped.
PC_LIBDIR = $(patsubst $(PREFIX)/%,$${prefix}/%,$(LIBDIR))
PC_INCLUDEDIR = $(patsubst $(PREFIX)/%,$${prefix}/%,$(INCLUDEDIR))
# pc.vars changes whenever PREFIX, LIBDIR, ... do, so that libbrk.pc is
# remade for `make install PREFIX=...` after a build with another PREFIX.
PC_VARS = $(PREFIX)|$(PC_LIBDIR)|$(PC_INCLUDEDIR)|$(VERSION)|$(REQUIRES_PRIVATE)
$(B)/pc.vars: FORCE
	@mkdir -p $(@D)
	@echo '$(PC_VARS)' | cmp -s - $@ || echo '$(PC_VARS)' > $@
$(B)/libbrk.pc: src/libbrk.pc.in $(B)/pc.vars Makefile
	@mkdir -p $(@D)
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(PC_LIBDIR)|' \
	    -e 's|@INCLUDEDIR@|$(PC_INCLUDEDIR)|' -e 's|@VERSION@|$(VERSION)|' \
	    -e 's|@REQUIRES_PRIVATE@|$(REQUIRES_PRIVATE)|' \
	    -e '/^Requires.private: *$$/d' $< > $@

# ---- tests -------------------------------------------------------------
$(B)/tests/test_abi: tests/test_abi.c include/brk.h $(SHLIB)
	@mkdir -p $(@D)
	$(CC) $(WARN) $(CFLAGS) -Iinclude $(CMOCKA_CFLAGS) -o $@ $< \
	  -L$(B) -lbrk -Wl,-rpath,$(abspath $(B)) $(LDFLAGS) $(CMOCKA_LIBS)

$(B)/tests/%: tests/%.c tests/brk_test.h tests/building.h $(B)/libbrk.a
	@mkdir -p $(@D)
	$(CC) $(WARN) $(CFLAGS) -pthread -Iinclude -Isrc $(PNG_CFLAGS) $(CMOCKA_CFLAGS) \
	  -o $@ $< $(B)/libbrk.a $(LDFLAGS) $(CMOCKA_LIBS) $(LIBS) -pthread

tests: $(TESTS)

# Runs every test even after a failure, then one closing line
# "check: N passed, N failed" and a non-zero status on any failure.
# CHECK_CLI=no leaves out the brk command tests (they read PNG files, so a
# PNG=no build runs the C unit tests only).
CHECK_CLI ?= yes
check: $(TESTS) $(B)/brk
	@pass=0; fail=0; failed=; \
	for t in $(TESTS); do \
	  echo "== $$t"; \
	  if $(TEST_ENV) $$t; then pass=$$((pass+1)); \
	  else fail=$$((fail+1)); failed="$$failed $$t"; fi; \
	done; \
	if [ "$(CHECK_CLI)" = yes ]; then \
	  echo "== tests/test_cli.sh"; \
	  if BRK=$(abspath $(B))/brk $(TEST_ENV) sh tests/test_cli.sh; then \
	    pass=$$((pass+1)); else fail=$$((fail+1)); failed="$$failed cli"; fi; \
	fi; \
	[ -z "$$failed" ] || echo "failed:$$failed"; \
	echo "check: $$pass passed, $$fail failed"; \
	[ $$fail -eq 0 ]

# The bindings' tests, when the bindings are there. The Python package is
# installed into a virtual environment under $(B) that sees the system's
# numpy, cffi and pytest (scripts/install-deps.sh).
check-python: $(B)/brk
	@if [ -f bindings/python/pyproject.toml ] || [ -f bindings/python/setup.py ]; then \
	  set -e; \
	  $(PYTHON) -m venv --system-site-packages $(B)/venv; \
	  $(B)/venv/bin/python -m pip install -q ./bindings/python; \
	  cd bindings/python && BRK=$(abspath $(B))/brk $(TEST_ENV) \
	    $(abspath $(B))/venv/bin/python -m pytest -q tests; \
	else echo "check-python: no bindings/python package yet, nothing to test"; fi

check-matlab: $(B)/brk
	@if ! command -v octave >/dev/null 2>&1; then \
	  echo "check-matlab: octave is not installed (scripts/install-deps.sh)" >&2; exit 1; \
	elif [ -f bindings/matlab/Makefile ]; then \
	  $(MAKE) -C bindings/matlab check BRK=$(abspath $(B))/brk; \
	elif [ -f bindings/matlab/tests/test_brk.m ]; then \
	  cd bindings/matlab && octave --no-gui --no-window-system --quiet \
	    --eval "make; cd tests; test_brk"; \
	else echo "check-matlab: no bindings/matlab tests yet, nothing to test"; fi

# One after the other, also under make -j.
check-all:
	$(MAKE) B=$(B) check
	$(MAKE) B=$(B) check-python
	$(MAKE) B=$(B) check-matlab

# ---- bindings, benchmarks, man pages ------------------------------------
mex:
	@if [ -f bindings/matlab/Makefile ]; then $(MAKE) -C bindings/matlab; \
	elif [ -f bindings/matlab/make.m ]; then \
	  cd bindings/matlab && octave --no-gui --no-window-system --quiet --eval make; \
	else echo "mex: bindings/matlab has no Makefile or make.m yet" >&2; exit 1; fi

mex-octave: mex

python:
	$(PYTHON) -m pip install ./bindings/python

# ---- hardening (HARDENING.md) ----
# fuzz: libFuzzer runs of every harness (clang); fuzz-regress: the corpora
# and the allocation-failure sweep replayed under ASan + UBSan; sanitize:
# ASan + UBSan, valgrind and TSan runs of the suites (scripts/sanitize.sh).
FUZZ_RUNS ?= 100000
FUZZ_RUNS_ANALYZE ?= 2000
fuzz:
	$(MAKE) -C tests/fuzz B=$(abspath $(B))/fuzz FUZZ_RUNS=$(FUZZ_RUNS) \
	  FUZZ_RUNS_ANALYZE=$(FUZZ_RUNS_ANALYZE) fuzz
fuzz-regress:
	$(MAKE) -C tests/fuzz B=$(abspath $(B))/fuzz CC="$(CC)" regress alloc-fail
sanitize:
	SANITIZE_DIR=$(abspath $(B))/sanitize CC="$(CC)" sh scripts/sanitize.sh all

# The broken examples, made by the generator from shipped maps with fixed
# seeds (same bytes every time): house-broken is the README's first command;
# tb3-world-broken is a hard case (two partitions only 4.6 degrees apart).
example-maps: $(B)/brk
	$(B)/brk perturb -q -s 1 --bumps 3 \
	  examples/aws-small-house/map.yaml examples/house-broken
	$(B)/brk perturb -q -s 7 --bumps 2 \
	  examples/tb3-world/map.yaml examples/tb3-world-broken

$(B)/bench/%: bench/%.c tests/building.h $(B)/libbrk.a
	@mkdir -p $(@D)
	$(CC) $(WARN) $(CFLAGS) -Iinclude -Isrc $(PNG_CFLAGS) -o $@ $< \
	  $(B)/libbrk.a $(LDFLAGS) $(LIBS)
bench: $(BENCHES)
	@[ -n "$(BENCHES)" ] || echo "bench: no bench/*.c"
	@for b in $(BENCHES); do echo "built $$b"; done

# mandoc -Tlint -Wwarning on every page (STYLE notes such as "referenced
# manual not found" depend on what is installed and pass), plus the API
# coverage and the compiling EXAMPLES: scripts/check-manpages.sh.
man-lint:
	CC="$(CC)" sh scripts/check-manpages.sh

# ---- install -------------------------------------------------------------
install: all
	$(INSTALL) -d $(DESTDIR)$(BINDIR) $(DESTDIR)$(LIBDIR) \
	  $(DESTDIR)$(INCLUDEDIR) $(DESTDIR)$(PKGCONFIGDIR) \
	  $(DESTDIR)$(MANDIR)/man1 $(DESTDIR)$(MANDIR)/man3
	$(INSTALL) -m 755 $(B)/brk $(DESTDIR)$(BINDIR)/brk
	$(INSTALL) -m 755 $(SHLIB) $(DESTDIR)$(LIBDIR)/libbrk.so.$(VERSION)
	ln -sf libbrk.so.$(VERSION) $(DESTDIR)$(LIBDIR)/$(SONAME)
	ln -sf $(SONAME) $(DESTDIR)$(LIBDIR)/libbrk.so
	$(INSTALL) -m 644 $(B)/libbrk.a $(DESTDIR)$(LIBDIR)/libbrk.a
	$(INSTALL) -m 644 include/brk.h $(DESTDIR)$(INCLUDEDIR)/brk.h
	$(INSTALL) -m 644 $(B)/libbrk.pc $(DESTDIR)$(PKGCONFIGDIR)/libbrk.pc
	$(INSTALL) -m 644 $(MAN1) $(DESTDIR)$(MANDIR)/man1
	$(INSTALL) -m 644 $(MAN3) $(DESTDIR)$(MANDIR)/man3
	sh scripts/man-links.sh | while read -r link page; do \
	  ln -sf $$page $(DESTDIR)$(MANDIR)/man3/$$link; done

uninstall:
	rm -f $(DESTDIR)$(BINDIR)/brk $(DESTDIR)$(LIBDIR)/libbrk.so.$(VERSION) \
	  $(DESTDIR)$(LIBDIR)/$(SONAME) $(DESTDIR)$(LIBDIR)/libbrk.so \
	  $(DESTDIR)$(LIBDIR)/libbrk.a $(DESTDIR)$(INCLUDEDIR)/brk.h \
	  $(DESTDIR)$(PKGCONFIGDIR)/libbrk.pc
	rm -f $(MAN1:man/%=$(DESTDIR)$(MANDIR)/man1/%) \
	  $(MAN3:man/%=$(DESTDIR)$(MANDIR)/man3/%)
	sh scripts/man-links.sh | while read -r link page; do \
	  rm -f $(DESTDIR)$(MANDIR)/man3/$$link; done

clean:
	rm -rf $(B)

FORCE:
