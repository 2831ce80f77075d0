#!/usr/bin/env bash
# scripts/evaluate as a user runs it, on a sequence the package renders (30 Hz, 6 DOF) with one
# frame repeated: the JSON must hold the five methods with the documented keys, count the duplicate,
# score the merged interval, and the package's estimator must beat zero motion on rotation. On the
# street at 10 Hz: the schedule from the motion bounds, the ground vehicle's defaults, and the
# forward speed within 4 % while braking to a crossing. The plots must be written. The
# hfr_true_depth reference beats the constant-depth basis (hfr_fixed_basis) where the scene has
# depth, goes on over an unreadable depth image, and is refused without depth images. Then
# --train-frames: learned on other frames, and refused when they overlap the evaluated ones; the
# saved basis given back with --basis gives the same figures; --calibrate-frames makes the
# covariance consistent there (NEES) and refuses an overlap. The package's rows report their NEES.
# Writes a JUnit result for catkin_test_results.
# Usage: evaluate_tool.sh REPO_ROOT BIN_DIR RESULT_XML
set -uo pipefail
root="$1"
bin="$2"
result="$3"
tmp="$(mktemp -d)"
log="$tmp/log.txt"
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
        "forward_velocity_rmse_rel", "ms_per_frame_median"]
assert set(j["methods"]) == {"hfr_egomotion", "hfr_fixed_basis", "orb_essential", "klt_basis_ls", "zero_motion"}, \
    j["methods"].keys()
for name, m in j["methods"].items():
    missing = [k for k in keys if k not in m]
    assert not missing, (name, missing)
    assert m["frames"] == 22, (name, m["frames"])  # 24 frames, one repeat: 22 pairs
assert j["duplicate_frames"] == 1, j["duplicate_frames"]
# A 6-DOF rig in the air: the constant-depth basis, the 30 Hz set's prior, all six DOF.
assert "constant_depth" in j["basis_provenance"] and j["prior_sigma_translation"] == 0.001, \
    (j["basis_provenance"], j["prior_sigma_translation"])
assert j["dofs"] == "vx,vy,vz,wx,wy,wz", j["dofs"]
h, z = j["methods"]["hfr_egomotion"], j["methods"]["zero_motion"]
assert h["rotation_error_deg_median"] < 0.5 * z["rotation_error_deg_median"], (h, z)
assert h["translation_rmse_mm"] is not None and z["translation_direction_deg_median"] is None
for name in ("hfr_egomotion", "hfr_fixed_basis"):  # the package's rows: the covariance's consistency
    m = j["methods"][name]
    assert m["nees_per_dof_mean"] > 0 and len(m["nees_by_dof"]) == 6, (name, m.get("nees_per_dof_mean"))
print("evaluate: rotation median %.3f deg (zero motion %.3f)" % (h["rotation_error_deg_median"],
      z["rotation_error_deg_median"]))
PY
  for f in velocities errors trajectory; do test -s "$tmp/plots/$f.png"; done
  # hfr_true_depth, the reference whose basis holds each pair's ground-truth depth: on a room
  # (depth varying across the image) it must beat the constant-depth basis clearly; a sequence
  # without depth images is refused with a message that says so.
  "$bin/render_sequence" --out "$tmp/deep" --scene room --trajectory 6dof --fps 30 --frames 24 \
    --width 256 --height 192 --seed 5 > /dev/null
  echo "not a png" > "$tmp/deep/depth/000007.png"  # one unreadable depth image: the last basis again
  "$root/scripts/evaluate" "$tmp/deep" --format render --json "$tmp/deep.json" \
    --methods hfr_egomotion,hfr_fixed_basis,hfr_true_depth,zero_motion 2> "$tmp/deep.txt"
  grep -q "hfr_true_depth: 1 frames without a readable, valid depth image kept the previous basis" "$tmp/deep.txt"
  if "$root/scripts/evaluate" "$tmp/seq" --format render --json "$tmp/nodepth.json" \
      --methods hfr_true_depth 2> "$tmp/nodepth.txt"; then
    echo "hfr_true_depth ran without depth images"; exit 1
  fi
  grep -q "hfr_true_depth needs the sequence's depth images" "$tmp/nodepth.txt"
  /usr/bin/python3 - "$tmp/deep.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["methods"]
