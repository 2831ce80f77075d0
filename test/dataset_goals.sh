#!/usr/bin/env bash
# The accuracy goals on real data, as the README reports them: scripts/evaluate on the held-out
# 7-Scenes RedKitchen frames 350-499 (nothing is chosen on them), once with the analytic basis
# and once with bases learned on frames 0-349 (--train-frames).
#   analytic: hfr_egomotion's rotation median <= 0.20 deg, share above 1 deg <= 0.01, direction
#             median <= 40 deg, rotation median and mean below orb_essential's, a time per frame;
#   learned:  rotation median <= 0.15 deg, direction median <= 35 deg, translation RMSE at most
#             0.75 of zero motion's, and both translation figures better than the analytic run's;
#   and with the covariance model fitted on frames 0-349 (--calibrate-frames), a NEES per DOF
#             within 0.5-2 on the held-out frames (the published covariance is consistent).
# Needs the dataset folder (not part of the repository): $HFR_DATASETS, or ../shared/datasets
# next to the repository. Without it the case is written as skipped, and says so.
# Usage: dataset_goals.sh REPO_ROOT RESULT_XML
set -uo pipefail
root="$1"
result="$2"
data="${HFR_DATASETS:-$root/../shared/datasets}/7scenes-redkitchen-000-499"
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/junit.sh"
if [ ! -f "$data/camera-intrinsics.txt" ]; then
  echo "skipped: no dataset at $data (set HFR_DATASETS to the folder that holds 7scenes-redkitchen-000-499)"
  write_junit dataset redkitchen_held_out_goals skip "" "$result" "no dataset at $data"
  exit 0
fi
tmp="$(mktemp -d)"
log="$tmp/log.txt"
(
  set -e
  "$root/scripts/evaluate" "$data" --format 7scenes --frames 350:499 \
    --methods hfr_egomotion,orb_essential,zero_motion --json "$tmp/analytic.json" 2> "$tmp/analytic.err"
  "$root/scripts/evaluate" "$data" --format 7scenes --frames 350:499 --train-frames 0:349 \
    --methods hfr_egomotion,zero_motion --json "$tmp/learned.json" 2> "$tmp/learned.err"
  "$root/scripts/evaluate" "$data" --format 7scenes --frames 350:499 --calibrate-frames 0:349 \
    --methods hfr_egomotion --json "$tmp/calibrated.json" 2> "$tmp/calibrated.err"
  /usr/bin/python3 - "$tmp/analytic.json" "$tmp/learned.json" "$tmp/calibrated.json" <<'PY'
import json, sys
aj = json.load(open(sys.argv[1]))
a = aj["methods"]
l = json.load(open(sys.argv[2]))["methods"]
h, orb = a["hfr_egomotion"], a["orb_essential"]
print("analytic start: rotation median %.3f deg, mean %.3f, above 1 deg %.3f, direction %.1f deg, "
      "%.2f mm, %.2f ms per frame; orb_essential %.3f / %.3f"
      % (h["rotation_error_deg_median"], h["rotation_error_deg_mean"], h["rotation_fail_fraction"],
         h["translation_direction_deg_median"], h["translation_rmse_mm"], h["ms_per_frame_median"],
         orb["rotation_error_deg_median"], orb["rotation_error_deg_mean"]))
assert h["frames"] == 149 - aj["duplicate_frames"], (h["frames"], aj["duplicate_frames"])  # repeats merged
assert h["rotation_error_deg_median"] <= 0.20, h
assert h["rotation_fail_fraction"] <= 0.01, h
assert h["translation_direction_deg_median"] <= 40, h
assert h["rotation_error_deg_median"] < orb["rotation_error_deg_median"], (h, orb)
assert h["rotation_error_deg_mean"] < orb["rotation_error_deg_mean"], (h, orb)
assert h["ms_per_frame_median"] > 0, h
hl, z = l["hfr_egomotion"], l["zero_motion"]
ratio = hl["translation_rmse_mm"] / z["translation_rmse_mm"]
print("learned on 0-349: rotation median %.3f deg, direction %.1f deg, %.2f mm (%.2f of zero motion's %.2f)"
      % (hl["rotation_error_deg_median"], hl["translation_direction_deg_median"], hl["translation_rmse_mm"],
         ratio, z["translation_rmse_mm"]))
assert hl["rotation_error_deg_median"] <= 0.15, hl
assert hl["translation_direction_deg_median"] <= 35, hl
assert ratio <= 0.75, ratio
assert hl["translation_direction_deg_median"] < h["translation_direction_deg_median"], (hl, h)
assert hl["translation_rmse_mm"] < h["translation_rmse_mm"], (hl, h)
c = json.load(open(sys.argv[3]))["methods"]["hfr_egomotion"]
print("covariance calibrated on 0-349: NEES per DOF %.2f on 350-499 (uncalibrated %.2f)"
      % (c["nees_per_dof_mean"], h["nees_per_dof_mean"]))
assert 0.5 < c["nees_per_dof_mean"] < 2.0, c["nees_per_dof_mean"]
PY
) > "$log" 2>&1
status=$?  # not `&& status=0`: a tested subshell ignores its set -e
[ "$status" -eq 0 ] || tail -n 5 "$tmp"/*.err >> "$log" 2>/dev/null
cat "$log"
write_junit dataset redkitchen_held_out_goals "$status" "$log" "$result"
rm -rf "$tmp"
exit $status
