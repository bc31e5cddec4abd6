# The front door: make setup, make, make test, make demo, make paper, make sweep, make bench.
# See README.md. Everything builds into build/; nothing generated is committed.

BUILD     := build
# REAL=q16: the ZMP compensator and the touchdown impedance law in Q16.16
# (firmware/core/qreal.h), the whole build beside the float one.
REAL      ?= float
ifeq ($(REAL),q16)
BUILD     := build/q16
REAL_DEF  := -DREAL_Q16
else ifneq ($(REAL),float)
$(error REAL must be float or q16, got '$(REAL)')
endif
# SAN=1: the host binaries under AddressSanitizer and UndefinedBehaviorSanitizer,
# the whole build beside the plain one (build/asan/; make sanitize).
SAN_FLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
ifeq ($(SAN),1)
BUILD     := build/asan
override CC  := $(CC) $(SAN_FLAGS)
override CXX := $(CXX) $(SAN_FLAGS)
endif
GEN       := $(BUILD)/gen
VENV      := .venv
PY        := $(VENV)/bin/python
HIL       := $(VENV)/bin/biped-hil
DBC       := protocol/biped.dbc

CC        ?= cc
CXX       ?= c++
# No -march=native: the same binaries run on the host and in the VM's
# baseline x86-64 CPU and must give the same floating-point results.
OPT       := -O2 -g -fno-fast-math -ffp-contract=off $(REAL_DEF)
# Header dependencies are tracked by the compiler (-MMD), not by hand.
DEPFLAGS  := -MMD -MP
CFLAGS_COMMON := -std=c11 $(OPT) $(DEPFLAGS) -Wall -Wextra -Werror
# firmware/core is the code that would run on a Cortex-M4F.
CFLAGS_CORE   := $(CFLAGS_COMMON) -Wdouble-promotion -Wconversion -Wshadow -Wstrict-prototypes \
                 -ffreestanding -fno-builtin-malloc
CFLAGS_GEN    := -std=c11 $(OPT) $(DEPFLAGS) -Wall
CXXFLAGS      := -std=c++17 $(OPT) $(DEPFLAGS) -Wall -Wextra -Werror $(shell pkg-config --cflags ode eigen3 2>/dev/null)
LDLIBS_SIM    := $(shell pkg-config --libs ode 2>/dev/null) -lm

INC := -Iprotocol -I$(GEN) -Ifirmware/core -Ifirmware/app -Ifirmware/port -Itools/hil

