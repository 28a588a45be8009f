# The README's two commands: `make demo` and `make check`. Everything else is a helper.
BUILD   ?= build
JOBS    ?= $(shell nproc)
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

.PHONY: setup configure build demo check bench fuzz sanitize clean
FUZZ_SECONDS ?= 60

setup:
	@bash tools/dev/setup-deps.sh

configure: setup
	@cmake -S . -B $(BUILD) $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	@bash tools/dev/demo.sh $(BUILD)

check: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -LE "full|povray-full|cycles-full|fuzz-long|validate-all|falsealarm|killtable|mpi-scaling"

bench: build
	@bash tools/dev/bench.sh $(BUILD)

# libFuzzer targets (clang, ASan + UBSan) for FUZZ_SECONDS each: make fuzz FUZZ_SECONDS=600
fuzz: setup
	@bash tools/dev/fuzz.sh $(FUZZ_SECONDS)

# The whole default suite in an ASan + UBSan build (build-asan/), plus valgrind runs.
sanitize: setup
	@bash tools/dev/sanitize.sh

clean:
	rm -rf $(BUILD)
