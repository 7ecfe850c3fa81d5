# The two set-up commands of the README: `make run` and `make test`. Both install what is missing
# (Debian 12, apt-get as root), configure, build, then run the example or every test.
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

.PHONY: all deps configure build run test bench fuzz clean

all: build

deps:
	@bash scripts/install-deps.sh

$(BUILD)/build.ninja: | deps
	cmake -S . -B $(BUILD) -G Ninja $(CMAKE_FLAGS)

configure: deps $(BUILD)/build.ninja

build: configure
	cmake --build $(BUILD) -j$(JOBS)

# The main job on our example: its defects, the conversion into simulation-ready parts with their
# tet mesh, and a short soft-body run on it (the capsules as 10 cm bodies, fixed along their bottoms).
run: build
	./$(BUILD)/simready inspect examples/capsules.obj
	mkdir -p $(BUILD)/example
	./$(BUILD)/simready convert examples/capsules.obj -o $(BUILD)/example/capsules_simready.obj \
	  --tet $(BUILD)/example/capsules.vtu --report $(BUILD)/example/capsules_report.json \
	  --report-dir $(BUILD)/example/report
	./$(BUILD)/simready simulate $(BUILD)/example/capsules.vtu --steps 20 --unit-scale 0.04 --fix-bottom 0.1 \
	  -o $(BUILD)/example/frames --every 5 --report $(BUILD)/example/simulation_report.json -q
	@echo "summary: $(BUILD)/example/capsules_simready.obj (surface with UVs), $(BUILD)/example/capsules.vtu (tets)," \
	  "$(BUILD)/example/frames/simulation.pvd (open in ParaView), reports in $(BUILD)/example/" \
	  "(pictures: $(BUILD)/example/report/index.html)"

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

bench: build
	bash bench/run_inspect_bench.sh

# libFuzzer on the OBJ reader (clang); FUZZ_SECONDS=600 for the 10-minute run.
FUZZ_SECONDS ?= 60
fuzz:
	@bash scripts/install-deps.sh clang libclang-rt-14-dev
	cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
	  -DSIMREADY_FUZZ=ON -DSIMREADY_BUILD_TESTS=OFF -DSIMREADY_BUILD_BENCH=OFF
	cmake --build build-fuzz -j$(JOBS) --target fuzz_obj
	mkdir -p build-fuzz/corpus
	./build-fuzz/fuzz/fuzz_obj -max_total_time=$(FUZZ_SECONDS) -max_len=4096 -timeout=10 build-fuzz/corpus fuzz/corpus_obj

clean:
	rm -rf $(BUILD) build-fuzz
