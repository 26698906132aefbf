# bindings/matlab/Makefile - the libbrk MEX files for GNU Octave.
#
#   make mex     builds brk_read_map.mex, brk_dt_manhattan.mex,
#                brk_register_arw.mex and brk_analyze.mex here, each with the
#                whole C core compiled in (no shared library to find);
#   make check   builds them and runs tests/test_brk.m in octave;
#   make clean   removes what mex built.
#
# MATLAB users run make.m instead (it also works in Octave).
MKOCTFILE ?= mkoctfile
OCTAVE ?= octave
PKG_CONFIG ?= pkg-config
PNG ?= auto
# The brk tool the tests compare against (skipped when it is missing).
BRK ?= $(abspath ../../build/brk)
# Where the core's objects go.
O ?= build

ifeq ($(PNG),auto)
PNG := $(shell $(PKG_CONFIG) --exists libpng && echo yes || echo no)
endif
ifeq ($(PNG),yes)
PNG_CFLAGS := -DBRK_HAVE_PNG $(shell $(PKG_CONFIG) --cflags libpng)
PNG_LIBS := $(shell $(PKG_CONFIG) --libs libpng)
endif

CORE_SRC := $(sort $(wildcard ../../src/*.c))
CORE_OBJ := $(CORE_SRC:../../src/%.c=$(O)/%.o)
CORE_HDR := ../../include/brk.h $(wildcard ../../src/*.h)
GATEWAYS := brk_read_map brk_dt_manhattan brk_register_arw brk_analyze
MEXFILES := $(GATEWAYS:%=%.mex)

# mkoctfile adds its own flags (-fPIC, Octave's include path); these come on
# top through the CFLAGS it honours.
# -fexceptions: Octave raises errors as C++ exceptions, which unwind through
# the C frames of the gateway (and of the library, for warnings turned into
# errors); unwind tables must be there on every target.
MEX_CFLAGS ?= -std=c99 -O2 -fexceptions -Wall -Wextra -pedantic
CPPFLAGS_BRK := -I../../include -I../../src $(PNG_CFLAGS)

.PHONY: mex check clean
.SECONDARY: $(CORE_OBJ)
mex: $(MEXFILES)

$(O)/%.o: ../../src/%.c $(CORE_HDR)
	@mkdir -p $(O)
	CFLAGS="$(MEX_CFLAGS)" $(MKOCTFILE) --mex -c $(CPPFLAGS_BRK) $< -o $@

%.mex: %.c brk_mexutils.h $(CORE_OBJ) $(CORE_HDR)
	CFLAGS="$(MEX_CFLAGS)" $(MKOCTFILE) --mex $(CPPFLAGS_BRK) -o $@ $< \
	  $(CORE_OBJ) $(PNG_LIBS) -lm

check: mex
	BRK="$(BRK)" $(OCTAVE) --no-gui --no-window-system --norc --quiet \
	  --eval "addpath('$(CURDIR)'); cd('$(CURDIR)/tests'); test_brk"

clean:
	rm -f $(MEXFILES) $(GATEWAYS:%=%.o)
	rm -rf $(O)
