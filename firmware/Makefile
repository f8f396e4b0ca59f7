# Firmware builds for the three targets. Called from the top-level Makefile
# with BUILD set; `make -C firmware all` works on its own too.
BUILD ?= ../build
PYTHON ?= ../.venv/bin/python
GEN := $(BUILD)/gen
CORE_SRC := core/qrng.c core/qcore.c core/tony.c core/crc16.c
APP_SRC := app/tony_app.c
# The trace learners (SARSA(lambda), Q(lambda), TD, Monte Carlo): their own
# units, which the Tony Tank program does not link.
TRACE_SRC := core/qtrace.c core/qvalue.c
PROTO_SRC := proto/cobs.c proto/msg_bytes.c proto/hunt.c proto/stream.c proto/lnp_frame.c proto/lnp_stream.c proto/isotp.c
# brickOS parses LNP itself: the RCX needs only the payload codec; it has no
# CAN, so no ISO-TP either (BRICK_NO_ISOTP: chunked transfers only)
RCX_PROTO_SRC := proto/cobs.c proto/msg_bytes.c proto/lnp_frame.c
LINK_SRC := app/store.c app/chunks.c app/auth.c core/mac.c app/brick_link.c
# Pairing over the air (app/link_pair.c): every brick but the RCX, which
# takes its key at flash time (BRICK_NO_PAIR); a host port brings the entropy.
PAIR_SRC := core/sha256.c core/x25519.c
HOST_PAIR_SRC := $(PAIR_SRC) port/host/entropy.c
INC := -Icore -Ihal -Iapp -Iproto -I$(GEN)

# The brick's codecs come from the protocol definition, never by hand.
GEN_OUT := $(GEN)/brickrl_msgs.h $(GEN)/proto_consts.h
# DBC: another definition (tests/test_dbc_changes.py builds against copies).
DBC ?= ../protocol/brickrl.dbc
$(GEN_OUT) &: $(DBC) ../protocol/gen.py
	$(PYTHON) ../protocol/gen.py $(GEN) $(DBC)

# ---- host: emulator-side tools and the shared library for the tests ----
HOST_CC ?= gcc
HOST_CFLAGS := -std=c99 -Wall -Wextra -Werror -O2 -g $(INC) -Iport/host -Iport/rcx
SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
HOST_LIB_SRC := $(CORE_SRC) port/host/qc_shim.c port/rcx/rcx_sense.c port/rcx/rcx_buttons.c \
  $(TRACE_SRC) port/host/trace_shim.c
HDRS := $(wildcard core/*.h hal/*.h app/*.h app/link_*.c proto/*.h port/*/*.h) Makefile $(GEN_OUT)

H := $(BUILD)/host
host: $(H)/libqcore.so $(H)/libbrick.so $(H)/vecrun $(H)/tony_trace $(H)/bench_core $(H)/protovec \
  $(H)/brick_emu $(H)/tracerun

EMU_SRC := $(CORE_SRC) $(APP_SRC) $(LINK_SRC) $(HOST_PAIR_SRC) $(PROTO_SRC) port/host/hal_mem.c hal/ram_store.c port/host/emu_main.c
$(H)/brick_emu: $(EMU_SRC) $(HDRS) | $(H)
	$(HOST_CC) $(HOST_CFLAGS) $(EMU_SRC) -o $@

PROTOVEC_SRC := $(CORE_SRC) $(APP_SRC) $(LINK_SRC) $(HOST_PAIR_SRC) $(PROTO_SRC) port/host/hal_mem.c hal/ram_store.c tools/protovec.c
$(H)/protovec: $(PROTOVEC_SRC) $(HDRS) | $(H)
	$(HOST_CC) $(HOST_CFLAGS) $(SAN) $(PROTOVEC_SRC) -o $@

BRICK_LIB_SRC := $(CORE_SRC) $(APP_SRC) $(LINK_SRC) $(HOST_PAIR_SRC) $(PROTO_SRC) port/host/hal_mem.c hal/ram_store.c port/host/brick_shim.c \
  port/host/tony_batch.c
