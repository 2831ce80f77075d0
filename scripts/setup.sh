#!/usr/bin/env bash
# Shared set-up for every user-facing script: installs what is missing from Debian's packages,
# lays out a catkin workspace under .ws/ whose src/ links to this repository, and builds it.
# Source it (`source scripts/setup.sh`) or call its functions; it is idempotent.
set -euo pipefail

HFR_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
HFR_WS="${HFR_WS:-$HFR_ROOT/.ws}"
export HFR_ROOT HFR_WS
# Debian's python3 (with catkin_pkg, rospkg, numpy) must win over any pyenv or venv python3
# earlier on PATH: catkin, ament's CMake helpers and rostest all call `python3`.
case ":$PATH:" in
  /usr/bin:*) ;;
  *) export PATH="/usr/bin:/bin:$PATH" ;;
esac

# Debian bookworm packages and what they are for (the README points here).
HFR_PACKAGES=(
  build-essential cmake pkg-config     # compilers and build
  catkin catkin-lint                   # catkin build system, package linter
  ros-base-dev                         # roscpp, rosbag, message runtime (ROS 1 Noetic from Debian)
  librosbag-dev python3-rosbag         # writing and replaying bags
  python3-rostest python3-roslaunch rosbash  # rostest, roslaunch, rosrun
  python3-rostopic python3-rosparam rospack-tools  # rostopic, rosparam, rospack (tests, demo)
  python3-rospy python3-sensor-msgs python3-nav-msgs python3-tf2-msgs python3-geometry-msgs  # Python test nodes
  python3-nodelet                      # the load/unload test calls the manager's services
  libsensor-msgs-dev libnav-msgs-dev libgeometry-msgs-dev libtf2-msgs-dev libstd-msgs-dev
  libstd-srvs-dev ros-message-generation   # message types of the package, the ~reset service
  libnodelet-dev libnodeletlib-dev pluginlib-dev  # nodelets and their manager
  libcv-bridge-dev libimage-transport-dev  # camera images in and out
  libtf2-ros-dev                           # base-to-camera transform, odom -> base_link
  libdiagnostic-updater-dev                # diagnostics of every nodelet
  libmessage-filters-dev                   # exact-time pairs of the depth nodelets' inputs
  libpcl-ros-dev libpcl-conversions-dev libpcl-dev  # the depth nodelet's PCL cloud (pcl_ros)
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure  # reconfigure while running
  python3-std-srvs python3-diagnostic-msgs # Python test nodes
  libeigen3-dev                        # linear algebra in the core
  libopencv-dev libopencv-contrib-dev  # images, blur, I/O, optical flow (DIS; TV-L1 from contrib)
  googletest libgtest-dev              # gtest for catkin_add_gtest
  python3-numpy python3-yaml           # Python readers of the basis and sequence files
  python3-matplotlib                   # plots of scripts/evaluate
  python3-opencv                       # the demo's depth scores (16-bit depth images)
  rviz xvfb xauth imagemagick          # test/rviz_displays.sh: rviz/egomotion.rviz on a virtual screen
  libfastrtps-dev libfastcdr-dev fastddsgen  # the Fast DDS link to ROS 2 (fastddsgen compiles idl/)
  openssl                              # scripts/dds_security_example (DDS-Security files)
  clang-14 libclang-rt-14-dev libomp-14-dev  # scripts/fuzz: libFuzzer, ASan, UBSan; OpenMP for the core
)

hfr_install_missing() {
  local missing=()
  for p in "${HFR_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    return 0
  fi
  echo "[setup] installing ${#missing[@]} missing Debian packages: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  if ! $sudo apt-get install -y --no-install-recommends "${missing[@]}"; then
    $sudo apt-get update
    $sudo apt-get install -y --no-install-recommends "${missing[@]}"
  fi
}

hfr_layout_workspace() {
  # The workspace's src/hfr_egomotion holds one link per top-level entry of the repository,
  # all but .ws itself: a single link to the repository would put the workspace inside its
  # own package, and rosrun's `find -L` would then see every executable twice.
  local pkg="$HFR_WS/src/hfr_egomotion"
  mkdir -p "$HFR_WS/src"
  [ -L "$pkg" ] && rm -f "$pkg"
  mkdir -p "$pkg"
  local entry name
  for entry in "$pkg"/* "$pkg"/.[!.]*; do
    [ -L "$entry" ] && [ ! -e "$entry" ] && rm -f "$entry"
  done
  for entry in "$HFR_ROOT"/* "$HFR_ROOT"/.[!.]*; do
    [ -e "$entry" ] || continue
    name="$(basename "$entry")"
    case "$name" in .ws|.git) continue ;; esac
    ln -sfn "$entry" "$pkg/$name"
  done
}

hfr_build() {
  hfr_layout_workspace
  local jobs
  jobs="$(nproc)"
  # The pyenv python3 that may come first on PATH lacks catkin_pkg: build with Debian's.
  (cd "$HFR_WS" && catkin_make -j"$jobs" \
      -DPYTHON_EXECUTABLE=/usr/bin/python3 \
      -DCMAKE_BUILD_TYPE="${HFR_BUILD_TYPE:-RelWithDebInfo}" \
      -DCATKIN_ENABLE_TESTING=ON "$@")
}

hfr_source_workspace() {
  # setup.bash reads unset variables; relax -u while sourcing it.
  set +u
  # shellcheck disable=SC1091
  source "$HFR_WS/devel/setup.bash"
  set -u
}

# Set-up and build without the build's output (for commands whose output is their result);
# on failure the log's tail and its path. Usage: hfr_setup_quiet NAME (log: .ws/NAME_build.log).
hfr_setup_quiet() {
  mkdir -p "$HFR_WS"
  local log="$HFR_WS/$1_build.log"
  if ! { hfr_install_missing && hfr_build; } >"$log" 2>&1; then
    tail -n 40 "$log" >&2
    echo "$1: set-up or build failed (log: $log)" >&2
    exit 1
  fi
  hfr_source_workspace
}

# A private ROS master on a free loopback port, for the commands that run the chain (the demo,
# the soak): hfr_start_master LOG exports ROS_MASTER_URI and ROS_HOSTNAME, starts roscore and
# waits for it; hfr_stop_master stops it (also from an EXIT trap).
hfr_start_master() {
  local port
  port="$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
  export ROS_MASTER_URI="http://127.0.0.1:$port" ROS_HOSTNAME=127.0.0.1
  roscore -p "$port" > "$1" 2>&1 &
  HFR_MASTER_PID=$!
  trap hfr_stop_master EXIT
  for _ in $(seq 100); do rosparam list > /dev/null 2>&1 && return 0; sleep 0.2; done
  echo "the ROS master did not start (log: $1)" >&2
  return 1
}

hfr_stop_master() {
  [ -n "${HFR_MASTER_PID:-}" ] || return 0
  kill "$HFR_MASTER_PID" 2>/dev/null || true
  wait "$HFR_MASTER_PID" 2>/dev/null || true
  HFR_MASTER_PID=""
  trap - EXIT
}

hfr_setup() {
  hfr_install_missing
  hfr_build "$@"
  hfr_source_workspace
}
