#!/usr/bin/env bash
# Installs the framework from the build tree to a temporary prefix, builds the optical proximity
# example against it and runs the INSTALLED pretouch with it: the plugin is listed, its
# parameters are validated, it passes the contract harness and it drives the probes of a trial.
# Run by CTest (tests/install/CMakeLists.txt), which sets the PRETOUCH_* variables.
set -euo pipefail
: "${PRETOUCH_BUILD_DIR:?}" "${PRETOUCH_EXAMPLE_DIR:?}" "${PRETOUCH_WORK_DIR:?}" "${PRETOUCH_CXX:?}"
work=$PRETOUCH_WORK_DIR
prefix=$work/prefix
example=$work/example
fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "== $*"; }

rm -rf "$work"
mkdir -p "$work"

step "install to $prefix"
cmake --install "$PRETOUCH_BUILD_DIR" --prefix "$prefix" > "$work/install.log"
pretouch=$prefix/bin/pretouch
[ -x "$pretouch" ] || fail "no $pretouch after install"
[ -f "$prefix/lib/cmake/pretouch/pretouchConfig.cmake" ] || fail "no CMake package installed"
[ -f "$prefix/share/pretouch/configs/default.yaml" ] || fail "no configs installed"

step "configure and build the example against the installed package"
gen=()
[ -n "${PRETOUCH_GENERATOR:-}" ] && gen=(-G "$PRETOUCH_GENERATOR")
launch=()
[ -n "${PRETOUCH_LAUNCHER:-}" ] && launch=(-DCMAKE_CXX_COMPILER_LAUNCHER="$PRETOUCH_LAUNCHER")
# The same compiler as the framework: the plugin's build fingerprint must match the host's.
cmake -S "$PRETOUCH_EXAMPLE_DIR" -B "$example" "${gen[@]}" "${launch[@]}" \
  -DCMAKE_CXX_COMPILER="$PRETOUCH_CXX" -DCMAKE_PREFIX_PATH="$prefix" > "$work/configure.log" ||
  { cat "$work/configure.log"; fail "the example does not configure against $prefix"; }
grep -q "pretouch_DIR:PATH=$prefix/lib/cmake/pretouch" "$example/CMakeCache.txt" ||
  fail "find_package(pretouch) did not pick the package installed in $prefix"
cmake --build "$example" -j 2 > "$work/build.log" ||
  { cat "$work/build.log"; fail "the example does not build"; }
plugin=$example/plugins/liboptical_proximity.so
[ -f "$plugin" ] || fail "no $plugin"
ctest --test-dir "$example" --output-on-failure > "$work/example_ctest.log" ||
  { cat "$work/example_ctest.log"; fail "the example's own checks fail"; }

step "the installed pretouch lists the built-in plugins from the prefix and the new one"
"$pretouch" plugins --kind pretouch_sensor --plugin-dir "$example/plugins" > "$work/plugins.txt"
grep -q "^pretouch_sensor  optical_proximity" "$work/plugins.txt" ||
  { cat "$work/plugins.txt"; fail "optical_proximity not listed"; }
grep -q "$plugin" "$work/plugins.txt" || fail "optical_proximity not loaded from $plugin"
grep -q "$prefix/lib/pretouch/plugins/libpretouch_seashell.so" "$work/plugins.txt" ||
  { cat "$work/plugins.txt"; fail "the installed pretouch does not find the installed plugins"; }

step "validate: the example config passes, a bad parameter of the new plugin is caught"
config=$example/optical_proximity.yaml
grep -q "^include: $prefix/share/pretouch/configs/default.yaml" "$config" ||
  fail "$config does not include the installed default.yaml"
"$pretouch" validate "$config" --plugin-dir "$example/plugins" > "$work/validate_ok.txt" ||
  { cat "$work/validate_ok.txt"; fail "the example config does not validate"; }
grep -q "pretouch_sensor: optical_proximity" "$work/validate_ok.txt" ||
  fail "the example config does not name optical_proximity"
cat > "$work/bad.yaml" <<YAML
include: $config
pretouch_sensor:
  name: optical_proximity
  params:
    treshold: 0.05
    glass_reflectance: 1.5
YAML
rc=0
"$pretouch" validate "$work/bad.yaml" --plugin-dir "$example/plugins" 2> "$work/validate_bad.txt" || rc=$?
cat "$work/validate_bad.txt"
[ "$rc" = 2 ] || fail "validate of a bad config exited $rc, expected 2"
grep -q "bad.yaml:5:5: pretouch_sensor.params.treshold: .*did you mean 'threshold'" \
  "$work/validate_bad.txt" || fail "no file:line:col and did-you-mean for the misspelt parameter"
grep -q "bad.yaml:6:24: .*glass_reflectance: 1.5 is out of range \[0, 1\]" "$work/validate_bad.txt" ||
  fail "no file:line:col for the out-of-range parameter"
rc=0
"$pretouch" validate "$config" 2> "$work/validate_noplugin.txt" || rc=$?
[ "$rc" = 2 ] || fail "without --plugin-dir the config must be refused (exit $rc)"

step "contract harness on the new plugin"
if [ -n "${PRETOUCH_CONTRACT:-}" ]; then
  PRETOUCH_PLUGIN_PATH=$example/plugins "$PRETOUCH_CONTRACT" --gtest_filter='*optical_proximity*' \
    > "$work/contract.txt" || { cat "$work/contract.txt"; fail "the contract harness fails"; }
  grep -Eq "^\[  PASSED  \] [3-9][0-9]* tests" "$work/contract.txt" ||
    { cat "$work/contract.txt"; fail "the contract harness ran fewer than 3 checks on it"; }
fi

# Two iterations keep it short. Seed 11 with the paper's planner: the best grasp closes on the
# glass jug, so each probes.
trial() {  # trial NAME [--set ...]: runs a recorded trial with the example config
  local name=$1
  shift
  "$pretouch" run "$config" --plugin-dir "$example/plugins" --seed 11 --record "$work/$name" \
    --set planner=weighted_pca --set loop.max_iterations=2 "$@" > "$work/$name.log" ||
    { cat "$work/$name.log"; fail "pretouch run ($name) failed"; }
  [ -f "$work/$name/trial.json" ] || fail "no trial.json in $work/$name"
  local probes
  probes=$(sed -n 's/^  "probes": \([0-9]*\),$/\1/p' "$work/$name/trial.json")
  echo "$name: $probes probes; $(grep -c '"detected": true' "$work/$name/trial.json") detected"
  [ -n "$probes" ] && [ "$probes" -gt 0 ] || fail "$name: the trial ran no probe"
  grep -Eq '"measurements": [1-9]' "$work/$name/trial.json" ||
    fail "$name: no probe produced a measurement"
}

step "run: a trial on the coffee press with the new sensor"
trial optical
grep -q '"detected": true' "$work/optical/trial.json" ||
  fail "optical: no probe detected a surface (the steel lid is in range)"
grep -q "outcome: " "$work/optical.log" || fail "no outcome line in the log"

step "run: the same with a threshold no surface reaches: the new sensor's decoder decides"
trial blind --set pretouch_sensor.params.threshold=0.9 \
  --set pretouch_sensor.params.assumed_reflectance=1.0
if grep -q '"detected": true' "$work/blind/trial.json"; then
  fail "blind: a probe detected although no reflectance reaches the threshold"
fi
echo "install test passed"
