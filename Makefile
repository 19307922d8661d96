# SPDX-License-Identifier: BSD-3-Clause
# Every target works on a fresh Debian 12 machine as root: it installs what is missing first.
.PHONY: deps build test demo tour bench test-asan fuzz clean

JOBS ?= $(shell nproc 2>/dev/null || echo 2)

deps:
	@./scripts/install-deps.sh

build: deps
	cmake --preset default
	cmake --build --preset default -j $(JOBS)

test: build
	ctest --preset default -j $(JOBS)

# The navigation demo: the LEGO phantom's CT and plan, the simulated tracker and a scripted session
# (pivot calibration, registration, then a tour of the targets), served at http://127.0.0.1:8090/
# with OpenIGTLink on 18944, until Ctrl-C. DEMO_ARGS passes options on (e.g. --exit-after 60).
demo: build
	./build/bin/ignav navigate --demo $(DEMO_ARGS)

# A tour of the toolkit's commands on the simulated world (CTs, recordings, camera calibration).
tour: build
	./scripts/tour.sh build

bench:
	@./scripts/install-deps.sh --bench
	cmake --preset bench
	cmake --build --preset bench -j $(JOBS)
	./scripts/bench.sh build-bench

test-asan: deps
	cmake --preset asan
	cmake --build --preset asan -j $(JOBS)
	ctest --preset asan -j $(JOBS)

# The fuzz targets under libFuzzer (clang 16, ASan, UBSan), FUZZ_SECONDS each (60 by default): the
# OpenIGTLink decoder, seeded with the reference messages, then the navigation page's commands,
# seeded with what the page sends. A crash leaves its input in build-fuzz/.
FUZZ_SECONDS ?= 60
fuzz:
	@./scripts/install-deps.sh --fuzz
	cmake -S libs/streaming/fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-16
	cmake --build build-fuzz
	mkdir -p build-fuzz/corpus build-fuzz/viewer-corpus
	cp tests/data/openigtlink/*.bin build-fuzz/corpus/
	cp libs/streaming/fuzz/viewer_seeds/*.json build-fuzz/viewer-corpus/
	cd build-fuzz && ./igtl_decode_fuzz corpus -max_total_time=$(FUZZ_SECONDS) -max_len=65536
	cd build-fuzz && ./viewer_command_fuzz viewer-corpus -max_total_time=$(FUZZ_SECONDS) -max_len=4096

clean:
	rm -rf build build-asan build-bench build-fuzz