h, f, d = m["hfr_egomotion"], m["hfr_fixed_basis"], m["hfr_true_depth"]
assert d["translation_rmse_mm"] < 0.6 * f["translation_rmse_mm"], (d, f)
assert d["rotation_error_deg_median"] < f["rotation_error_deg_median"], (d, f)
print("hfr_true_depth: rotation median %.3f deg, translation rmse %.2f mm (constant depth %.3f, %.2f)"
      % (d["rotation_error_deg_median"], d["translation_rmse_mm"], f["rotation_error_deg_median"],
         f["translation_rmse_mm"]))
# hfr_egomotion (the 30 Hz set's depth feedback) is reported, not compared: 23 pairs are the
# time its map takes to form (test_depth_filter.cpp measures it on a longer sequence).
print("depth feedback: rotation median %.3f deg, translation rmse %.2f mm"
      % (h["rotation_error_deg_median"], h["translation_rmse_mm"]))
PY
  # The street at 10 Hz: the coarse-to-fine start follows the motion bounds at this image size
  # and frame rate (512x160, 80 deg: 181 px at the side edge want level 4; 3 is the coarsest
  # whose 160-pixel side keeps 16 px); a given schedule is kept as it is. Forward speed's
  # relative RMSE: 1 for zero motion by definition, none for orb_essential (no scale).
  "$bin/render_sequence" --out "$tmp/street" --scene street --fps 10 --frames 12 --width 512 --height 160 \
    --no-depth --seed 3 > /dev/null
  "$root/scripts/evaluate" "$tmp/street" --format render --json "$tmp/street.json" \
    --methods hfr_fixed_basis,orb_essential,zero_motion
  "$root/scripts/evaluate" "$tmp/street" --format render --json "$tmp/street_gp.json" --schedule 2:3,1:3 \
    --translation-model ground_plane --methods hfr_fixed_basis
  "$root/scripts/evaluate" "$tmp/street" --format render --json "$tmp/street_cd.json" \
    --translation-model constant_depth --methods hfr_fixed_basis
  if "$root/scripts/evaluate" "$tmp/street" --format render --json "$tmp/bad.json" --min-depth 0 \
      2> "$tmp/bad.txt"; then
    echo "a zero --min-depth was accepted"; exit 1
  fi
  grep -q "min-depth" "$tmp/bad.txt"
  /usr/bin/python3 - "$tmp/street.json" "$tmp/street_gp.json" "$tmp/street_cd.json" <<'PY'
import json, sys
j, g, c = (json.load(open(a)) for a in sys.argv[1:4])
assert "constant_depth" in c["basis_provenance"] and c["prior_sigma_translation"] == 0.001, \
    (c["basis_provenance"], c["prior_sigma_translation"])  # asked for: the 30 Hz set's prior
assert j["schedule"] == "3:3,2:3,1:3", j["schedule"]
# The car's base_link is on the road (base_on_ground): the ground-plane basis by default, and a
# translation prior of the motion's scale (15 m/s / 10 Hz / 5), and a wheeled vehicle's DOF (no
# sideways slip).
assert "ground_plane" in j["basis_provenance"], j["basis_provenance"]
assert j["dofs"] == "vx,vz,wx,wy,wz" and c["dofs"] == j["dofs"], (j["dofs"], c["dofs"])
assert abs(j["prior_sigma_translation"] - 0.3) < 1e-12, j["prior_sigma_translation"]
assert g["schedule"] == "2:3,1:3" and "ground_plane" in g["basis_provenance"], (g["schedule"], g["basis_provenance"])
assert abs(g["prior_sigma_translation"] - 0.3) < 1e-12, g["prior_sigma_translation"]  # with a given schedule too
m = j["methods"]
assert abs(m["zero_motion"]["forward_velocity_rmse_rel"] - 1.0) < 1e-9, m["zero_motion"]
assert m["orb_essential"]["forward_velocity_rmse_rel"] is None, m["orb_essential"]
f = m["hfr_fixed_basis"]["forward_velocity_rmse_rel"]
assert f is not None and f >= 0, f
print("street at 10 Hz: schedule %s; forward speed relative RMSE %.3f (defaults: ground plane), "
      "%.3f (ground plane, 2:3,1:3), %.3f (constant depth)"
      % (j["schedule"], f, g["methods"]["hfr_fixed_basis"]["forward_velocity_rmse_rel"],
         c["methods"]["hfr_fixed_basis"]["forward_velocity_rmse_rel"]))
