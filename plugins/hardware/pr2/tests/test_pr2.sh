#!/usr/bin/env bash
# Trials and faults through the pr2 plugin against a private ROS master and the fake PR2.
#   test_pr2.sh trials SCENE SEED...  whole trials on configs/scenes/SCENE.yaml: pr2 reaches the
#                                     sim's outcome class
#   test_pr2.sh fault KIND        one fault ends the trial as a named fault within its timeout + 1 s
#   test_pr2.sh bag               a bag recorded from the fake PR2, read back by perceive --bag,
#                                 gives the live frame's map, compressed (bz2, lz4) as well
#   test_pr2.sh contract          the plugin contract harness (CONTRACT) on pr2, the fake PR2 up
#   test_pr2.sh interrupt         Ctrl-C during a move: the arm's last goal holds where it was
# Env: PRETOUCH (the command), FAKE_PR2, SRC.
set -u
here=$(cd "$(dirname "$0")" && pwd)
source "$here/ros_env.sh"
fail=0
check() {
  local what=$1; shift
  if "$@"; then echo "ok: $what"; else echo "FAILED: $what"; fail=1; fi
}
# The paper's planner (about 2 ms a plan, where surface_grasp under the sanitizers takes
# seconds): the fault cases time the plugin's own waits, and the trial seeds below were chosen
# with it.
# The whole planner section is replaced: default.yaml's planner params are surface_grasp's.
replace_section "$SRC/configs/default.yaml" "$ros_tmp/default.yaml" planner "  name: weighted_pca"
grep -q "^  name: weighted_pca$" "$ros_tmp/default.yaml" || { echo "no planner line in default.yaml"; exit 1; }
sed -i "s|^\(    scene: \)\(scenes/.*\)|\1$SRC/configs/\2|" "$ros_tmp/default.yaml"
cfg="$ros_tmp/default.yaml"
# Short timeouts so that each fault shows within seconds.
params='{move_speed_m_per_s: 0.5, master_timeout_s: 1.0, cloud_timeout_s: 1.5, tf_timeout_s: 0.3, motion_timeout_s: 2.0, reading_timeout_s: 0.5, connect_timeout_s: 2.0, gripper_timeout_s: 2.0}'
pr2_config "$cfg" "$ros_tmp/pr2.yaml" "$params"

run_pr2() {  # run_pr2 SEED OUT: one trial through the pr2 plugin; prints the elapsed seconds
  local t0 t1
  t0=$(date +%s.%N)
  timeout 600 "$PRETOUCH" run "$ros_tmp/pr2.yaml" --seed "$1" --record "$2" >"$2.log" 2>&1
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc
}
outcome_of() { /usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["outcome"])' "$1/trial.json"; }
reason_of() { /usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["reason"])' "$1/trial.json"; }

