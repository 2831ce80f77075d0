#!/usr/bin/env bash
# The native DDS front end, no ROS master: a rendered 256x256 120 Hz bag played by dds_play into
# egomotion_dds on a random domain, dds_echo (reliable keep-all) reading its twist and
# odometry. It must publish one twist and one odometry per frame after the first, with the same
# per-frame motion as run_sequence on the same sequence, basis and estimator file (same runtime,
# same pipeline): the motion over each frame interval, velocity x interval, to 1e-9 relative.
# (The velocities differ by up to 1e-7: the bag's stamps are rounded to nanoseconds, so each
# interval differs from the sequence's k/120 s by up to a nanosecond.) Every socket of the
# front end is bound to 127.0.0.1. Then the same with config/egomotion_dds.yaml: no basis file,
# the analytic basis built from the first camera_info with the camera's mount from rt/tf_static,
# against run_sequence with make_basis's analytic basis of the same parameters. Writes a JUnit
# result.
# Usage: dds_frontend.sh REPO_ROOT BIN_DIR RESULT_XML
set -uo pipefail
root="$1"
bin="$2"
result="$3"
# shellcheck source=test/junit.sh
source "$root/test/junit.sh"
tmp="$(mktemp -d)"
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$tmp"' EXIT
log="$tmp/log.txt"
frames=121
# The comparison with run_sequence: TMP N ESTIMATES_CSV TWISTS_JSONL ODOMETRY_JSONL.
cat > "$tmp/compare.py" <<'PY'
import csv, json, sys
tmp, n, estimates, twist_file, odom_file = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
rows = list(csv.DictReader(open(tmp + "/" + estimates)))
frames = list(csv.DictReader(open(tmp + "/test/frames.csv")))
twists = [json.loads(l) for l in open(tmp + "/" + twist_file)]
odoms = [json.loads(l) for l in open(tmp + "/" + odom_file)]
print("run_sequence %d estimates; DDS: %d twists, %d odometry" % (len(rows), len(twists), len(odoms)))
assert len(rows) == n and len(twists) == n and len(odoms) == n, (len(rows), len(twists), len(odoms))
ns = [t["sec"] * 10**9 + t["nanosec"] for t in twists]
assert ns == sorted(set(ns)), "stamps repeat or go back"
assert [o["sec"] * 10**9 + o["nanosec"] for o in odoms] == ns
axis = {"vx": ("linear", 0), "vy": ("linear", 1), "vz": ("linear", 2),
        "wx": ("angular", 0), "wy": ("angular", 1), "wz": ("angular", 2)}
dofs = [k for k in axis if k in rows[0]]
first_ns = ns[0] - round((float(frames[1]["stamp"]) - float(frames[0]["stamp"])) * 1e9)
worst_motion = worst_velocity = 0.0
prev = first_ns
for k, (r, t) in enumerate(zip(rows, twists)):
    i = int(r["index"])
    dt_seq = float(frames[i]["stamp"]) - float(frames[i - 1]["stamp"])
    dt_dds = (ns[k] - prev) * 1e-9
    prev = ns[k]
    for d in dofs:
        part, j = axis[d]
        v_seq, v_dds = float(r[d]), t[part][j]
        scale = max(abs(v_seq), 1e-3)
        worst_velocity = max(worst_velocity, abs(v_seq - v_dds) / scale)
        worst_motion = max(worst_motion, abs(v_seq * dt_seq - v_dds * dt_dds) / (scale * dt_seq))
print("largest difference from run_sequence, relative: per-frame motion %.2e, velocity %.2e"
      % (worst_motion, worst_velocity))
