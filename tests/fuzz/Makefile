# tests/fuzz/Makefile - libFuzzer harnesses of every reader and of
# brk_analyze. Run from the top level: `make fuzz FUZZ_RUNS=100000`, or
# `make -C tests/fuzz regress` (no libFuzzer needed: replays the corpora).
TOP := ../..
CLANG ?= clang
CC ?= cc
FUZZ_RUNS ?= 100000
HARNESSES := png pgm yaml carmen analyze
B ?= $(TOP)/build/fuzz
PNG_FLAGS := $(shell pkg-config --exists libpng && echo "-DBRK_HAVE_PNG $$(pkg-config --cflags libpng)")
PNG_LIBS := $(shell pkg-config --exists libpng && pkg-config --libs libpng)
LIB_SRC := $(sort $(wildcard $(TOP)/src/*.c))
FLAGS := -std=c99 -g -O1 -I$(TOP)/include -I$(TOP)/src $(PNG_FLAGS)

.PHONY: all fuzz regress clean
all: $(HARNESSES:%=$(B)/fuzz_%)

$(B)/fuzz_%: fuzz_%.c $(LIB_SRC) fuzz_file.h
	@mkdir -p $(B)
	$(CLANG) $(FLAGS) -fsanitize=fuzzer,address,undefined \
	  -fno-sanitize-recover=undefined -o $@ $< $(LIB_SRC) $(PNG_LIBS) -lm

$(B)/replay_%: fuzz_%.c standalone.c $(LIB_SRC) fuzz_file.h
	@mkdir -p $(B)
	$(CC) $(FLAGS) -o $@ $< standalone.c $(LIB_SRC) $(PNG_LIBS) -lm

# Each harness runs FUZZ_RUNS executions from its seed corpus; new inputs
# go to a scratch corpus, crashes to $(B)/crash-*.
fuzz: all
	@set -e; for h in $(HARNESSES); do \
	  mkdir -p $(B)/corpus-$$h; \
	  echo "== fuzz_$$h: $(FUZZ_RUNS) runs"; \
	  $(B)/fuzz_$$h -runs=$(FUZZ_RUNS) -max_len=65536 -timeout=10 \
	    -rss_limit_mb=2048 -artifact_prefix=$(B)/crash-$$h- -print_final_stats=1 \
	    $(B)/corpus-$$h corpus/$$h 2>&1 | grep -E "stat::number_of_executed_units|ERROR|SUMMARY|Done" ; \
	done

# Replays every seed and every kept finding with ASan-free plain builds.
regress: $(HARNESSES:%=$(B)/replay_%)
	@set -e; for h in $(HARNESSES); do \
	  printf "fuzz_%s: " $$h; $(B)/replay_$$h corpus/$$h/*; done

clean:
	rm -rf $(B)
