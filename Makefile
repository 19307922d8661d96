# SPDX-License-Identifier: BSD-3-Clause
# Every target works on a fresh Debian 12 machine as root: it installs what is missing first.
.PHONY: deps build test demo bench test-asan clean

JOBS ?= $(shell nproc 2>/dev/null || echo 2)

deps:
	@./scripts/install-deps.sh

build: deps
	cmake --preset default
	cmake --build --preset default -j $(JOBS)

test: build
	ctest --preset default -j $(JOBS)

demo: build
	./scripts/demo.sh build

bench:
	@./scripts/install-deps.sh --bench
	cmake --preset bench
	cmake --build --preset bench -j $(JOBS)
	./scripts/bench.sh build-bench

test-asan: deps
	cmake --preset asan
	cmake --build --preset asan -j $(JOBS)
	ctest --preset asan -j $(JOBS)

clean:
	rm -rf build build-asan build-bench