assert worst_motion < 1e-9, worst_motion
assert worst_velocity < 1e-6, worst_velocity
PY
(
  set -e
  "$bin/render_sequence" --out "$tmp/train" --frames 120 --seed 31 --width 256 --height 256 > /dev/null 2>&1
  "$bin/make_basis" "$tmp/train" --mean-depth --out "$tmp/basis.json" > /dev/null 2>&1
  "$bin/render_sequence" --out "$tmp/test" --frames "$frames" --seed 32 --width 256 --height 256 --no-depth \
    --bag "$tmp/test.bag" > /dev/null 2>&1
  "$bin/run_sequence" "$tmp/test" --basis "$tmp/basis.json" --config "$root/config/estimator_120hz.yaml" \
    --csv "$tmp/estimates.csv" > /dev/null 2>&1
  domain=$((100 + RANDOM % 100))
  n=$((frames - 1))
  "$bin/dds_echo" --domain "$domain" --keep-all --count "$n" --timeout 120 > "$tmp/twists.jsonl" 2> "$tmp/echo1.err" &
  echo1=$!
  "$bin/dds_echo" --domain "$domain" --topic odom --keep-all --count "$n" --timeout 120 > "$tmp/odom.jsonl" \
    2> "$tmp/echo2.err" &
  echo2=$!
  "$bin/egomotion_dds" --basis "$tmp/basis.json" --config "$root/config/estimator_120hz.yaml" --domain "$domain" \
    --frames "$frames" --timeout 20 > "$tmp/frontend.txt" 2> "$tmp/frontend.err" &
  frontend=$!
  sleep 2
  # Every socket of the front end (it has no ROS 1 ones) on 127.0.0.1.
  /usr/bin/python3 "$root/scripts/dds_helpers.py" "$frontend"
  "$bin/dds_play" "$tmp/test.bag" --domain "$domain" --wait-readers 1 --wait 60
  wait "$frontend"
  cat "$tmp/frontend.txt"
  wait "$echo1" "$echo2" || true
  cat "$tmp/echo1.err" "$tmp/echo2.err"
  /usr/bin/python3 "$tmp/compare.py" "$tmp" "$n" estimates.csv twists.jsonl odom.jsonl
  # The analytic basis, its camera mount from rt/tf_static (dds_play publishes the bag's):
  # config/egomotion_dds.yaml against run_sequence with make_basis's analytic basis of the same
  # parameters (constant 2 m, pioneer DOF, 33x33).
  "$bin/make_basis" "$tmp/test" --dof pioneer --constant-depth 2 --out "$tmp/analytic.json" > /dev/null 2>&1
  "$bin/run_sequence" "$tmp/test" --basis "$tmp/analytic.json" --config "$root/config/estimator_120hz.yaml" \
    --csv "$tmp/analytic.csv" > /dev/null 2>&1
  domain=$((domain < 199 ? domain + 1 : 100))
  "$bin/dds_echo" --domain "$domain" --keep-all --count "$n" --timeout 120 > "$tmp/twists2.jsonl" 2> /dev/null &
  echo1=$!
  "$bin/dds_echo" --domain "$domain" --topic odom --keep-all --count "$n" --timeout 120 > "$tmp/odom2.jsonl" \
    2> /dev/null &
  echo2=$!
  "$bin/egomotion_dds" --params "$root/config/egomotion_dds.yaml" --config "$root/config/estimator_120hz.yaml" \
    --domain "$domain" --frames "$frames" --timeout 20 > "$tmp/frontend2.txt" 2> "$tmp/frontend2.err" &
  frontend=$!
  "$bin/dds_play" "$tmp/test.bag" --domain "$domain" --wait-readers 1 --wait 60
  wait "$frontend"
  cat "$tmp/frontend2.txt"
  grep "basis ready" "$tmp/frontend2.err"
  wait "$echo1" "$echo2" || true
  /usr/bin/python3 "$tmp/compare.py" "$tmp" "$n" analytic.csv twists2.jsonl odom2.jsonl
) > "$log" 2>&1
status=$?
cat "$log"
write_junit dds frontend_equals_run_sequence "$status" "$log" "$result"
exit "$status"
