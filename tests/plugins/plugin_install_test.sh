#!/usr/bin/env bash
# The installed pkmcal package, used from outside (OMPL's tests/cmake_export, for plugins):
# installs a build into a temporary prefix and, in two parts that run as separate ctest entries
# (each with its own prefix):
#   plugin: builds examples/out_of_tree_plugin against the prefix as a separate CMake project
#           and runs the whole workflow through the plugin with the installed pkmcal: init ->
#           simulate (perturbed machine, noisy tracker, checkerboard split) -> calibrate ->
#           validate, where the calibrated model must validate within 1.5x the noise floor;
#   app:    the package's version file refuses a version it does not have, and an application
#           of its own links the optional component nlopt.
#
#   bash tests/plugins/plugin_install_test.sh [--part plugin|app] BUILD_DIR SOURCE_DIR [CMAKE [GENERATOR [CXX [SANITIZED]]]]
#
# Without --part, both parts. SANITIZED = 1: the build uses PKMCAL_SANITIZE; the test is
# skipped (exit 77), since a plugin cannot link the instrumented archives without the sanitizer
# runtime.

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=../cli/lib.sh
source "$HERE/../cli/lib.sh"

PARTS=(plugin app)
if [ "${1:-}" = --part ]; then
  PARTS=("${2:-}")
  case ${PARTS[0]} in plugin|app) ;; *) echo "$0: --part plugin or app" >&2; exit 2 ;; esac
  shift 2
