# granpack build. Layout: solver/ (libgpsolver + granpack-solve), scheduler/
# (libgpsched + granpack), tests/test_*.c (one cmocka binary each), bench/.
# Every solver/*.c except the program's main goes into the library, so a new
# module needs no edit here; solver/kernels/ holds sources compiled once per
# instruction-set path (below).  The default build runs on any x86-64 CPU.

CC      ?= gcc
OPT     ?= -O3
CFLAGS  ?= $(OPT) -g
# Always, whatever CFLAGS says: OpenMP threads, and no contraction into FMA
# (every path and thread count must give the same bits).
MUST     = -fno-math-errno -ffp-contract=off -fopenmp
WARN     = -Wall -Wextra -Werror
STD      = -std=c11 -D_GNU_SOURCE
PKGS     = sqlite3 libcjson gsl libcurl
PKG_CFLAGS := $(shell pkg-config --cflags $(PKGS))
PKG_LIBS   := $(shell pkg-config --libs $(PKGS))
TEST_LIBS  := $(shell pkg-config --libs cmocka)
B = build

# Tests run the programs they test from the build directory they were built
# in (GP_BUILD_DIR "/granpack-solve"), so that the sanitized suite runs the
# sanitized programs.
ALL_CFLAGS = $(STD) $(WARN) $(CFLAGS) $(MUST) $(PKG_CFLAGS) -Isolver -Ischeduler -Itests/helpers -MMD -MP \
             -DGP_BUILD_DIR='"$(B)"'

