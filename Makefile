# GNU Makefile for libbrk. See README.md; meson.build gives the same result.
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
WARN = -std=c99 -Wall -Wextra -Werror -pedantic
PKG_CONFIG ?= pkg-config
PNG ?= auto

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
CLI_SRC := $(sort $(wildcard src/cli/*.c))
LIB_OBJ := $(LIB_SRC:src/%.c=$(B)/obj/%.o)
PIC_OBJ := $(LIB_SRC:src/%.c=$(B)/pic/%.o)
CLI_OBJ := $(CLI_SRC:src/cli/%.c=$(B)/cli/%.o)
TEST_SRC := $(sort $(wildcard tests/test_*.c))
TESTS := $(TEST_SRC:tests/%.c=$(B)/tests/%)

ALL_CFLAGS = $(WARN) $(CFLAGS) -Iinclude -Isrc -fvisibility=hidden $(PNG_CFLAGS)
LIBS = $(PNG_LIBS) -lm
SONAME := libbrk.so.$(VERSION_MAJOR)
SHLIB := $(B)/libbrk.so.$(VERSION)

.PHONY: all lib cli check install uninstall clean man-lint bench
all: lib cli $(B)/libbrk.pc

lib: $(B)/libbrk.a $(SHLIB)
cli: $(B)/brk

$(B)/obj/%.o: src/%.c include/brk.h src/brk_internal.h
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -c $< -o $@
$(B)/pic/%.o: src/%.c include/brk.h src/brk_internal.h
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -fPIC -c $< -o $@
$(B)/cli/%.o: src/cli/%.c src/cli/cli.h include/brk.h
	@mkdir -p $(@D)
	$(CC) $(WARN) $(CFLAGS) -Iinclude -c $< -o $@

$(B)/libbrk.a: $(LIB_OBJ)
	@rm -f $@
	$(AR) rcs $@ $^
$(SHLIB): $(PIC_OBJ) src/libbrk.map
	$(CC) -shared -Wl,-soname,$(SONAME) -Wl,--version-script=src/libbrk.map \
	  $(LDFLAGS) -o $@ $(PIC_OBJ) $(LIBS)
	ln -sf libbrk.so.$(VERSION) $(B)/$(SONAME)
	ln -sf $(SONAME) $(B)/libbrk.so

$(B)/brk: $(CLI_OBJ) $(B)/libbrk.a
	$(CC) $(LDFLAGS) -o $@ $(CLI_OBJ) $(B)/libbrk.a $(LIBS)

$(B)/libbrk.pc: src/libbrk.pc.in include/brk.h
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(LIBDIR)|' \
	    -e 's|@INCLUDEDIR@|$(INCLUDEDIR)|' -e 's|@VERSION@|$(VERSION)|' \
	    -e 's|@REQUIRES_PRIVATE@|$(REQUIRES_PRIVATE)|' $< > $@

$(B)/tests/%: tests/%.c tests/brk_test.h $(B)/libbrk.a
	@mkdir -p $(@D)
	$(CC) $(WARN) $(CFLAGS) -Iinclude -Isrc $(PNG_CFLAGS) $(shell $(PKG_CONFIG) --cflags cmocka) \
	  -o $@ $< $(B)/libbrk.a $(shell $(PKG_CONFIG) --libs cmocka) $(LIBS)

check: $(TESTS) $(B)/brk
	@set -e; for t in $(TESTS); do echo "== $$t"; BRK_TEST_DATA=tests/data $$t; done
	@BRK=$(B)/brk sh tests/test_cli.sh

clean:
	rm -rf $(B)
