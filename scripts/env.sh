# Source this file after a build (scripts/demo or scripts/test): `source scripts/env.sh`.
# It gives a shell where `roslaunch hfr_egomotion …` and `rosrun hfr_egomotion …` work.
_hfr_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_hfr_ws="${HFR_WS:-$_hfr_root/.ws}"
case ":$PATH:" in
  /usr/bin:*) ;;
  *) export PATH="/usr/bin:/bin:$PATH" ;;  # Debian's python3 has catkin_pkg and rospkg
esac
if [ -f "$_hfr_ws/devel/setup.bash" ]; then
  # shellcheck disable=SC1091
  source "$_hfr_ws/devel/setup.bash"
else
  echo "hfr_egomotion: no build in $_hfr_ws yet; run scripts/demo or scripts/test first" >&2
fi
unset _hfr_root _hfr_ws
