#!/usr/bin/env bash
# Mutation testing of pkmcal: plants one known bug (a "mutant") at a time in a scratch copy of
# the sources, rebuilds incrementally and runs the tests; a mutant the tests do not notice
# "survives" and points at a test gap (or is equivalent to the original code).
#
#   scripts/mutation-test.sh              the default pass (every mutant not marked extra)
#   scripts/mutation-test.sh --all        every mutant, the extra ones too
#   scripts/mutation-test.sh 3 7 12       mutants 3, 7 and 12, in this order
#   scripts/mutation-test.sh --list       the numbered list (x: extra), nothing built
#   scripts/mutation-test.sh --no-baseline 5   skip the first baseline run (build only)
#
# The repository's files are never modified: the tracked files are copied into
# build-mutation/src (only those that changed since the last run, so that ninja rebuilds
# incrementally) and built in build-mutation/src/build (Release, Ninja, ccache if installed).
# Each mutant replaces one exact snippet, which must occur exactly once in its file; a trap
# restores the scratch file whatever happens. Stages per mutant, the first failure kills it:
#   1. build pkmcal_tests. A mutant that does not compile is "stillborn", not counted.
#   2. the unit tests, build/bin/pkmcal_tests --abort (skipped when the mutant leaves the
#      test binary byte for byte as it was: code the unit tests do not link).
#   3. only if they pass: build everything, then the rest of ctest: the command-line and
#      plugin tests (ctest's unit test cases are the ones stage 2 ran in one process;
#      MUTATION_FULL_CTEST=1 runs them again).
#   4. only if that passes, and only where it exists: ../shared/tools/contract-check beside
#      the repository (an outside check against an independent implementation; a clone
#      without it skips the stage and says so).
# A stage that runs past its timeout (a mutant that makes a test loop) counts as a kill, and
# the line says "timeout". The baseline (no mutant) must pass every stage first; its times
# set the timeouts (4x + 60 s, override with MUTATION_UNIT_TIMEOUT / MUTATION_CTEST_TIMEOUT /
# MUTATION_CHECK_TIMEOUT in seconds).
#
# Environment: MUTATION_DIR (default build-mutation), MUTATION_JOBS (ninja -j, default 2),
# MUTATION_CTEST_JOBS (ctest -j, default 1), MUTATION_CTEST_ARGS (extra ctest arguments),
# MUTATION_CONTRACT_CHECK (path of the contract check; default ../shared/tools/contract-check).
# Output: one line per mutant, the kill rate; results.tsv and per-mutant logs in MUTATION_DIR.
set -uo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)

# --- the mutants -------------------------------------------------------------------------
# mutant FILE ORIGINAL REPLACEMENT DESCRIPTION. ORIGINAL must occur exactly once in FILE.
# Bash $'...' strings carry newlines (\n) and quotes (\') where a snippet needs them.
# `extra` declares a mutant outside the default pass (run it by number or with --all): the
# default pass is sized to run in about an hour on a loaded 2-core machine.
files=() originals=() replacements=() descriptions=() in_default=()
mutant() {
  files+=("$1")
  originals+=("$2")
  replacements+=("$3")
  descriptions+=("$4")
  in_default+=("${5:-1}")
}
extra() { mutant "$@" 0; }

# framework: optimizers (Gauss-Newton, Levenberg-Marquardt)
mutant framework/src/optimizer.cpp \
  'while (summary.iterations < options.max_iterations) {' \
  'while (summary.iterations + 1 < options.max_iterations) {' \
  'Gauss-Newton stops one iteration before max_iterations'
mutant framework/src/optimizer.cpp \
  'lambda = std::max(lambda * nu, 1e-6);  // a rejected step: damp for real' \
  'lambda = std::max(lambda / nu, 1e-15);  // a rejected step: damp for real' \
  'Levenberg-Marquardt lowers the damping after a rejected step instead of raising it'
mutant framework/src/optimizer.cpp \
  'double lambda = 1e-9;' \
  'double lambda = 1e-3;' \
  'Levenberg-Marquardt starts from the textbook damping 1e-3 instead of ~Gauss-Newton'
