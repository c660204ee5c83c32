#!/usr/bin/env bash
# Recorded frames as a user with a robot has them: `perceive` and `plan` on clouds in the camera's
# optical frame with the camera's pose, on world-frame clouds, and on frames that hold nothing.
set -u
fail=0
check() {  # check <description> <condition...>
  local what=$1; shift
  if "$@"; then echo "ok: $what"; else echo "FAILED: $what"; fail=1; fi
}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
press="$SRC/configs/scenes/coffee_press.yaml"

# One simulated frame, written both ways, and the map of the live frame.
"$PRETOUCH" perceive --scene "$press" --depth-out world.pcd --camera-frame-out cam.pcd \
  --camera-pose-out pose.txt --map-out live.bt >live.txt 2>&1
check "perceive --scene writes the frame in both frames" test $? -eq 0 -a -s world.pcd -a -s cam.pcd -a -s pose.txt
pose=$(sed -n 's/.*--camera-pose \([^)]*\)).*/\1/p' live.txt)
check "perceive prints the --camera-pose of the frame it wrote" test -n "$pose"
origin=$(awk '!/^#/ && NF == 4 && n < 3 {printf "%s%s", (n ? "," : ""), $4; n++}' pose.txt)

"$PRETOUCH" perceive --cloud cam.pcd --camera-pose "$pose" --map-out cam.bt >cam.txt 2>&1
check "a camera-frame cloud with x,y,z,qx,qy,qz,qw perceives" test $? -eq 0
check "  and gives the live frame's map, byte for byte" cmp -s live.bt cam.bt
"$PRETOUCH" perceive --cloud cam.pcd --camera-pose pose.txt --map-out camfile.bt >/dev/null 2>&1
check "a 4x4 pose file gives the same map as the 7 numbers" cmp -s cam.bt camfile.bt

"$PRETOUCH" perceive --cloud world.pcd --sensor-origin "$origin" --map-out world.bt >world.txt 2>&1
check "the same frame in the world frame perceives" test $? -eq 0
check "  and says how many of the file's points it used (the returns; the pixels without are NaN)" \
  grep -qE "^loaded: +307200 points in world.pcd: 211937 used \(its pixel layout kept\), 95263 dropped \(95263 non-finite\)$" world.txt
"$COMPARE_MAPS" world.bt cam.bt 0.001 >cmp.txt 2>&1
check "  and gives the same map as the camera-frame cloud (all but 0.1% of the cells)" test $? -eq 0
cat cmp.txt
# The comparison can fail: a camera pose 2 cm off gives another map.
off=$(awk -F, -v OFS=, '{$3 = $3 + 0.02; print}' <<<"$pose")
"$PRETOUCH" perceive --cloud cam.pcd --camera-pose "$off" --map-out off.bt >/dev/null 2>&1
"$COMPARE_MAPS" off.bt cam.bt 0.001 >/dev/null 2>&1
check "a camera pose 2 cm off gives a different map" test $? -eq 1
# The same returns as an unorganised ASCII cloud, with two points behind the sensor origin: the
# report counts each point once, used or under why it was dropped.
python3 - "$origin" <<'PY'
import math, struct, sys
ox, oy, oz = map(float, sys.argv[1].split(","))
data = open("world.pcd", "rb").read()
body = data[data.index(b"DATA binary\n") + len(b"DATA binary\n"):]
pts = [p for p in struct.iter_unpack("<fff", body) if all(math.isfinite(c) for c in p)]
pts += [(ox - 1.0, oy, oz), (ox - 2.0, oy, oz)]
with open("unorganised.pcd", "w") as f:
    f.write("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n")
    f.write("WIDTH %d\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA ascii\n" % (len(pts), len(pts)))
    f.writelines("%.6f %.6f %.6f\n" % p for p in pts)
PY
returns=$(($(grep -c . unorganised.pcd) - 10))
"$PRETOUCH" perceive --cloud unorganised.pcd --sensor-origin "$origin" >unorg.txt 2>&1
check "an unorganised world-frame cloud perceives" test $? -eq 0
check "  and reports its $returns points: used, and 2 behind the sensor origin" \
  grep -qE "^loaded: +$returns points in unorganised.pcd: [0-9]+ used \(projected into a virtual 640 x 480 camera\), [0-9]+ dropped \((.*, )?2 behind the sensor origin" unorg.txt

