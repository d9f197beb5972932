#!/usr/bin/env bash
# `make demo` (with the workspace's devel/setup.sh sourced): the full stack on the emulator flies the
# paper's experiments 1-4, each with both command mappings at once (rviz when $DISPLAY is set,
# headless otherwise), prints the metrics table and writes report/ (JSON, PNG plots, summary.md and a
# GUI screenshot of a two-drone scene taken offscreen).
#   scripts/demo.sh            full stack (default)
#   scripts/demo.sh --core     only the core closed loop (no ROS), the former demo
#   scripts/demo.sh --screenshot   only the GUI screenshot of the two-drone scene
# If the full stack cannot start at all, the core-only demo runs as a fallback.
set -uo pipefail
export PATH=/usr/bin:/bin:$PATH   # Debian's python3 with rospy first, not a pyenv one

root="$(cd "$(dirname "$0")/.." && pwd)"
report="${PF_REPORT_DIR:-${root}/report}"

find_core_demo() {
  local found
  found="$(catkin_find --first-only pf_tracker pf_demo_core 2>/dev/null || true)"
  if [[ -n "${found}" && -x "${found}" ]]; then
    echo "${found}"
    return
  fi
  local prefix="${CMAKE_PREFIX_PATH%%:*}"
  if [[ -n "${prefix}" && -x "${prefix}/lib/pf_tracker/pf_demo_core" ]]; then
    echo "${prefix}/lib/pf_tracker/pf_demo_core"
    return
  fi
  return 1
}

core_demo() {
  local demo
  if ! demo="$(find_core_demo)"; then
    echo "demo.sh: pf_demo_core not found; run 'make build' first" >&2
    return 1
  fi
  echo "demo.sh: core-only closed loop: ${demo}"
  "${demo}"
}

if [[ "${1:-}" == "--core" ]]; then
  core_demo
  exit $?
fi

mkdir -p "${report}"
rviz_flag=()
if [[ -n "${DISPLAY:-}" ]]; then
  rviz_flag=(--rviz)
  echo "demo.sh: DISPLAY=${DISPLAY}: each experiment is shown in rviz"
else
  echo "demo.sh: no display: headless run, plots and a screenshot go to ${report}"
fi

status=0
if [[ "${1:-}" != "--screenshot" ]]; then
  /usr/bin/python3 "${root}/scripts/run_experiments.py" --report "${report}" "${rviz_flag[@]}"
  status=$?
fi

if ! ls "${report}"/exp*_*.json >/dev/null 2>&1; then
  echo "demo.sh: the full stack produced no results (see ${report}/*.log); core-only fallback:" >&2
  core_demo
  exit 1
fi

# A GUI screenshot of the live two-drone scene (offscreen when there is no display).
screenshot="${root}/test/render/screenshot.sh"
if [[ -x "${screenshot}" ]]; then
  port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  export ROS_MASTER_URI="http://127.0.0.1:${port}"
  roslaunch -p "${port}" pf_tracker full_stack.launch headless:=true \
    fleet:="${root}/config/fleet_two.yaml" > "${report}/screenshot_stack.log" 2>&1 &
  stack=$!
  ok=0
  for _ in $(seq 1 60); do
    if rosservice list 2>/dev/null | grep -q "^/fleet/set_mode$"; then ok=1; break; fi
    sleep 1
  done
  if [[ ${ok} == 1 ]]; then
    sleep 5   # navdata and mocap up on every drone
    # a drone still starting refuses with its reason; asking again is harmless for the others
    for _ in 1 2 3; do rosservice call /fleet/set_mode TAKEOFF > /dev/null 2>&1 || true; sleep 2; done
    sleep 4
    rosservice call /fleet/set_mode TRACK > /dev/null 2>&1 || true
    sleep 8
    bash "${screenshot}" "${report}/screenshot.png" --wait 40 --settle 4 --width 1280 \
      && echo "demo.sh: GUI screenshot: ${report}/screenshot.png" \
      || echo "demo.sh: screenshot failed (see above)" >&2
    rosservice call /fleet/set_mode LAND > /dev/null 2>&1 || true
  else
    echo "demo.sh: two-drone scene did not start (${report}/screenshot_stack.log); no screenshot" >&2
  fi
  kill -INT "${stack}" 2>/dev/null
  wait "${stack}" 2>/dev/null
fi

echo "demo.sh: report in ${report} (summary.md, exp*.json, exp*.png)"
exit ${status}
