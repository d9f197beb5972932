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
  # third-party AR.Drone clients flown against the emulator (test_third_party_clients)
  nodejs python3-pip
  # the remote <machine> test (test/integration/remote_machines.test): a private sshd on a loopback
  # address, reached by roslaunch through paramiko. On a host with systemd the package also enables
  # the system sshd; the test never uses it (own port, config and keys).
  openssh-server openssh-client python3-paramiko
)

missing=()
for p in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

SUDO=""
[[ $(id -u) -eq 0 ]] || SUDO="sudo"

install_third_party() {
  # AR.Drone client libraries no one here wrote, pinned, into the workspace (never system-wide):
  # node-ar-drone (npm ar-drone) and pyardrone (PyPI), and PyAV (PyPI av, FFmpeg) to decode the
  # emulator's video. Skipped in a few ms when present.
  local dir="${PF_THIRD_PARTY_DIR:-$(cd "$(dirname "$0")/.." && pwd)/.ws/third_party}"
  mkdir -p "$dir/node" "$dir/python"
  if ! command -v npm >/dev/null; then  # NodeSource's nodejs ships npm; Debian's needs the npm package
    $SUDO apt-get install -y -qq --no-install-recommends npm >/tmp/pf_tracker_apt.log 2>&1 || {
      echo "install_deps: ERROR: no npm and apt-get install npm failed" >&2; exit 1; }
  fi
  if [[ ! -f "$dir/node/node_modules/ar-drone/package.json" ]]; then
    echo "install_deps: npm install ar-drone@0.3.3 into $dir/node"
    (cd "$dir/node" && npm install --no-audit --no-fund --silent ar-drone@0.3.3 >/tmp/pf_tracker_npm.log 2>&1) || {
      echo "install_deps: ERROR: npm install ar-drone failed; see /tmp/pf_tracker_npm.log" >&2; exit 1; }
  fi
  if [[ ! -f "$dir/python/pyardrone/__init__.py" ]]; then
    echo "install_deps: pip install pyardrone==0.6.1 into $dir/python"
    /usr/bin/python3 -m pip install --quiet --no-deps --target "$dir/python" pyardrone==0.6.1 \
      >/tmp/pf_tracker_pip.log 2>&1 || {
      echo "install_deps: ERROR: pip install pyardrone failed; see /tmp/pf_tracker_pip.log" >&2; exit 1; }
  fi
  if [[ ! -f "$dir/python/atheris/__init__.py" ]]; then  # coverage-guided fuzzing of the Python fleet loader
    echo "install_deps: pip install atheris==3.0.0 into $dir/python"
    /usr/bin/python3 -m pip install --quiet --no-deps --target "$dir/python" atheris==3.0.0 \
      >/tmp/pf_tracker_pip.log 2>&1 || {
      echo "install_deps: ERROR: pip install atheris failed; see /tmp/pf_tracker_pip.log" >&2; exit 1; }
  fi
  if [[ ! -f "$dir/python/av/__init__.py" ]]; then  # FFmpeg (bundled in the wheel) decodes the emulator's video
    echo "install_deps: pip install av==18.1.1 into $dir/python"
    /usr/bin/python3 -m pip install --quiet --no-deps --target "$dir/python" av==18.1.1 \
      >/tmp/pf_tracker_pip.log 2>&1 || {
      echo "install_deps: ERROR: pip install av failed; see /tmp/pf_tracker_pip.log" >&2; exit 1; }
  fi
}

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  install_third_party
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
install_third_party
echo "install_deps: done"
