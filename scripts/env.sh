# Source this file in bash for a shell where every executable of the project runs:
#   source scripts/env.sh
# It puts the venv first on PATH, overlays the colcon workspace in install/, keeps DDS
# discovery on this machine and gives Fast DDS the project's transport settings. It works
# under `set -u` and from any directory.

_dock_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [ ! -f "$_dock_root/install/setup.bash" ]; then
  echo "env.sh: $_dock_root/install is not built; run 'make setup' first" >&2
  unset _dock_root
  return 1
fi
export VIRTUAL_ENV=$_dock_root/.venv
case ":$PATH:" in
  *":$VIRTUAL_ENV/bin:"*) ;;
  *) export PATH=$VIRTUAL_ENV/bin:$PATH ;;
esac
# The wheels install ROS into the venv, so the venv is the underlay colcon's overlay extends.
case ":${AMENT_PREFIX_PATH:-}:" in
  *":$VIRTUAL_ENV:"*) ;;
  *) export AMENT_PREFIX_PATH=$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH} ;;
esac
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
# Whole camera images through shared memory, not UDP fragments (see src/dock_bringup/config/fastdds.xml).
export FASTRTPS_DEFAULT_PROFILES_FILE=${FASTRTPS_DEFAULT_PROFILES_FILE:-$_dock_root/src/dock_bringup/config/fastdds.xml}
# colcon's setup script reads unset variables: relax `set -u` around it, then restore it.
case $- in
  *u*) _dock_nounset=1; set +u ;;
  *) _dock_nounset= ;;
esac
. "$_dock_root/install/setup.bash"
if [ -n "$_dock_nounset" ]; then set -u; fi
unset _dock_root _dock_nounset
