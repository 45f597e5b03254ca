#!/usr/bin/env bash
# Cost of `calibrate` (the seed's two steps, --seed-only, and the default plan) and
# `validate` against the number of poses: simulates a 3-PRS data set per size (pose form,
# full-precision numbers, 5 um noise), runs each command once in its own process and prints
# a Markdown table of its CPU time (user + system, /usr/bin/time) and peak resident memory
# per pose. Not in CI: the largest sizes take minutes and gigabytes of disk.
#   scripts/scaling.sh [build-dir] [grid levels ...] > scaling.md
# Levels L give L^3 poses: the default 5 10 22 47 100 160 gives 125 to 4.1e6 poses (10^7
# poses, L = 216, would be a 2.1 GB file: over the 1 GiB input limit of interface.md).
set -euo pipefail
build=${1:-build}
shift || true
levels=("$@")
[ ${#levels[@]} -gt 0 ] || levels=(5 10 22 47 100 160)
pk=$(realpath "$build/bin/pkmcal")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
"$pk" init 3-PRS --out nominal.json >/dev/null

echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load average $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%Y-%m-%d)."
echo
echo "| poses | command | CPU [s] | CPU per pose [us] | peak RSS [MB] | peak RSS per pose [B] |"
echo "|---:|---|---:|---:|---:|---:|"
measure() {  # poses label command...
  local poses=$1 label=$2
  shift 2
  /usr/bin/time -f '%U %S %M' -o time.txt "$@" >/dev/null
  read -r user sys rss_kb <time.txt
  awk -v n="$poses" -v l="$label" -v u="$user" -v s="$sys" -v r="$rss_kb" 'BEGIN {
    cpu = u + s
    printf "| %d | %s | %.3f | %.3f | %.1f | %.0f |\n", n, l, cpu, 1e6 * cpu / n, r / 1024, 1024 * r / n
  }'
}
for level in "${levels[@]}"; do
  "$pk" simulate --model nominal.json --grid "$level" --noise 5e-6 --perturb 1e-3 --seed 4 \
    --out rows.csv 2>/dev/null
  poses=$(( $(grep -cv '^#' rows.csv) - 1 ))
  measure "$poses" "calibrate --seed-only" "$pk" calibrate --model nominal.json --data rows.csv \
    --out seed.json --seed-only
  measure "$poses" "calibrate" "$pk" calibrate --model nominal.json --data rows.csv --out plan.json
  measure "$poses" "validate" "$pk" validate --model plan.json --data rows.csv
  measure "$poses" "validate --json --rows" "$pk" validate --model plan.json --data rows.csv \
    --json --rows
  rm -f rows.csv
done
