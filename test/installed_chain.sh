#!/usr/bin/env bash
# The package from its install space: `catkin_make install` output alone (no devel space, no
# source tree on the package path) renders a bag and runs launch/replay.launch on it; the
# chain must publish egomotion/odom. Writes a JUnit result for catkin_test_results.
# Usage: installed_chain.sh INSTALL_PREFIX RESULT_XML
set -uo pipefail
prefix="$1"
result="$2"
tmp="$(mktemp -d)"
log="$tmp/log.txt"
(
  set -e
  set +u
  # shellcheck disable=SC1091
  source "$prefix/setup.bash"
  set -u
  case "$ROS_PACKAGE_PATH" in
    *"/src/hfr_egomotion"*) echo "source tree on ROS_PACKAGE_PATH: not an install-space test"; exit 1 ;;
  esac
  share="$(rospack find hfr_egomotion)"
  case "$share" in
    "$prefix"/*) ;;
    *) echo "hfr_egomotion resolved to $share, not inside $prefix"; exit 1 ;;
  esac
  port="$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
  export ROS_MASTER_URI="http://127.0.0.1:$port" ROS_HOSTNAME=127.0.0.1
  roscore -p "$port" > "$tmp/roscore.log" 2>&1 &
  master=$!
  trap 'kill $master 2>/dev/null; wait $master 2>/dev/null' EXIT
  for _ in $(seq 100); do rosparam list > /dev/null 2>&1 && break; sleep 0.2; done
  rosrun hfr_egomotion render_sequence --out "$tmp/seq" --width 128 --height 96 --frames 60 --no-depth \
    --bag "$tmp/seq.bag" > /dev/null
  roslaunch hfr_egomotion replay.launch bag:="$tmp/seq.bag" rate:=0.5 \
    config:="$share/config/pioneer.yaml" > "$tmp/launch.log" 2>&1 &
  launch=$!
  if timeout 60 rostopic echo -n 1 /egomotion/odom > "$tmp/odom.txt" 2>&1 && grep -q "child_frame_id: \"base_link\"" "$tmp/odom.txt"; then
    echo "installed chain published egomotion/odom"
    ok=0
  else
    echo "no egomotion/odom from the installed chain"; tail -20 "$tmp/launch.log"
    ok=1
  fi
  kill -INT $launch 2>/dev/null; wait $launch 2>/dev/null
  exit $ok
) > "$log" 2>&1
status=$?  # not `&& status=0`: a tested subshell ignores its set -e
cat "$log"
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/junit.sh"
write_junit installed chain_from_install_space "$status" "$log" "$result"
rm -rf "$tmp"
exit $status