CORE_SRC := $(wildcard firmware/core/*.c)
APP_SRC  := $(wildcard firmware/app/*.c)
PORT_SRC := $(wildcard firmware/port/*.c)
PLANT_SRC := $(wildcard sim/plant/*.cpp)
DEV_SRC  := $(wildcard sim/devices/*.cpp)

CORE_OBJ := $(patsubst %.c,$(BUILD)/obj/%.o,$(CORE_SRC))
APP_OBJ  := $(patsubst %.c,$(BUILD)/obj/%.o,$(APP_SRC))
PORT_OBJ := $(patsubst %.c,$(BUILD)/obj/%.o,$(PORT_SRC))
PROTO_OBJ := $(BUILD)/obj/gen/biped.o $(BUILD)/obj/protocol/e2e.o $(BUILD)/obj/protocol/cmac.o
PLANT_OBJ := $(patsubst %.cpp,$(BUILD)/obj/%.o,$(PLANT_SRC))
DEV_OBJ  := $(patsubst %.cpp,$(BUILD)/obj/%.o,$(DEV_SRC))

BINARIES := $(BUILD)/biped-fw $(BUILD)/biped-sim $(BUILD)/biped-inproc $(BUILD)/codec-check $(BUILD)/format-check \
            $(BUILD)/libfwapp.so $(BUILD)/pad-rig $(BUILD)/plant-bench $(BUILD)/dyn-probe \
            $(BUILD)/walk-cost $(BUILD)/can-uart-bridge $(BUILD)/biped-gateway $(BUILD)/param-table

.PHONY: all setup vcan test test-host test-hil demo paper sweep tradeoff bench firmware q16 audit fuzz guard params clean help \
        sanitize san-flags loss soak
all: $(BINARIES)

help:
	@echo "make setup   install system packages, .venv and the VM kernel (idempotent)"
	@echo "make         build build/biped-fw, build/biped-sim, build/biped-inproc"
	@echo "make test    every test; HIL tests over vcan (in one VM boot where the host has no CAN)"
	@echo "make demo    the headline HIL session: +20 N with and without compensation over SocketCAN (out/demo)"
	@echo "make paper   the paper's cases over SocketCAN, Figures 4-9 and a report (out/paper/report.md)"
	@echo "make sweep   the push-recovery sweep, in-process over the cores (out/sweep)"
	@echo "make tradeoff the paper's four push outcomes over a grid of base impedances (out/tradeoff)"
	@echo "make bench   benchmark report (build/bench/report.md)"
	@echo "make firmware the node for a Cortex-M4F (QEMU mps2-an386): build/m4/biped-fw.elf, .bin, .map, size.txt, budget.txt (flash, RAM, stack)"
	@echo "make q16     the Q16.16 build of the compensator and touchdown law, beside the float one (build/q16/;"
	@echo "             make firmware REAL=q16 for its ELF, build/q16/m4/)"
	@echo "make fuzz    the receive path (SECONDS, default 60, in FUZZ_JOBS processes, default 1) and the file"
	@echo "             parsers (PARSE_SECONDS, default 60) under libFuzzer + ASan/UBSan: build/fuzz/report.md"
	@echo "make audit   the range audit of the core's state and outputs, for fixed point (out/audit)"
	@echo "make sanitize the host binaries under ASan and UBSan (build/asan/), which make test runs"
	@echo "make loss    the largest random feedback loss the walk survives (out/loss/report.md)"
	@echo "make soak    N (default 200) in-process sessions with random faults, each checked (build/soak/report.md)"
	@echo "make params  the core's parameter tables (default, unit, range, reason) -> build/params.md"
	@echo "make guard   REF=rev (default HEAD): truth.csv and bus.log of every scenario, this tree against REF,"
	@echo "             byte for byte, float and Q16.16: the check that a refactor kept behaviour"
	@echo "make vcan    create vcan0 (CAN FD) on a host with the vcan module"
	@echo "make clean   remove build/"

PYTHON ?= python3
setup:
	@PYTHON=$(PYTHON) bash tools/setup.sh

vcan:
	@bash tools/make_vcan.sh

$(PY):
	@echo "missing $(VENV): run 'make setup' first" >&2; exit 1

$(GEN)/biped.c $(GEN)/biped.h $(GEN)/biped_limits.h: $(DBC) tools/codegen/gen_codec_table.py | $(PY)
	@mkdir -p $(GEN)
	$(PY) -m cantools generate_c_source --use-round --database-name biped -o $(GEN) $(DBC)
	$(PY) tools/codegen/gen_codec_table.py $(DBC) $(GEN)

$(GEN)/codec_table.c: $(GEN)/biped.c

$(BUILD)/obj/gen/biped.o: $(GEN)/biped.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_GEN) -I$(GEN) -c $< -o $@

$(BUILD)/obj/gen/codec_table.o: $(GEN)/codec_table.c $(GEN)/biped.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_GEN) -I$(GEN) -Iprotocol -Itools/codegen -c $< -o $@

$(BUILD)/obj/protocol/%.o: protocol/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_COMMON) -Ifirmware/app -c $< -o $@

$(BUILD)/obj/firmware/core/%.o: firmware/core/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_CORE) -Ifirmware/core -c $< -o $@

$(BUILD)/obj/firmware/app/%.o: firmware/app/%.c $(GEN)/biped.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_COMMON) $(INC) -c $< -o $@

$(BUILD)/obj/firmware/port/%.o: firmware/port/%.c $(GEN)/biped.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_COMMON) $(INC) -c $< -o $@

$(BUILD)/obj/sim/%.o: sim/%.cpp $(GEN)/biped.h
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -Isim -Iprotocol -I$(GEN) -c $< -o $@

$(BUILD)/obj/tools/%.o: tools/%.cpp $(GEN)/biped.h
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -Isim $(INC) -c $< -o $@

$(BUILD)/biped-fw: $(CORE_OBJ) $(APP_OBJ) $(PORT_OBJ) $(PROTO_OBJ)
	$(CC) -o $@ $^ -lm

SIM_MAIN_OBJ := $(BUILD)/obj/sim/main_sim.o
$(BUILD)/pad-rig: $(BUILD)/obj/sim/rig/pad_rig.o $(BUILD)/obj/sim/plant/pad_contact.o
	$(CXX) -o $@ $^ $(LDLIBS_SIM)

$(BUILD)/plant-bench: $(BUILD)/obj/tools/bench/plant_bench.o $(PLANT_OBJ)
	$(CXX) -o $@ $^ $(LDLIBS_SIM)
$(BUILD)/dyn-probe: $(BUILD)/obj/sim/rig/dyn_probe.o $(PLANT_OBJ)
	$(CXX) -o $@ $^ $(LDLIBS_SIM)
$(BUILD)/biped-sim: $(SIM_MAIN_OBJ) $(PLANT_OBJ) $(DEV_OBJ) $(PROTO_OBJ)
	$(CXX) -o $@ $^ $(LDLIBS_SIM)

# The fault layer (docs/faults.md): one C module behind the gateway on the
# live bus and the in-process runner's --fault.
FAULT_OBJ := $(BUILD)/obj/tools/hil/fault_layer.o
$(BUILD)/obj/tools/hil/%.o: tools/hil/%.c $(GEN)/biped.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_COMMON) -Wconversion -Wshadow $(INC) -c $< -o $@
$(BUILD)/biped-gateway: $(BUILD)/obj/tools/hil/can_gateway.o $(FAULT_OBJ) $(BUILD)/obj/firmware/port/can_link.o \
                        $(BUILD)/obj/firmware/port/host_main.o
	$(CC) -o $@ $^

$(BUILD)/biped-inproc: $(BUILD)/obj/tools/hil/biped_inproc.o $(BUILD)/obj/tools/hil/range_audit.o $(FAULT_OBJ) $(CORE_OBJ) $(APP_OBJ) $(PLANT_OBJ) $(DEV_OBJ) $(PROTO_OBJ)
	$(CXX) -o $@ $^ $(LDLIBS_SIM)

$(BUILD)/walk-cost: $(BUILD)/obj/tools/bench/walk_cost.o $(CORE_OBJ) $(APP_OBJ) $(PROTO_OBJ)
	$(CC) -o $@ $^ -lm

$(BUILD)/obj/tools/bench/walk_cost.o: tools/bench/walk_cost.c $(GEN)/biped.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_COMMON) $(INC) -c $< -o $@

# The parameter tables as Markdown (make params: build/params.md).
$(BUILD)/param-table: $(BUILD)/obj/tools/probes/param_table.o $(CORE_OBJ) $(APP_OBJ) $(PROTO_OBJ)
	$(CC) -o $@ $^ -lm
$(BUILD)/obj/tools/probes/param_table.o: tools/probes/param_table.c $(GEN)/biped.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_COMMON) $(INC) -c $< -o $@

$(BUILD)/can-uart-bridge: $(BUILD)/obj/tools/hil/can_uart_bridge.o $(BUILD)/obj/firmware/port/can_link.o \
                          $(BUILD)/obj/firmware/port/host_main.o $(BUILD)/obj/protocol/slink.o
	$(CC) -o $@ $^

$(BUILD)/format-check: $(BUILD)/obj/tools/probes/format_check.o
	$(CXX) -o $@ $^

$(BUILD)/codec-check: $(BUILD)/obj/tools/probes/codec_check.o $(BUILD)/obj/gen/codec_table.o $(PROTO_OBJ)
	$(CC) -o $@ $^ -lm

$(BUILD)/obj/tools/probes/codec_check.o: tools/probes/codec_check.c $(GEN)/biped.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_COMMON) -I$(GEN) -Iprotocol -Itools/codegen -c $< -o $@

# The node logic and core as a shared library for the pytest bindings
# (tests/bindings/, the C shims beside their Python halves): position-independent
# copies of the same sources.
SHIM_SRC := $(wildcard tests/bindings/*_shim.c)
PIC_SRC := $(CORE_SRC) $(APP_SRC) protocol/e2e.c protocol/cmac.c protocol/slink.c tools/hil/fault_layer.c $(SHIM_SRC)
PIC_OBJ := $(patsubst %.c,$(BUILD)/pic/%.o,$(PIC_SRC)) $(BUILD)/pic/gen/biped.o
$(BUILD)/pic/firmware/core/%.o: firmware/core/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_CORE) -fPIC -Ifirmware/core -c $< -o $@
$(BUILD)/pic/gen/biped.o: $(GEN)/biped.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_GEN) -fPIC -I$(GEN) -c $< -o $@
$(BUILD)/pic/%.o: %.c $(GEN)/biped.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_COMMON) -fPIC $(INC) -c $< -o $@
$(BUILD)/libfwapp.so: $(PIC_OBJ)
	$(CC) -shared -o $@ $^ -lm

# Host tests first (fast), then the HIL tests over vcan: directly where
# vcan0 exists, else all of them inside one VM boot.
test: all firmware q16 fuzz-build sanitize
	$(PY) -m pytest -q tests -m "not hil"
	$(HIL) hil-tests -- -q

test-host: all firmware q16 fuzz-build sanitize
	$(PY) -m pytest -q tests -m "not hil"

# The sanitizer build of the binaries of a session (tests/test_sanitizers.py,
# tests/hil/test_hil_sanitizers.py).
SAN_BINARIES := biped-inproc biped-fw biped-sim biped-gateway
sanitize:
	$(MAKE) --no-print-directory SAN=1 $(addprefix build/asan/,$(SAN_BINARIES))

san-flags:
	@echo $(SAN_FLAGS)

loss: all
	$(HIL) loss --out out/loss

N ?= 200
params: $(BUILD)/param-table
	$(BUILD)/param-table > $(BUILD)/params.md
	@echo "params: $(BUILD)/params.md"

# A behaviour-preserving change keeps every session's files byte for byte.
REF ?= HEAD
guard: all
	$(HIL) guard --ref $(REF) --q16

soak: all
	$(HIL) soak -n $(N) --out $(BUILD)/soak

# The Q16.16 build's in-process runner, bindings and ELF, for the tests
# that hold it against the float build.
q16:
	$(MAKE) --no-print-directory REAL=q16 build/q16/biped-inproc build/q16/libfwapp.so firmware

test-hil: all firmware sanitize
	$(HIL) hil-tests -- -q

demo: all
	$(HIL) demo

paper: all
	$(HIL) paper

sweep: all
	$(HIL) sweep --onsets 32 --modes paper,paper+comp,dcm,dcm+comp,dcm+stepping,dcm+stepping+comp,dcm+stepping+comp+faults \
		--faults scenarios/faults/noisy_delayed.toml --max-force 80
	$(HIL) sweep --onsets 32 --foot paper --modes paper,paper+comp --max-force 60 --out out/sweep-paper-foot

tradeoff: all
	$(HIL) tradeoff --out out/tradeoff
	$(HIL) tradeoff --foot paper --out out/tradeoff-paper-foot

audit: all
	$(HIL) audit --out out/audit

# The receive path under libFuzzer with ASan and UBSan (clang), seeded from
# a recorded walk. make fuzz SECONDS=N runs it for N seconds and writes
# build/fuzz/report.md; make test runs a bounded number of executions
# (tests/test_fuzz.py).
FUZZ      := $(BUILD)/fuzz
SECONDS   ?= 60
# The parsers' input space is small: a minute finds what a long run would.
PARSE_SECONDS ?= 60
FUZZ_SRC  := tools/fuzz/fuzz_rx.c $(CORE_SRC) $(APP_SRC) protocol/e2e.c protocol/cmac.c $(GEN)/biped.c
FUZZ_PARSE_SRC := tools/fuzz/fuzz_parse.c tools/hil/fault_layer.c $(CORE_SRC) $(APP_SRC) protocol/e2e.c \
                  protocol/cmac.c $(GEN)/biped.c
FUZZ_CC   := clang -std=c11 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
.PHONY: fuzz-build
fuzz-build: $(FUZZ)/fuzz-rx $(FUZZ)/corpus/.seeded $(FUZZ)/fuzz-parse $(FUZZ)/parse-corpus/.seeded
$(FUZZ)/fuzz-rx: $(FUZZ_SRC) $(GEN)/biped.h
	@command -v clang >/dev/null || { echo "make: clang is missing: run 'make setup'" >&2; exit 3; }
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(INC) -o $@ $(FUZZ_SRC) -lm
# The second harness: the parsers the scenario and fault files feed.
$(FUZZ)/fuzz-parse: $(FUZZ_PARSE_SRC) $(GEN)/biped.h
	@command -v clang >/dev/null || { echo "make: clang is missing: run 'make setup'" >&2; exit 3; }
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(INC) -o $@ $(FUZZ_PARSE_SRC) -lm
$(FUZZ)/parse-corpus/.seeded: tools/fuzz/seed_parsers.py $(wildcard scenarios/*.toml scenarios/faults/*.toml) | $(PY)
	rm -rf $(FUZZ)/parse-corpus && $(PY) tools/fuzz/seed_parsers.py $(FUZZ)/parse-corpus
	@touch $@
$(FUZZ)/corpus/.seeded: $(BUILD)/biped-inproc tools/fuzz/seed_corpus.py
	@mkdir -p $(FUZZ)/walk
	$(BUILD)/biped-inproc --out $(FUZZ)/walk --quiet --no-truth --duration 3 --mode walk --bus-log $(FUZZ)/walk/bus.log
	rm -rf $(FUZZ)/corpus && $(PY) tools/fuzz/seed_corpus.py $(FUZZ)/walk/bus.log $(FUZZ)/corpus --walk
	@touch $@
# FUZZ_JOBS=N: the receive path in N processes at once (libFuzzer's -jobs,
# a log each in build/fuzz/jobs/), sharing one corpus; the report sums them.
FUZZ_JOBS ?= 1
fuzz: fuzz-build
	@mkdir -p $(FUZZ)/found $(FUZZ)/parse-found
	@rm -rf $(FUZZ)/jobs && mkdir -p $(FUZZ)/jobs
	if [ $(FUZZ_JOBS) -gt 1 ]; then \
	    cd $(FUZZ)/jobs && ../fuzz-rx -jobs=$(FUZZ_JOBS) -workers=$(FUZZ_JOBS) -max_total_time=$(SECONDS) \
	        -print_final_stats=1 -artifact_prefix=../ ../found ../corpus >/dev/null 2>&1; \
	else \
	    $(FUZZ)/fuzz-rx -max_total_time=$(SECONDS) -print_final_stats=1 -artifact_prefix=$(FUZZ)/ \
	        $(FUZZ)/found $(FUZZ)/corpus 2>&1 | tee $(FUZZ)/jobs/fuzz-0.log | grep -E "^(#[0-9]+.*(pulse|DONE)|Done|stat::)"; \
	fi
	$(FUZZ)/fuzz-parse -max_total_time=$(PARSE_SECONDS) -print_final_stats=1 -artifact_prefix=$(FUZZ)/parse- \
	    $(FUZZ)/parse-found $(FUZZ)/parse-corpus 2>&1 | tee $(FUZZ)/fuzz-parse.log | grep -E "^(Done|stat::)"
	$(PY) -m biped_hil.report.fuzz_report $(FUZZ)/jobs/fuzz-*.log $(FUZZ)/fuzz-parse.log $(FUZZ)/report.md

# MuJoCo is the benchmark's reference only: installed here, not by setup.
bench: all firmware q16
	$(PY) -m pip install -q --disable-pip-version-check -r tools/requirements-bench.txt
	$(HIL) bench --out $(BUILD)/bench

clean:
	rm -rf $(BUILD)

-include $(shell find $(BUILD)/obj $(BUILD)/pic $(BUILD)/m4/obj -name '*.d' 2>/dev/null)

# The node for a Cortex-M4F with FPU, on QEMU's mps2-an386 (docs/mcu.md):
# the same core, app and generated codec, the board port beside the Linux
# one. No FMA contraction, so that a product rounds where the source says.
ARM_CC    := arm-none-eabi-gcc
M4        := $(BUILD)/m4
M4_CPU    := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb
M4_OPT    := -O2 -g -fno-fast-math -ffp-contract=off $(REAL_DEF) -ffunction-sections -fdata-sections -fstack-usage -fcallgraph-info=su
M4_BOARD  := firmware/port/mps2_an386
M4_SRC    := $(CORE_SRC) $(APP_SRC) $(wildcard $(M4_BOARD)/*.c) protocol/e2e.c protocol/cmac.c protocol/slink.c
M4_OBJ    := $(patsubst %.c,$(M4)/obj/%.o,$(M4_SRC)) $(M4)/obj/gen/biped.o
M4_INC    := $(INC) -I$(M4_BOARD)
# The node's start-up code (options, parameters by name) is compiled for
# size: it runs before the first cycle, or in the cycle of a rare PARAM_SET.
M4_COLD   := $(M4)/obj/firmware/app/fw_options.o $(M4)/obj/firmware/app/fw_params.o
$(M4_COLD): M4_OPT := $(subst -O2,-Os,$(M4_OPT))

firmware: $(M4)/biped-fw.elf $(M4)/biped-fw.bin $(M4)/size.txt $(M4)/budget.txt

$(M4)/.toolchain:
	@command -v $(ARM_CC) >/dev/null || { echo "make firmware: $(ARM_CC) is missing: run 'make setup'" >&2; exit 3; }
	@mkdir -p $(M4) && touch $@

$(M4)/obj/firmware/core/%.o: firmware/core/%.c | $(M4)/.toolchain
	@mkdir -p $(dir $@)
	$(ARM_CC) -std=c11 $(M4_CPU) $(M4_OPT) $(DEPFLAGS) -Wall -Wextra -Werror -Wdouble-promotion -Wconversion \
	    -Wshadow -Wstrict-prototypes -ffreestanding -fno-builtin-malloc -Ifirmware/core -c $< -o $@
$(M4)/obj/gen/biped.o: $(GEN)/biped.c | $(M4)/.toolchain
	@mkdir -p $(dir $@)
	$(ARM_CC) -std=c11 $(M4_CPU) $(M4_OPT) $(DEPFLAGS) -Wall -I$(GEN) -c $< -o $@
$(M4)/obj/%.o: %.c $(GEN)/biped.h | $(M4)/.toolchain
	@mkdir -p $(dir $@)
	$(ARM_CC) -std=c11 $(M4_CPU) $(M4_OPT) $(DEPFLAGS) -Wall -Wextra -Werror $(M4_INC) -c $< -o $@

$(M4)/biped-fw.elf: $(M4_OBJ) $(M4_BOARD)/mps2_an386.ld
	$(ARM_CC) $(M4_CPU) -nostartfiles --specs=nano.specs --specs=nosys.specs -T $(M4_BOARD)/mps2_an386.ld \
	    -Wl,--gc-sections -Wl,-Map=$(M4)/biped-fw.map -o $@ $(M4_OBJ) -lm
$(M4)/biped-fw.bin: $(M4)/biped-fw.elf
	arm-none-eabi-objcopy -O binary $< $@
$(M4)/size.txt: $(M4)/biped-fw.elf
	arm-none-eabi-size -A -d $< > $@
	@arm-none-eabi-size -B -d $<
# Flash, static RAM and the worst-case stack against their budgets, from
# the sections and the compiler's frame and call-graph files; over budget
# fails the build.
$(M4)/budget.txt: $(M4)/size.txt | $(PY)
	@$(PY) -m biped_hil.mcu.stack $(M4) > $@.tmp; rc=$$?; cat $@.tmp; [ $$rc -eq 0 ] && mv $@.tmp $@