mode=$1; shift
case "$mode" in
  bag)
    start_master || exit 1
    start_bg "$ros_tmp/fake.log" "$FAKE_PR2" "$cfg" --seed 1
    sleep 2
    topic=/head_mount_kinect/depth_registered/points
    # About ten clouds (3.7 MB each) and their tf.
    timeout 60 /usr/bin/rosbag record -q -O "$ros_tmp/frames.bag" --duration=1.2 "$topic" /tf \
      >"$ros_tmp/record.log" 2>&1
    check "rosbag record wrote a bag from the fake PR2" test -s "$ros_tmp/frames.bag"
    "$PRETOUCH" perceive --config "$ros_tmp/pr2.yaml" --live --map-out "$ros_tmp/live.bt" >"$ros_tmp/live.txt" 2>&1
    check "perceive --live through the pr2 plugin" test $? -eq 0
    # From the second cloud on: rosbag record may subscribe to /tf after the first cloud's
    # transform went out, and perceive --bag then refuses that cloud (no tf at its stamp).
    for i in 1 2; do
      "$PRETOUCH" perceive --bag "$ros_tmp/frames.bag" --topic "$topic" --index $i \
        --map-out "$ros_tmp/bag$i.bt" >"$ros_tmp/bag$i.txt" 2>&1
      check "perceive --bag --index $i" test $? -eq 0
    done
    cat "$ros_tmp/live.txt" "$ros_tmp/bag1.txt"
    # The fake publishes the trial's two frames in turn: the live capture is one of them.
    check "the bag's frame gives the live frame's map, byte for byte" \
      bash -c "cmp -s '$ros_tmp/live.bt' '$ros_tmp/bag1.bt' || cmp -s '$ros_tmp/live.bt' '$ros_tmp/bag2.bt'"
    check "  (and its two frames differ: the comparison can fail)" \
      bash -c "! cmp -s '$ros_tmp/bag1.bt' '$ros_tmp/bag2.bt'"
    # The same bag compressed as rosbag compresses (bz2 and lz4 chunks): the same map.
    for how in bz2 lz4; do
      mkdir -p "$ros_tmp/$how"
      /usr/bin/rosbag compress -q "--$how" --output-dir="$ros_tmp/$how" "$ros_tmp/frames.bag" \
        >"$ros_tmp/$how.log" 2>&1
      check "rosbag compress --$how wrote a bag" test -s "$ros_tmp/$how/frames.bag"
      check "  whose chunks are $how" grep -qa "compression=$how" "$ros_tmp/$how/frames.bag"
      "$PRETOUCH" perceive --bag "$ros_tmp/$how/frames.bag" --topic "$topic" --index 1 \
        --map-out "$ros_tmp/$how.bt" >"$ros_tmp/$how.txt" 2>&1
      check "perceive --bag on the $how bag" test $? -eq 0
      check "  gives the uncompressed bag's map, byte for byte" cmp -s "$ros_tmp/bag1.bt" "$ros_tmp/$how.bt"
    done
    "$PRETOUCH" perceive --bag "$ros_tmp/frames.bag" --topic /nope >/dev/null 2>"$ros_tmp/e1.txt"
    check "a topic the bag lacks exits 1 listing the bag's topics" \
      bash -c "test $? -eq 1 && grep -q 'no message on /nope; the bag holds:' '$ros_tmp/e1.txt' && grep -q 'sensor_msgs/PointCloud2' '$ros_tmp/e1.txt'"
    "$PRETOUCH" perceive --bag "$ros_tmp/frames.bag" --index 1000 >/dev/null 2>"$ros_tmp/e2.txt"
    check "an index past the last cloud exits 1 saying how many there are" \
      bash -c "test $? -eq 1 && grep -qE '[0-9]+ clouds on /head_mount_kinect/depth_registered/points; --index 1000' '$ros_tmp/e2.txt'"
    "$PRETOUCH" perceive --bag "$ros_tmp/record.log" >/dev/null 2>"$ros_tmp/e3.txt"
    check "a file that is not a bag exits 1" bash -c "test $? -eq 1 && grep -q 'not a ROS 1 bag' '$ros_tmp/e3.txt'"
    head -c 3000000 "$ros_tmp/frames.bag" >"$ros_tmp/cut.bag"
    # A compressed chunk whose data is damaged: refused, saying which compression failed.
    /usr/bin/python3 - "$ros_tmp/bz2/frames.bag" "$ros_tmp/bad_bz2.bag" <<'PY'