mutant framework/src/optimizer.cpp \
  'if (std::isfinite(trial_cost) && trial_cost <= cost && rho > 0) {' \
  'if (std::isfinite(trial_cost)) {' \
  'Levenberg-Marquardt accepts every finite step, uphill ones included'
extra framework/src/optimizer.cpp \
  'if (step.lpNorm<Eigen::Infinity>() < options.step_tolerance) return true;' \
  'if (step.lpNorm<Eigen::Infinity>() < 1e3 * options.step_tolerance) return true;' \
  'the step-size stopping test is 1000x looser than the option says'
# framework: pose errors and their statistics
mutant framework/src/pose_error.cpp \
  's.rms = std::sqrt(sum_squares / n);' \
  's.rms = std::sqrt(sum_squares / (n - 1.0));' \
  'RMS of the errors with the sample (n-1) denominator'
mutant framework/src/rotation.cpp \
  'return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));' \
  'return std::atan2(q.vec().norm(), std::abs(q.w()));' \
  'orientation error is the half angle (quaternion angle not doubled)'
mutant framework/src/calibration_methods.cpp \
  'r.tail<3>() = length_scale_ * phi;' \
  'r.tail<3>() = phi;' \
  'full-pose residual drops the orientation length scale (Jacobian keeps it)'
# framework: manifold retractions
mutant framework/src/manifold.cpp \
  'return moved.normalized();' \
  'return moved;' \
  'unit-vector retraction leaves the sphere (no renormalisation)'
mutant framework/src/manifold.cpp \
  'return AsVector(ExpRotation(Eigen::Vector3d(delta)) * AsRotation(x));' \
  'return AsVector(AsRotation(x) * ExpRotation(Eigen::Vector3d(delta)));' \
  'rotation retraction on the right while its Jacobian and Minus are on the left'
extra framework/src/manifold.cpp \
  'return Eigen::VectorXd::Constant(1, std::atan2(a.cross(b).dot(axis_), a.dot(b)));' \
  'return Eigen::VectorXd::Constant(1, std::atan2(b.cross(a).dot(axis_), a.dot(b)));' \
  'direction-in-plane Minus with the wrong sense of rotation'
extra framework/src/manifold.cpp \
  'return TangentBasis(x).transpose() * Eigen::Vector3d(y) / Eigen::Vector3d(x).dot(y);' \
  'return TangentBasis(x).transpose() * Eigen::Vector3d(y);' \
  'unit-vector Minus is not the inverse of Plus (missing 1/(x.y))'
# framework: rotation conventions
mutant framework/src/rotation.cpp \
  'ca * sg + sa * sb * cg, ca * cg - sa * sb * sg, -sa * cb,' \
  'ca * sg - sa * sb * cg, ca * cg - sa * sb * sg, -sa * cb,' \
  'a sign error in one entry of the Euler u-v-w matrix (Eq. 4)'
extra framework/src/rotation.cpp \
  'const double alpha = std::atan2(-r(1, 2), r(2, 2));' \
  'const double alpha = std::atan2(r(1, 2), r(2, 2));' \
  'Euler alpha extracted with the wrong sign'
mutant framework/src/rotation.cpp \
  'delta.tail<3>() = LogRotation(to.rotation * from.rotation.transpose());' \
  'delta.tail<3>() = LogRotation(from.rotation.transpose() * to.rotation);' \
  'pose difference in the body frame while the retraction is in the fixed frame'
extra framework/src/rotation.cpp \
  'if (wxyz[0] < 0) wxyz = -wxyz;' \
  '' \
  'quaternion output not canonicalised to qw >= 0'
# framework: reflector frames (Eqs. 22-23)
mutant framework/src/reflector_frame.cpp \
  'frame.position = (t.first + t.second + t.third) / 3.0;  // Eq. (23)' \
  'frame.position = t.first;  // Eq. (23)' \
  'reflector frame origin at the first reflector instead of the centroid'
extra framework/src/reflector_frame.cpp \
  'const Eigen::Vector3d u = (t.first - frame.position).normalized();' \
  'const Eigen::Vector3d u = (t.second - frame.position).normalized();' \
  'reflector frame u axis towards the second reflector'
