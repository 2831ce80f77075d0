#!/usr/bin/env bash
# The layers' dependencies point one way (doc/design.md, "Layers"): each folder's files include
# only the package headers of the layers below it, the runtime only OpenCV core and imgproc,
# and the chain's nodelet library (devel and install space) links none of OpenCV's optflow,
# features2d, calib3d, video or dnn, nor Fast DDS. Writes a JUnit result for catkin_test_results.
# Usage: layers.sh REPO_ROOT DEVEL_LIB INSTALL_LIB RESULT_XML
set -uo pipefail
root="$1"
devel_lib="$2"
install_lib="$3"
result="$4"
tmp="$(mktemp -d)"
log="$tmp/log.txt"
# shellcheck source=test/junit.sh
source "$root/test/junit.sh"

# check LAYER ALLOWED_LAYERS... : package headers of other layers included by LAYER's files.
check() {
  local layer="$1"
  shift
  local allowed="runtime|$layer"
  local a
  for a in "$@"; do allowed="$allowed|$a"; done
  local files
  files="$(find "$root/src/$layer" "$root/include/hfr_egomotion/$layer" -type f 2>/dev/null)"
  [ -n "$files" ] || { echo "no files in layer $layer"; return 1; }
  # shellcheck disable=SC2086
  if grep -Hn '#include "hfr_egomotion/\(runtime\|data\|learning\|evaluation\|depth\|dds\|ros\)/' $files |
      grep -vE "hfr_egomotion/($allowed)/"; then
    echo "layer $layer includes a header of a layer it must not depend on (above)"
    return 1
  fi
}

status=0
{
  check runtime || status=1
  check data || status=1
  check learning data || status=1
  check evaluation || status=1
  check depth || status=1
  check dds || status=1
  check ros depth dds || status=1
  # The runtime: no ROS, no message headers, OpenCV core and imgproc only.
  if grep -rHn '#include <\(ros\|sensor_msgs\|geometry_msgs\|nav_msgs\|std_msgs\)/\|#include "hfr_egomotion/[A-Z]' \
      "$root/src/runtime" "$root/include/hfr_egomotion/runtime"; then
    echo "the runtime includes ROS (above)"; status=1
  fi
  if grep -rHn '#include <opencv2/' "$root/src/runtime" "$root/include/hfr_egomotion/runtime" |
      grep -vE '<opencv2/(core|imgproc)(\.hpp|/)'; then
    echo "the runtime includes OpenCV beyond core and imgproc (above)"; status=1
  fi
  for lib in "$devel_lib/libhfr_egomotion_nodelets.so" "$install_lib/libhfr_egomotion_nodelets.so" \
      "$devel_lib/libhfr_egomotion_runtime.so"; do
    if [ ! -f "$lib" ]; then
      echo "missing $lib"; status=1; continue
    fi
    linked="$(ldd "$lib" | grep -o 'libopencv_[a-z0-9_]*' | sort -u | tr '\n' ' ')"
    echo "$lib: $linked"
    if echo "$linked" | grep -qE 'libopencv_(optflow|features2d|calib3d|video|dnn)\b'; then
      echo "$lib links a module the chain must not load"; status=1
    fi
    if ldd "$lib" | grep -qE 'libfastrtps|libfastcdr'; then
      echo "$lib links Fast DDS (only the dds libraries may)"; status=1
    fi
  done
} > "$log" 2>&1
cat "$log"
write_junit layers dependencies_point_one_way "$status" "$log" "$result"
rm -rf "$tmp"
exit "$status"