# Frames that hold nothing to perceive: exit 1 with the numbers, no map written.
"$PRETOUCH" perceive --cloud cam.pcd --camera-pose 0,0,5,0,0,0,1 --map-out none.bt >empty.out 2>empty.err
check "a camera pose that puts every point outside the workspace exits 1" test $? -eq 1
check "  saying so" grep -q "no point of the frame falls in the workspace" empty.err
check "  with the points, where they lie and the box" \
  grep -qE "211937 points with a return, 0 inside the workspace; they lie in x \[.*\] m; the workspace is x \[0.300, 1.100\] y \[-0.400, 0.400\] z \[0.600, 1.100\] m" empty.err
check "  and writes no map" test ! -e none.bt
"$PRETOUCH" perceive --cloud cam.pcd --camera-pose "$pose" --workspace 2,2,2,3,3,3 >/dev/null 2>ws.err
check "--workspace overrides the config's box" test $? -eq 1
check "  and the message names the given box" grep -q "the workspace is x \[2.000, 3.000\]" ws.err
"$PRETOUCH" perceive --cloud cam.pcd --camera-pose "$pose" --workspace 0.3,-0.4,0.8,1.1,0.4,0.88 >/dev/null 2>notable.err
check "a workspace holding only the objects' sides (no plane) exits 1" test $? -eq 1
check "  saying no table was found, with the numbers" grep -qE "no table found .*: [0-9]+ points with a return, [1-9][0-9]* inside the workspace" notable.err

# Bad poses and options: a clear message, no crash.
"$PRETOUCH" perceive --cloud cam.pcd --camera-pose 1,2,3 >/dev/null 2>bad1.err
check "a pose of 3 numbers exits 1 naming the forms" test $? -eq 1
check "  (message)" grep -q "3 numbers; expected x,y,z,qx,qy,qz,qw" bad1.err
"$PRETOUCH" perceive --cloud cam.pcd --camera-pose 0,0,1,0,0,0,2 >/dev/null 2>bad2.err
check "a quaternion of length 2 is refused" grep -q "the quaternion's length is 2" bad2.err
printf '1 0 0 0\n0 2 0 0\n0 0 1 0\n0 0 0 1\n' >scaled.txt
"$PRETOUCH" perceive --cloud cam.pcd --camera-pose scaled.txt >/dev/null 2>bad3.err
check "a 4x4 that is not a rotation is refused" grep -q "is not a rotation" bad3.err
"$PRETOUCH" perceive --cloud cam.pcd --camera-pose "$pose" --sensor-origin 0,0,1 >/dev/null 2>&1
check "--camera-pose and --sensor-origin together exit 2" test $? -eq 2
"$PRETOUCH" perceive --cloud cam.pcd >/dev/null 2>bad4.err
check "--cloud without a pose or origin exits 2" test $? -eq 2
check "  saying what to give" grep -q "needs --sensor-origin X,Y,Z (a world-frame cloud) or --camera-pose" bad4.err
"$PRETOUCH" perceive --cloud cam.pcd --camera-pose "$pose" --workspace 1,1,1,0,0,0 >/dev/null 2>&1
check "an inverted --workspace exits 2" test $? -eq 2

# `plan` on a recorded camera-frame frame of a tabletop with several objects.
three="$SRC/tests/recorded/three_objects.yaml"
"$PRETOUCH" perceive --scene "$three" --camera-frame-out three.pcd --camera-pose-out three_pose.txt >/dev/null 2>&1
"$PRETOUCH" plan --cloud three.pcd --camera-pose three_pose.txt --per-object --top 100 --record rec \
  >plan.txt 2>plan.err