mutant framework/src/reflector_frame.cpp \
  'return base_in_tracker.Inverse() * tool_in_tracker;  // Eq. (22)' \
  'return tool_in_tracker.Inverse() * base_in_tracker;  // Eq. (22)' \
  'relative pose inverted (base in tool instead of tool in base)'
# framework: measurement CSV
mutant framework/src/measurement_csv.cpp \
  'fields->push_back({line.substr(begin, end - begin), static_cast<std::int64_t>(begin) + 1});' \
  'fields->push_back({line.substr(begin, end - begin), static_cast<std::int64_t>(begin)});' \
  'CSV error columns 0-based'
mutant framework/src/measurement_csv.cpp \
  'if (second_sign || ec != std::errc() || end != digits.data() + digits.size()) {' \
  'if (second_sign || ec != std::errc()) {' \
  'CSV number with trailing junk (1.5abc) accepted'
mutant framework/src/measurement_csv.cpp \
  'if (!(std::abs(norm - 1.0) <= 1e-3)) {' \
  'if (!(std::abs(norm - 1.0) <= 1e-1)) {' \
  'CSV quaternion-norm tolerance 1e-1 instead of 1e-3'
extra framework/src/measurement_csv.cpp \
  'if (fields_.size() != header_.size()) {' \
  'if (fields_.size() < header_.size()) {' \
  'CSV row with more fields than the header accepted'
# framework: model files
mutant framework/src/model_file.cpp \
  'size_t offset = position > 0 ? position - 1 : 0;' \
  'size_t offset = position;' \
  'invalid-JSON error column one past the offending character'
extra framework/src/model_file.cpp \
  'if (!root.Child("nominal").IsObject()) root.Child("nominal").Fail("expected an object");' \
  '' \
  'model file whose "nominal" is not an object accepted at load'
mutant framework/src/model_node.cpp \
  'if (!(x > 0.0)) value.Fail(fmt::format("must be positive ({}), is {}", unit, x));' \
  'if (x < 0.0) value.Fail(fmt::format("must be positive ({}), is {}", unit, x));' \
  'model value that must be positive accepts zero'
extra framework/src/model_node.cpp \
  'if (!(std::abs(norm - 1.0) <= 1e-6)) {' \
  'if (!(std::abs(norm - 1.0) <= 1e-1)) {' \
  'model unit vector tolerance 1e-1 instead of 1e-6'
# framework: simulation
mutant framework/src/simulation.cpp \
  'for (int c = 0; c < 3; ++c) (*p)[c] += random.Gaussian(noise_sigma);' \
  'for (int c = 0; c < 3; ++c) (*p)[c] += random.Gaussian(noise_sigma * std::sqrt(2.0));' \
  'simulated tracker noise sigma*sqrt(2) instead of sigma'
mutant framework/src/simulation.cpp \
  'for (int a = 0; a < num_actuators; ++a, index /= levels) sum += index % levels;' \
  'for (int a = 0; a + 1 < num_actuators; ++a, index /= levels) sum += index % levels;' \
  'checkerboard split ignores one actuator (stripes, not a checkerboard)'
extra framework/src/simulation.cpp \
  'return levels == 1 ? 0.0 : -range + 2.0 * range * i / (levels - 1);' \
  'return levels == 1 ? 0.0 : -range + 2.0 * range * i / levels;' \
  'input grid never reaches +range'
# framework: forward kinematics
mutant framework/src/forward_kinematics.cpp \
  'result.status = mechanism.InWorkingAssemblyMode(inputs, result.pose)' \
  'result.status = true' \
  'forward kinematics skips the assembly-mode check'
mutant framework/src/forward_kinematics.cpp \
  'if (result.residual_norm <= options.exact_residual || small_step) {' \
  'if (result.residual_norm <= options.accepted_residual || small_step) {' \
  'forward kinematics stops at the loose accepted residual instead of the exact one'
# framework: identification analysis
mutant framework/src/identification_analysis.cpp \
  '!(analysis.scaled_condition <= kRankDeficientScaledCondition);' \
  '!(analysis.scaled_condition <= 1e3 * kRankDeficientScaledCondition);' \
  'rank-deficiency threshold 1000x too permissive'
