#!/usr/bin/env bash
# Checks `pretouch --version`, `plugins`, `validate` and `plot` as a user sees them.
set -u
fail=0
check() {  # check <description> <condition...>
  local what=$1; shift
  if "$@"; then echo "ok: $what"; else echo "FAILED: $what"; fail=1; fi
}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT

out=$("$PRETOUCH" --version); check "--version names the ABI" grep -q "plugin ABI" <<<"$out"

"$PRETOUCH" plugins >"$tmp/plugins.txt" 2>"$tmp/plugins.err"
check "plugins exits 0" test $? -eq 0
check "plugins lists knn_mean with its k parameter" grep -q "stability_metric  knn_mean" "$tmp/plugins.txt"
check "plugins shows parameter k" grep -qE -- "- k +int" "$tmp/plugins.txt"
"$PRETOUCH" plugins --kind nonsense >/dev/null 2>&1; check "unknown --kind exits 2" test $? -eq 2

"$PRETOUCH" validate "$SRC/configs/default.yaml" >"$tmp/ok.txt" 2>&1
check "default.yaml validates" test $? -eq 0

cat >"$tmp/typo.yaml" <<'YAML'
stability:
  name: knn_mean
  params:
    kk: 40
planner:
  name: nonexistent_planner
YAML
"$PRETOUCH" validate "$tmp/typo.yaml" >"$tmp/out.txt" 2>"$tmp/err.txt"
rc=$?
check "validate of a typo'd config exits 2" test $rc -eq 2
check "the typo is reported at file:line:column with a suggestion" \
  grep -qF "$tmp/typo.yaml:4:5: stability.params.kk: unknown parameter of knn_mean; did you mean 'k'?" "$tmp/err.txt"
check "an unknown plugin is reported" grep -qF "$tmp/typo.yaml:6:9: planner.name: no grasp planner 'nonexistent_planner'" "$tmp/err.txt"

"$PRETOUCH" validate "$tmp/missing.yaml" >/dev/null 2>"$tmp/err2.txt"
check "a missing file exits 2" test $? -eq 2
check "a missing file is named" grep -q "no such file" "$tmp/err2.txt"

"$PRETOUCH" run "$SRC/configs/default.yaml" --set loop.max_candidates=300 >/dev/null 2>"$tmp/err3.txt"
check "a bad --set exits 2" test $? -eq 2
check "a bad --set is named as the option, not as a file" \
  grep -qxF -- "--set: loop.max_candidates: 300 is out of range [1, 100]" "$tmp/err3.txt"

# `plot`: a recorded trial drawn as DIR/trial.svg.
rec="$tmp/rec"
"$PRETOUCH" run "$SRC/configs/default.yaml" --seed 11 --set planner=weighted_pca --set loop.max_iterations=2 --record "$rec" >"$tmp/run.txt" 2>&1
check "a recorded trial runs" test $? -eq 0
"$PRETOUCH" plot "$rec" >"$tmp/plot.txt" 2>&1
check "plot of a record exits 0" test $? -eq 0
check "plot writes trial.svg" test -s "$rec/trial.svg"
# Well-formed XML with one panel per iteration of trial.json, and a probe arrow for each probe.
python3 - "$rec" >"$tmp/svgcheck.txt" 2>&1 <<'PY'
import json, sys, xml.dom.minidom
d = sys.argv[1]
t = json.load(open(d + "/trial.json"))
doc = xml.dom.minidom.parse(d + "/trial.svg")
assert doc.documentElement.tagName == "svg", "root is not <svg>"
def cls(e): return e.getAttribute("class").split()
panels = [g for g in doc.getElementsByTagName("g") if "panel" in cls(g)]
n = len(t["iterations"])
assert n >= 1 and len(panels) == n, f"{len(panels)} panels for {n} iterations"
for it, g in zip(t["iterations"], panels):
    assert g.getAttribute("id") == f"iteration-{it['index']}", g.getAttribute("id")
    probes = [l for l in g.getElementsByTagName("line") if "probe" in cls(l)]
    # One arrow per probe in each of the two views.
    assert len(probes) == 2 * len(it["probes"]), f"{len(probes)} arrows for {len(it['probes'])} probes"
    cloud = [p for p in g.getElementsByTagName("path") if p.parentNode.getAttribute("class") == "cloud"]
    assert (it["cloud_points"] > 0) == (len(cloud) > 0), "cloud drawn iff the record has one"
    if "candidate" in it:
        assert len([c for c in g.getElementsByTagName("circle") if "contact" in cls(c)]) == 4
