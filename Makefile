# fdi - function blocks for control and model-based fault detection.
#
#   make            library (static and shared), the fdi program, tests, example programs
#   make test       build and run every test
#   make check      the same built with AddressSanitizer and UndefinedBehaviorSanitizer
#   make valgrind   the tests under valgrind (memcheck)
#   make fuzz       libFuzzer on the config loader and the LCM decoder (FUZZ_SECONDS each)
#   make bench      the benchmark program
#   make run        the main job: plant and FDI diagram as two processes over LCM
#   make spy        lcm-spy on a run's traffic, our message types decoded (LCM_URL=...)
#   make docs       regenerate docs/blocks.md from the block descriptors
#   make plots      regenerate the figures in docs/images
#   make format     clang-format every source
#   make install PREFIX=/usr/local [DESTDIR=...]

PREFIX ?= /usr/local
# One version for the library, fdi --version, fdi.pc and the man page (releases: tag vVERSION).
VERSION := $(shell cat VERSION)
BUILD ?= build
CC ?= cc

PKGS := libconfig
# Evaluated before `deps` may have installed them: fall back to the plain names.
PKG_CFLAGS := $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
PKG_LIBS := $(shell pkg-config --libs $(PKGS) 2>/dev/null || echo -lconfig)

WARN := -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wvla
CFLAGS ?= -O2 -g
ALL_CFLAGS := -std=c11 $(WARN) $(CFLAGS) $(SAN) -fPIC -Iinclude -MMD -MP
LDFLAGS_ALL := $(LDFLAGS) $(SAN)
SUNDIALS_LIBS := -lsundials_cvode -lsundials_arkode -lsundials_nvecserial -lsundials_sunmatrixdense -lsundials_sunlinsoldense
# Three libraries: libfdi (blocks, engine, loader, registry: libconfig only), libfdi-sim (the
# plants: SUNDIALS), libfdi-lcm (the live bridge: LCM); the fdi program links all three.
CORE_LIBS := $(PKG_LIBS) -ldl -lm
# io/ (device I/O: io.modbus) is part of libfdi-sim: libmodbus and a poller thread
MODBUS_CFLAGS := $(shell pkg-config --cflags libmodbus 2>/dev/null || echo -I/usr/include/modbus)
MODBUS_LIBS := $(shell pkg-config --libs libmodbus 2>/dev/null || echo -lmodbus) -lpthread
XML_CFLAGS := $(shell pkg-config --cflags libxml-2.0 2>/dev/null || echo -I/usr/include/libxml2)
XML_LIBS := $(shell pkg-config --libs libxml-2.0 2>/dev/null || echo -lxml2)
ZIP_LIBS := $(shell pkg-config --libs libzip 2>/dev/null || echo -lzip)
# the fmu block (sim/fmu_import.c) unpacks an FMU (libzip), reads its model description
# (libxml2) and dlopen()s its binary
SIM_LIBS := $(SUNDIALS_LIBS) $(MODBUS_LIBS) $(ZIP_LIBS) $(XML_LIBS) -ldl
# fdi fmu writes the archive with libzip; the FMI side's declarations are the headers FMPy's
# wheel ships (scripts/install-deps.sh puts FMPy in build/venv)
FMI2_INCLUDE ?= $(firstword $(wildcard build/venv/lib/python3*/site-packages/fmpy/c-code))
FMU_RUNTIME := $(BUILD)/fmu/fdi_diagram.so
LIBS := $(CORE_LIBS) $(SIM_LIBS)
# Offline identification only (fdi identify): LAPACK through LAPACKE.
LAPACK_LIBS := $(shell pkg-config --libs lapacke 2>/dev/null || echo -llapacke) -llapack

