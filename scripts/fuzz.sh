#!/usr/bin/env bash
# Builds the libFuzzer harnesses of the input readers (tests/fuzz, docs/fuzzing.md) with clang
# in build-fuzz/ and runs each for SECONDS (default 20), starting from its seeds
# (tests/fuzz/corpus/NAME, the matching files of examples/, tests/fuzz/regressions/NAME) and
# the corpus it grew in earlier runs (build-fuzz/fuzz/NAME/corpus). Prints the executions of
# each harness; exits 1 if any found a crash, a sanitizer error, a leak, an out-of-memory or a
# timeout, after copying the input to tests/fuzz/regressions/NAME/ (fix it, then commit it:
# ctest replays that directory). Further arguments go to every libFuzzer run, e.g.
#   scripts/fuzz.sh 3600 -jobs=4 -workers=2
# Environment: PKMCAL_FUZZ_CXX (default clang++-14); PKMCAL_FUZZ_FLAGS, the optimisation and
# debug flags (default -O1 -g1; read when build-fuzz/ is first configured); PKMCAL_FUZZ_MAX_LEN
# overrides every harness's -max_len (tests/fuzz/CMakeLists.txt sets them).
# PKMCAL_FUZZ_BUILD_DIR=DIR uses another build directory instead of build-fuzz/: one configured
# with -DPKMCAL_FUZZ=ON already (.ci/run's build-asan/, which also builds the tests with the
# same libraries), or a new one that this script configures as it would build-fuzz/.
# PKMCAL_FUZZ_RUNS=N makes a run reproducible (what CI does): each harness then stops after N
# executions from the fixed random seed PKMCAL_FUZZ_SEED (default 1), SECONDS only a cap, and
# it starts from the seeds alone (not from the corpus earlier runs grew, which differs from
# machine to machine), so the same build finds the same inputs wherever it runs.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
seconds=${1:-20}
shift || true
if ! [[ $seconds =~ ^[0-9]+$ ]] || [ "$seconds" -eq 0 ]; then
  echo "usage: scripts/fuzz.sh [SECONDS] [LIBFUZZER-FLAG...]" >&2
  exit 2
