# Shared by the scripts: where the workspace lives and how to get a ROS environment.
# The python3 on PATH may be a pyenv interpreter without ROS modules: pin the system one everywhere.
export PYENV_VERSION=system
export PATH="/usr/bin:$PATH"
STM_REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The catkin workspace sits beside the repository (it links the repository in as its package; inside it
# would make a directory loop that rosrun's find walks into).
STM_WS="${STM_WS:-$(dirname "$STM_REPO")/$(basename "$STM_REPO")-ws}"
STM_DATA_DIR="${STM_DATA_DIR:-$STM_REPO/../shared/data}"
export STM_REPO STM_WS STM_DATA_DIR

stm_source_ws() {
  # shellcheck disable=SC1091
  set +u
  source "$STM_WS/devel/setup.bash"
  set -u
}
