#!/usr/bin/env bash
# Installs every system package pf_tracker needs on Debian 12 (bookworm), where ROS 1 comes from
# Debian's own packages. Idempotent: when everything is present it only runs `dpkg-query` and exits.
# Ubuntu 20.04 + ROS Noetic users: see the README's "Other platforms" table instead.
set -euo pipefail

PACKAGES=(
  # build tools
  build-essential cmake python3-catkin-pkg python3-empy python3-rospkg python3-yaml python3-numpy
  python3-matplotlib python3-scipy python3-rosdep2 catkin   # scipy: the QP oracle (scripts/qp_oracle.py)
  # ROS 1 core and the pieces we use
  ros-core-dev ros-message-generation ros-std-msgs ros-geometry-msgs ros-nav-msgs ros-sensor-msgs
  ros-visualization-msgs ros-diagnostic-msgs ros-std-srvs
  libnodeletlib-dev libnodeletlib-tools libtf2-ros-dev libtf2-geometry-msgs-dev libtf2-eigen-dev python3-tf2-ros
  librostest-dev python3-rostest rosbash python3-roslaunch
  libdiagnostic-updater-dev libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  librviz-dev rviz libinteractive-markers-dev librosbag-dev python3-rosbag
  # geometry and maps
  libeigen3-dev liboctomap-dev libfcl-dev libdynamicedt3d-dev libyaml-cpp-dev
  # tests and rendering
  libgtest-dev googletest xvfb xauth imagemagick xdotool x11-utils mesa-utils libgl1-mesa-dri
  # libFuzzer harnesses (scripts/fuzz.sh, make fuzz)
  clang-14 libclang-rt-14-dev
  # offscreen GUI tests (test/render): python message modules and image reading
  python3-nav-msgs python3-visualization-msgs python3-std-srvs python3-pil qtbase5-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install_deps: installing ${#missing[@]} missing packages: ${missing[*]}"
SUDO=""
[[ $(id -u) -eq 0 ]] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get update -qq; then
  echo "install_deps: ERROR: apt-get update failed (network or sources.list?)" >&2
  exit 1
fi
if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/pf_tracker_apt.log 2>&1; then
  echo "install_deps: ERROR: apt-get install failed; last lines of /tmp/pf_tracker_apt.log:" >&2
  tail -n 30 /tmp/pf_tracker_apt.log >&2
  exit 1
fi
echo "install_deps: done"