fi
build=${PKMCAL_FUZZ_BUILD_DIR:-build-fuzz}
[[ $build = /* ]] || build=$root/$build
if [ -n "${PKMCAL_FUZZ_RUNS:-}" ] && ! [[ $PKMCAL_FUZZ_RUNS =~ ^[1-9][0-9]*$ ]]; then
  echo "scripts/fuzz.sh: PKMCAL_FUZZ_RUNS must be a positive count, not '$PKMCAL_FUZZ_RUNS'" >&2
  exit 2
fi

bash scripts/install-deps.sh fuzz
start=$(date +%s)
if [ -f "$build/CMakeCache.txt" ]; then
  if ! grep -q '^PKMCAL_FUZZ:BOOL=ON$' "$build/CMakeCache.txt"; then
    echo "scripts/fuzz.sh: $build is not configured with -DPKMCAL_FUZZ=ON" >&2
    exit 2
  fi
else
  configure=(-DCMAKE_CXX_COMPILER="${PKMCAL_FUZZ_CXX:-clang++-14}" -DPKMCAL_FUZZ=ON
             -DPKMCAL_BUILD_TESTS=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo
             # -O1 -g1, assertions left on: line numbers in the reports, and it compiles in
             # three quarters of the CPU time of -O2 -g (docs/testing.md); PKMCAL_FUZZ_FLAGS
             # overrides them, e.g. "-O2 -g" for a long run.
             "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=${PKMCAL_FUZZ_FLAGS:--O1 -g1}")
  command -v ninja >/dev/null 2>&1 && configure+=(-G Ninja)
  command -v ccache >/dev/null 2>&1 && configure+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  cmake -S . -B "$build" "${configure[@]}" >/dev/null
fi
cmake --build "$build" --target pkmcal_fuzz --parallel "$(nproc)" >"$build/fuzz-build.log" 2>&1 \
  || { cat "$build/fuzz-build.log" >&2; exit 1; }
echo "fuzz: harnesses built in $(( $(date +%s) - start )) s"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# The harnesses run side by side, one a core (each libFuzzer process is single-threaded, so
# each still gets a core for its SECONDS); one at a time when libFuzzer flags are given (they
# may ask for -jobs/-workers of their own), or with PKMCAL_FUZZ_PARALLEL=1.
parallel=${PKMCAL_FUZZ_PARALLEL:-$(nproc)}
[ $# -ne 0 ] && parallel=${PKMCAL_FUZZ_PARALLEL:-1}
fuzz_one() {  # NAME EXE SEEDS MAX_LEN [LIBFUZZER-FLAG...]: runs one, writes $run/result
  local name=$1 exe=$2 seeds=$3 max_len=$4
  shift 4
  local run=$build/fuzz/$name
  local dirs flags t0 rc elapsed
  dirs=("$run/corpus" "$root/tests/fuzz/corpus/$name" "$run/examples")
  [ -d "tests/fuzz/regressions/$name" ] && dirs+=("$root/tests/fuzz/regressions/$name")
  flags=(-max_total_time="$seconds" -max_len="$max_len" -timeout=25 -rss_limit_mb=2048
         -print_final_stats=1 -artifact_prefix="$run/artifacts/")
  if [ -n "${PKMCAL_FUZZ_RUNS:-}" ]; then
    dirs[0]=$run/corpus-reproducible
    rm -rf "${dirs[0]}" && mkdir -p "${dirs[0]}"
    flags+=(-runs="$PKMCAL_FUZZ_RUNS" -seed="${PKMCAL_FUZZ_SEED:-1}" -reload=0)
  fi
  [ -f "tests/fuzz/$name.dict" ] && flags+=(-dict="$root/tests/fuzz/$name.dict")
  t0=$(date +%s)
  rc=0
  (cd "$run" && "$exe" "${flags[@]}" "$@" "${dirs[@]}") >"$run/main.log" 2>&1 || rc=$?
  elapsed=$(( $(date +%s) - t0 ))
  echo "$rc $elapsed" >"$run/result"
}
names=()
while IFS=$'\t' read -r name exe seeds max_len; do
  max_len=${PKMCAL_FUZZ_MAX_LEN:-$max_len}
  run=$build/fuzz/$name
  mkdir -p "$run/corpus" "$run/artifacts"
  rm -rf "$run/examples" "$run"/*.log "$run/result"
  mkdir -p "$run/examples"
  if [ "$seeds" != "-" ]; then
    for f in $seeds; do [ -f "$f" ] && cp "$f" "$run/examples/"; done
  fi
  while [ "$(jobs -rp | wc -l)" -ge "$parallel" ]; do wait -n || true; done
  fuzz_one "$name" "$exe" "$seeds" "$max_len" "$@" &
  names+=("$name")
done <"$build/bin/fuzz-harnesses.txt"
wait

failed=()
for name in "${names[@]}"; do
  run=$build/fuzz/$name
  read -r rc elapsed <"$run/result" || { rc=1; elapsed=0; }
  # Executions: the final stats of the run, or of each job's log with -jobs.
  execs=$(cat "$run"/*.log | awk '/^stat::number_of_executed_units:/ {n += $2} END {print n + 0}')
  rate=$(( execs / (elapsed > 0 ? elapsed : 1) ))
  if [ "$rc" -ne 0 ]; then
    failed+=("$name")
    echo "fuzz: $name FAILED (exit $rc) after $execs executions in $elapsed s; log $run/main.log:"
    grep -h -E "ERROR|SUMMARY|fuzz invariant|terminate|Test unit written|deadly|leak|timeout" \
      "$run"/*.log | head -20 || true
    mkdir -p "tests/fuzz/regressions/$name"
    for a in "$run"/artifacts/*; do
      [ -f "$a" ] || continue
      cp "$a" "tests/fuzz/regressions/$name/"
      echo "fuzz: kept $(basename "$a") in tests/fuzz/regressions/$name/ (fix it, then commit it)"
      rm -f "$a"
    done
  else
    echo "fuzz: $name: $execs executions in $elapsed s ($rate exec/s)," \
         "corpus $(ls "$run/corpus${PKMCAL_FUZZ_RUNS:+-reproducible}" | wc -l) inputs"
  fi
done

echo "fuzz: total $(( $(date +%s) - start )) s"
if [ ${#failed[@]} -ne 0 ]; then
  echo "fuzz: FAILED: ${failed[*]}" >&2
  exit 1
fi
