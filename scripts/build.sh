#!/usr/bin/env bash
# Configures and builds pkmcal in BUILD_DIR (default: build). Extra arguments go to CMake's
# configure step, e.g. scripts/build.sh build-asan -DPKMCAL_SANITIZE=ON.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${1:-build}
shift || true
generator=()
command -v ninja >/dev/null 2>&1 && [ ! -f "$build_dir/Makefile" ] && generator=(-G Ninja)
cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build_dir" --parallel "$(nproc)"
