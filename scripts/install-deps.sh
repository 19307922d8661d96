#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Installs the Debian 12 packages that ignav's build, tests and demo need.
# Idempotent: it runs `apt-get update` and `apt-get install` only when a package is missing.
# With --bench it also installs the benchmarks' peer libraries; with --fuzz, clang for the fuzzers.
set -euo pipefail

packages=(
  # toolchain
  g++ cmake ninja-build make pkg-config
  # core, io, apps
  libeigen3-dev libfmt-dev libspdlog-dev nlohmann-json3-dev libcli11-dev zlib1g-dev libdeflate-dev
  # volumes (DICOM, NRRD, MHA, NIfTI) behind the io adapter
  libinsighttoolkit5-dev
  # isosurfaces of CTs (flying edges) behind the imaging adapter
  libvtk9-dev
  # cameras, ArUco markers (contrib, the pre-4.7 aruco API), camera calibration
  libopencv-dev libopencv-contrib-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev libnanoflann-dev libtbb-dev
  # surface reconstruction (ball pivoting) for the tracing coverage check
  libopen3d-dev
  # OpenIGTLink: Boost.Asio for the server and client; the reference library for interop tests
  libboost-dev libopenigtlink-dev
  # the browser viewer's end-to-end tests (headless, driven by playwright-core from npm)
  chromium
)
# The viewer is bundled with Node.js and npm (its packages pinned by web/package-lock.json); a
# machine that has them already (another packaging) keeps its own.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  packages+=(nodejs npm)
fi

# make bench: the peers timed against ours in the same binaries (PCL's ICP).
if [[ ${1:-} == --bench ]]; then
  packages+=(libpcl-dev)
fi
# make fuzz: clang and its libFuzzer runtime.
if [[ ${1:-} == --fuzz ]]; then
  packages+=(clang-16 libclang-rt-16-dev)
fi

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps: run as root or install sudo" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
