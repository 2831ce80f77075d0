#!/usr/bin/env bash
# scripts/evaluate as a user runs it, on a sequence the package renders (30 Hz, 6 DOF) with one
# frame repeated: the JSON must hold the four methods with the documented keys, count the
# duplicate, score the merged interval, and the package's estimator must beat zero motion on
# rotation. The plots must be written. Writes a JUnit result for catkin_test_results.
# Usage: evaluate_tool.sh REPO_ROOT BIN_DIR RESULT_XML
set -uo pipefail
root="$1"
bin="$2"
result="$3"
tmp="$(mktemp -d)"
log="$tmp/log.txt"
status=1
(
  set -e
  "$bin/render_sequence" --out "$tmp/seq" --scene room --trajectory 6dof --fps 30 --frames 24 \
    --width 256 --height 192 --no-depth --seed 5 > /dev/null
  cp "$tmp/seq/images/000010.png" "$tmp/seq/images/000011.png"  # a repeated frame
  "$root/scripts/evaluate" "$tmp/seq" --format render --json "$tmp/out.json" --plots "$tmp/plots"
  /usr/bin/python3 - "$tmp/out.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
keys = ["frames", "rotation_error_deg_median", "rotation_error_deg_mean", "rotation_error_deg_rmse",
        "rotation_fail_fraction", "translation_direction_deg_median", "translation_rmse_mm",
        "ms_per_frame_median"]
assert set(j["methods"]) == {"hfr_egomotion", "orb_essential", "klt_basis_ls", "zero_motion"}, j["methods"].keys()
for name, m in j["methods"].items():
    missing = [k for k in keys if k not in m]
    assert not missing, (name, missing)
    assert m["frames"] == 22, (name, m["frames"])  # 24 frames, one repeat: 22 pairs
assert j["duplicate_frames"] == 1, j["duplicate_frames"]
h, z = j["methods"]["hfr_egomotion"], j["methods"]["zero_motion"]
assert h["rotation_error_deg_median"] < 0.5 * z["rotation_error_deg_median"], (h, z)
assert h["translation_rmse_mm"] is not None and z["translation_direction_deg_median"] is None
print("evaluate: rotation median %.3f deg (zero motion %.3f)" % (h["rotation_error_deg_median"],
      z["rotation_error_deg_median"]))
PY
  for f in velocities errors trajectory; do test -s "$tmp/plots/$f.png"; done
) > "$log" 2>&1 && status=0
cat "$log"
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/junit.sh"
write_junit evaluate evaluate_command "$status" "$log" "$result"
rm -rf "$tmp"
exit $status