mutant framework/src/identification_analysis.cpp \
  'const double variance = m > n ? r.squaredNorm() / (m - n) : 0.0;' \
  'const double variance = m > n ? r.squaredNorm() / m : 0.0;' \
  'residual variance without the degrees-of-freedom correction (m instead of m-n)'
# framework: calibration plans
mutant framework/src/calibration_plan.cpp \
  'if (members[component[i]].size() > 1 || self_loop) {' \
  'if (members[component[i]].size() > 1 || (self_loop && false)) {' \
  'a stage that depends on itself is not reported as a cycle'
mutant framework/src/calibration_plan.cpp \
  'bool produced = initial_.Has(block);' \
  'bool produced = true;' \
  'a stage reading a block nobody produces is not refused'
extra framework/src/calibration_plan.cpp \
  'const int next = *ready.begin();' \
  'const int next = *ready.rbegin();' \
  'independent stages run latest-declared first'
extra framework/src/calibration_plan.cpp \
  'if (start.rank_deficient) {' \
  'if (false && start.rank_deficient) {' \
  'rank-deficient sub-problems solved instead of refused'
# constraints: Jacobians
mutant constraints/src/constraints.cpp \
  'if (jacobians[2]) Put(jacobians[2] + 3 * k, n.transpose() * pose.rotation);' \
  'if (jacobians[2]) Put(jacobians[2] + 3 * k, n.transpose());' \
  'point-on-plane Jacobian w.r.t. s misses the rotation'
mutant constraints/src/constraints.cpp \
  'if (jacobians[2]) Put(jacobians[2] + 3 * k, -q * direction);' \
  'if (jacobians[2]) Put(jacobians[2] + 3 * k, q * direction);' \
  'sliding-sphere Jacobian w.r.t. the slider direction with the wrong sign'
mutant constraints/src/constraints.cpp \
  'if (jacobians[1]) jacobians[1][k] = q * unit.dot(normal);' \
  'if (jacobians[1]) jacobians[1][k] = unit.dot(normal);' \
  'sliding-circle Jacobian w.r.t. the angle misses the input factor'
extra constraints/src/constraints.cpp \
  'PutMatrix(jacobians[2] + 9 * k, -u.dot(w) * Eigen::Matrix3d::Identity() - u * w.transpose());' \
  'PutMatrix(jacobians[2] + 9 * k, -u.dot(w) * Eigen::Matrix3d::Identity());' \
  'point-on-line Jacobian w.r.t. the direction misses a term'
# mechanisms: geometry and inverse kinematics
mutant mechanisms/prs3/src/prs3_inverse_kinematics.cpp \
  'result.inputs[i] = along - std::sqrt(discriminant);' \
  'result.inputs[i] = along + std::sqrt(discriminant);' \
  '3-PRS inverse kinematics on the other root (erratum 3 undone)'
mutant mechanisms/prs3/src/prs3_inverse_kinematics.cpp \
  'return std::atan2(-std::sin(alpha) * std::sin(beta), std::cos(alpha) + std::cos(beta));' \
  'return std::atan2(std::sin(alpha) * std::sin(beta), std::cos(alpha) + std::cos(beta));' \
  '3-PRS nominal parasitic rotation gamma with the wrong sign (Eq. 5)'
mutant mechanisms/prs3/src/prs3_mechanism.cpp \
  'if (!(link.dot(limb.qhat) > 0.0)) return false;' \
  'if (!(link.dot(limb.qhat) > -1e3)) return false;' \
  '3-PRS assembly-mode test accepts links reaching down'
extra mechanisms/prs3/src/prs3_geometry.cpp \
  'limb.d -= limb.n.dot(base_frame.position);' \
  'limb.d += limb.n.dot(base_frame.position);' \
  '3-PRS re-expression moves the limb planes the wrong way'
mutant mechanisms/rps3/src/rps3_mechanism.cpp \
  'jacobians.J_c_pose->block<1, 3>(i, 3) = Rs.cross(limb.n).transpose();' \
  'jacobians.J_c_pose->block<1, 3>(i, 3) = limb.n.cross(Rs).transpose();' \
  '3-RPS closure Jacobian, plane rows, rotation part with the wrong sign'
