# Sourced by the pr2 tests: a private ROS master on a free loopback port, stopped on exit.
#   start_master; ...; (the EXIT trap stops it and every process started with start_bg)
# Never leaves ROS_MASTER_URI unset: it would default to a real robot's 11311.
ros_tmp=$(mktemp -d)
bg_pids=()
cleanup() {
  for pid in "${bg_pids[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  for pid in "${bg_pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null
  done
  rm -rf "$ros_tmp"
}
trap cleanup EXIT
free_port() {
  /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
export ROS_IP=127.0.0.1 ROS_HOSTNAME=127.0.0.1 ROS_HOME="$ros_tmp" ROS_LOG_DIR="$ros_tmp/log"
export ROS_MASTER_URI="http://127.0.0.1:$(free_port)"
start_bg() {  # start_bg LOG CMD...: runs CMD in the background, remembered for cleanup
  local log=$1; shift
  "$@" >"$log" 2>&1 &
  bg_pids+=($!)
}
start_master() {
  local port=${ROS_MASTER_URI##*:}
  start_bg "$ros_tmp/master.log" /usr/bin/rosmaster --core -p "$port"
  master_pid=${bg_pids[-1]}
  for _ in $(seq 100); do
    if /usr/bin/python3 - "$ROS_MASTER_URI" <<'PY' 2>/dev/null; then return 0; fi
import sys, xmlrpc.client
code, _, pid = xmlrpc.client.ServerProxy(sys.argv[1]).getPid("/test")
sys.exit(0 if code == 1 and pid > 0 else 1)
PY
    sleep 0.1
  done
  echo "rosmaster did not come up on $ROS_MASTER_URI"; cat "$ros_tmp/master.log"; return 1
}
# IN with its top-level SECTION replaced by SECTION: TEXT (awk escapes such as \n in TEXT).
replace_section() {  # replace_section IN OUT SECTION TEXT
  awk -v section="$3" -v text="$4" '
    $0 ~ "^" section ":" { print section ":\n" text; skip = 1; next }
    skip && /^[^ #]/ { skip = 0 }
    !skip { print }' "$1" >"$2"
}

# A config with the pr2 hardware in place of the sim (the rest as in $1).
pr2_config() {  # pr2_config IN OUT [hardware params YAML]
  local params='{}'
  [ $# -ge 3 ] && params=$3
  replace_section "$1" "$2" hardware "  name: pr2\\n  params: $params"
}