assert sum(len(i["probes"]) for i in t["iterations"]) > 0, "the seed-11 trial probes"
last = panels[-1].getElementsByTagName("text")[0].firstChild.data
assert t["outcome"] in last, "the last panel names the outcome: " + last
print("svg ok:", n, "panels")
PY
check "trial.svg is well-formed, one panel per iteration, probe arrows" test $? -eq 0
cat "$tmp/svgcheck.txt"
"$PRETOUCH" plot "$rec" --max-points 50 --out "$tmp/small.svg" >/dev/null 2>&1
check "--max-points makes a smaller picture" test "$(stat -c %s "$tmp/small.svg")" -lt "$(stat -c %s "$rec/trial.svg")"

# The marks at the probes' ends: a detection (orange dot), nothing (cross), a touch (red cross).
cp -r "$rec" "$tmp/marks"
python3 - "$tmp/marks/trial.json" <<'PY'
import json, sys
t = json.load(open(sys.argv[1]))
it = t["iterations"][0]
base = it["probes"][0] if it["probes"] else None
assert base, "the seed-11 trial's first iteration probes"
def probe(detected, disturbed):
    p = dict(base, skipped="", detected=detected, disturbed=disturbed, travelled_m=0.02)
    p["detection_m"] = p["start"]["position_m"] if detected else [0, 0, 0]
    return p
it["probes"] = [probe(True, False), probe(False, False), probe(False, True)]
json.dump(t, open(sys.argv[1], "w"))
PY
"$PRETOUCH" plot "$tmp/marks" >/dev/null 2>&1
check "plot of hand-made probe outcomes exits 0" test $? -eq 0
python3 - "$tmp/marks/trial.svg" <<'PY'
import sys, xml.dom.minidom
g = [g for g in xml.dom.minidom.parse(sys.argv[1]).getElementsByTagName("g") if g.getAttribute("class") == "panel"][0]
dots = [c for c in g.getElementsByTagName("circle") if c.getAttribute("class") == "detection"]
crosses = [p for p in g.getElementsByTagName("path") if p.getAttribute("class") in ("nothing", "touched")]
kinds = sorted(p.getAttribute("class") for p in crosses)
assert len(dots) == 2, f"{len(dots)} detection marks, expected one per view"
assert kinds == ["nothing", "nothing", "touched", "touched"], kinds
PY
check "a detection, a miss and a touch are each marked in both views" test $? -eq 0

plot_fails() {  # plot_fails <description> <dir> <expected message>
  "$PRETOUCH" plot "$2" >/dev/null 2>"$tmp/plot_err.txt"
  local rc=$?
  check "plot of $1 exits 2 (got $rc)" test $rc -eq 2
  check "plot of $1 says: $3" grep -qF -- "$3" "$tmp/plot_err.txt"
}
plot_fails "a missing directory" "$tmp/nowhere" "no such directory"
mkdir -p "$tmp/empty"
plot_fails "a directory without trial.json" "$tmp/empty" "trial.json: cannot read the trial record"
mkdir -p "$tmp/badjson"; printf '{"outcome": "grasped", "iterations": [' >"$tmp/badjson/trial.json"
plot_fails "malformed JSON" "$tmp/badjson" "not valid JSON"
mkdir -p "$tmp/nofield"; printf '{"outcome": "grasped", "seed": 1, "iterations": [{"index": 1}]}' >"$tmp/nofield/trial.json"
plot_fails "a record without a field" "$tmp/nofield" "iterations[0].probes is missing"
cp -r "$rec" "$tmp/nopcd"; rm "$tmp/nopcd/iter_01_cloud.pcd"
plot_fails "a record without its cloud" "$tmp/nopcd" "iter_01_cloud.pcd: cannot read"
cp -r "$rec" "$tmp/cutpcd"; head -c 2000 "$rec/iter_01_cloud.pcd" >"$tmp/cutpcd/iter_01_cloud.pcd"
plot_fails "a truncated cloud" "$tmp/cutpcd" "iter_01_cloud.pcd:"

# Inputs that used to be accepted and meant nothing: each is refused with exit 2 and says why.
refused() {  # refused <description> <expected message> <command arguments...>
  local what=$1 expect=$2; shift 2
  "$PRETOUCH" "$@" >"$tmp/refused.out" 2>&1
  local rc=$?
  check "$what exits 2 (got $rc)" test $rc -eq 2
  # A crash or a sanitizer's report says why only in what the command printed: show it.
  if [ $rc -ne 2 ]; then sed 's/^/  | /' "$tmp/refused.out" | tail -n 60; fi
  check "$what says: $expect" grep -qF -- "$expect" "$tmp/refused.out"
}
refused "validate of a directory" "is a directory; name a YAML file in it" validate "$SRC/configs"
printf 'include: %s\n' "$SRC/configs" >"$tmp/incdir.yaml"
refused "include of a directory" "is a directory; name a YAML file in it" validate "$tmp/incdir.yaml"
refused "a missing scene" "hardware.params.scene: no such file" \
  validate "$SRC/configs/default.yaml" --set hardware.params.scene=nowhere.yaml
