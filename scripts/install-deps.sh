#!/usr/bin/env bash
# Installs the Debian packages pkmcal needs to build and test, and nothing else.
# Idempotent: when every package is present it prints nothing and touches nothing.
# Runs `apt-get update` once, only when something is missing.
# Usage: install-deps.sh [GROUP...]; the optional groups add packages for one task:
#   fuzz  clang and its runtimes: libFuzzer, ASan and UBSan (scripts/fuzz.sh)
#   bench valgrind: instruction counts with callgrind (scripts/fused-floor.sh, docs/benchmarks.md)
set -euo pipefail

packages=(
  g++ cmake ninja-build pkg-config python3
  libeigen3-dev libnlopt-cxx-dev libboost-graph-dev libfmt-dev
  catch2 libcli11-dev nlohmann-json3-dev
  libxml2-utils  # xmllint: the tests check that `pkmcal report` pages are well-formed
)
for group in "$@"; do
  case $group in
    # clang-14 only recommends the runtimes (libclang_rt.fuzzer-x86_64.a and the sanitizers').
    fuzz) packages+=(clang-14 libclang-rt-14-dev) ;;
    bench) packages+=(valgrind) ;;
    *) echo "install-deps: unknown package group '$group' (known: fuzz, bench)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
