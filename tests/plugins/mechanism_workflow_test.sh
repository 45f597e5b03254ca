#!/usr/bin/env bash
# The user's workflow on every registered mechanism (the built-ins and the out-of-tree 6-PUS
# plugin): init -> simulate --perturb 1e-3 --noise 5e-6 --grid 4 -> calibrate on the even
# checkerboard half -> validate on the odd half, against the true machine on the same rows.
#
#   bash tests/plugins/mechanism_workflow_test.sh PATH_TO_PKMCAL TEST_PLUGIN_DIR
#
# Expected values are independent of the code under test: the noise floor is the simulated
# true machine validated on the same rows (interface.md: "validating M on it gives the noise
# floor"), and the nominal machine's error is the size of the manufacturing errors.
#   - calibrate --refine: mean position and orientation error <= 1.5x the floor, every seed;
#   - calibrate (the two-step plan alone): mean position error <= 2.5x the floor. The seed's
#     two steps are not statistically efficient on 32 rows (docs/benchmarks.md, "Small data
#     sets"): the bound is the worst of 40 seeds of the 3-RPS (2.23x) with margin; the
#     orientation ratio (up to ~5x here) is printed, not bounded.
#   - both at least 30x better than the nominal machine.
# Prints "PASS name" or "FAIL name: details" per check, then "N passed, M failed".

set -u
if [ $# -ne 2 ]; then
  echo "usage: bash $0 PATH_TO_PKMCAL TEST_PLUGIN_DIR" >&2
  exit 2
fi
PKMCAL=$1
case $PKMCAL in /*) ;; *) PKMCAL=$PWD/$PKMCAL ;; esac
PLUGINS=$(cd "$2" && pwd) || exit 2
command -v python3 >/dev/null || { echo "$0: python3 is needed" >&2; exit 2; }
PLUGIN=$PLUGINS/pkmcal_test_plugin_6pus.so
[ -r "$PLUGIN" ] || { echo "$0: no 6-PUS plugin in $PLUGINS" >&2; exit 2; }

WORK=$(mktemp -d -t pkmcal-workflow.XXXXXX) || exit 2
trap 'rm -rf "$WORK"' EXIT
unset PKMCAL_PLUGIN_PATH
pk() { "$PKMCAL" "$@" --plugin "$PLUGIN"; }

passed=0
failed=0
pass() { echo "PASS $1"; passed=$((passed + 1)); }
fail() { echo "FAIL $1: $2"; failed=$((failed + 1)); }

# Mean position and orientation errors of validate --json, as "position orientation".
means() {
  python3 -c 'import json,sys; j=json.load(open(sys.argv[1]))
print(j["position_error_m"]["mean"], j["orientation_error_rad"]["mean"])' "$1"
}

pk plugins --json >"$WORK/plugins.json" 2>"$WORK/err" || {
  fail "plugins --json" "$(head -c 300 "$WORK/err")"
  echo "$passed passed, $failed failed"
  exit 1
}
mapfile -t MECHANISMS < <(python3 -c 'import json,sys
for e in json.load(open(sys.argv[1]))["mechanisms"]: print(e["name"])' "$WORK/plugins.json")
if [ "${#MECHANISMS[@]}" -ge 4 ]; then
  pass "plugins --json lists ${#MECHANISMS[@]} mechanisms: ${MECHANISMS[*]}"
else
  fail "plugins --json lists the built-ins and the plugin" "${MECHANISMS[*]}"
fi

for mechanism in "${MECHANISMS[@]}"; do
  d=$WORK/$mechanism
  mkdir -p "$d"
  if ! pk init "$mechanism" --out "$d/nominal.json" >/dev/null 2>"$d/err"; then
    fail "$mechanism: init" "$(head -c 300 "$d/err")"
    continue
  fi
  for seed in 1 2 3; do
    name="$mechanism, seed $seed"
    if ! pk simulate --model "$d/nominal.json" --perturb 1e-3 --noise 5e-6 --grid 4 \
      --seed "$seed" --out "$d/id.csv" --split-out "$d/val.csv" --truth-out "$d/truth.json" \
      >/dev/null 2>"$d/err"; then
      fail "$name: simulate" "$(head -c 300 "$d/err")"
      continue
    fi
    pk validate --model "$d/truth.json" --data "$d/val.csv" --json >"$d/floor.json" 2>"$d/err"
    pk validate --model "$d/nominal.json" --data "$d/val.csv" --json >"$d/nominal-val.json" \
      2>>"$d/err"
    read -r floor_p floor_o < <(means "$d/floor.json")
    read -r nominal_p _ < <(means "$d/nominal-val.json")
    for plan in refine two-step; do
      flag=()
      limit=2.5
      orientation_limit=1e9  # printed only
      if [ "$plan" = refine ]; then
        flag=(--refine)
        limit=1.5
        orientation_limit=1.5
      fi
      if ! pk calibrate --model "$d/nominal.json" --data "$d/id.csv" --out "$d/$plan.json" \
        "${flag[@]}" >/dev/null 2>"$d/err" ||
        ! pk validate --model "$d/$plan.json" --data "$d/val.csv" --json >"$d/$plan-val.json" \
          2>"$d/err"; then
        fail "$name, $plan" "$(head -c 300 "$d/err")"
        continue
      fi
      read -r p o < <(means "$d/$plan-val.json")
      verdict=$(python3 -c "
p, o, fp, fo, n, limit, olimit = $p, $o, $floor_p, $floor_o, $nominal_p, $limit, $orientation_limit
ok = p <= limit * fp and o <= olimit * fo and n >= 30 * p
print('ok' if ok else 'bad', 'position %.3e m = %.3fx the floor %.3e, orientation %.3fx, nominal %.0fx worse'
      % (p, p / fp, fp, o / fo, n / p))")
      if [ "${verdict%% *}" = ok ]; then
        pass "$name, $plan: ${verdict#* } (limit ${limit}x)"
      else
        fail "$name, $plan" "${verdict#* } (limit ${limit}x)"
      fi
    done
  done
done

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
