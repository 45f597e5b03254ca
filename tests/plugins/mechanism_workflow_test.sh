#!/usr/bin/env bash
# The user's workflow on every registered mechanism (the built-ins and the out-of-tree 6-PUS
# plugin): init -> simulate --perturb 1e-3 --noise 5e-6 --grid 4 -> calibrate on the even
# checkerboard half -> validate on the odd half, against the true machine on the same rows.
#
#   bash tests/plugins/mechanism_workflow_test.sh PATH_TO_PKMCAL TEST_PLUGIN_DIR MECHANISM [SEED...]
#   bash tests/plugins/mechanism_workflow_test.sh PATH_TO_PKMCAL TEST_PLUGIN_DIR --list NAME...
#
# The first form runs the workflow on one mechanism for each SEED (default 1 2 3);
# tests/CMakeLists.txt registers one ctest entry per mechanism. The second checks that
# `plugins --json` lists exactly the mechanisms NAME... (those registered as entries), so that
# a new mechanism cannot go untested.
#
# Expected values are independent of the code under test. The noise floor is computed from the
# data files alone (tests/cli/pose_floor.py): the mean distance and rotation angle between each
# held-out row's noisy pose and its true pose, the latter built (Eqs. 22-23, in python) from the
# same rows simulated without noise in points form (same seed: same machine, reflectors and
# configurations). The true machine, validated by pkmcal on the same rows, must give exactly
# that floor (interface.md: "validating M on it gives the noise floor"); the floor must match
# its Monte Carlo expectation for 5 um of noise on each reflector coordinate; and the nominal
# machine's error is the size of the manufacturing errors.
#   - calibrate (the default: the mechanism's whole plan, its joint refinement stage included):
#     mean position and orientation error <= 1.5x the floor, every seed;
#   - calibrate --refine (accepted, changes nothing): the same model file, byte for byte;
#   - calibrate --seed-only (the seed's staged steps alone): mean position error <= 2.5x the
#     floor. The seed's two steps are not statistically efficient on 32 rows
#     (docs/benchmarks.md, "Small data sets"): the bound is the worst of 40 seeds of the 3-RPS
#     (2.23x) with margin; the orientation ratio (up to ~5x here) is printed, not bounded.
#   - both at least 30x better than the nominal machine.
#   - calibrate --validate on the held-out file reports the errors the separate validate run
#     of the written model gives (1e-9 relative: the model file's 17 digits).
# Prints "PASS name" or "FAIL name: details" per check, then "N passed, M failed".

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=../cli/lib.sh
source "$HERE/../cli/lib.sh"