$(H)/libbrick.so: $(BRICK_LIB_SRC) $(HDRS) | $(H)
	$(HOST_CC) $(HOST_CFLAGS) -fPIC -shared -fsanitize=undefined \
	  -fno-sanitize-recover=all $(BRICK_LIB_SRC) -o $@

# UBSan only: ASan in a library dlopen()ed by Python needs LD_PRELOAD.
$(H)/libqcore.so: $(HOST_LIB_SRC) $(HDRS) | $(H)
	$(HOST_CC) $(HOST_CFLAGS) -fPIC -shared -fsanitize=undefined \
	  -fno-sanitize-recover=all $(HOST_LIB_SRC) -o $@

$(H)/vecrun: $(CORE_SRC) tools/vecrun.c $(HDRS) | $(H)
	$(HOST_CC) $(HOST_CFLAGS) $(SAN) $(CORE_SRC) tools/vecrun.c -o $@

TRACERUN_SRC := core/qrng.c core/crc16.c $(TRACE_SRC) tools/tracerun.c
$(H)/tracerun: $(TRACERUN_SRC) $(HDRS) | $(H)
	$(HOST_CC) $(HOST_CFLAGS) $(SAN) $(TRACERUN_SRC) -o $@

$(H)/tony_trace: $(CORE_SRC) $(APP_SRC) port/host/hal_stdio.c port/host/trace_main.c $(HDRS) | $(H)
	$(HOST_CC) $(HOST_CFLAGS) $(SAN) $(CORE_SRC) $(APP_SRC) \
	  port/host/hal_stdio.c port/host/trace_main.c -o $@

# No sanitizers: callgrind counts the instructions of the real build.
$(H)/bench_core: $(CORE_SRC) tools/bench_core.c $(HDRS) | $(H)
	$(HOST_CC) $(HOST_CFLAGS) $(CORE_SRC) tools/bench_core.c -o $@

# The Chaskey-12 MAC (core/mac.c, core/MAC.md): its own unit, linked by the
# brick's link code (LINK_SRC), not the learner; macvec runs it on the
# tests' lines.
MAC_SRC := core/mac.c
host: $(H)/macvec
$(H)/macvec: $(MAC_SRC) tools/macvec.c $(HDRS) | $(H)
	$(HOST_CC) $(HOST_CFLAGS) $(SAN) $(MAC_SRC) tools/macvec.c -o $@

# ---- ARM7TDMI: newlib + semihosting (rdimon), run under qemu-arm ----
ARM_CC ?= arm-none-eabi-gcc
ARM_CFLAGS := -std=c99 -Wall -Wextra -Werror -Os -mcpu=arm7tdmi $(INC) -Iport/host
A := $(BUILD)/arm
arm: $(A)/vecrun.elf $(A)/tony_trace.elf $(A)/learner.o $(A)/core.o $(A)/tasks.o $(A)/proto.o \
  $(A)/tracerun.elf $(A)/traces.o

$(A)/tracerun.elf: $(TRACERUN_SRC) $(HDRS) | $(A)
	$(ARM_CC) $(ARM_CFLAGS) --specs=rdimon.specs $(TRACERUN_SRC) -o $@

$(A)/traces.o: $(patsubst %.c,$(A)/%.o,$(TRACE_SRC))
	arm-none-eabi-ld -r $^ -o $@

$(A)/vecrun.elf: $(CORE_SRC) tools/vecrun.c $(HDRS) | $(A)
	$(ARM_CC) $(ARM_CFLAGS) --specs=rdimon.specs $(CORE_SRC) tools/vecrun.c -o $@

$(A)/tony_trace.elf: $(CORE_SRC) $(APP_SRC) port/host/hal_stdio.c port/host/trace_main.c $(HDRS) | $(A)
	$(ARM_CC) $(ARM_CFLAGS) --specs=rdimon.specs $(CORE_SRC) $(APP_SRC) \
	  port/host/hal_stdio.c port/host/trace_main.c -o $@

# For the size budget: the learner alone, and all of firmware/core.
$(A)/%.o: %.c $(HDRS)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(ARM_CFLAGS) -c $< -o $@

$(A)/learner.o: $(A)/core/qrng.o $(A)/core/qcore.o
	arm-none-eabi-ld -r $^ -o $@

$(A)/core.o: $(patsubst %.c,$(A)/%.o,$(CORE_SRC))
	arm-none-eabi-ld -r $^ -o $@

