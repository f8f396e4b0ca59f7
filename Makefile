# The two commands a newcomer needs: `make train` and `make test`.
# Both install what they need first (scripts/install-deps.sh).
BUILD := $(CURDIR)/build
VENV := .venv/bin
export BRICKRL_BUILD := $(BUILD)

.PHONY: deps firmware host arm rcx sizes train test test-load test-rcx lint bench flash clean

deps:
	@scripts/install-deps.sh

host: deps
	@$(MAKE) -s -C firmware host BUILD=$(BUILD)

arm: deps
	@$(MAKE) -s -C firmware arm BUILD=$(BUILD)

# RCX_KEY_FILE may be relative to where make was called (the shell's $$PWD,
# also under `make -C`), else to here; the sub-make runs in firmware/.
KEY_AT = $(firstword $(wildcard $(abspath $(PWD)/$(RCX_KEY_FILE))) $(abspath $(RCX_KEY_FILE)))
KEY_ARG = $(if $(RCX_KEY_FILE),RCX_KEY_FILE=$(if $(filter /%,$(RCX_KEY_FILE)),$(RCX_KEY_FILE),$(KEY_AT)))
rcx: deps
	@$(MAKE) -s -C firmware rcx BUILD=$(BUILD) $(KEY_ARG)

# All three targets, with text/data/bss of each.
firmware: deps
	@$(MAKE) -s -C firmware all BUILD=$(BUILD)

# The main job: train on defaults, no hardware needed.
train: host
	$(VENV)/brickrl train

lint: deps
	$(VENV)/ruff check host sim tests bench protocol experiments

# Every test, the emulated RCX's too, in one pytest session on TEST_WORKERS
# workers: most tests wait on links in real time, so more workers than cores
# pays; the RCX's tests share one brickEmu on one worker (--dist loadgroup).
TEST_WORKERS ?= 8
test: firmware lint
	@$(VENV)/python -m tests.rcx_emu check
	BRICKRL_TEST_RCX=1 $(VENV)/python -m pytest -q -n $(TEST_WORKERS) --dist loadgroup

# The flakiness check: the suite 5 times in a row under a CPU burner on
# every core (scripts/test-under-load.sh RUNS for another count).
test-load: firmware
	scripts/test-under-load.sh 5

# The real keyed program on an emulated RCX: brickEmu built from BRICKEMU_SRC
# (a tarball or a checkout; ../shared/tools/brickemu/brickEmu.tar.gz here),
# brickOS booted, `dll`, RUN, and the host over brickEmu's IR (tests/rcx).
# RECORD=1 writes what the kernel allocates (host/brickrl/brick/brickos_boot.json).
test-rcx: firmware
	@$(VENV)/python -m tests.rcx_emu check
	BRICKRL_TEST_RCX=1 $(VENV)/python -m pytest -q tests/rcx

bench: firmware
	$(VENV)/python -m bench.core_bench core protocol lightroom link
	$(VENV)/python -m bench.cliff_gym
	$(VENV)/python -m bench.traces_bench
	$(VENV)/python -m bench.pour_bench
	$(VENV)/python -m bench.reliability_bench
	$(VENV)/python -m bench.auth_bench
	$(VENV)/python -m bench.rcx_bench
	$(VENV)/python -m bench.startup_bench

# brickOS (when missing) and the learner onto the RCX through the tower in
# $$RCXTTY (or: make flash RCXTTY=/dev/ttyUSB0), with the host's pairing key
# built in ($$BRICKRL_KEY_FILE, else ~/.config/brickrl/brick.key, made when
# there is none): the host tools read the same file.
flash: deps
	@$(MAKE) -s -C firmware rcx BUILD=$(BUILD) RCX_KEY_FILE="$$($(VENV)/python -m brickrl.brick.keys)"
	$(VENV)/brickrl flash

clean:
	rm -rf $(BUILD)