import sys
b = bytearray(open(sys.argv[1], 'rb').read())
i = b.find(b'compression=bz2')
j = b.find(b'BZh', i)          # the chunk's bzip2 stream
b[j + 200:j + 400] = bytes(200)
open(sys.argv[2], 'wb').write(b)
PY
    "$PRETOUCH" perceive --bag "$ros_tmp/bad_bz2.bag" >/dev/null 2>"$ros_tmp/e5.txt"
    check "a damaged bz2 chunk exits 1 saying so" bash -c "test $? -eq 1 && grep -q 'bz2 chunk does not decompress' '$ros_tmp/e5.txt'"
    "$PRETOUCH" perceive --bag "$ros_tmp/cut.bag" >/dev/null 2>"$ros_tmp/e4.txt"
    check "a truncated bag exits 1 saying so" bash -c "test $? -eq 1 && grep -qE 'truncated|no message' '$ros_tmp/e4.txt'"
    cat "$ros_tmp/e1.txt" "$ros_tmp/e2.txt" "$ros_tmp/e4.txt" "$ros_tmp/e5.txt"
    ;;
  contract)
    start_master || exit 1
    start_bg "$ros_tmp/fake.log" "$FAKE_PR2" "$cfg" --seed 1
    sleep 2
    PRETOUCH_CONTRACT_REQUIRE_ACTIVE=1 "$CONTRACT" --gtest_filter='*pr2*' 2>&1 | tee "$ros_tmp/contract.log"
    check "the contract harness passes on pr2" test "${PIPESTATUS[0]}" -eq 0
    check "  and ran at least one pr2 test" grep -qE "\[  PASSED  \] [1-9][0-9]* test" "$ros_tmp/contract.log"
    ;;
  trials)
    scene=$1; shift
    sed "s|^\(    scene: \).*|\1$SRC/configs/scenes/$scene.yaml|" "$ros_tmp/default.yaml" >"$ros_tmp/sim.yaml"
    cfg="$ros_tmp/sim.yaml"
    pr2_config "$cfg" "$ros_tmp/pr2.yaml" "$params"
    grep -q "scenes/$scene.yaml" "$cfg" || { echo "no scene line in default.yaml"; exit 1; }
    start_master || exit 1
    for seed in "$@"; do
      timeout 600 "$PRETOUCH" run "$cfg" --seed "$seed" --record "$ros_tmp/sim$seed" >"$ros_tmp/sim$seed.log" 2>&1
      sim=$(outcome_of "$ros_tmp/sim$seed")
      start_bg "$ros_tmp/fake$seed.log" "$FAKE_PR2" "$cfg" --seed "$seed"
      fake=${bg_pids[-1]}
      sleep 2
      secs=$(run_pr2 "$seed" "$ros_tmp/pr2_$seed")
      pr2=$(outcome_of "$ros_tmp/pr2_$seed")
      kill -TERM "$fake" 2>/dev/null; wait "$fake" 2>/dev/null
      echo "$scene seed $seed: sim $sim ($(reason_of "$ros_tmp/sim$seed")); pr2 $pr2 ($(reason_of "$ros_tmp/pr2_$seed")), ${secs} s"
      check "$scene seed $seed: the pr2 trial reaches the sim's outcome class ($sim)" test "$sim" = "$pr2"
      check "$scene seed $seed: it probed or grasped through ROS (not a fault)" test "$pr2" != fault
      echo "  pr2: $(grep -cE "probe toward" "$ros_tmp/pr2_$seed.log") probes; sim: $(grep -cE "probe toward" "$ros_tmp/sim$seed.log") probes"
      grep -E "probe toward" "$ros_tmp/pr2_$seed.log" | cut -c1-200
      tail -3 "$ros_tmp/fake$seed.log"
    done
    ;;
  interrupt)
    # Ctrl-C in the middle of a move: the plugin holds the arm where tf last saw it, sends
    # nothing more, and the trial ends as a fault with its record written; exit 130.
    slow='{move_speed_m_per_s: 0.02, master_timeout_s: 1.0, cloud_timeout_s: 1.5, tf_timeout_s: 0.3, motion_timeout_s: 2.0, reading_timeout_s: 0.5, connect_timeout_s: 2.0, gripper_timeout_s: 2.0}'
    pr2_config "$cfg" "$ros_tmp/slow.yaml" "$slow"
    start_master || exit 1
    start_bg "$ros_tmp/fake.log" "$FAKE_PR2" "$cfg" --seed 3
    sleep 2
    # A script's background job starts with SIGINT ignored (and pretouch leaves an ignored
    # signal ignored): give it the terminal's default back, as an interactive shell would.
    /usr/bin/python3 -c 'import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.execv(sys.argv[1], sys.argv[1:])' \
      "$PRETOUCH" run "$ros_tmp/slow.yaml" --seed 3 --record "$ros_tmp/rec" >"$ros_tmp/run.log" 2>&1 &
    run_pid=$!
    # Moving once goals arrive (at 20 mm/s a move takes seconds).
    for _ in $(seq 1 600); do grep -q "goals, the last" "$ros_tmp/fake.log" && break; sleep 0.1; done
    sleep 1
    before=$(grep -c "goals, the last" "$ros_tmp/fake.log")
    kill -INT "$run_pid"
    t0=$(date +%s.%N)
    wait "$run_pid"; code=$?
    secs=$(echo "$(date +%s.%N) - $t0" | bc)
    sleep 1.5  # the fake logs its last goal within half a second
    cat "$ros_tmp/run.log"; tail -4 "$ros_tmp/fake.log"
    check "the command exits 130 on Ctrl-C ($code)" test "$code" -eq 130
    check "  within a second ($secs s)" test "$(echo "$secs < 1" | bc)" -eq 1
    check "  after goals had been streamed ($before logs)" test "$before" -ge 1
    check "  with the record written: outcome fault" test "$(outcome_of "$ros_tmp/rec")" = fault
    why=$(reason_of "$ros_tmp/rec")
    check "  naming the interrupt: $why" grep -qF "interrupted (SIGINT) during a move; the arm holds at (" <<<"$why"
    held=$(sed -E 's/.*the arm holds at \(([^)]*)\) mm.*/\1/' <<<"$why")
    last=$(grep "goals, the last" "$ros_tmp/fake.log" | tail -1 | sed -E 's/.*the last at \(([^)]*)\) mm/\1/')
    check "  and the arm's last goal is that hold: ($last) mm" test "$held" = "$last"
    ;;
  fault)
    kind=$1
    case "$kind" in
      no_master) expect="no ROS master at $ROS_MASTER_URI"; limit=1.0 ;;
      silent_cloud) expect="no sensor_msgs/PointCloud2 on /head_mount_kinect/depth_registered/points"; limit=1.5 ;;
      stale_tf) expect="stale or missing tf base_link <- head_mount_kinect_rgb_optical_frame"; limit=0.3 ;;
      no_controller) expect="the Cartesian controller (r_cart/command_pose) did not bring r_wrist_roll_link"; limit=2.0 ;;
      malformed_buffer) expect="malformed raw buffer on raw_pressure/r_gripper_motor: seashell buffer of 100 bytes"; limit=2.5 ;;  # reading + connect timeout
      *) echo "unknown fault $kind"; exit 2 ;;
    esac
    if [ "$kind" != no_master ]; then
      start_master || exit 1
      start_bg "$ros_tmp/fake.log" "$FAKE_PR2" "$cfg" --seed 3 --fault "$kind"
      sleep 2
    fi
    secs=$(run_pr2 3 "$ros_tmp/rec")
    out=$(outcome_of "$ros_tmp/rec")
    why=$(reason_of "$ros_tmp/rec")
    echo "outcome $out after $secs s: $why"
    check "$kind ends the trial as a fault" test "$out" = fault
    check "  naming what was missing" grep -qF -- "$expect" <<<"$why"
    # The trial's time beyond its perception and its planning (which the record times, and which
    # the sanitizers slow several times over): the fault's own wait, plus at most a second.
    # Before a controller fault comes the move's nominal duration at 0.5 m/s: two seconds more.
    spent=$(/usr/bin/python3 - "$ros_tmp/rec/trial.json" <<'PY'
import json, sys
t = json.load(open(sys.argv[1]))
computed = sum(t["setup_times"].values())
for it in t.get("iterations", []):
    computed += sum(it.get("times", {}).get(k, 0.0) for k in ("plan_s", "stability_s", "motion_s"))
print(round(t["elapsed_s"] - computed, 3))
PY
)
    if [ "$kind" = no_controller ]; then
      # The fault comes in the middle of the first iteration: the record keeps that iteration.
      iterations=$(/usr/bin/python3 -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["iterations"]))' "$ros_tmp/rec/trial.json")
      check "  the record keeps the iteration the fault interrupted ($iterations)" test "$iterations" -ge 1
    fi
    case "$kind" in
      no_controller) bound=$(echo "$limit + 1 + 2" | bc) ;;
      *) bound=$(echo "$limit + 1" | bc) ;;
    esac
    check "  within its timeout ($limit s) plus one second: $spent s" \
      test "$(echo "$spent <= $bound" | bc)" -eq 1
    check "  and the command did not hang ($secs s in all)" test "$(echo "$secs < 30" | bc)" -eq 1
    ;;
esac
exit $fail
