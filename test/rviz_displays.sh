#!/usr/bin/env bash
# rviz/egomotion.rviz as a user opens it (replay.launch rviz:=true depth:=true), under Xvfb: a
# rendered 120 Hz corridor bag plays at a tenth of real time through the chain with the depth
# stages, and a screenshot of the screen is taken once the depth map has formed. In it, every
# image panel (camera, gradients, depth) shows an image (none shows rviz's "No Image") and the 3-D
# view shows the depth cloud (its points coloured along the axis: many saturated pixels, where
# the grid and the background are grey). The same run with depth:=false must fail both checks.
# Writes a JUnit result for catkin_test_results. Usage: rviz_displays.sh REPO_ROOT RESULT_XML
set -uo pipefail
root="$1"
result="$2"
tmp="$(mktemp -d)"
log="$tmp/log.txt"
# shellcheck source=test/junit.sh
source "$root/test/junit.sh"

# shot DEPTH PNG: the chain and rviz under a fresh Xvfb, a screenshot 16 s after the start.
shot() {
  cat > "$tmp/run.sh" <<RUN
#!/usr/bin/env bash
roslaunch hfr_egomotion replay.launch bag:="$tmp/corridor.bag" rviz:=true depth:=$1 rate:=0.1 \
  config:="$root/config/pioneer.yaml" > "$tmp/launch_$1.log" 2>&1 &
launch=\$!
sleep 16
/usr/bin/import -window root "$2"
kill -INT \$launch
wait \$launch
RUN
  chmod +x "$tmp/run.sh"
  timeout 120 xvfb-run -a -s "-screen 0 1600x1000x24" "$tmp/run.sh"
}

(
  set -e
  rosrun hfr_egomotion render_sequence --out "$tmp/seq" --frames 240 --seed 7 --no-depth \
    --bag "$tmp/corridor.bag" > /dev/null
  shot true "$tmp/depth.png"
  shot false "$tmp/nodepth.png"
  /usr/bin/python3 - "$tmp/depth.png" "$tmp/nodepth.png" <<'PY'
import sys
import cv2
import numpy as np

def scores(path):
    """The share of the image panels' column that is rviz's white "No Image" box (a panel with
    no image yet), and the 3-D view's share of saturated pixels. rviz/egomotion.rviz's layout:
    a 1200x800 window at the screen's corner, the three image panels stacked on the left (in an
    order that varies from run to run), the 3-D view on the right."""
    img = cv2.imread(path)
    assert img is not None, path
    column = img[60:450, 0:350]
    no_image = (column.min(axis=2) == 255).mean()
    view = cv2.cvtColor(img[70:760, 380:1180], cv2.COLOR_BGR2HSV)
    coloured = ((view[:, :, 1] > 128) & (view[:, :, 2] > 100)).mean()
    return no_image, coloured

d, n = scores(sys.argv[1]), scores(sys.argv[2])
print("depth:=true: image panels' 'No Image' share %.3f, 3-D view coloured %.3f; depth:=false: %.3f, %.3f"
      % (d + n))
assert d[0] < 0.02, ("an image panel shows no image", d)
assert d[1] > 0.05, ("no depth cloud in the 3-D view", d)
assert n[0] > 0.05 and n[1] <= 0.05, ("the checks pass without the depth stages", n)
PY
) > "$log" 2>&1
status=$?
cat "$log"
write_junit rviz egomotion_rviz_displays "$status" "$log" "$result"
[ "$status" -ne 0 ] || rm -rf "$tmp"
exit "$status"
