# geoflow: the two commands a new machine needs are `make demo` and `make test`.
BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc)
DEMO_DIR ?= $(BUILD_DIR)/demo

ASAN_DIR ?= build-asan
# Parser, map, vocabulary and unit tests under AddressSanitizer + UndefinedBehaviorSanitizer.
ASAN_TESTS ?= test_common test_camera test_io test_features test_map
# clang when there is one: its build also carries libFuzzer's coverage, so scripts/fuzz.sh links
# its targets against the same objects; gcc otherwise (no fuzz targets then).
ASAN_CXX ?= $(shell command -v clang++ >/dev/null 2>&1 && echo clang++ || echo g++)
ASAN_FUZZ ?= $(if $(findstring clang,$(ASAN_CXX)),ON,OFF)
ASAN_OPTIONS_RUN ?= detect_leaks=1:abort_on_error=0:halt_on_error=1:strict_string_checks=1
UBSAN_OPTIONS_RUN ?= print_stacktrace=1:halt_on_error=1

.PHONY: all deps configure build test demo clean asan asan-build

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) > $(BUILD_DIR).configure.log 2>&1 || (cat $(BUILD_DIR).configure.log; exit 1)

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

demo: build
	@bash scripts/demo.sh $(BUILD_DIR) $(DEMO_DIR)

asan-build: deps
	@cmake -S . -B $(ASAN_DIR) -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" \
	  -DCMAKE_CXX_COMPILER=$(ASAN_CXX) -DGEOFLOW_SANITIZE=address,undefined \
	  -DGEOFLOW_FUZZ=$(ASAN_FUZZ) -DGEOFLOW_BUILD_BENCH=OFF > $(ASAN_DIR).configure.log 2>&1 \
	  || (cat $(ASAN_DIR).configure.log; exit 1)
	@cmake --build $(ASAN_DIR) -j $(JOBS) --target $(ASAN_TESTS)

asan: asan-build
	@set -e; for t in $(ASAN_TESTS); do \
	  bin=$$(find $(ASAN_DIR)/src -name $$t -type f | head -1); echo "== $$bin"; \
	  ASAN_OPTIONS=$(ASAN_OPTIONS_RUN) UBSAN_OPTIONS=$(UBSAN_OPTIONS_RUN) $$bin --gtest_brief=1; \
	done

clean:
	rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log
