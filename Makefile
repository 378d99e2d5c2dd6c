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
TSAN_DIR ?= build-tsan
# The tests that run geoflow's own threads (realtime tracker/mapper/loop closer, per-camera
# tracking threads), under ThreadSanitizer; scripts/tsan.supp says why what it hides is not ours.
TSAN_TESTS ?= test_mapping test_tracking test_system
TSAN_FILTER ?= *Realtime*:Tracker.SameInputGivesBitIdenticalOutput
TSAN_OPTIONS_RUN ?= halt_on_error=1:second_deadlock_stack=1:suppressions=$(CURDIR)/scripts/tsan.supp

.PHONY: all deps configure build test demo clean asan asan-build tsan tsan-build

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

# Test discovery at ctest time (PRE_TEST): the binaries are only run by the loop below. No
# default vocabulary: test_system would wait for geoflow to train it under TSan (whose GDAL
# reports the run's suppressions hide), and no test of TSAN_FILTER uses it.
tsan-build: deps
	@cmake -S . -B $(TSAN_DIR) -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" \
	  -DGEOFLOW_SANITIZE=thread -DGEOFLOW_BUILD_BENCH=OFF -DGEOFLOW_DEFAULT_VOCABULARY=OFF \
	  -DCMAKE_GTEST_DISCOVER_TESTS_DISCOVERY_MODE=PRE_TEST > $(TSAN_DIR).configure.log 2>&1 \
	  || (cat $(TSAN_DIR).configure.log; exit 1)
	@cmake --build $(TSAN_DIR) -j $(JOBS) --target $(TSAN_TESTS)

# The simulator's renders (and vocabularies, maps) the Release tests cached are the same bytes:
# reuse them, as rendering under TSan takes most of an hour on 2 cores.
tsan: tsan-build
	@if [ -d $(BUILD_DIR)/test_data ]; then cp -rn $(BUILD_DIR)/test_data $(TSAN_DIR)/; fi
	@set -e; for t in $(TSAN_TESTS); do \
	  bin=$$(find $(TSAN_DIR)/src -name $$t -type f | head -1); echo "== $$bin"; \
	  TSAN_OPTIONS=$(TSAN_OPTIONS_RUN) $$bin --gtest_brief=1 --gtest_filter='$(TSAN_FILTER)'; \
	done

clean:
	rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log