$(A)/tasks.o: $(A)/core/tony.o
	arm-none-eabi-ld -r $^ -o $@

# What a bare ARM brick would carry: every framing, ISO-TP, codecs, the link.
$(A)/proto.o: $(patsubst %.c,$(A)/%.o,$(filter proto/%,$(PROTO_SRC)) $(LINK_SRC) $(PAIR_SRC))
	arm-none-eabi-ld -r $^ -o $@

arm: $(A)/macvec.elf $(A)/core/mac.o
$(A)/macvec.elf: $(MAC_SRC) tools/macvec.c $(HDRS) | $(A)
	$(ARM_CC) $(ARM_CFLAGS) --specs=rdimon.specs $(MAC_SRC) tools/macvec.c -o $@

# ---- RCX: brickOS with h8300-hms-gcc 3.4.6 (gnu89, 16-bit int) ----
BRICKOS ?= /usr/lib/brickos
RCX_CC := h8300-hms-gcc
# -fno-loop-optimize: measured 100 B smaller on this compiler. The IR link
# is a byte link: no CAN FD padding (ISOTP_NO_PAD), and no CAN: no ISO-TP (BRICK_NO_ISOTP).
# The pairing key is built in (BRICK_NO_PAIR: the RCX takes no key over the
# air): RCX_KEY_FILE, 32 hex digits (`make flash` passes the host's key
# file, making one when there is none). Without it the program starts
# unpaired and answers Ping only. The key is compiled into main.o alone.
RCX_KEY_FILE ?=
RCX_KEY := $(if $(RCX_KEY_FILE),$(shell sed -n 's/^ *\([0-9a-fA-F]\{32\}\) *$$/\1/p' $(RCX_KEY_FILE) | sed 's/../0x&,/g; s/,$$//'))
# What brickOS leaves a program (port/rcx/README.md, tests/test_rcx_budget.py)
# is too little for the seeker's 72 x 9 table three times over (the live
# table, the store, the transfer buffer): the RCX carries the Tony Tank's
# 24 x 9 alone, and the queues and stacks are cut to what it needs.
RCX_MEM := -DTONY_APP_CELLS=216 -DRAM_STORE_IN_PLACE -DHAL_STORE_MAX=257 -DISOTP_MAX=236 -DBRICK_TXQ=2 -DBRICK_TX_SPARE=1
# makelx's stack for main (hex): bench/rcx_stack.py measures what it needs.
RCX_MAIN_STACK := 1b0
RCX_CFLAGS := -Os -fno-loop-optimize -fno-builtin -fomit-frame-pointer -Wall -Wextra -Werror \
  -DISOTP_NO_PAD -DBRICK_NO_ISOTP $(RCX_MEM) -DBRICK_NO_PAIR -DBRICK_AIR_BOUNDS_GUESSES -I/usr/include/brickos -I/usr/include/brickos/lnp $(INC) -Iport/rcx
RCX_SRC := $(CORE_SRC) $(APP_SRC) $(LINK_SRC) $(RCX_PROTO_SRC) hal/ram_store.c port/rcx/rcx_sense.c port/rcx/rcx_buttons.c port/rcx/hal_rcx.c \
  port/rcx/link_rcx.c port/rcx/main.c
R := $(BUILD)/rcx
# tonyq signs frames incrementally: its MAC leaves the one-shot mac_tag out
# (core/mac.o, all of it, is what tests/test_mac.py measures).
RCX_OBJ := $(patsubst $(R)/core/mac.o,$(R)/core/mac_frames.o,$(patsubst %.c,$(R)/%.o,$(RCX_SRC)))
$(R)/core/mac_frames.o: core/mac.c $(HDRS)
	@mkdir -p $(dir $@)
	$(RCX_CC) $(RCX_CFLAGS) -DMAC_NO_ONE_SHOT -c $< -o $@
rcx: $(R)/tonyq.lx $(R)/learner.o $(R)/core.o $(R)/tasks.o $(R)/proto.o $(R)/tools/ram_probe.o \
  $(R)/tonyql.lx $(R)/traces.o $(R)/core/qtrace.o $(R)/app/tony_trace_app.o