refused "a scene that is a directory" "is a directory; name a file in it" \
  run "$SRC/configs/default.yaml" --scene "$SRC/configs/scenes"
refused "a negative seed" "--seed -1: expected a whole number" run "$SRC/configs/default.yaml" --seed -1
refused "an overflowing seed" "expected a whole number" \
  run "$SRC/configs/default.yaml" --seed 99999999999999999999
refused "--set include" "include cannot be set" run "$SRC/configs/default.yaml" --set include=x.yaml
refused "--record ''" "an empty path" run "$SRC/configs/default.yaml" --record ''
touch "$tmp/afile"
refused "--record into a file" "is a file; name a directory" run "$SRC/configs/default.yaml" --record "$tmp/afile"
printf 'include: %s\nprior_rule: set\n' "$SRC/configs/default.yaml" >"$tmp/rule.yaml"
refused "prior_rule at the top" "prior_rule: has no effect here" validate "$tmp/rule.yaml"
printf 'include: %s\nworkspace: {min_m: [0.3, -0.4, 0.6], max_m: [0.3, 0.4, 1.1]}\n' \
  "$SRC/configs/default.yaml" >"$tmp/flat.yaml"
refused "a zero-volume workspace" "workspace: has no volume" validate "$tmp/flat.yaml"
# The framework's own sections are declared like plugin parameters: a bad value is still
# refused at its file, line and column, and the reference lists their keys.
printf 'include: %s\nloop: {probe_target: contac}\n' "$SRC/configs/default.yaml" >"$tmp/target.yaml"
refused "a loop.probe_target that is not a choice" \
  "target.yaml:2:22: loop.probe_target: 'contac' is not one of: first_touch, contact, knn_centroid; did you mean 'contact'?" \
  validate "$tmp/target.yaml"
printf 'include: %s\ngripper:\n  palm_min_m: [0.04, 0.1]\n' "$SRC/configs/default.yaml" >"$tmp/palm.yaml"
refused "a gripper corner of two numbers" \
  "palm.yaml:3:15: gripper.palm_min_m: expected 3 numbers [x, y, z]" validate "$tmp/palm.yaml"
"$PRETOUCH" plugins --markdown >"$tmp/reference.md" 2>/dev/null
check "the reference lists the loop section's keys" \
  grep -qF '| `probe_target` | string |  | first_touch \| contact \| knn_centroid | `"first_touch"` |' "$tmp/reference.md"
"$PRETOUCH" validate "$SRC/configs/default.yaml" --set planner=cgal_hull \
  --set planner.params.max_candidates=5 >"$tmp/short.out" 2>&1
check "a planner shorthand takes --set params (got $?)" grep -q "planner: cgal_hull" "$tmp/short.out"
"$PRETOUCH" plugins --plugin-dir "$tmp/afile" >/dev/null 2>"$tmp/pdir.err"
check "--plugin-dir FILE says it is a file" grep -q "is a file, not a plugin directory" "$tmp/pdir.err"
"$PRETOUCH" plugins --plugin-dir "$PLUGINS" >/dev/null 2>"$tmp/notelf.err"
check "a file that is not a library: the loader's reason, no stray errno" \
  bash -c "grep -q 'not_elf.so: cannot load as a shared library (file too short)' '$tmp/notelf.err' && ! grep -q 'Bad file descriptor' '$tmp/notelf.err'"

# Meshes: non-finite, absurd and degenerate geometry is refused, naming the file and the element.
# A plugin that refuses what the config gives it (the sim's scene, its objects and their meshes)
# is a bad config: `validate` makes every plugin as `run` does, and both exit 2 before anything
# moves.
meshscene() {  # meshscene <mesh file name> <mesh text>: a scene of one object made of that mesh
  printf '%b' "$2" >"$tmp/$1"
  printf 'parts:\n  - {type: mesh, file: %s}\n' "$1" >"$tmp/mesh_object.yaml"
  sed "s|../objects/box.yaml|$tmp/mesh_object.yaml|" "$SRC/configs/scenes/box.yaml" >"$tmp/mesh_scene.yaml"
}
meshscene inf.obj 'v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n'
refused "a mesh vertex at inf" "inf.obj:3: vertex 3 has a coordinate that is not finite" \
  run "$SRC/configs/default.yaml" --scene "$tmp/mesh_scene.yaml"
