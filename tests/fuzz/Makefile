# tests/fuzz/Makefile - libFuzzer harnesses of every reader and of
# brk_analyze. Run from the top level: `make fuzz FUZZ_RUNS=100000`
# (FUZZ_RUNS_ANALYZE=... for the slow analysis harness), or
# `make -C tests/fuzz regress` (no libFuzzer needed: replays the corpora).
TOP := ../..
CLANG ?= clang
CC ?= cc
FUZZ_RUNS ?= 100000
# brk_analyze runs 20 to 50 inputs a second: its own count.
FUZZ_RUNS_ANALYZE ?= $(FUZZ_RUNS)
HARNESSES := png pgm yaml carmen analyze
B ?= $(TOP)/build/fuzz
PNG_FLAGS := $(shell pkg-config --exists libpng && echo "-DBRK_HAVE_PNG $$(pkg-config --cflags libpng)")
PNG_LIBS := $(shell pkg-config --exists libpng && pkg-config --libs libpng)
LIB_SRC := $(sort $(wildcard $(TOP)/src/*.c))
LIB_HDR := $(wildcard $(TOP)/src/*.h) $(TOP)/include/brk.h
FLAGS := -std=c99 -g -O1 -I$(TOP)/include -I$(TOP)/src $(PNG_FLAGS)

.PHONY: all fuzz merge regress alloc-fail clean
all: $(HARNESSES:%=$(B)/fuzz_%)

$(B)/fuzz_%: fuzz_%.c $(LIB_SRC) $(LIB_HDR) fuzz_file.h
	@mkdir -p $(B)
	$(CLANG) $(FLAGS) -fsanitize=fuzzer,address,undefined,float-cast-overflow \
	  -fno-sanitize-recover=all -o $@ $< $(LIB_SRC) $(PNG_LIBS) -lm

# REPLAY_FLAGS: e.g. -fsanitize=address,undefined,float-cast-overflow
# -fno-sanitize-recover=all (scripts/sanitize.sh).
REPLAY_FLAGS ?=
$(B)/replay_%: fuzz_%.c standalone.c $(LIB_SRC) $(LIB_HDR) fuzz_file.h
	@mkdir -p $(B)
	$(CC) $(FLAGS) $(REPLAY_FLAGS) -o $@ $< standalone.c $(LIB_SRC) $(PNG_LIBS) -lm

# Each harness runs FUZZ_RUNS executions from its seed corpus, one after
# the other; new inputs go to a scratch corpus $(B)/corpus-<harness>,
# crashes to $(B)/crash-<harness>-*, the log to $(B)/fuzz-<harness>.log.
# Prints executions and exec/s per harness; fails on the first crash.
# Files of the path-based harness (carmen) go to FUZZ_TMPDIR (memory).
FUZZ_TMPDIR ?= $(shell [ -d /dev/shm ] && echo /dev/shm || echo /tmp)
FUZZ_ASAN_OPTIONS ?= quarantine_size_mb=8:max_malloc_fill_size=0
FUZZ_FLAGS ?= -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
max_len_carmen := 4096
max_len_analyze := 2050
fuzz: all
	@for h in $(HARNESSES); do \
	  mkdir -p $(B)/corpus-$$h; \
	  runs=$(FUZZ_RUNS); \
	  case $$h in carmen) ml=$(max_len_carmen);; analyze) ml=$(max_len_analyze); runs=$(FUZZ_RUNS_ANALYZE);; *) ml=65536;; esac; \
	  TMPDIR=$(FUZZ_TMPDIR) ASAN_OPTIONS=$(FUZZ_ASAN_OPTIONS) \
	  $(B)/fuzz_$$h -runs=$$runs -max_len=$$ml $(FUZZ_FLAGS) \
	    -artifact_prefix=$(B)/crash-$$h- $(B)/corpus-$$h corpus/$$h \
	    > $(B)/fuzz-$$h.log 2>&1; rc=$$?; \
	  runs=$$(sed -n 's/^stat::number_of_executed_units: *//p' $(B)/fuzz-$$h.log); \
	  rate=$$(sed -n 's/^stat::average_exec_per_sec: *//p' $(B)/fuzz-$$h.log); \
	  echo "fuzz_$$h: $${runs:-?} executions, $${rate:-?} exec/s, exit $$rc"; \
	  if [ $$rc -ne 0 ]; then grep -E "ERROR|SUMMARY|Test unit written" $(B)/fuzz-$$h.log; exit 1; fi; \
	done

# Folds what a fuzz run found into the seed corpora (libFuzzer -merge=1:
# only inputs that add coverage, up to 4 kB each).
merge: all
	@for h in $(HARNESSES); do \
	  [ -d $(B)/corpus-$$h ] || continue; \
	  rm -rf $(B)/merge-$$h; mkdir -p $(B)/merge-$$h; \
	  TMPDIR=$(FUZZ_TMPDIR) $(B)/fuzz_$$h -merge=1 -max_len=4096 \
	    $(B)/merge-$$h corpus/$$h $(B)/corpus-$$h > $(B)/merge-$$h.log 2>&1 || exit 1; \
	  cp -n $(B)/merge-$$h/* corpus/$$h/ 2>/dev/null; \
	  echo "corpus/$$h: $$(ls corpus/$$h | wc -l) inputs"; \
	done

# Replays every seed and every kept finding with ASan-free plain builds.
regress: $(HARNESSES:%=$(B)/replay_%)
	@set -e; for h in $(HARNESSES); do \
	  printf "fuzz_%s: " $$h; $(B)/replay_$$h corpus/$$h/*; done

# Every allocation of the readers, the DT, a registration and an analysis
# fails in turn (alloc_fail.c): errors, no leak, no crash. Build it with
# REPLAY_FLAGS=-fsanitize=address,undefined to see leaks.
$(B)/alloc_fail: alloc_fail.c $(LIB_SRC) $(LIB_HDR)
	@mkdir -p $(B)
	$(CC) $(FLAGS) $(REPLAY_FLAGS) -o $@ $< $(LIB_SRC) $(PNG_LIBS) -lm
alloc-fail: $(B)/alloc_fail
	$(B)/alloc_fail $(TOP)/tests/data

clean:
	rm -rf $(B)