SOLVER_MAIN = solver/granpack_solve.c
SOLVER_SRC  = $(filter-out $(SOLVER_MAIN),$(wildcard solver/*.c))
SCHED_MAIN  = scheduler/granpack.c
SCHED_SRC   = $(filter-out $(SCHED_MAIN),$(wildcard scheduler/*.c))
TEST_SRC    = $(wildcard tests/test_*.c)
TEST_HELPERS = $(wildcard tests/helpers/*.c)
TEST_BINS   = $(patsubst tests/%.c,$(B)/tests/%,$(TEST_SRC))
TEST_TOOLS  = $(patsubst tests/tools/%.c,$(B)/tests/tools/%,$(wildcard tests/tools/*.c))
BENCH_SRC   = $(wildcard bench/*.c)
BENCH_BINS  = $(patsubst bench/%.c,$(B)/bench/%,$(BENCH_SRC))

# The pair kernel, once per instruction-set path (solver/isa.h); the gather
# tuning is on because GCC's generic tuning avoids gathers.
KERNEL_SRC  = solver/kernels/pair_kernel.c
KERNEL_PATHS = scalar avx2 avx512
KERNEL_FLAGS_scalar = -fno-tree-vectorize
KERNEL_FLAGS_avx2   = -mavx2 -fno-trapping-math -mtune-ctrl=use_gather_4parts,use_gather
KERNEL_FLAGS_avx512 = -mavx512f -mavx512vl -mavx512dq -mprefer-vector-width=512 -fno-trapping-math \
                      -mtune-ctrl=use_gather_2parts,use_gather_4parts,use_gather
KERNEL_OBJ  = $(patsubst %,$(B)/solver/kernels/pair_kernel_%.o,$(KERNEL_PATHS))

SOLVER_OBJ = $(patsubst %.c,$(B)/%.o,$(SOLVER_SRC)) $(KERNEL_OBJ)
SCHED_OBJ  = $(patsubst %.c,$(B)/%.o,$(SCHED_SRC))
HELPER_OBJ = $(patsubst %.c,$(B)/%.o,$(TEST_HELPERS))

PROGRAMS = $(B)/granpack-solve
ifneq ($(wildcard $(SCHED_MAIN)),)
PROGRAMS += $(B)/granpack
endif

.PHONY: all test bench validate clean check sanitize sanitize-build build-all fuzz fuzz-build fuzz-replay fuzz-corpus
# Keep objects that make would otherwise delete as intermediates (and whose
# removal would print after the test summary line).
.SECONDARY:
all: $(PROGRAMS)

$(B)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -c $< -o $@

# (Dependency files are made by the compiler, never by make: without this
# rule make's built-in '%: %.o' would try to make them from the kernel rule.)
$(B)/solver/kernels/%.d: ;

$(B)/solver/kernels/pair_kernel_%.o: $(KERNEL_SRC)
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) $(KERNEL_FLAGS_$*) -DGP_PAIR_KERNEL=gp_pair_kernel_$* -c $< -o $@

$(B)/libgpsolver.a: $(SOLVER_OBJ)
	@rm -f $@; ar rcs $@ $^

$(B)/libgpsched.a: $(SCHED_OBJ)
	@rm -f $@; ar rcs $@ $^

$(B)/granpack-solve: $(B)/$(SOLVER_MAIN:.c=.o) $(B)/libgpsolver.a
	$(CC) $(CFLAGS) $(MUST) $^ $(PKG_LIBS) -lm -o $@

$(B)/granpack: $(B)/$(SCHED_MAIN:.c=.o) $(B)/libgpsched.a $(B)/libgpsolver.a
	$(CC) $(CFLAGS) $(MUST) $^ $(PKG_LIBS) -lm -o $@

$(B)/tests/%: $(B)/tests/%.o $(HELPER_OBJ) $(B)/libgpsched.a $(B)/libgpsolver.a
	$(CC) $(CFLAGS) $(MUST) $^ $(TEST_LIBS) $(PKG_LIBS) -lm -o $@

$(B)/tests/tools/%: $(B)/tests/tools/%.o $(B)/libgpsched.a $(B)/libgpsolver.a
	$(CC) $(CFLAGS) $(MUST) $^ $(PKG_LIBS) -lm -o $@

$(B)/bench/%: $(B)/bench/%.o $(B)/libgpsched.a $(B)/libgpsolver.a
	$(CC) $(CFLAGS) $(MUST) $^ $(PKG_LIBS) -lm -o $@

# The test command of README.md: every cmocka binary, then one summary line.
test: all $(TEST_BINS) $(TEST_TOOLS)
	@tests/run-tests.sh $(TEST_BINS)

bench: all $(BENCH_BINS)
	@bench/run-bench.sh

validate: all $(B)/tests/tools/analyze_packing
	@tests/validation/run-validation.sh

# Everything there is to build: programs, tests, test tools, benchmarks.
build-all: all $(TEST_BINS) $(TEST_TOOLS) $(BENCH_BINS)

# --- make check: the whole test command (README.md, .ci/run) -------------
# The suite on the normal build, the suite again under the sanitizers, and
# the fuzzers' replay; each runs whatever the others gave, and the last line
# says which failed.
JOBS ?= $(shell nproc)
check:
	@st=0; r=; for t in test sanitize fuzz-replay; do \
	    if $(MAKE) --no-print-directory -j$(JOBS) $$t; then r="$$r $$t ok,"; else r="$$r $$t FAILED,"; st=1; fi; \
	done; echo "check:$${r%,}"; exit $$st

# --- make sanitize: the suite under AddressSanitizer and UBSan -------------
# (float-cast-overflow too: GCC leaves it out of "undefined", and a double
# from input that does not fit an int is exactly what the readers must catch.)
# Everything is built again in $(SAN_B) with the sanitizers (gcc, as the
# normal build) and the whole suite is run on it; the tests run the programs
# of the build they belong to (GP_BUILD_DIR), so the sanitized ones.  Any
# report fails the run, also from a program a test runs and whose exit status
# it does not look at: the runtimes log into $(SAN_B)/sanitizer-logs/, one
# prefix per test binary, and tests/run-tests.sh counts every log as a
# failure (and prints it).  Leak detection is on.  (verify_asan_link_order=0:
# run-tests.sh runs each binary under stdbuf, whose LD_PRELOAD library comes
# before the ASan runtime; it only sets stdio buffering.)  SAN_EXTRA adds
# compiler flags (e.g. SAN_EXTRA=-Wno-error=... while a warning is fixed).
SAN_B      = build-san
SAN_CFLAGS = -O1 -g -fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer -fno-sanitize-recover=all
SAN_EXTRA  =
SAN_ASAN   = halt_on_error=1:abort_on_error=1:disable_coredump=1:detect_leaks=1:verify_asan_link_order=0
SAN_UBSAN  = halt_on_error=1:abort_on_error=1:disable_coredump=1:print_stacktrace=1
SAN_TEST_BINS = $(patsubst tests/%.c,$(SAN_B)/tests/%,$(TEST_SRC))

sanitize: sanitize-build
	@if grep -n '"build/' $(TEST_SRC) tests/*.h $(TEST_HELPERS) tests/helpers/*.h tests/tools/*.c; then \
	    echo 'sanitize: the tests above run build/... itself: write GP_BUILD_DIR "/granpack-solve" (and so on),' \
	         'so that the sanitized suite runs the sanitized programs' >&2; exit 1; fi
	@ASAN_OPTIONS=$(SAN_ASAN) UBSAN_OPTIONS=$(SAN_UBSAN) GP_SANITIZER_LOGS=$(abspath $(SAN_B))/sanitizer-logs \
	    GP_TEST_TIMES=1 tests/run-tests.sh $(SAN_TEST_BINS)

sanitize-build:
	+@$(MAKE) --no-print-directory B=$(SAN_B) CFLAGS='$(SAN_CFLAGS) $(SAN_EXTRA)' build-all

# --- Fuzzers: tests/fuzz/ ------------------------------------------------
# libFuzzer harnesses of the five readers of untrusted files, built with
# clang (the rest is gcc's): every library source again in $(F) with
# -fsanitize=fuzzer-no-link,address,undefined.  Seed corpora are made from
# the repository's files and from runs of the normal build
# (tests/fuzz/make-corpus.py into $(F)/seeds/).
#   make fuzz FUZZ_SECONDS=N [FUZZ_TARGETS=...]   each target N seconds
#   make fuzz-replay    every corpus input and every tests/fuzz/crashes/ file once
# See tests/fuzz/run.sh for where findings go.
FUZZ_CC      = clang
F            = build-fuzz
FUZZ_TARGETS = job campaign lammps_data checkpoint result
FUZZ_SECONDS = 60
FUZZ_SAN     = -fsanitize=address,undefined -fno-sanitize-recover=all
FUZZ_CFLAGS  = -O1 -g -fno-omit-frame-pointer $(FUZZ_SAN)
# No OpenMP (the readers are serial; clang's runtime is another library).
FUZZ_ALL_CFLAGS = $(STD) -Wall -Wextra -Wno-unknown-pragmas -Wno-source-uses-openmp $(FUZZ_CFLAGS) \
                  -fno-math-errno -ffp-contract=off $(PKG_CFLAGS) -Isolver -Ischeduler -I$(F)/gen -MMD -MP
FUZZ_KERNEL_FLAGS_scalar = -fno-vectorize -fno-slp-vectorize
FUZZ_KERNEL_FLAGS_avx2   = -mavx2
FUZZ_KERNEL_FLAGS_avx512 = -mavx512f -mavx512vl -mavx512dq
FUZZ_SOLVER_OBJ = $(patsubst %.c,$(F)/%.o,$(SOLVER_SRC)) $(patsubst %,$(F)/solver/kernels/pair_kernel_%.o,$(KERNEL_PATHS))
FUZZ_SCHED_OBJ  = $(patsubst %.c,$(F)/%.o,$(SCHED_SRC))
FUZZ_BINS       = $(patsubst %,$(F)/fuzz_%,$(FUZZ_TARGETS))
FUZZ_CKPT_JOBS  = $(sort $(wildcard tests/fuzz/checkpoint-jobs/*.json))

$(F)/solver/%.o: solver/%.c
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_ALL_CFLAGS) -fsanitize=fuzzer-no-link -c $< -o $@
$(F)/scheduler/%.o: scheduler/%.c
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_ALL_CFLAGS) -fsanitize=fuzzer-no-link -c $< -o $@
$(F)/solver/kernels/%.d: ;
$(F)/solver/kernels/pair_kernel_%.o: $(KERNEL_SRC)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_ALL_CFLAGS) -fsanitize=fuzzer-no-link $(FUZZ_KERNEL_FLAGS_$*) \
	    -DGP_PAIR_KERNEL=gp_pair_kernel_$* -c $< -o $@
# The harnesses themselves with -Werror.
$(F)/tests/fuzz/%.o: tests/fuzz/%.c $(F)/gen/checkpoint_jobs.h
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_ALL_CFLAGS) -Werror -fsanitize=fuzzer-no-link -c $< -o $@
# The jobs of fuzz_checkpoint, as C strings.
$(F)/gen/checkpoint_jobs.h: $(FUZZ_CKPT_JOBS)
	@mkdir -p $(dir $@)
	@{ echo '/* Generated from tests/fuzz/checkpoint-jobs/ by the Makefile. */'; \
	   echo 'static const char *const checkpoint_jobs[] = {'; \
	   for f in $^; do printf '    "'; sed 's/\\/\\\\/g; s/"/\\"/g' $$f | tr '\n\t' '  '; echo '",'; done; \
	   echo '};'; } >$@
$(F)/libgpsolver.a: $(FUZZ_SOLVER_OBJ)
	@rm -f $@; ar rcs $@ $^
$(F)/libgpsched.a: $(FUZZ_SCHED_OBJ)
	@rm -f $@; ar rcs $@ $^
$(F)/fuzz_%: $(F)/tests/fuzz/fuzz_%.o $(F)/libgpsched.a $(F)/libgpsolver.a
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer $^ $(PKG_LIBS) -lm -o $@

# Seeds from the repository and from runs of the normal build's programs.
$(F)/seeds/.made: tests/fuzz/make-corpus.py $(PROGRAMS) $(wildcard campaigns/*.json) $(FUZZ_CKPT_JOBS)
	@python3 tests/fuzz/make-corpus.py $(F)/seeds $(B)
	@touch $@

fuzz-build: $(FUZZ_BINS)
fuzz-corpus: $(F)/seeds/.made

fuzz: fuzz-build fuzz-corpus
	@tests/fuzz/run.sh fuzz $(FUZZ_SECONDS) $(F) $(FUZZ_TARGETS)

fuzz-replay: fuzz-build fuzz-corpus
	@tests/fuzz/run.sh replay $(F) $(FUZZ_TARGETS)

clean:
	rm -rf $(B) $(SAN_B) $(F)

-include $(shell find $(B) $(F) -name '*.d' 2>/dev/null)