$(R)/%.o: %.c $(HDRS)
	@mkdir -p $(dir $@)
	$(RCX_CC) $(RCX_CFLAGS) -c $< -o $@

# main.o carries the key (or none): built every time, so a changed key file
# (or none given now) never leaves an old key in the program.
$(R)/port/rcx/main.o: port/rcx/main.c $(HDRS) FORCE
	@mkdir -p $(dir $@)
	$(if $(RCX_KEY_FILE),$(if $(RCX_KEY),,$(error RCX_KEY_FILE=$(RCX_KEY_FILE): not a file of 32 hex digits)))
	@$(RCX_CC) $(RCX_CFLAGS) $(if $(RCX_KEY),-DBRICK_KEY='$(RCX_KEY)') -c $< -o $@
FORCE:

$(R)/proto.o: $(patsubst %.c,$(R)/%.o,$(filter proto/%,$(RCX_PROTO_SRC)) $(LINK_SRC))
	h8300-hms-ld -r $^ -o $@

# learner.o: PRNG and update rules; core.o: all of firmware/core.
$(R)/learner.o: $(R)/core/qrng.o $(R)/core/qcore.o
	h8300-hms-ld -r $^ -o $@

$(R)/core.o: $(patsubst %.c,$(R)/%.o,$(CORE_SRC))
	h8300-hms-ld -r $^ -o $@

# tasks.o: the light-seeker tasks (one observe, tony.c, serves all three).
$(R)/tasks.o: $(R)/core/tony.o
	h8300-hms-ld -r $^ -o $@