extra mechanisms/rps3/src/rps3_geometry.cpp \
  'limb.n = base_inverse.rotation * limb.n;' \
  'limb.n = base_frame.rotation * limb.n;' \
  '3-RPS re-expression rotates the leg-plane normals the wrong way'
mutant mechanisms/ups6/src/ups6_geometry.cpp \
  'const double offset = M_PI / 3.0 - design.platform_half_angle;' \
  'const double offset = design.platform_half_angle;' \
  '6-UPS platform joints placed at the half angle instead of pi/3 minus it'
extra mechanisms/ups6/src/ups6_geometry.cpp \
  'if (!(x >= 0.0 && x < M_PI / 3.0)) {' \
  'if (!(x >= 0.0)) {' \
  '6-UPS half angle of pi/3 or more accepted'
extra mechanisms/ups6/src/ups6_mechanism.cpp \
  'J.block<1, 3>(k, 7 * k + 3) = direction * pose.rotation;' \
  'J.block<1, 3>(k, 7 * k + 3) = direction;' \
  '6-UPS parameter Jacobian w.r.t. b misses the platform rotation'
# plugins: loader ABI checks, NLopt adapter
mutant plugins/loader/src/plugin_loader.cpp \
  'if (descriptor->abi_version != kPluginAbiVersion) {' \
  'if (descriptor->abi_version > kPluginAbiVersion) {' \
  'plugin loader accepts plugins built for an older ABI version'
mutant plugins/loader/src/plugin_loader.cpp \
  'if (descriptor->mechanism_type_size != sizeof(MechanismType)) {' \
  'if (false) {' \
  'plugin loader drops the MechanismType size check'
extra plugins/loader/src/plugin_loader.cpp \
  'if (AlreadyLoaded(registry, file)) return;' \
  '' \
  'plugin loader loads the same library twice'
mutant plugins/nlopt/src/nlopt_optimizer.cpp \
  'g = scale_ * ChartGradient(delta);' \
  'g = ChartGradient(delta);' \
  'NLopt adapter gradient not scaled like the cost it returns'
extra plugins/nlopt/src/nlopt_optimizer.cpp \
  'if (chart.euclidean || delta_b.isZero(0.0)) continue;' \
  'continue;' \
  'NLopt adapter gradient not transported to the round chart on manifolds'
# app: commands, exit codes, option checks
mutant app/main.cpp \
  'return Fail(2, fmt::format(' \
  'return Fail(1, fmt::format(' \
  'unknown command exits 1 instead of 2'
mutant app/main.cpp \
  $'} catch (const UsageError& e) {\n    return Fail(2, e.what());' \
  $'} catch (const UsageError& e) {\n    return Fail(1, e.what());' \
  'usage errors found by a command exit 1 instead of 2'
mutant app/simulate_command.cpp \
  'if (options.grid < 1) throw UsageError' \
  'if (options.grid < 0) throw UsageError' \
  'simulate --grid 0 not refused as a usage error'
extra app/calibrate_command.cpp \
  'if (options.threads < 1 || options.threads > kMaxThreads) {' \
  'if (options.threads < 0 || options.threads > kMaxThreads) {' \
  'calibrate --threads 0 accepted'
extra app/kinematics_commands.cpp \
  'if (!(std::abs(quaternion.norm() - 1.0) <= 1e-3)) {' \
  'if (!(std::abs(quaternion.norm() - 1.0) <= 1e-1)) {' \
  'ik --pose quaternion-norm tolerance 1e-1 instead of 1e-3'
extra app/main.cpp \
  'throw CLI::RequiredError("one of --pose and --abz");' \
  'return;' \
  'ik with neither --pose nor --abz not refused'

# --- the runner --------------------------------------------------------------------------
count=${#files[@]}
usage() { sed -n '2,30p' "$0" | sed 's/^# \{0,1\}//'; }

list=0 baseline=1 all=0 selected=()
for arg in "$@"; do
  case "$arg" in
    --list) list=1 ;;
    --no-baseline) baseline=0 ;;
    --all) all=1 ;;
    -h | --help) usage; exit 0 ;;
    *)
      if ! [[ "$arg" =~ ^[0-9]+$ ]] || ((arg < 1 || arg > count)); then
        echo "mutation-test: '$arg' is not a mutant number (1..$count) or an option" >&2
        exit 2
      fi
      selected+=("$arg")
      ;;
  esac
