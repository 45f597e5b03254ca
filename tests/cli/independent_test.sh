#!/usr/bin/env bash
# `ik --independent` (interface.md section 3) on the mechanisms whose platform only translates
# and on the 6-RUS (declared by its limbs, six coordinates x, y, z, alpha, beta, gamma):
# it inverts `fk` (the inputs back to 1e-9 from the position fk gives, at nominal and perturbed
# machines); a wrong count is a usage error (exit 2); `ik --pose` refuses an orientation off
# the platform's R0 by more than 1e-6 rad, saying by how much (exit 1); `plugins --json` lists
# each built-in's independent coordinates as the contract names them.
#
#   independent_test.sh PKMCAL
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
P=$(absolute "$1")
test_setup independent
cd "$WORK"

for mech in linear-delta rotary-delta; do
  run "$P" init "$mech" --out "$mech.json"
  run "$P" simulate --model "$mech.json" --perturb 1e-3 --seed 4 --grid 2 --out unused.csv \
    --truth-out "$mech-perturbed.json"
  for model in "$mech.json" "$mech-perturbed.json"; do
    for q in 0,0,0 0.03,-0.02,0.01 -0.04,0.02,0.035; do
      run "$P" fk --model "$model" --q "$q" --json
      if [ "$STATUS" -ne 0 ]; then fail "$model: fk at $q" "$(stderr_text)"; continue; fi
      xyz=$(json_value "$OUT" "','.join(repr(v) for v in j['position'])")
      run "$P" ik --model "$model" --independent "$xyz" --json
      if [ "$STATUS" -ne 0 ]; then fail "$model: ik --independent $xyz" "$(stderr_text)"; continue; fi
      if message=$(json_holds "$OUT" "
q = [float(v) for v in '$q'.split(',')]
for a, b in zip(j['q'], q): near(a, b, 1e-9, 'q')"); then
        pass "$model: ik --independent inverts fk at q = $q"
      else fail "$model: ik --independent inverts fk at q = $q" "$message"; fi
    done
  done
  expect_fail 2 "$mech: ik --independent with 2 numbers is a usage error" "expected 3" -- \
    "$P" ik --model "$mech.json" --independent 0,0
  # Turned by 2*asin(1e-5) = 2e-5 rad about x.
  expect_fail 1 "$mech: ik --pose refuses a turned platform, saying by how much" "2e-05 rad" -- \
    "$P" ik --model "$mech.json" --pose 0,0,-0.3,0.99999999995,0.00001,0,0
done

# The 6-RUS: fk gives the position and the Euler angles; ik --independent of those six numbers
# gives the inputs back.
run "$P" init 6-RUS --out rus.json
run "$P" simulate --model rus.json --perturb 1e-3 --seed 4 --grid 2 --out unused.csv \
  --truth-out rus-perturbed.json
for model in rus.json rus-perturbed.json; do
  for q in 0,0,0,0,0,0 0.2,-0.1,0.05,0.15,-0.2,0.1; do
    run "$P" fk --model "$model" --q "$q" --json
    if [ "$STATUS" -ne 0 ]; then fail "$model: fk at $q" "$(stderr_text)"; continue; fi
    six=$(json_value "$OUT" "','.join(repr(v) for v in j['position'] + j['euler_uvw_rad'])")
    run "$P" ik --model "$model" --independent "$six" --json
    if [ "$STATUS" -ne 0 ]; then fail "$model: ik --independent $six" "$(stderr_text)"; continue; fi
    if message=$(json_holds "$OUT" "
q = [float(v) for v in '$q'.split(',')]
for a, b in zip(j['q'], q): near(a, b, 1e-9, 'q')"); then
      pass "$model: ik --independent inverts fk at q = $q"
    else fail "$model: ik --independent inverts fk at q = $q" "$message"; fi
  done
done
expect_fail 2 "6-RUS: ik --independent with 3 numbers is a usage error" "expected 6" -- \
  "$P" ik --model rus.json --independent 0,0,0.4

run "$P" plugins --json
if message=$(json_holds "$OUT" "
m = {e['name']: e['independent_coordinates'] for e in j['mechanisms']}
assert m['3-PRS'] == m['3-RPS'] == ['alpha', 'beta', 'z'], m
assert m['6-UPS'] == m['6-RUS'] == ['x', 'y', 'z', 'alpha', 'beta', 'gamma'], m
assert m['linear-delta'] == m['rotary-delta'] == ['x', 'y', 'z'], m"); then
  pass "plugins --json: independent_coordinates as the contract names them"
else fail "plugins --json: independent_coordinates" "$message"; fi
finish