check "plan on a three-object frame exits 0" test $? -eq 0
cat plan.txt | head -20
python3 - plan.txt rec <<'PY' >plancheck.txt 2>&1
import json, re, sys, xml.dom.minidom
text = open(sys.argv[1]).read()
objects = re.findall(r"^object (\d+): +centre \((-?\d+), (-?\d+), (-?\d+)\) mm", text, re.M)
ys = sorted(int(o[2]) for o in objects)
# The scene's three objects stand at y = -220, 0, +220 mm (the press jug may split in two).
for y in (-220, 0, 220):
    assert any(abs(v - y) < 40 for v in ys), f"no object near y = {y} mm: {ys}"
rows = re.findall(r"^[* ] *(\d+) (\d+|-) +(\S+) +(-?[\d.]+) +([\d.]+) +([\d.]+)  (.*)$", text, re.M)
assert rows, "no candidate rows"
by_object = {}
for r in rows:
    by_object.setdefault(r[1], []).append(r)
for o in objects:
    y = int(o[2])
    if len(objects) > 3 and y == 0: continue
    assert o[0] in by_object, f"object {o[0]} (y {y} mm) has no candidate: {sorted(by_object)}"
for y in (-220, 220, 0):
    assert any(abs(int(o[2]) - y) < 40 and o[0] in by_object for o in objects), f"no candidate near y = {y}"
for r in rows:
    assert 0 <= float(r[4]) <= 1 and 0 <= float(r[5]) <= 1, r
chosen = [l for l in text.splitlines() if l.startswith("*")]
assert len(chosen) == 1, chosen
t = json.load(open(sys.argv[2] + "/trial.json"))
it = t["iterations"]
assert len(it) == 1 and it[0]["index"] == 1, "one iteration"
assert len(it[0]["ranking"]) == len(rows), (len(it[0]["ranking"]), len(rows))
assert t["reason"].startswith("plan only, nothing executed"), t["reason"]
probes = len(it[0]["probes"])
planned = chosen[0].count(" toward (")
assert probes >= planned, (probes, planned)
doc = xml.dom.minidom.parse(sys.argv[2] + "/trial.svg")
panels = [g for g in doc.getElementsByTagName("g") if "panel" in g.getAttribute("class").split()]
assert len(panels) == 1, len(panels)
print("plan ok:", len(objects), "objects,", len(rows), "candidates on", sorted(by_object), ";", chosen[0][:60])
PY
check "plan lists candidates on each object, and records one iteration and its picture" test $? -eq 0
cat plancheck.txt
check "plan --record writes the first iteration's map and cloud" test -s rec/iter_01_map.bt -a -s rec/iter_01_cloud.pcd

# With a scene and a seed, plan weighs what the trial with that seed weighs first.
# The glass-only jug: its first plan probes on about half the seeds (seed 1 does; the press is
# mostly grasped at once).
jug="$SRC/configs/scenes/press_jug.yaml"
"$PRETOUCH" plan --scene "$jug" --seed 1 >plan1.txt 2>&1
check "plan --scene --seed exits 0" test $? -eq 0
"$PRETOUCH" run "$SRC/configs/default.yaml" --scene "$jug" --seed 1 --set loop.max_iterations=1 >run1.txt 2>&1
first_probe=$(grep -m1 -o "iteration 1: candidate #[0-9]* [a-z_]*, s_[a-z]* [0-9.]* < [0-9.]*: probe toward ([-0-9, ]*) mm" run1.txt)
target=$(grep -o "toward ([-0-9, ]*) mm" <<<"$first_probe")
cells=$(grep -o "iteration 1: [0-9]* cloud points" run1.txt | grep -o "[0-9]* cloud" | grep -o "[0-9]*")
check "the seed-1 trial probes in its first iteration" test -n "$target"
check "  and plan's chosen candidate would probe there" grep -q "^\*.*would probe.*$target" plan1.txt
check "  on the same cloud" grep -q "on $cells cells" plan1.txt
"$PRETOUCH" plan --cloud cam.pcd --camera-pose 0,0,5,0,0,0,1 >/dev/null 2>planempty.err
check "plan on an empty-workspace frame exits 1 with the message" \
  bash -c "test $? -eq 1 && grep -q 'no point of the frame falls in the workspace' planempty.err"

exit $fail