done
if ((${#selected[@]} == 0)); then
  for i in $(seq 1 "$count"); do
    ((all || in_default[i - 1])) && selected+=("$i")
  done
fi

# How often ORIGINAL occurs in FILE (must be 1).
occurrences_in() {  # file original
  ORIGINAL=$2 python3 -c 'import os, sys
o = os.environ["ORIGINAL"]
print(open(sys.argv[1], encoding="utf-8").read().count(o) if o else 0)' "$1" 2>/dev/null || echo 0
}

if ((list)); then
  bad=0
  for i in $(seq 1 "$count"); do
    n=$(occurrences_in "$repo/${files[i - 1]}" "${originals[i - 1]}")
    note=""
    [ "$n" = 1 ] || { note="  [INVALID: the snippet occurs $n times]"; bad=1; }
    [[ "${files[i - 1]}" == tests/* ]] && { note="  [INVALID: test code]"; bad=1; }
    printf '%3d %s %-46s %s%s\n' "$i" "$( ((in_default[i - 1])) && echo ' ' || echo x)" \
      "${files[i - 1]}" "${descriptions[i - 1]}" "$note"
  done
  exit "$bad"
fi

for tool in cmake ninja ctest python3 timeout git; do
  command -v "$tool" >/dev/null || { echo "mutation-test: needs $tool" >&2; exit 2; }
done

work=${MUTATION_DIR:-$repo/build-mutation}
# The build dir sits in the copy as build/ does in a clone: compile lines then match other
# builds of the same sources, and ccache (with CCACHE_BASEDIR) shares their objects.
src=$work/src build=$work/src/build logs=$work/logs
jobs=${MUTATION_JOBS:-2}
ctest_jobs=${MUTATION_CTEST_JOBS:-1}
read -r -a ctest_extra <<<"${MUTATION_CTEST_ARGS:-}"
contract=${MUTATION_CONTRACT_CHECK:-$(dirname "$repo")/shared/tools/contract-check}
mkdir -p "$src" "$logs"

# The scratch copy: the repository's tracked files as they are in the working tree. Only
# files whose content differs are copied, so unchanged files keep their time stamps.
# Prints how many files it copied that the build or the tests use.
sync_sources() {
  local f copied=0
  while IFS= read -r -d '' f; do
    [ -f "$repo/$f" ] || continue
    if ! cmp -s "$repo/$f" "$src/$f"; then
      mkdir -p "$(dirname "$src/$f")"
      cp "$repo/$f" "$src/$f"
      # Documents and this script do not change what the tests see.
      [[ "$f" == *.md || "$f" == scripts/mutation-test.sh ]] || copied=$((copied + 1))
    fi
  done < <(cd "$repo" && git ls-files -z)
  echo "$copied"
}

# Replaces the one occurrence of ORIGINAL in FILE by REPLACEMENT; prints how many there were
# and changes nothing unless exactly one.
apply_snippet() {  # file original replacement
  ORIGINAL=$2 REPLACEMENT=$3 python3 - "$1" <<'EOF'
import os, sys
path = sys.argv[1]
text = open(path, encoding="utf-8").read()
original, replacement = os.environ["ORIGINAL"], os.environ["REPLACEMENT"]
n = text.count(original) if original else 0
print(n)
if n == 1:
    with open(path, "w", encoding="utf-8") as f:
        f.write(text.replace(original, replacement))
EOF
}

mutated_file="" saved_copy=""
restore() {
  if [ -n "$mutated_file" ] && [ -f "$saved_copy" ]; then
    cp "$saved_copy" "$mutated_file"  # a new time stamp: ninja recompiles it next time
    rm -f "$saved_copy"
  fi
  mutated_file=""
}
trap restore EXIT
trap 'restore; echo "mutation-test: interrupted" >&2; exit 130' INT TERM

configure() {
  local launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  CCACHE_BASEDIR=${CCACHE_BASEDIR:-$work} cmake -S "$src" -B "$build" -G Ninja \
    -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" >"$logs/configure.log" 2>&1
}

# Builds the given targets (all without any); the log gets the compiler's output.
build_targets() {  # log [target...]
  local log=$1
  shift
  local targets=()
  (($#)) && targets=(--target "$@")
  # ccache caches compilations that use a precompiled header only with this sloppiness.
  CCACHE_BASEDIR=${CCACHE_BASEDIR:-$work} \
    CCACHE_SLOPPINESS=${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime} \
    timeout "${MUTATION_BUILD_TIMEOUT:-3600}" \
    cmake --build "$build" --parallel "$jobs" "${targets[@]}" >"$log" 2>&1
}

# The ctest stage: every test that is not one of the unit test cases, which stage 2 has just
# run in one process (MUTATION_FULL_CTEST=1 runs them again, one process per case).
ctest_selection() {
  if [ "${MUTATION_FULL_CTEST:-0}" = 1 ]; then
    echo "."
    return
  fi
  ctest --test-dir "$build" --show-only=json-v1 | python3 -c '
import json, os, sys
tests = json.load(sys.stdin)["tests"]
names = [t["name"] for t in tests if os.path.basename(t["command"][0]) != "pkmcal_tests"]
special = set(".^$*+?()[]{}|\\")
print("^(" + "|".join("".join("\\" + c if c in special else c for c in n) for n in names) + ")$")'
}

# Runs one stage; prints pass, fail or timeout.
run_stage() {  # name seconds log
  local name=$1 seconds=$2 log=$3 status
  case "$name" in
    unit) timeout "$seconds" "$build/bin/pkmcal_tests" --abort >"$log" 2>&1 ;;
    ctest) timeout "$seconds" ctest --test-dir "$build" --output-on-failure --stop-on-failure \
      --parallel "$ctest_jobs" -R "$ctest_regex" "${ctest_extra[@]}" >"$log" 2>&1 ;;
    contract) (cd "$(dirname "$contract")" && timeout "$seconds" "$contract" \
      "$build/bin/pkmcal") >"$log" 2>&1 ;;
  esac
  status=$?
  if ((status == 124 || status == 137)); then echo timeout
  elif ((status == 0)); then echo pass
  else echo fail
  fi
}

stages=(unit ctest)
if [ -x "$contract" ]; then
  stages+=(contract)
  echo "contract check: $contract"
else
  echo "contract check: not run ($contract not found; the stage is skipped)"
fi

echo "scratch copy: $src; build: $build; logs: $logs"
sync_sources >/dev/null
configure || { echo "mutation-test: cmake configure failed, see $logs/configure.log" >&2; exit 2; }

declare -A limit
limit[unit]=${MUTATION_UNIT_TIMEOUT:-900}
limit[ctest]=${MUTATION_CTEST_TIMEOUT:-3600}
limit[contract]=${MUTATION_CHECK_TIMEOUT:-900}
# The unmutated sources must build and pass every stage; their times set the timeouts.
run_baseline() {  # tag
  local t0 stage result elapsed env_name
  t0=$(date +%s)
  if ! build_targets "$logs/$1-build.log"; then
    echo "mutation-test: the unmutated sources do not build, see $logs/$1-build.log" >&2
    exit 2
  fi
  echo "$1 build: $(($(date +%s) - t0)) s"
  # A mutant whose test binary is byte for byte the baseline's (code the unit tests do not
  # link, e.g. the command line's) passes the unit tests as the baseline does: not run again.
  baseline_hash=$(sha256sum "$build/bin/pkmcal_tests" | cut -d' ' -f1)
  ctest_regex=$(ctest_selection) || { echo "mutation-test: ctest cannot list the tests" >&2; exit 2; }
  [ "$1" = baseline ] && ((!baseline)) && return 0  # --no-baseline: the first one only
  for stage in "${stages[@]}"; do
    t0=$(date +%s)
    result=$(run_stage "$stage" "${limit[$stage]}" "$logs/$1-$stage.log")
    elapsed=$(($(date +%s) - t0))
    if [ "$result" != pass ]; then
      echo "mutation-test: the unmutated sources fail stage '$stage' ($result), see $logs/$1-$stage.log" >&2
      exit 2
    fi
    echo "$1 $stage: pass in $elapsed s"
    env_name=MUTATION_$(echo "$stage" | tr a-z A-Z)_TIMEOUT
    [ "$stage" = contract ] && env_name=MUTATION_CHECK_TIMEOUT
    [ -z "${!env_name:-}" ] && limit[$stage]=$((4 * elapsed + 60))
  done
  return 0
}
pass_start=$(date +%s)
run_baseline baseline
echo "timeouts: unit ${limit[unit]} s, ctest ${limit[ctest]} s, contract ${limit[contract]} s"

results=$work/results.tsv
printf 'mutant\tfile\tresult\tstage\tseconds\tcommit\tdescription\n' >"$results"
killed=0 survived=0 stillborn=0 invalid=0 survivors=()
for i in "${selected[@]}"; do
  file=${files[i - 1]} description=${descriptions[i - 1]}
  t0=$(date +%s)
  # The working tree as it is now: a long pass picks up new tests as they land, after a new
  # baseline (the unmutated sources with them must pass every stage too).
  if [ "$(sync_sources)" != 0 ]; then
    echo "---- the working tree changed: a new baseline"
    run_baseline "baseline-$i"
  fi
  tested=$(git -C "$repo" rev-parse --short HEAD)$(git -C "$repo" diff --quiet HEAD || echo +)
  if [[ "$file" == tests/* ]]; then
    result=invalid stage="test code is not mutated"
  else
    saved_copy=$(mktemp "$work/original.XXXXXX")
    cp "$src/$file" "$saved_copy"
    mutated_file=$src/$file
    occurrences=$(apply_snippet "$src/$file" "${originals[i - 1]}" "${replacements[i - 1]}")
    if [ "$occurrences" != 1 ]; then
      result=invalid stage="snippet occurs ${occurrences:-?} times"
    elif ! build_targets "$logs/mutant-$i-build.log" pkmcal_tests; then
      result=stillborn stage=build
    else
      result=survived stage=-
      for s in "${stages[@]}"; do
        if [ "$s" = unit ] &&
          [ "$(sha256sum "$build/bin/pkmcal_tests" | cut -d' ' -f1)" = "$baseline_hash" ]; then
          continue
        fi
        # Everything else (the command line, the examples, the test plugins) before ctest.
        if [ "$s" = ctest ] && ! build_targets "$logs/mutant-$i-build-all.log"; then
          result=stillborn stage=build
          break
        fi
        outcome=$(run_stage "$s" "${limit[$s]}" "$logs/mutant-$i-$s.log")
        case "$outcome" in
          fail) result=killed stage=$s; break ;;
          timeout) result=killed stage="$s (timeout)"; break ;;
        esac
      done
    fi
    restore
  fi
  seconds=$(($(date +%s) - t0))
  case "$result" in
    killed) killed=$((killed + 1)) ;;
    survived) survived=$((survived + 1)); survivors+=("$i") ;;
    stillborn) stillborn=$((stillborn + 1)) ;;
    invalid) invalid=$((invalid + 1)) ;;
  esac
  printf '%3d  %-9s %-16s %4ds  %s: %s\n' "$i" "$result" "$([ "$stage" = - ] || echo "$stage")" \
    "$seconds" "$file" "$description"
  printf '%d\t%s\t%s\t%s\t%d\t%s\t%s\n' "$i" "$file" "$result" "$stage" "$seconds" "$tested" \
    "$description" >>"$results"
done

counted=$((killed + survived))
echo "----"
if ((counted > 0)); then
  rate=$(python3 -c "print(f'{100.0 * $killed / $counted:.1f}')")
  echo "kill rate: $killed of $counted = $rate% ($stillborn stillborn and $invalid invalid not counted)"
else
  echo "kill rate: no mutant compiled ($stillborn stillborn, $invalid invalid)"
fi
((${#survivors[@]})) && echo "survivors: ${survivors[*]}"
echo "pass: $(($(date +%s) - pass_start)) s; results in $results"
((invalid == 0))