# The packaged archives have no index; link against indexed copies.
$(R)/lib/.stamp: | $(R)
	mkdir -p $(R)/lib
	cp $(BRICKOS)/libc.a $(BRICKOS)/libmint.a $(BRICKOS)/libfloat.a $(BRICKOS)/libc++.a $(R)/lib/
	for l in $(R)/lib/*.a; do h8300-hms-ranlib $$l; done
	touch $@

RCX_LD = h8300-hms-ld -T $(BRICKOS)/brickOS.lds -relax -L$(R)/lib $(RCX_OBJ) \
  -lc -lmint -lfloat -lc++ --oformat coff-h8300
$(R)/tonyq.lx: $(RCX_OBJ) $(R)/lib/.stamp
	$(RCX_LD) -Ttext 0xb000 -o $(R)/tonyq.dc1
	$(RCX_LD) -Ttext 0xb210 -o $(R)/tonyq.dc2
	@# The S0 record carries the file name and makelx rejects long lines:
	@# convert from inside the build folder so that name stays short.
	cd $(R) && h8300-hms-objcopy -I coff-h8300 -O symbolsrec tonyq.dc1 tonyq.ds1
	cd $(R) && h8300-hms-objcopy -I coff-h8300 -O symbolsrec tonyq.dc2 tonyq.ds2
	cd $(R) && $(BRICKOS)/makelx tonyq.ds1 tonyq.ds2 tonyq.lx -s$(RCX_MAIN_STACK) >/dev/null

# The Tony Tank with Watkins's Q(lambda): a second program beside tonyq,
# without the IR link (port/rcx/main_qlambda.c).
RCXQL_SRC := core/qrng.c core/qtrace.c core/tony.c app/tony_trace_app.c port/rcx/rcx_sense.c \
  port/rcx/rcx_buttons.c port/rcx/hal_rcx.c hal/ram_store.c port/rcx/main_qlambda.c
RCXQL_OBJ := $(patsubst %.c,$(R)/%.o,$(RCXQL_SRC))
RCXQL_LD = h8300-hms-ld -T $(BRICKOS)/brickOS.lds -relax -L$(R)/lib $(RCXQL_OBJ) \
  -lc -lmint -lfloat -lc++ --oformat coff-h8300
$(R)/tonyql.lx: $(RCXQL_OBJ) $(R)/lib/.stamp
	$(RCXQL_LD) -Ttext 0xb000 -o $(R)/tonyql.dc1
	$(RCXQL_LD) -Ttext 0xb210 -o $(R)/tonyql.dc2
	cd $(R) && h8300-hms-objcopy -I coff-h8300 -O symbolsrec tonyql.dc1 tonyql.ds1
	cd $(R) && h8300-hms-objcopy -I coff-h8300 -O symbolsrec tonyql.dc2 tonyql.ds2
	cd $(R) && $(BRICKOS)/makelx tonyql.ds1 tonyql.ds2 tonyql.lx >/dev/null

# traces.o: both trace units (qtrace + qvalue), for their size.
$(R)/traces.o: $(patsubst %.c,$(R)/%.o,$(TRACE_SRC))
	h8300-hms-ld -r $^ -o $@

rcx: $(R)/core/mac.o $(R)/pairing.o
# What pairing over the air would cost the RCX, which leaves it out (the
# 64-bit multiply it calls from libgcc not counted).
$(R)/pairing.o: $(patsubst %.c,$(R)/%.o,$(PAIR_SRC))
	h8300-hms-ld -r $^ -o $@

$(H) $(A) $(R):
	mkdir -p $@

SIZE_ROW = awk -v name="$(1)" 'NR==2{printf "%-28s %6d %5d %5d\n",name,$$1,$$2,$$3}'
# The RCX budget is brickOS's (host/brickrl/brick/brickos_memory.py, tests/test_targets.py):
# the create block, then the program's stacks, with 1 KB left free. The IR
# sender task's stack (port/rcx/link_rcx.h) comes from the same memory.
RCX_SENDER_STACK := $(shell sed -n 's/^\#define LINK_RCX_SENDER_STACK \([0-9]*\).*/\1/p' port/rcx/link_rcx.h)
sizes: arm rcx
	@echo "target/part                    text  data   bss"
	@h8300-hms-size $(R)/learner.o | $(call SIZE_ROW,rcx learner (qrng+qcore))
	@h8300-hms-size $(R)/tasks.o | $(call SIZE_ROW,rcx tasks (tony.c))
	@h8300-hms-size $(R)/core.o | $(call SIZE_ROW,rcx firmware/core)
	@h8300-hms-size $(R)/proto.o | $(call SIZE_ROW,rcx protocol (codecs+link))
	@h8300-hms-size $(R)/tools/ram_probe.o | $(call SIZE_ROW,rcx learner RAM (tony_app))
	@h8300-hms-size $(R)/port/rcx/main.o | $(call SIZE_ROW,rcx app + link RAM)
	@h8300-hms-size $(R)/tonyq.dc1 | $(call SIZE_ROW,rcx whole program)
	@arm-none-eabi-size $(A)/learner.o | $(call SIZE_ROW,arm learner (qrng+qcore))
	@arm-none-eabi-size $(A)/tasks.o | $(call SIZE_ROW,arm tasks (tony.c))
	@arm-none-eabi-size $(A)/core.o | $(call SIZE_ROW,arm firmware/core)
	@arm-none-eabi-size $(A)/proto.o | $(call SIZE_ROW,arm protocol (codecs+link))
	@$(PYTHON) -m brickrl.brick.brickos_memory $(R)/tonyq.lx $(RCX_SENDER_STACK)
	@h8300-hms-size $(R)/traces.o | $(call SIZE_ROW,rcx traces (qtrace+qvalue))
	@h8300-hms-size $(R)/core/qtrace.o | $(call SIZE_ROW,rcx qtrace (Q/SARSA(lambda)))
	@h8300-hms-size $(R)/app/tony_trace_app.o | $(call SIZE_ROW,rcx Q(lambda) app)
	@h8300-hms-size $(R)/tonyql.dc1 | $(call SIZE_ROW,rcx Q(lambda) Tony program)
	@arm-none-eabi-size $(A)/traces.o | $(call SIZE_ROW,arm traces (qtrace+qvalue))
	@h8300-hms-size $(R)/core/mac.o | $(call SIZE_ROW,rcx mac (Chaskey-12))
	@arm-none-eabi-size $(A)/core/mac.o | $(call SIZE_ROW,arm mac (Chaskey-12))
	@h8300-hms-size $(R)/pairing.o | $(call SIZE_ROW,rcx pairing (not linked))
	@$(PYTHON) -m brickrl.brick.brickos_memory $(R)/tonyql.lx

all: host arm rcx sizes

.PHONY: host arm rcx sizes all