refused "validate of a scene with a bad mesh" "inf.obj:3: vertex 3 has a coordinate that is not finite" \
  validate "$SRC/configs/default.yaml" --scene "$tmp/mesh_scene.yaml"
meshscene huge.obj 'v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n'
refused "a mesh vertex at 1e39" "huge.obj': face 1, vertex 2 (1e+39, 0, 0) lies more than 10 m" \
  run "$SRC/configs/default.yaml" --scene "$tmp/mesh_scene.yaml"
sed "s|../objects/box.yaml|$tmp/no_such_object.yaml|" "$SRC/configs/scenes/box.yaml" >"$tmp/noobj_scene.yaml"
refused "validate of a scene whose object file is missing" \
  "noobj_scene.yaml:14:12: objects[0].model: in object file" \
  validate "$SRC/configs/default.yaml" --scene "$tmp/noobj_scene.yaml"
meshscene flat.obj 'v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n'
refused "a mesh of zero-area triangles" "flat.obj': all of its 1 triangles have zero area" \
  run "$SRC/configs/default.yaml" --scene "$tmp/mesh_scene.yaml"

# The real meshes' scenes: they validate where scripts/real-meshes extracted the files, and
# without the files the missing mesh is named with the object file's line.
if [ -d "$SRC/configs/objects/real/meshes" ]; then
  for scene in "$SRC"/configs/scenes/real/*.yaml; do
    "$PRETOUCH" validate "$SRC/configs/default.yaml" --scene "$scene" >/dev/null 2>&1
    check "$(basename "$scene") validates" test $? -eq 0
  done
fi
mkdir -p "$tmp/real/objects/real" "$tmp/real/scenes/real"
cp "$SRC/configs/objects/real/sh3d_bath_bottle.yaml" "$tmp/real/objects/real/"
cp "$SRC/configs/scenes/real/sh3d_bath_bottle.yaml" "$tmp/real/scenes/real/"
refused "a real-mesh scene before scripts/real-meshes" \
  "sh3d_bath_bottle.yaml:11:11: parts[0].file: mesh file '$tmp/real/objects/real/meshes/scopia/com_bath/com_bath.obj' does not exist" \
  validate "$SRC/configs/default.yaml" --scene "$tmp/real/scenes/real/sh3d_bath_bottle.yaml"

# Scenes: an object hanging over the table's edge is refused; one that leaves the workspace warned of.
sed "s|pose: {x_m: 0.68|pose: {x_m: 1.14|; s|\.\./objects/|$SRC/configs/objects/|" \
  "$SRC/configs/scenes/box.yaml" >"$tmp/edge_scene.yaml"
refused "an object over the table's edge" "the object's poses reach off the table: its footprint spans x" \
  run "$SRC/configs/default.yaml" --scene "$tmp/edge_scene.yaml"
"$PRETOUCH" run "$SRC/configs/default.yaml" --scene "$SRC/configs/scenes/box.yaml" \
  --set workspace.max_m=[0.70,0.40,1.10] >"$tmp/ws.out" 2>&1
check "an object leaving the workspace is warned of" \
  grep -qF "warning: $SRC/configs/scenes/box.yaml: objects[0] ('box') can lie outside the config's workspace" "$tmp/ws.out"

# `plan --judge`: every weighed candidate with the simulator's verdict, and a count of them.
"$PRETOUCH" plan --config "$SRC/configs/presets/surface_grasp.yaml" \
  --scene "$SRC/configs/scenes/mug.yaml" --seed 3 --top 4 --judge >"$tmp/judge.out" 2>&1
check "plan --judge exits 0 (got $?)" test $? -eq 0
check "plan --judge gives each of 4 candidates a verdict" \
  test "$(grep -cE '^ +sim judge: (success|fails: |disturbed: )' "$tmp/judge.out")" -eq 4
check "plan --judge counts them" grep -qE "^sim judge: +[0-4] of 4 candidates weighed" "$tmp/judge.out"
"$PRETOUCH" plan --cloud "$tmp/frame.pcd" --sensor-origin 0,0,1.4 \
  --judge >"$tmp/judge2.out" 2>&1
check "plan --judge without --scene exits 2 (got $?)" test $? -eq 2
check "plan --judge without --scene says why" grep -q "needs --scene" "$tmp/judge2.out"

cat "$tmp/err.txt"
exit $fail