fi
if [ $# -lt 2 ]; then
  echo "usage: bash $0 [--part plugin|app] BUILD_DIR SOURCE_DIR [CMAKE [GENERATOR [CXX [SANITIZED]]]]" >&2
  exit 2
fi
BUILD=$1
SOURCE=$2
CMAKE=${3:-cmake}
GENERATOR=${4:-}
CXX_COMPILER=${5:-}
SANITIZED=${6:-0}
if [ "$SANITIZED" = "1" ]; then
  echo "SKIP: a sanitizer build is not installed (install from a build without PKMCAL_SANITIZE)"
  exit 77
fi

test_setup "install-$(IFS=-; echo "${PARTS[*]}")"
PREFIX=$WORK/prefix

# step NAME COMMAND...: runs it with its output in $WORK/log; a failure ends the test.
step() {
  local name=$1
  shift
  if "$@" >"$WORK/log" 2>&1; then
    pass "$name"
  else
    fail "$name" "$(tail -n 15 "$WORK/log" | tr '\n' '|')"
    finish
  fi
}
# The generator and compiler of this build, for the projects configured here.
configure_options() {
  if [ -n "$GENERATOR" ]; then printf '%s\n' -G "$GENERATOR"; fi
  if [ -n "$CXX_COMPILER" ]; then printf '%s\n' "-DCMAKE_CXX_COMPILER=$CXX_COMPILER"; fi
}
mapfile -t OPTIONS < <(configure_options)

step "cmake --install into a temporary prefix" "$CMAKE" --install "$BUILD" --prefix "$PREFIX"
for f in lib/cmake/pkmcal/pkmcalConfig.cmake lib/cmake/pkmcal/pkmcalConfigVersion.cmake \
         include/pkmcal/framework/plugin_api.h include/pkmcal/framework/topology.h \
         include/pkmcal/constraints/point_on_sphere.h bin/pkmcal; do
  [ -e "$PREFIX/$f" ] || { fail "the prefix holds $f" "missing"; finish; }
done
pass "the prefix holds the package config, its version file, the headers and pkmcal"
PKMCAL=$PREFIX/bin/pkmcal

part_plugin() {
# The example, configured from outside the tree, knowing only the prefix.
step "configure examples/out_of_tree_plugin against the installed package" \
  "$CMAKE" -S "$SOURCE/examples/out_of_tree_plugin" -B "$WORK/build" \
  -DCMAKE_PREFIX_PATH="$PREFIX" -DCMAKE_BUILD_TYPE=Release ${OPTIONS[@]+"${OPTIONS[@]}"}
step "build the out-of-tree plugin" "$CMAKE" --build "$WORK/build"
local PLUGIN lines
PLUGIN=$(find "$WORK/build" -maxdepth 1 -name '*.so' -print -quit)
[ -n "$PLUGIN" ] || { fail "the build made a shared library" "none in $WORK/build"; finish; }
# Declared by its limbs: at most 80 lines of code (neither blank nor only a comment).
lines=$(awk '!/^[[:space:]]*$/ && !/^[[:space:]]*\/\// { n++ } END { print n + 0 }' \
  "$SOURCE/examples/out_of_tree_plugin/pus6_plugin.cpp")
if [ "$lines" -gt 0 ] && [ "$lines" -le 80 ]; then pass "the plugin is $lines lines of code"; else fail "the plugin is at most 80 lines of code" "$lines lines"; fi

# plugins --json: the plugin's mechanism with the plugin's path as its source.
local LISTED="
m = [e for e in j['mechanisms'] if e['name'] == '6-PUS']
assert len(m) == 1 and m[0]['source'] == '$PLUGIN' and m[0]['actuators'] == 6, (m, '$PLUGIN')
assert any(e['name'] == '3-PRS' and e['source'] == 'built-in' for e in j['mechanisms']), j"
expect_json "pkmcal --plugin: plugins --json lists 6-PUS from $PLUGIN" "$LISTED" \
  -- "$PKMCAL" --plugin "$PLUGIN" plugins --json
expect_json "PKMCAL_PLUGIN_PATH: plugins --json lists 6-PUS from $PLUGIN" "$LISTED" \
  -- env PKMCAL_PLUGIN_PATH="$(dirname "$PLUGIN")" "$PKMCAL" plugins --json

# The workflow: a machine ~1 mm off its nominal design, tracker noise 5 um, 4^6 grid split in
# two checkerboard halves (identify, validate).
local D=$WORK/data
mkdir -p "$D"
step "init 6-PUS" "$PKMCAL" --plugin "$PLUGIN" init 6-PUS --out "$D/nominal.json"
local common=(--model "$D/nominal.json" --perturb 1e-3 --grid 4 --seed 7)
step "simulate --perturb 1e-3 --noise 5e-6 --grid 4 --split-out" \
  env PKMCAL_PLUGIN_PATH="$(dirname "$PLUGIN")" "$PKMCAL" simulate "${common[@]}" --noise 5e-6 \
  --out "$D/identify.csv" --split-out "$D/validate.csv" --truth-out "$D/truth.json"
# The same rows without noise, as reflector points, for the floor computed without pkmcal.
step "simulate --noise 0 --form points (the true poses)" \
  "$PKMCAL" --plugin "$PLUGIN" simulate "${common[@]}" --noise 0 --form points \
  --out "$D/identify-exact.csv" --split-out "$D/validate-exact.csv"
step "calibrate" "$PKMCAL" calibrate --plugin "$PLUGIN" --model "$D/nominal.json" \
  --data "$D/identify.csv" --out "$D/calibrated.json" --report "$D/report.json"
step "validate the true machine" "$PKMCAL" validate --plugin "$PLUGIN" --model "$D/truth.json" \
  --data "$D/validate.csv" --json
cp "$WORK/log" "$D/truth-validation.json"
step "validate the calibrated machine" "$PKMCAL" validate --plugin "$PLUGIN" \
  --model "$D/calibrated.json" --data "$D/validate.csv" --json
cp "$WORK/log" "$D/calibrated-validation.json"
step "validate the nominal machine" "$PKMCAL" validate --plugin "$PLUGIN" \
  --model "$D/nominal.json" --data "$D/validate.csv" --json
cp "$WORK/log" "$D/nominal-validation.json"
py "$HERE/../cli/pose_floor.py" "$D/validate.csv" "$D/validate-exact.csv" \
  "$D/validate-exact.csv" 5e-6 >"$D/floor.json"

# The floor: the mean distance between the noisy and the true poses of the held-out rows,
# from the files alone (tests/cli/pose_floor.py). The true machine, validated by the installed
# pkmcal, must report exactly it (1e-9 relative); the calibrated one must be within 1.5x of it.
local message
if message=$(py - "$D" 2>&1 <<'PYTHON'
import json, sys
d = sys.argv[1]
v = {k: json.load(open(f"{d}/{k}-validation.json")) for k in ("truth", "calibrated", "nominal")}
floor = json.load(open(f"{d}/floor.json"))
report = json.load(open(f"{d}/report.json"))
limbs = [l for s in report["stages"] for l in s["limbs"]]
assert len(limbs) == 6 and all(l["termination"] == "converged" for l in limbs), report["stages"]
for k, r in v.items():
    assert r["fk_failures"] == 0, (k, r["fk_failures"])
    assert r["poses"] == floor["rows"], (k, r["poses"], floor["rows"])
independent = floor["realised_position_m"]
truth = v["truth"]["position_error_m"]["mean"]
calibrated = v["calibrated"]["position_error_m"]["mean"]
nominal = v["nominal"]["position_error_m"]["mean"]
assert abs(truth - independent) <= 1e-9 * independent, \
    f"the true machine's mean error {truth!r} m is not the floor {independent!r} m"
print(f"mean position error on {v['truth']['poses']} held-out poses: noise floor {independent:.4e} m, "
      f"calibrated {calibrated:.4e} m ({calibrated / independent:.4f}x), nominal {nominal:.4e} m")
assert calibrated <= 1.5 * independent, f"calibrated {calibrated:.4e} m > 1.5 x the floor {independent:.4e} m"
assert nominal > 100 * independent, "the nominal machine should be far off (is the data perturbed?)"
PYTHON
); then
  pass "calibrated mean position error <= 1.5x the noise floor: $message"
else
  fail "calibrated mean position error <= 1.5x the noise floor" "$message"
fi
}

part_app() {
# A project asking for a version the package does not have is refused (versioned config).
mkdir -p "$WORK/too_new"
cat >"$WORK/too_new/CMakeLists.txt" <<'EOF'
cmake_minimum_required(VERSION 3.25)
project(too_new LANGUAGES NONE)
find_package(pkmcal 99 CONFIG REQUIRED)
EOF
if "$CMAKE" -S "$WORK/too_new" -B "$WORK/too_new/b" -DCMAKE_PREFIX_PATH="$PREFIX" \
    >"$WORK/log" 2>&1; then
  fail "find_package(pkmcal 99) is refused" "it configured"
elif grep -q "pkmcalConfigVersion.cmake" "$WORK/log" || grep -qi "version" "$WORK/log"; then
  pass "find_package(pkmcal 99) is refused by the version file"
else
  fail "find_package(pkmcal 99) is refused by the version file" "$(tail -n 5 "$WORK/log" | tr '\n' '|')"
fi

# An application of its own: the optional component nlopt (pkmcal::nlopt and NLopt itself).
mkdir -p "$WORK/app"
cat >"$WORK/app/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.25)
project(pkmcal_app LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(pkmcal 0.1 CONFIG REQUIRED COMPONENTS nlopt)
add_executable(list_optimizers main.cpp)
target_link_libraries(list_optimizers PRIVATE pkmcal::nlopt)
CMAKE
cat >"$WORK/app/main.cpp" <<'CXX'
#include <cstdio>

#include "pkmcal/framework/optimizer_registry.h"
#include "pkmcal/plugins/nlopt_optimizer.h"

int main() {
  pkmcal::OptimizerRegistry registry;
  pkmcal::RegisterNativeOptimizers(registry);
  pkmcal::RegisterNloptOptimizers(registry);
  for (const std::string& name : registry.Names()) std::printf("%s\n", name.c_str());
}
CXX
step "configure an application with find_package(pkmcal COMPONENTS nlopt)" \
  "$CMAKE" -S "$WORK/app" -B "$WORK/app/b" -DCMAKE_PREFIX_PATH="$PREFIX" ${OPTIONS[@]+"${OPTIONS[@]}"}
step "build it against pkmcal::nlopt" "$CMAKE" --build "$WORK/app/b"
run "$WORK/app/b/list_optimizers"
if [ "$STATUS" -eq 0 ] && grep -qx "nlopt:LD_SLSQP" "$OUT"; then
  pass "the application lists nlopt:LD_SLSQP"
else
  fail "the application lists nlopt:LD_SLSQP" "exit $STATUS: $(tr '\n' ' ' <"$OUT") $(stderr_text)"
fi
}

for part in "${PARTS[@]}"; do "part_$part"; done
finish