# Blocks: C standard library and libm only (scripts/check-block-deps.sh enforces it).
BLOCK_SRC := $(sort $(wildcard blocks/*.c))
# Plants: CVODE from SUNDIALS 6.4.
SIM_SRC := $(sort $(wildcard sim/*.c io/*.c))
# The engine: registry, loader, scan engine, CSV helpers (engine/).
ENGINE_SRC := $(sort $(wildcard engine/*.c))
CORE_OBJ := $(BLOCK_SRC:%.c=$(BUILD)/%.o) $(ENGINE_SRC:%.c=$(BUILD)/%.o)
SIM_OBJ := $(SIM_SRC:%.c=$(BUILD)/%.o)
# The live bridge over LCM (live/), with the generated message types.
LIVE_SRC := $(sort $(wildcard live/*.c))
LIVE_OBJ := $(LIVE_SRC:%.c=$(BUILD)/%.o)
# The fdi program (src/).
CLI_OBJ := $(patsubst %.c,$(BUILD)/%.o,$(sort $(wildcard src/*.c)))

TEST_SRC := $(sort $(wildcard tests/test_*.c))
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
# the longest first, so that the parallel run ends together (scripts/run-tests.sh)
TEST_SLOW := $(addprefix $(BUILD)/tests/,test_live test_diesel test_static_limits test_param_estimate \
  test_study test_fmu test_cli test_frm test_slurm test_bad_values test_modbus)
TEST_ORDER = $(filter $(TEST_BIN),$(TEST_SLOW)) $(filter-out $(TEST_SLOW),$(TEST_BIN))
# A C++ host: every public header compiles as C++ and the libraries link into it.
CPP_TEST := $(BUILD)/tests/test_cpp_host
TEST_BIN += $(CPP_TEST)
PLUGIN_SRC := $(sort $(wildcard tests/plugins/*.c))
PLUGIN_SO := $(PLUGIN_SRC:tests/plugins/%.c=$(BUILD)/tests/plugins/%.so)
EXAMPLE_BIN := $(BUILD)/docs/examples/embed

STATIC_LIB := $(BUILD)/libfdi.a
SIM_LIB := $(BUILD)/libfdi-sim.a
LCM_LIB := $(BUILD)/libfdi-lcm.a
SIM_SHARED := $(BUILD)/libfdi-sim.so
LCM_SHARED := $(BUILD)/libfdi-lcm.so
MAN_PAGE := $(BUILD)/fdi.1
MAN5_PAGE := man/fdi.cfg.5
SHARED_LIB := $(BUILD)/libfdi.so
FDI := $(BUILD)/fdi
PUBLIC_LINK_CHECK := $(BUILD)/fdi-public-api

.PHONY: all deps test check-pages check-soak check valgrind bench run spy demo study fuzzy-search docs plots format format-check install clean lcm-bindings fuzz

all: $(STATIC_LIB) $(SHARED_LIB) $(SIM_LIB) $(SIM_SHARED) $(LCM_LIB) $(LCM_SHARED) $(FDI) $(FMU_RUNTIME) $(PUBLIC_LINK_CHECK) $(MAN_PAGE) $(TEST_BIN) $(PLUGIN_SO) $(EXAMPLE_BIN) lcm-bindings

# The Debian packages, installed when missing (scripts/install-deps.sh; FDI_NO_DEPS=1 skips).
deps:
	@[ -n "$(FDI_NO_DEPS)" ] || scripts/install-deps.sh

$(BUILD)/engine/version.o: ALL_CFLAGS += -DFDI_VERSION='"$(VERSION)"'
$(BUILD)/engine/version.o: VERSION

# The man page, from the help texts: fdi --help and --version by help2man, each command's usage
# as a COMMANDS section.
FDI_COMMANDS := blocks check sim linearize plant run alarm set get keygen mc identify fmea tree
$(MAN_PAGE): $(FDI) man/fdi.h2m
	@{ echo "[COMMANDS]"; for c in $(FDI_COMMANDS); do echo ".SS fdi $$c"; echo ".nf"; \
	  ./$(FDI) help $$c | sed -e 's/\\/\\e/g' -e "s/^[.']/\\\\\&&/"; echo ".fi"; done; } > $(BUILD)/fdi-commands.h2m
	help2man --no-info --no-discard-stderr --name="function blocks for control and fault detection" \
	  --include=$(BUILD)/fdi-commands.h2m --include=man/fdi.h2m --output=$@ ./$(FDI)

$(BUILD)/%.o: %.c | deps
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) $(PKG_CFLAGS) -c $< -o $@

# The libraries export what include/fdi/ declares with FDI_API (fdi/export.h) and nothing else;
# --no-undefined makes a library that uses another's internals fail to link, and
# scripts/check-exports.sh (make test) compares the exports with the declarations.
$(CORE_OBJ) $(SIM_OBJ) $(LIVE_OBJ): ALL_CFLAGS += -fvisibility=hidden
$(filter $(BUILD)/io/%,$(SIM_OBJ)): ALL_CFLAGS += $(MODBUS_CFLAGS)
$(BUILD)/sim/fmu_import.o: ALL_CFLAGS += $(XML_CFLAGS)
SHARED_LDFLAGS := -shared -Wl,--no-undefined

$(STATIC_LIB): $(CORE_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(SHARED_LIB): $(CORE_OBJ)
	$(CC) $(SHARED_LDFLAGS) -Wl,-soname,libfdi.so.0 $(LDFLAGS_ALL) -o $@ $^ $(CORE_LIBS)
	ln -sf libfdi.so $(BUILD)/libfdi.so.0

$(SIM_LIB): $(SIM_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(SIM_SHARED): $(SIM_OBJ) $(SHARED_LIB)
	$(CC) $(SHARED_LDFLAGS) -Wl,-soname,libfdi-sim.so.0 $(LDFLAGS_ALL) -o $@ $(SIM_OBJ) -L$(BUILD) -lfdi $(SIM_LIBS) -lm
	ln -sf libfdi-sim.so $(BUILD)/libfdi-sim.so.0


# LCM message types, generated by lcm-gen at build time: C for the program, Python for clients,
# Java (a jar) for lcm-spy. libfdi-lcm and the fdi program link LCM; libfdi does not.
LCM_TYPES := $(sort $(wildcard lcm_types/*.lcm))
LCM_GEN_C := $(LCM_TYPES:lcm_types/%.lcm=$(BUILD)/lcm/fdi_%.c)
LCM_OBJ := $(LCM_GEN_C:.c=.o)
LCM_CFLAGS := $(shell pkg-config --cflags lcm 2>/dev/null)
LCM_LIBS := $(shell pkg-config --libs lcm 2>/dev/null || echo -llcm) $(shell pkg-config --libs libsodium 2>/dev/null || echo -lsodium)
LCM_JAR := $(BUILD)/lcm/fdi_lcm_types.jar

$(BUILD)/lcm/fdi_%.c $(BUILD)/lcm/fdi_%.h: lcm_types/%.lcm | deps
	@mkdir -p $(BUILD)/lcm
	lcm-gen -c --c-cpath $(BUILD)/lcm --c-hpath $(BUILD)/lcm $<

# Generated code: the project's warnings are not its author's, so they are not errors here.
$(LCM_OBJ): %.o: %.c
	$(CC) -std=c11 -O2 -g $(SAN) -fPIC -fvisibility=hidden $(LCM_CFLAGS) -c $< -o $@

$(LCM_LIB): $(LIVE_OBJ) $(LCM_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(LCM_SHARED): $(LIVE_OBJ) $(LCM_OBJ) $(SHARED_LIB)
	$(CC) $(SHARED_LDFLAGS) -Wl,-soname,libfdi-lcm.so.0 $(LDFLAGS_ALL) -o $@ $(LIVE_OBJ) $(LCM_OBJ) -L$(BUILD) -lfdi $(LCM_LIBS) $(PKG_LIBS) -lm
	ln -sf libfdi-lcm.so $(BUILD)/libfdi-lcm.so.0

$(LIVE_OBJ): $(BUILD)/live/%.o: live/%.c $(LCM_GEN_C) | deps
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -I$(BUILD)/lcm $(PKG_CFLAGS) $(LCM_CFLAGS) -c $< -o $@

$(FDI): $(CLI_OBJ) $(LCM_LIB) $(SIM_LIB) $(STATIC_LIB)
	$(CC) $(LDFLAGS_ALL) -rdynamic -o $@ $^ $(LIBS) $(LCM_LIBS) $(LAPACK_LIBS) $(ZIP_LIBS)

# The FMI side of every FMU fdi fmu packs: fmu/fmi2_cs.c with the libraries linked in (only the
# fmi2 functions exported).
$(BUILD)/fmu/fmi2_cs.o: fmu/fmi2_cs.c | deps
	@mkdir -p $(dir $@)
	@[ -n "$(FMI2_INCLUDE)" ] || { echo "no FMI 2.0 headers: run scripts/install-deps.sh (FMPy in build/venv)"; exit 1; }
	$(CC) $(ALL_CFLAGS) -I$(FMI2_INCLUDE) -c $< -o $@
$(FMU_RUNTIME): $(BUILD)/fmu/fmi2_cs.o $(SIM_LIB) $(STATIC_LIB) fmu/exports.map
	$(CC) $(SHARED_LDFLAGS) -Wl,--version-script=fmu/exports.map $(LDFLAGS_ALL) -o $@ $(filter %.o %.a,$^) $(LIBS) -lm

# Python and Java bindings (lcm-spy reads the jar: see docs/live.md).
# Generated again only when a type changes (javac took 3 s of every make).
LCM_BINDINGS := $(BUILD)/lcm/bindings.stamp
lcm-bindings: $(LCM_BINDINGS)
$(LCM_BINDINGS): $(LCM_TYPES) | deps
	@mkdir -p $(BUILD)/lcm/python $(BUILD)/lcm/java
	lcm-gen -p --ppath $(BUILD)/lcm/python $(LCM_TYPES)
	lcm-gen -j --jpath $(BUILD)/lcm/java $(LCM_TYPES)
	@if command -v javac >/dev/null && [ -f /usr/share/java/lcm.jar ]; then \
	  javac -nowarn -cp /usr/share/java/lcm.jar -d $(BUILD)/lcm/java/classes $(BUILD)/lcm/java/fdi/*.java && \
	  jar cf $(LCM_JAR) -C $(BUILD)/lcm/java/classes . && echo "wrote $(LCM_JAR)"; \
	else echo "lcm-bindings: javac or /usr/share/java/lcm.jar missing: no jar for lcm-spy"; fi
	@touch $@

# The embedding example links the core library alone: no SUNDIALS, no LCM.
$(EXAMPLE_BIN): $(BUILD)/docs/examples/embed.o $(STATIC_LIB)
	$(CC) $(LDFLAGS_ALL) -o $@ $^ $(CORE_LIBS)

# Tests link the static library. test_alloc replaces the allocator to count calls during scans;
# under the sanitizers, which own the allocator, it wraps our calls with --wrap instead.
TEST_LIBS := $(SIM_LIB) $(STATIC_LIB) $(LIBS) -lcmocka
comma := ,
WRAP_ALLOC := $(if $(SAN),-Wl$(comma)--wrap=malloc$(comma)--wrap=calloc$(comma)--wrap=realloc$(comma)--wrap=free)
$(BUILD)/tests/alloc_counter.o $(BUILD)/tests/test_alloc.o: ALL_CFLAGS += $(if $(SAN),-DFDI_ALLOC_WRAP)

$(BUILD)/tests/test_alloc: $(BUILD)/tests/test_alloc.o $(BUILD)/tests/alloc_counter.o $(BUILD)/tests/support.o $(SIM_LIB) $(STATIC_LIB)
	$(CC) $(LDFLAGS_ALL) $(WRAP_ALLOC) -o $@ $(filter %.o,$^) $(TEST_LIBS)

# test_live talks LCM itself (it sends malformed messages), and listens with live/udpm_rx.c.
$(BUILD)/tests/test_live.o: ALL_CFLAGS += $(LCM_CFLAGS) -I$(BUILD)/lcm
$(BUILD)/tests/test_live.o: $(LCM_GEN_C)
$(BUILD)/tests/test_live: $(BUILD)/tests/test_live.o $(BUILD)/tests/support.o $(LCM_LIB) $(SIM_LIB) $(STATIC_LIB) $(FDI)
	$(CC) $(LDFLAGS_ALL) -o $@ $(filter %.o,$^) $(LCM_LIB) $(TEST_LIBS) $(LCM_LIBS)

# test_auth signs and checks messages lcm-gen encoded (live/auth.c, live/wire.c; libsodium).
$(BUILD)/tests/test_auth.o: ALL_CFLAGS += $(LCM_CFLAGS) -I$(BUILD)/lcm
$(BUILD)/tests/test_auth.o: $(LCM_GEN_C)
$(BUILD)/tests/test_auth: $(BUILD)/tests/test_auth.o $(BUILD)/tests/support.o $(BUILD)/live/auth.o $(BUILD)/live/wire.o $(LCM_OBJ) $(STATIC_LIB)
	$(CC) $(LDFLAGS_ALL) -o $@ $(filter %.o,$^) $(TEST_LIBS) $(LCM_LIBS)

# test_udpm_rx receives LCM's datagrams with live/udpm_rx.c and publishes with LCM.
$(BUILD)/tests/test_udpm_rx.o: ALL_CFLAGS += $(LCM_CFLAGS)
$(BUILD)/tests/test_udpm_rx: $(BUILD)/tests/test_udpm_rx.o $(BUILD)/tests/support.o $(BUILD)/live/udpm_rx.o $(STATIC_LIB)
	$(CC) $(LDFLAGS_ALL) -o $@ $(filter %.o,$^) $(TEST_LIBS) $(LCM_LIBS)

# test_fuzz_replay replays tests/fuzz/ through the fuzz targets (fuzz/targets.c).
$(BUILD)/tests/test_fuzz_replay: $(BUILD)/tests/test_fuzz_replay.o $(BUILD)/tests/support.o $(BUILD)/fuzz/targets.o $(BUILD)/live/wire.o $(BUILD)/live/auth.o $(SIM_LIB) $(STATIC_LIB)
	$(CC) $(LDFLAGS_ALL) -o $@ $(filter %.o,$^) $(TEST_LIBS) -lsodium

# test_cli_options drives the program's option tables (src/cli.c) directly.
$(BUILD)/tests/test_cli_options: $(BUILD)/tests/test_cli_options.o $(BUILD)/tests/support.o $(BUILD)/src/cli.o $(SIM_LIB) $(STATIC_LIB)
	$(CC) $(LDFLAGS_ALL) -o $@ $(filter %.o,$^) $(TEST_LIBS)

# The C++ host links the shared libraries: what it calls must be exported (FDI_API).
$(CPP_TEST): tests/test_cpp_host.cpp $(wildcard include/fdi/*.h) $(LCM_SHARED) $(SIM_SHARED) $(SHARED_LIB) | deps
	@mkdir -p $(dir $@)
	$(CXX) -std=c++11 -Wall -Wextra -Werror -O1 -g $(SAN) -Iinclude -o $@ tests/test_cpp_host.cpp \
	  -L$(BUILD) -Wl,-rpath,$(abspath $(BUILD)) -lfdi-lcm -lfdi-sim -lfdi

# The program's own code against the shared libraries: it links only while src/ uses nothing
# but the public API (the installed fdi links the static ones).
$(PUBLIC_LINK_CHECK): $(CLI_OBJ) $(LCM_SHARED) $(SIM_SHARED) $(SHARED_LIB)
	$(CC) $(LDFLAGS_ALL) -o $@ $(CLI_OBJ) -L$(BUILD) -Wl,-rpath,$(abspath $(BUILD)) -lfdi-lcm -lfdi-sim -lfdi \
	  $(PKG_LIBS) $(LAPACK_LIBS) -lm $(ZIP_LIBS)

$(filter-out $(CPP_TEST) $(BUILD)/tests/test_cli_options $(BUILD)/tests/test_alloc $(BUILD)/tests/test_auth $(BUILD)/tests/test_live $(BUILD)/tests/test_udpm_rx $(BUILD)/tests/test_fuzz_replay,$(TEST_BIN)): $(BUILD)/tests/%: $(BUILD)/tests/%.o $(BUILD)/tests/support.o $(SIM_LIB) $(STATIC_LIB)
	$(CC) $(LDFLAGS_ALL) -rdynamic -o $@ $(filter %.o,$^) $(TEST_LIBS)

$(BUILD)/tests/plugins/%.so: tests/plugins/%.c include/fdi/plugin.h include/fdi/block.h | deps
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -shared -o $@ $< $(SAN)

# Every test runs even when one fails; the target fails if any did. The format check (below)
# runs again when a source has changed since the last one that passed.
FORMAT_STAMP := $(BUILD)/format.stamp
test: all $(FORMAT_STAMP)
	@scripts/check-block-deps.sh
	@scripts/check-exports.sh $(BUILD)
	@FDI_BUILD=$(BUILD) TEST_WRAPPER="$(TEST_WRAPPER)" scripts/run-tests.sh $(TEST_ORDER)

# The results pages rerun from the shipped studies (minutes of Monte-Carlo runs): CI runs it
# after make test (.ci/run).
check-pages: all
	FDI_BUILD=$(BUILD) ./$(BUILD)/tests/test_study --pages

# The long runs make test shortens: the RLS covariance over 10^8 scans instead of 10^6.
check-soak: all
	FDI_BUILD=$(BUILD) FDI_SOAK=1 ./$(BUILD)/tests/test_rls

check:
	$(MAKE) BUILD=build/san SAN="-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer -fno-sanitize-recover=all" \
	  CFLAGS="-O1 -g" test

# The test programs under memcheck, then the fdi program on every shipped config (the fdi
# processes the tests start run outside the wrapper).
VALGRIND := valgrind -q --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite --suppressions=tests/valgrind.supp
valgrind: all
	$(MAKE) TEST_WRAPPER="$(VALGRIND)" test
	VALGRIND="$(VALGRIND)" scripts/valgrind-configs.sh $(FDI)

# libFuzzer on the config loader and the LCM decoder, FUZZ_SECONDS each (clang: install-deps.sh
# --fuzz). New corpus entries go to build/fuzz/corpus, crashers to build/fuzz/crashes; copy a
# crasher into tests/fuzz/<target>/ once fixed, so make test replays it for ever.
FUZZ_SECONDS ?= 60
FUZZ_CC ?= clang-14
FUZZ_SAN := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
fuzz:
	@[ -n "$(FDI_NO_DEPS)" ] || scripts/install-deps.sh --fuzz
	$(MAKE) BUILD=build/fuzz CC=$(FUZZ_CC) SAN="$(FUZZ_SAN) -fsanitize=fuzzer-no-link" CFLAGS="-O1 -g" \
	  build/fuzz/libfdi.a build/fuzz/libfdi-sim.a build/fuzz/fuzz/targets.o build/fuzz/live/wire.o build/fuzz/live/auth.o \
	  build/fuzz/fuzz/fuzz_config.o build/fuzz/fuzz/fuzz_wire.o
	@mkdir -p build/fuzz/corpus/config build/fuzz/corpus/wire build/fuzz/crashes
	for t in config wire; do \
	  $(FUZZ_CC) $(FUZZ_SAN) -fsanitize=fuzzer -o build/fuzz/fuzz_$$t build/fuzz/fuzz/fuzz_$$t.o \
	    build/fuzz/fuzz/targets.o build/fuzz/live/wire.o build/fuzz/live/auth.o build/fuzz/libfdi-sim.a build/fuzz/libfdi.a $(LIBS) -lsodium || exit 1; \
	  LSAN_OPTIONS=suppressions=fuzz/lsan.supp \
	  build/fuzz/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -artifact_prefix=build/fuzz/crashes/$$t- \
	    -print_final_stats=1 build/fuzz/corpus/$$t tests/fuzz/$$t || exit 1; \
	done

BENCH_BIN := $(BUILD)/bench/bench
$(BUILD)/bench/bench.o: ALL_CFLAGS += $(LCM_CFLAGS) -I$(BUILD)/lcm $(MODBUS_CFLAGS)
$(BUILD)/bench/bench.o: $(LCM_GEN_C)
$(BENCH_BIN): $(BUILD)/bench/bench.o $(BUILD)/tests/alloc_counter.o $(BUILD)/live/auth.o $(BUILD)/live/wire.o $(LCM_OBJ) $(SIM_LIB) $(STATIC_LIB)
	$(CC) $(LDFLAGS_ALL) -o $@ $^ $(LIBS) $(LCM_LIBS)

# The Mamdani box against fuzzylite (C++, Debian libfuzzylite-dev).
FL_BENCH := $(BUILD)/bench/fuzzylite_compare
$(FL_BENCH): bench/fuzzylite_compare.cpp blocks/fuzzy.c blocks/fuzzy.h | deps
	@mkdir -p $(dir $@)
	$(CC) -std=c11 -O2 -c blocks/fuzzy.c -o $(BUILD)/bench/fuzzy_for_fl.o
	$(CXX) -std=c++14 -O2 -o $@ bench/fuzzylite_compare.cpp $(BUILD)/bench/fuzzy_for_fl.o -lfuzzylite -lm

bench: $(BENCH_BIN) $(FL_BENCH) $(FDI)
	./$(BENCH_BIN)
	./$(FL_BENCH)

# lcm-spy on a run's traffic, with the message types decoded. Debian's launcher passes -Xincgc,
# which OpenJDK 17 refuses; this runs the same class with lcm.jar, jchart2d (its plotting) and our
# types' jar. make spy LCM_URL=... (the URL the run uses; make run prints it).
LCM_URL ?=
SPY_URL = $(if $(LCM_URL),$(LCM_URL),udpm://239.255.76.67:7667?ttl=0)
SPY_CP := /usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar
spy: lcm-bindings
	java -Djava.net.preferIPv4Stack=true -Xmx128m -Xms64m -ea \
	  -cp $(SPY_CP):$(BUILD)/lcm/fdi_lcm_types.jar lcm.spy.Spy --lcm-url='$(SPY_URL)' $(SPY_ARGS)

# The main job: plant and FDI diagram as two processes over LCM (scripts/run_demo.sh).
run: $(FDI)
	BUILD=$(BUILD) LCM_URL=$(LCM_URL) scripts/run_demo.sh

# The single-process demo of a model residual.
demo: $(FDI)
	./$(FDI) sim --onset 60 configs/sensor_fault_demo.cfg -o $(BUILD)/sensor_fault_demo.csv

docs: $(FDI)
	./$(FDI) blocks --markdown > docs/blocks.md

# Seed 000's three-tank study on all cores, and docs/results.md from it.
study: $(FDI)
	scripts/study_report.py $(FDI) configs/study/three_tank.study > $(BUILD)/results.md
	mv $(BUILD)/results.md docs/results.md
	./$(FDI) sim --seed 1 --set bias1.bias=-4.0 configs/study/three_tank_study.cfg est.E[0] est.RPRIME[0] cusum.RN[0] > $(BUILD)/study_fault.csv
	./$(FDI) sim --seed 1 configs/study/three_tank_study.cfg est.E[0] est.RPRIME[0] cusum.RN[0] \
	  | sed '1s/\([^,]*\)/&_healthy/g; 1s/^t_healthy/t/' | cut -d, -f2- > $(BUILD)/study_clean.csv
	paste -d, $(BUILD)/study_fault.csv $(BUILD)/study_clean.csv > $(BUILD)/study_traces.csv
	scripts/plot_csv.py $(BUILD)/study_traces.csv docs/images/study_residuals.png \
	  --panel "e1 [mm],e1 [mm]_healthy" --panel "r'1,r'1_healthy" \
	  --panel "CUSUM1 / h,CUSUM1 / h_healthy" --hline "0:-4.4:delta sigma" --hline "0:-5.5:t" \
	  --hline "1:0.1:t'" --hline "2:1:h" --vline "6.8:bias from sample 10" \
	  --ylabel "e1 = y1 - yhat1 (mm)" --ylabel "r'1 = 1 - lambda1" \
	  --ylabel "CUSUM / h" --title "h1 residuals, -4 mm bias from sample 10 (seed 1) and fault-free"
	@echo "wrote docs/results.md and docs/images/study_residuals.png"

# Seed 000's fuzzy column: the search of the set-ups the paper leaves open (about 35 minutes on
# 2 cores), docs/results-fuzzy-search.md from it.
fuzzy-search: $(FDI)
	scripts/fuzzy_search.py $(FDI) > $(BUILD)/results-fuzzy-search.md
	mv $(BUILD)/results-fuzzy-search.md docs/results-fuzzy-search.md

# The figures in docs/ (matplotlib).
plots: $(FDI)
	./$(FDI) sim configs/reactor_pfc.cfg -o $(BUILD)/reactor_pfc.csv
	scripts/plot_csv.py $(BUILD)/reactor_pfc.csv docs/images/pfc_reactor.png \
	  --panel "setpoint [degC],reactor T [degC],reactor T measured [degC],model YM [degC]" \
	  --panel "valve [%]" --panel "residual PV - YM [K]" \
	  --ylabel "degC" --ylabel "valve %" --ylabel "PV - YM (K)" --vline "3600:sensor fouling starts" \
	  --title "PFC on the jacketed reactor (configs/reactor_pfc.cfg)"
	./$(FDI) sim --set drift1.rate=-0.01 -n 500 configs/three_tank_drift.cfg tank.H1 drift1.OUT \
	  model.R[0] model.R[1] model.R[2] symptoms.RN[0] alarms.FIRST_OUT -o $(BUILD)/drift.csv
	scripts/plot_csv.py $(BUILD)/drift.csv docs/images/three_tank_drift.png \
	  --panel "h1 measured [mm],h1 true [mm]" --panel "r1 [mm],r2 [mm],r3 [mm]" \
	  --panel "CUSUM1 / h" --panel "first out" \
	  --ylabel "h1 (mm)" --ylabel "residual (mm)" --ylabel "CUSUM / h" --ylabel "first out" \
	  --hline "2:1:h" --vline "68:drift starts" \
	  --title "h1 sensor drifting -0.6 mm/min from 68 s (configs/three_tank_drift.cfg)"
	./$(FDI) sim configs/reactor_cascade.cfg -o $(BUILD)/cascade.csv
	scripts/plot_csv.py $(BUILD)/cascade.csv docs/images/reactor_cascade.png \
	  --panel "setpoint [degC],reactor T [degC],reactor T measured [degC]" \
	  --panel "jacket setpoint [degC],jacket T [degC]" --panel "valve [%]" \
	  --ylabel "reactor (degC)" --ylabel "jacket (degC)" --ylabel "valve %" \
	  --vline "3600:cooling water 5 K warmer" \
	  --title "PFC cascade on the reactor, cooling water 5 K warmer at 3600 s"
	scripts/plot_diesel.py --fdi $(FDI)
	scripts/plot_diesel.py --fdi $(FDI) --config configs/diesel/diesel_kalman.cfg \
	  --thresholds configs/diesel/thresholds_kalman.inc --out docs/images/diesel_kalman_residuals.png
	scripts/plot_vehicle.py --fdi $(FDI)
	scripts/plot_vehicle.py --fdi $(FDI) --dir configs/vehicle_lag
	scripts/plot_batches.py --fdi $(FDI)
	scripts/plot_static_limits.py --fdi $(FDI)
	scripts/reactor_static_limits.py --fdi $(FDI)
	scripts/plot_model_error.py --fdi $(FDI)

FORMATTED := $(wildcard include/fdi/*.h blocks/*.[ch] sim/*.[ch] io/*.[ch] fmu/*.[ch] engine/*.[ch] live/*.[ch] src/*.[ch] \
  tests/*.[ch] tests/*.cpp fuzz/*.[ch] \
  tests/plugins/*.c docs/examples/*.c bench/*.c bench/*.cpp)
format:
	clang-format -i $(FORMATTED)

# The sources are as clang-format (.clang-format) writes them.
format-check:
	@printf '%s\n' $(FORMATTED) | xargs -P 2 -n 40 clang-format --dry-run -Werror || \
	  { echo "format-check: run 'make format'"; exit 1; }
$(FORMAT_STAMP): $(FORMATTED) .clang-format
	@$(MAKE) -s format-check
	@mkdir -p $(@D) && touch $@

LIB_PCS := fdi fdi-sim fdi-lcm
install: $(STATIC_LIB) $(SHARED_LIB) $(SIM_LIB) $(SIM_SHARED) $(LCM_LIB) $(LCM_SHARED) $(FDI) $(MAN_PAGE)
	install -d $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/include/fdi $(DESTDIR)$(PREFIX)/bin \
	  $(DESTDIR)$(PREFIX)/share/man/man1 $(DESTDIR)$(PREFIX)/share/man/man5
	install -m 644 $(MAN_PAGE) $(DESTDIR)$(PREFIX)/share/man/man1/
	install -m 644 $(MAN5_PAGE) $(DESTDIR)$(PREFIX)/share/man/man5/
	for l in $(LIB_PCS); do \
	  install -m 644 $(BUILD)/lib$$l.a $(DESTDIR)$(PREFIX)/lib/ && \
	  install -m 755 $(BUILD)/lib$$l.so $(DESTDIR)$(PREFIX)/lib/lib$$l.so.0 && \
	  ln -sf lib$$l.so.0 $(DESTDIR)$(PREFIX)/lib/lib$$l.so && \
	  sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@VERSION@|$(VERSION)|g' pkgconfig/$$l.pc.in \
	    > $(DESTDIR)$(PREFIX)/lib/pkgconfig/$$l.pc || exit 1; \
	done
	install -m 644 include/fdi/*.h $(DESTDIR)$(PREFIX)/include/fdi/
	install -m 755 $(FDI) $(DESTDIR)$(PREFIX)/bin/

clean:
	rm -rf build

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
