# Sourced by the project's scripts (not by users' shells: it replaces PYTHONPATH; for a shell
# with the project's environment added to yours, run `scripts/ros bash`): the environment every
# ROS tool and cargo call of the project runs in.
#  - /usr/bin before any pyenv/virtualenv python3: Debian's ROS tools (rostest, hztest, rospy
#    peers) need Debian's python3 with its ROS modules.
#  - cargo's own bin folder first, so the rustup toolchain builds the nodes.
#  - ROS_PACKAGE_PATH names this package; ROS_HOME keeps logs and test results in the checkout.
MOTOMINI_DIK_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export MOTOMINI_DIK_ROOT
export PATH="${CARGO_HOME:-$HOME/.cargo}/bin:/usr/local/sbin:/usr/sbin:/usr/bin:/sbin:/bin:$PATH"
export ROS_PACKAGE_PATH="$MOTOMINI_DIK_ROOT${ROS_PACKAGE_PATH:+:$ROS_PACKAGE_PATH}"
export ROS_HOME="${ROS_HOME:-$MOTOMINI_DIK_ROOT/.ros}"
export PYTHONNOUSERSITE=1
unset PYTHONPATH PYTHONHOME

# cargo with the environment rosrust_msg's build script sees kept constant: it also scans
# ROS_PACKAGE_PATH and CMAKE_PREFIX_PATH, and a change of either rebuilds every message crate.
motomini_cargo() {
    env -u ROS_PACKAGE_PATH -u CMAKE_PREFIX_PATH cargo "$@"
}