if [ $# -lt 3 ]; then
  echo "usage: bash $0 PATH_TO_PKMCAL TEST_PLUGIN_DIR (MECHANISM [SEED...] | --list NAME...)" >&2
  exit 2
fi
PKMCAL=$(absolute "$1")
PLUGINS=$(cd "$2" && pwd)
shift 2
PLUGIN=$PLUGINS/pkmcal_test_plugin_6pus.so
[ -r "$PLUGIN" ] || { echo "$0: no 6-PUS plugin in $PLUGINS" >&2; exit 2; }
FLOOR=$HERE/../cli/pose_floor.py
NOISE=5e-6

test_setup "workflow-$1"
pk() { "$PKMCAL" "$@" --plugin "$PLUGIN"; }

if [ "$1" = --list ]; then
  shift
  run pk plugins --json
  expected=$(printf '%s\n' "$@" | sort | tr '\n' ' ')
  if [ "$STATUS" -ne 0 ]; then
    fail "plugins --json" "exit $STATUS; $(stderr_text)"
  else
    listed=$(json_value "$OUT" "' '.join(sorted(e['name'] for e in j['mechanisms'])) + ' '")
    if [ "$listed" = "$expected" ]; then
      pass "plugins --json lists the mechanisms with workflow entries: $listed"
    else
      fail "plugins --json lists the mechanisms with workflow entries" \
        "listed: $listed; entries in tests/CMakeLists.txt: $expected"
    fi
  fi
  finish
fi

mechanism=$1
shift
SEEDS=("$@")
[ ${#SEEDS[@]} -gt 0 ] || SEEDS=(1 2 3)

d=$WORK/data
mkdir -p "$d"
run pk init "$mechanism" --out "$d/nominal.json"
if [ "$STATUS" -ne 0 ]; then
  fail "$mechanism: init" "$(stderr_text)"
  finish
fi

for seed in "${SEEDS[@]}"; do
  name="$mechanism, seed $seed"
  common=(--model "$d/nominal.json" --perturb 1e-3 --grid 4 --seed "$seed")
  run pk simulate "${common[@]}" --noise "$NOISE" --out "$d/id.csv" --split-out "$d/val.csv" \
    --truth-out "$d/truth.json"
  if [ "$STATUS" -ne 0 ]; then
    fail "$name: simulate" "$(stderr_text)"
    continue
  fi
  # The same rows without noise, as reflector points: the true poses and the reflector layout.
  run pk simulate "${common[@]}" --noise 0 --form points --out "$d/id-exact.csv" \
    --split-out "$d/val-exact.csv"
  if [ "$STATUS" -ne 0 ]; then
    fail "$name: simulate --noise 0 --form points" "$(stderr_text)"
    continue
  fi
  py "$FLOOR" "$d/val.csv" "$d/val-exact.csv" "$d/val-exact.csv" "$NOISE" >"$d/floor.json"

  run pk validate --model "$d/truth.json" --data "$d/val.csv" --json
  cp "$OUT" "$d/truth-val.json"
  if [ "$STATUS" -ne 0 ]; then
    fail "$name: validate the true machine" "$(stderr_text)"
    continue
  fi
  run pk validate --model "$d/nominal.json" --data "$d/val.csv" --json
  cp "$OUT" "$d/nominal-val.json"
  if [ "$STATUS" -ne 0 ]; then
    fail "$name: validate the nominal machine" "$(stderr_text)"
    continue
  fi
  # The true machine's errors are the data's noise: the means pkmcal reports equal the floor
  # computed from the files (1e-9 relative: 17-digit files and FK converged to ~1e-12 m).
  # And the floor is that of 5 um noise: the realised mean over the held-out rows lies within
  # 4 standard deviations (of the mean over independent rows, plus the Monte Carlo's own) of
  # its expectation; a wrong noise level, or noise left out of some coordinates, fails this.
  if message=$(json_holds "$d/floor.json" "
t = json.load(open('$d/truth-val.json'))
for key, what in (('position_error_m', 'position'), ('orientation_error_rad', 'orientation')):
    unit = key.rsplit('_', 1)[1]
    realised = j[f'realised_{what}_{unit}']
    near(t[key]['mean'], realised, 1e-9 * realised + 1e-13, f'true machine: {key}.mean')
    tol = 4 * (j[f'sd_{what}_{unit}'] + j[f'mc_sd_{what}_{unit}'])
    near(realised, j[f'expected_{what}_{unit}'], tol, f'realised mean {what} error')
assert t['poses'] == j['rows'] and t['fk_failures'] == 0, (t['poses'], j['rows'], t['fk_failures'])
print(f\"position {j['realised_position_m']:.3e} m (expected {j['expected_position_m']:.3e}), \"
      f\"orientation {j['realised_orientation_rad']:.3e} rad (expected {j['expected_orientation_rad']:.3e})\")" 2>&1); then
    pass "$name: the true machine validates to the independent noise floor, that of ${NOISE} m noise: $message"
  else
    fail "$name: the true machine validates to the independent noise floor" "$message"
  fi

  for plan in default seed-only; do
    flag=(--validate "$d/val.csv" --report "$d/$plan-report.json")
    limit=1.5
    orientation_limit=1.5
    if [ "$plan" = seed-only ]; then
      flag+=(--seed-only)
      limit=2.5
      orientation_limit=1e9  # printed only
    fi
    run pk calibrate --model "$d/nominal.json" --data "$d/id.csv" --out "$d/$plan.json" "${flag[@]}"
    if [ "$STATUS" -ne 0 ]; then
      fail "$name, $plan: calibrate" "$(stderr_text)"
      continue
    fi
    run pk validate --model "$d/$plan.json" --data "$d/val.csv" --json
    if [ "$STATUS" -ne 0 ]; then
      fail "$name, $plan: validate" "$(stderr_text)"
      continue
    fi
    if message=$(json_holds "$OUT" "
f = json.load(open('$d/floor.json'))
n = json.load(open('$d/nominal-val.json'))['position_error_m']['mean']
fp, fo = f['realised_position_m'], f['realised_orientation_rad']
p = finite(j['position_error_m']['mean'], 'position_error_m.mean')
o = finite(j['orientation_error_rad']['mean'], 'orientation_error_rad.mean')
assert j['fk_failures'] == 0, j['fk_failures']
text = 'position %.3e m = %.3fx the floor %.3e, orientation %.3fx, nominal %.0fx worse' % (p, p / fp, fp, o / fo, n / p)
assert p <= $limit * fp and o <= $orientation_limit * fo and n >= 30 * p, text
print(text)" 2>&1); then
      pass "$name, $plan: $message (limit ${limit}x)"
    else
      fail "$name, $plan" "$message (limit ${limit}x)"
    fi
    if message=$(json_holds "$OUT" "
r = json.load(open('$d/$plan-report.json'))['validation']
assert r['poses'] == j['poses'] and r['fk_failures'] == j['fk_failures'], (r, j)
for key in ('position_error_m', 'orientation_error_rad', 'euler_error_rad'):
    for s in ('mean', 'rms', 'max'):
        near(r[key][s], j[key][s], 1e-9 * j[key][s] + 1e-15, f'validation.{key}.{s}')" 2>&1); then
      pass "$name, $plan: calibrate --validate reports the separate validate run's errors"
    else
      fail "$name, $plan: calibrate --validate reports the separate validate run's errors" "$message"
    fi
  done
  # --refine is still accepted and changes nothing.
  run pk calibrate --model "$d/nominal.json" --data "$d/id.csv" --out "$d/refine.json" --refine
  if [ "$STATUS" -eq 0 ] && cmp -s "$d/refine.json" "$d/default.json"; then
    pass "$name: calibrate --refine writes the default's model, byte for byte"
  else
    fail "$name: calibrate --refine writes the default's model, byte for byte" \
      "exit $STATUS; $(stderr_text)"
  fi
done

finish
