# Thin wrapper over CMake. Every target installs missing Debian packages first.
BUILD      ?= build
BUILD_ASAN ?= build-asan
JOBS       ?= $(shell nproc)
DEMO_DIR   ?= out/demo

.PHONY: all deps configure build test test-asan demo bench eval soak fuzz clean

all: build

deps:
	@bash scripts/install-deps.sh

$(BUILD)/build.ninja: | deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo

configure: deps $(BUILD)/build.ninja

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# The tests keep their index cache in the build folder, not in the user's ~/.cache.
test: build
	cd $(BUILD) && REALBRUSH_INDEX_CACHE=$$PWD/index-cache ctest --output-on-failure -j $(JOBS)

test-asan: deps
	cmake -S . -B $(BUILD_ASAN) -G Ninja -DCMAKE_BUILD_TYPE=Debug -DREALBRUSH_SANITIZE=ON
	cmake --build $(BUILD_ASAN) -j $(JOBS)
	cd $(BUILD_ASAN) && REALBRUSH_INDEX_CACHE=$$PWD/index-cache ctest --output-on-failure -j $(JOBS)

demo: build
	bash scripts/demo.sh $(BUILD) $(DEMO_DIR)

bench: build
	cmake --build $(BUILD) --target bench
	bash scripts/bench.sh $(BUILD)

# The realism study and coverage report (eval/README.md): sample library, and the real dev
# data when ../shared is present. Writes out/eval/.
eval: build
	bash scripts/eval.sh $(BUILD) out/eval $(DEMO_DIR)

# kill -9 soak (issue 18): SOAK random kills during rb-capture import --role and rb-annotate
# extract, each followed by rb-media check, a rerun and a count (scripts/soak.sh).
SOAK ?= 1000
soak: build
	bash scripts/soak.sh $(SOAK) $(BUILD)/capture/rb-capture $(BUILD)/annotate/rb-annotate $(BUILD)/db/rb-media

# libFuzzer (issue 18): each target of tests/fuzz for FUZZ_TIME seconds in a clang build
# (FUZZ_BUILD, ASan + UBSan); fails on a crash, leak, hang or memory blow-up (scripts/fuzz.sh).
# Not part of `make test`, which replays the committed corpus (fuzz.replay.*).
FUZZ_BUILD ?= build-fuzz
FUZZ_TIME  ?= 60
fuzz: deps
	bash scripts/fuzz.sh $(FUZZ_BUILD) $(FUZZ_TIME) $(FUZZ_TARGETS)

clean:
	rm -rf $(BUILD) $(BUILD_ASAN) out
