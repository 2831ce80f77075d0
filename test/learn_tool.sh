#!/usr/bin/env bash
# learn_basis as a user runs it: from a rendered bag (images, camera_info, odometry, tf_static)
# and through launch/learn_basis.launch, and its refusals: a corrupt bag, a bag without the pose
# topic, poses that do not cover the images' stamps, and a recording without motion on a learned
# DOF each give a clear message and leave no basis file behind. run_sequence calibrates the
# covariance model on the same bag, and refuses one without poses. Writes a JUnit result.
# Usage: learn_tool.sh BIN_DIR RESULT_XML
set -uo pipefail
bin="$1"
result="$2"
tmp="$(mktemp -d)"
log="$tmp/log.txt"
expect_failure() {  # expect_failure WHAT PATTERN OUT -- command...
  local what="$1" pattern="$2" out="$3"
  shift 4
  if "$@" > "$tmp/msg.txt" 2>&1; then
    echo "FAIL: $what was accepted"; return 1
  fi
  if ! grep -q "$pattern" "$tmp/msg.txt"; then
    echo "FAIL: $what: message lacks '$pattern':"; cat "$tmp/msg.txt"; return 1
  fi
  if [ -e "$out" ] || [ -e "$out.partial" ]; then
    echo "FAIL: $what left $out behind"; return 1
  fi
  echo "ok: $what: $(tail -1 "$tmp/msg.txt")"
}
(
  set -e
  "$bin/render_sequence" --out "$tmp/seq" --fps 30 --frames 40 --width 256 --height 192 --no-depth \
    --seed 3 --bag "$tmp/seq.bag" > /dev/null
  "$bin/learn_basis" "$tmp/seq.bag" --out "$tmp/basis.json" --dof pioneer --odom-topic /ground_truth/odom \
    > "$tmp/learn.txt"
  grep -q "frame pairs used: 39" "$tmp/learn.txt"
  for f in basis.json basis.json.png basis.json.report.txt; do test -s "$tmp/$f"; done
  /usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); assert j['format']=='hfr_egomotion_basis' and j['dofs']==['vx','wy','wz'], j['dofs']" "$tmp/basis.json"
  echo "ok: learned from the bag"
  # The launch file, as a ROS user runs it (roslaunch starts its own master), with the
  # combined learner.
  roslaunch hfr_egomotion learn_basis.launch bag:="$tmp/seq.bag" out:="$tmp/launch.json" \
    odom_topic:=/ground_truth/odom method:=combined > "$tmp/launch.txt" 2>&1
  test -s "$tmp/launch.json"
  grep -q "mean of the per-node maps of two learners" "$tmp/launch.json.report.txt"
  echo "ok: learned through learn_basis.launch (combined learner)"
  # The learned basis's covariance model calibrated on the same bag (run_sequence reads bags as
  # learn_basis does): the saved basis says so, and it gives a NEES per DOF of 1 there.
  "$bin/run_sequence" "$tmp/seq.bag" --basis "$tmp/basis.json" --calibrate-into "$tmp/calibrated.json" \
    --json "$tmp/run.json" > "$tmp/run.txt"
  /usr/bin/python3 -c "import json,sys; b=json.load(open(sys.argv[1])); r=json.load(open(sys.argv[2])); \
src=b['covariance_model']['source']; assert src.startswith('calibrated on frames 0-39 of'), src; \
assert r['frames'] == 39 and abs(r['nees_per_dof_mean'] - 1) < 0.05, r" "$tmp/calibrated.json" "$tmp/run.json"
  echo "ok: run_sequence calibrated the covariance model on the bag"
  head -c 20000 "$tmp/seq.bag" > "$tmp/corrupt.bag"
  expect_failure "a truncated bag" "bag" "$tmp/c.json" -- "$bin/learn_basis" "$tmp/corrupt.bag" --out "$tmp/c.json"
  expect_failure "a bag without the pose topic" "no poses on /odom" "$tmp/c.json" -- \
    "$bin/learn_basis" "$tmp/seq.bag" --out "$tmp/c.json" --odom-topic /odom
  expect_failure "run_sequence on a bag without the pose topic" "no poses on /odom" "$tmp/c.json" -- \
    "$bin/run_sequence" "$tmp/seq.bag" --basis "$tmp/basis.json" --odom-topic /odom --calibrate-into "$tmp/c.json"
  expect_failure "poses 100 s off the images" "no frame pair has poses" "$tmp/c.json" -- \
    "$bin/learn_basis" "$tmp/seq.bag" --out "$tmp/c.json" --odom-topic /ground_truth/odom --time-offset 100
  "$bin/render_sequence" --out "$tmp/rot" --trajectory rotation --fps 30 --frames 30 --width 256 --height 192 \
    --no-depth --seed 4 > /dev/null
  expect_failure "no motion on vx" "no motion on vx" "$tmp/c.json" -- \
    "$bin/learn_basis" "$tmp/rot" --out "$tmp/c.json" --dof vx,wz
) > "$log" 2>&1
status=$?  # not `&& status=0`: a tested subshell ignores its set -e
cat "$log"
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/junit.sh"
write_junit learn learn_basis_command "$status" "$log" "$result"
rm -rf "$tmp"
exit $status
