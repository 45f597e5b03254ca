#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (ctest: unit tests and the command
# line against the contract). Benchmarks are not run here: build/bin/pkmcal_tests "[!benchmark]".
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh build
ctest --test-dir build --output-on-failure --parallel "$(nproc)"
