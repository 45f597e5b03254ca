#!/usr/bin/env bash
# pkmcal's 3-PRS calibration against its fused floor (tests/benchmarks/prs3_fused_floor.h) on
# the 216-pose experiment's 108 identification rows: instructions of one calibration of each
# (callgrind, inclusive, one run for all four), then the median thread CPU time of each over
# 2001 interleaved rounds. Not in CI (valgrind: scripts/install-deps.sh bench).
#   scripts/fused-floor.sh [build-dir]
set -euo pipefail
build=${1:-build}
tests=$(realpath "$build/bin/pkmcal_floor_tests")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" "$tests" "[.floor-once]" \
  >/dev/null 2>&1
callgrind_annotate --inclusive=yes "$work/cg.out" 2>/dev/null | python3 -c '
import re, sys
counts = {}
for line in sys.stdin:
    m = re.match(r"\s*([\d,]+) .*Measured(\w+)\(", line)
    if m: counts[m.group(2)] = int(m.group(1).replace(",", ""))
print("instructions of one calibration (callgrind):")
for plan in ("TwoSteps", "DefaultPlan"):
    f, p = counts["Floor" + plan], counts["Pkmcal" + plan]
    print("  %-12s floor %.3f M, pkmcal %.3f M (%.2fx)" % (plan, f / 1e6, p / 1e6, p / f))
'
"$tests" "[.floor-cpu]" | grep -E "^(median|two steps)"
