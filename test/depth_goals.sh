#!/usr/bin/env bash
# evaluate_depth on a rendered room (its JSON, a map that is right, and its refusals), then the
# dense depth figures on 7-Scenes RedKitchen, four 100-frame segments from frames 0, 100, 200
# and 300, with config/depth_30hz.yaml (doc/depth.md):
#   with the dataset's poses: median <= 0.06 is issue 18's goal, not reached: today's 0.101 is
#     held (<= 0.11), worst segment <= 0.12, confident >= 0.40;
#   with the package's own estimates, scale-aligned: median <= 0.12, confident >= 0.35;
#   the direct measurement (config/depth_30hz_direct.yaml) with the poses: today's figures held.
# The 7-Scenes part needs the dataset folder: $HFR_DATASETS, or ../shared/datasets next to the
# repository; without it that case is written as skipped, and says so.
# Usage: depth_goals.sh REPO_ROOT BIN_DIR RESULT_DIR
set -uo pipefail
root="$1"
bin="$2"
results="$3"
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/junit.sh"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

log="$tmp/tool.txt"
(
  set -e
  "$bin/render_sequence" --out "$tmp/room" --scene room --fps 30 --frames 31 > /dev/null 2>&1
  "$bin/evaluate_depth" "$tmp/room" --depth-config "$root/config/depth.yaml" --frames 31 --json "$tmp/room.json"
  /usr/bin/python3 - "$tmp/room.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
s = j["segments"]["0"]
for k in ("depth_rel_error_median", "confident_fraction", "within_10pct", "depth_rel_error_edges_median",
          "inverse_depth_nees_mean"):
    assert k in s, k
assert j["motion"] == "truth"
assert s["depth_rel_error_median"] < 0.05, s  # test_depth's room figure is 0.0275 (without the pillar)
assert s["confident_fraction"] > 0.9, s
print("rendered room: median %.4f, confident %.3f" % (s["depth_rel_error_median"], s["confident_fraction"]))
PY
  if "$bin/evaluate_depth" "$tmp/room" --depth-config "$root/config/depth.yaml" --frames 99 > "$tmp/refused.txt" 2>&1; then
    echo "a segment past the sequence's end was not refused"; exit 1
  fi
  grep -q "runs past" "$tmp/refused.txt"
) > "$log" 2>&1
status=$?
cat "$log"
write_junit depth evaluate_depth_tool "$status" "$log" "$results/depth-tool.xml"
overall=$status

data="${HFR_DATASETS:-$root/../shared/datasets}/7scenes-redkitchen-000-499"
if [ ! -f "$data/camera-intrinsics.txt" ]; then
  echo "skipped: no dataset at $data (set HFR_DATASETS to the folder that holds 7scenes-redkitchen-000-499)"
  write_junit depth redkitchen_depth_goals skip "" "$results/depth-dataset.xml" "no dataset at $data"
  exit "$overall"
fi
log="$tmp/dataset.txt"
(
  set -e
  common=(--format 7scenes --depth-config "$root/config/depth_30hz.yaml" --segments 0,100,200,300 --frames 100
          --focal 525 --register-7scenes)
  "$bin/evaluate_depth" "$data" "${common[@]}" --motion truth --json "$tmp/truth.json"
  "$bin/evaluate_depth" "$data" "${common[@]}" --motion estimates --json "$tmp/estimates.json"
  common[3]="$root/config/depth_30hz_direct.yaml"  # the --depth-config value
  "$bin/evaluate_depth" "$data" "${common[@]}" --motion truth --json "$tmp/direct.json"
  /usr/bin/python3 - "$tmp/truth.json" "$tmp/estimates.json" "$tmp/direct.json" <<'PY'
import json, sys
t, e, d = (json.load(open(f)) for f in sys.argv[1:4])
print("7-Scenes depth, dataset poses: median %.4f (worst %.4f), confident %.3f"
      % (t["depth_rel_error_median"], t["depth_rel_error_worst_segment"], t["confident_fraction"]))
print("7-Scenes depth, own estimates: %.4f unaligned; scale-aligned %.4f (worst %.4f), confident %.3f"
      % (e["depth_rel_error_median"], e["scale_aligned_depth_rel_error_median"],
         e["scale_aligned_depth_rel_error_worst_segment"], e["scale_aligned_confident_fraction"]))
assert t["depth_rel_error_median"] <= max(0.06, 0.11), t       # goal 0.06; today's 0.101 held
assert t["depth_rel_error_worst_segment"] <= 0.12, t
assert t["confident_fraction"] >= 0.40, t
assert e["scale_aligned_depth_rel_error_median"] <= 0.12, e
assert e["scale_aligned_confident_fraction"] >= 0.35, e
# The direct measurement (config/depth_30hz_direct.yaml), with the poses: today's 0.096 (worst
# 0.105), 0.62 confident, held.
print("7-Scenes depth, direct, dataset poses: median %.4f (worst %.4f), confident %.3f"
      % (d["depth_rel_error_median"], d["depth_rel_error_worst_segment"], d["confident_fraction"]))
assert d["depth_rel_error_median"] <= 0.11, d
assert d["depth_rel_error_worst_segment"] <= 0.12, d
assert d["confident_fraction"] >= 0.40, d
PY
) > "$log" 2>&1
status=$?
cat "$log"
write_junit depth redkitchen_depth_goals "$status" "$log" "$results/depth-dataset.xml"
[ "$status" -eq 0 ] || overall=$status

# The dataset's poses are not exact: scripts/pose_error.py measures their error per frame from the
# dense flow at the registered depth (frames 400-496, which the segments above do not use). With
# that error as the poses' covariance (evaluate_depth --pose-sigma) the map's inverse-depth NEES is
# within [0.5, 3] in every segment (with the poses taken as exact it is 9-16: doc/depth.md).
log="$tmp/pose_error.txt"
(
  set -e
  /usr/bin/python3 "$root/scripts/pose_error.py" "$data" --gaps 1 --json "$tmp/pose_error.json"
  sigma="$(/usr/bin/python3 - "$tmp/pose_error.json" <<'PY'
import json, sys
g = json.load(open(sys.argv[1]))["1"]
rot, trans = max(g["rotation_deg_per_axis"]), max(g["translation_m_per_axis"])
assert 0.01 < rot < 0.5 and 0.0005 < trans < 0.02, g  # a fit that went wrong
assert g["flow_residual_px_median_after"] < 0.6 * g["flow_residual_px_median_before"], g
print("%.4f,%.5f" % (rot, trans))
PY
)"
  echo "the poses' error per frame (deg,m): $sigma"
  "$bin/evaluate_depth" "$data" --format 7scenes --depth-config "$root/config/depth_30hz.yaml" --segments 0,100,200,300 \
    --frames 100 --focal 525 --register-7scenes --motion truth --pose-sigma "$sigma" \
    --json "$tmp/pose_sigma.json"
  /usr/bin/python3 - "$tmp/pose_sigma.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for k, s in sorted(j["segments"].items()):
    print("segment %s: NEES %.2f, median %.4f, confident %.3f"
          % (k, s["inverse_depth_nees_mean"], s["depth_rel_error_median"], s["confident_fraction"]))
    assert 0.5 <= s["inverse_depth_nees_mean"] <= 3.0, (k, s)
PY
) > "$log" 2>&1
status=$?
cat "$log"
write_junit depth redkitchen_pose_error_nees "$status" "$log" "$results/depth-pose-error.xml"
[ "$status" -eq 0 ] || overall=$status
exit "$overall"