PY
  # The street at 10 Hz at its own size (1024x320), seed 5's first 6 s: braking from 12 to 5.5 m/s
  # for the first crossing, where the far scene's map comes out too near and the estimate short
  # with it. The forward speed from the ground stays within 4 %: the anchors' median scale alone,
  # without the vertical step's share taken out of it (doc/outdoors.md), gave 0.073 here; with
  # it 0.030 (0.066 and 0.022 with the pitch's 2 s instead of 3 s).
  "$bin/render_sequence" --out "$tmp/crossing" --scene street --fps 10 --frames 60 --no-depth --seed 5 > /dev/null
  "$root/scripts/evaluate" "$tmp/crossing" --format render --json "$tmp/crossing.json" --methods hfr_egomotion
  /usr/bin/python3 - "$tmp/crossing.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["methods"]["hfr_egomotion"]
print("street at 10 Hz, braking to a crossing: forward speed relative RMSE %.4f" % m["forward_velocity_rmse_rel"])
assert m["forward_velocity_rmse_rel"] <= 0.04, m
assert m["rotation_fail_fraction"] == 0.0, m
PY
  # Learning the translational bases on other frames of the same drive first (a corridor: the
  # structure a learned basis captures stays the same along the drive).
  "$bin/render_sequence" --out "$tmp/long" --scene corridor --trajectory pioneer --fps 30 --frames 60 \
    --width 256 --height 192 --no-depth --seed 6 > /dev/null
  "$root/scripts/evaluate" "$tmp/long" --format render --frames 40:59 --train-frames 0:39 \
    --dof pioneer --json "$tmp/learned.json" --methods hfr_egomotion,zero_motion --save-basis "$tmp/learned_basis.json"
  # The saved basis, given back with --basis, gets the learned basis's defaults: the same run.
  "$root/scripts/evaluate" "$tmp/long" --format render --frames 40:59 --basis "$tmp/learned_basis.json" \
    --json "$tmp/reloaded.json" --methods hfr_egomotion,zero_motion
  if "$root/scripts/evaluate" "$tmp/long" --format render --frames 30:59 --train-frames 0:39 \
      --json "$tmp/overlap.json" 2> "$tmp/overlap.txt"; then
    echo "overlapping training and evaluation frames were accepted"; exit 1
  fi
  grep -q "overlap" "$tmp/overlap.txt"
  # The covariance model fitted on the training frames: consistent on the evaluated ones
  # (measured NEES per DOF 0.64; the uncalibrated defaults gave 0.10 here). Overlap is refused.
  "$root/scripts/evaluate" "$tmp/long" --format render --frames 40:59 --train-frames 0:39 --calibrate-frames 0:39 \
    --dof pioneer --json "$tmp/calibrated.json" --methods hfr_egomotion,zero_motion
  if "$root/scripts/evaluate" "$tmp/long" --format render --frames 30:59 --calibrate-frames 0:39 \
      --json "$tmp/overlap.json" 2> "$tmp/overlap.txt"; then
    echo "overlapping calibration and evaluation frames were accepted"; exit 1
  fi
  grep -q "overlap" "$tmp/overlap.txt"
  /usr/bin/python3 - "$tmp/learned.json" "$tmp/reloaded.json" "$tmp/calibrated.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
h, z = j["methods"]["hfr_egomotion"], j["methods"]["zero_motion"]
assert j["train_frames"] == "0:39" and "learned" in j["basis_provenance"], j["basis_provenance"]
assert h["rotation_error_deg_median"] < 0.5 * z["rotation_error_deg_median"], (h, z)
print("evaluate with a learned basis: rotation median %.3f deg, translation rmse %.2f mm (zero motion %.2f)"
      % (h["rotation_error_deg_median"], h["translation_rmse_mm"], z["translation_rmse_mm"]))
r = json.load(open(sys.argv[2]))["methods"]["hfr_egomotion"]
for k in ("rotation_error_deg_median", "translation_rmse_mm", "translation_direction_deg_median"):
    assert abs(r[k] - h[k]) <= 1e-6 * max(1.0, abs(h[k])), ("--basis differs from --train-frames", k, r[k], h[k])
print("the same basis through --basis: translation rmse %.2f mm" % r["translation_rmse_mm"])
c = json.load(open(sys.argv[3]))
n = c["methods"]["hfr_egomotion"]["nees_per_dof_mean"]
assert c["covariance_model"].startswith("calibrated on frames 0-39"), c["covariance_model"]
assert 0.25 < n < 4.0, n
print("calibrated on frames 0-39: NEES per DOF %.2f on frames 40-59 (uncalibrated %.2f)"
      % (n, h["nees_per_dof_mean"]))
PY
) > "$log" 2>&1
status=$?  # not `&& status=0`: a tested subshell ignores its set -e
cat "$log"
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/junit.sh"
write_junit evaluate evaluate_command "$status" "$log" "$result"
rm -rf "$tmp"
exit $status
