#!/usr/bin/env bash
# `make demo` (with the workspace's devel/setup.sh sourced): the full stack on the emulator flies the
# paper's experiments 1-4, each with both command mappings at once (rviz when $DISPLAY is set,
# headless otherwise), prints the metrics table and writes report/ (JSON, PNG plots, summary.md and a
# GUI screenshot of a two-drone scene taken offscreen).
#   scripts/demo.sh            full stack (default)
#   scripts/demo.sh --core     only the core closed loop (no ROS), the former demo
#   scripts/demo.sh --screenshot   only the GUI screenshot of the two-drone scene
#   scripts/demo.sh --formation    only the formation: 3 drones at 120 deg around the walking person
#                                  (report/formation.png from ground truth, report/formation_rviz.png)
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

# The formation of three around the walking person (config/fleet_formation.yaml): formation_demo.py
# flies it and plots it from ground truth; an rviz screenshot (slots, which drone holds which) is taken
# while the ring follows the person.
formation_demo() {
  local port stack demo ok
  port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  export ROS_MASTER_URI="http://127.0.0.1:${port}"
  roslaunch -p "${port}" pf_tracker full_stack.launch headless:=true fleet:="${root}/config/fleet_formation.yaml" \
    map:="${root}/config/scenarios/map_open.yaml" > "${report}/formation_stack.log" 2>&1 &
  stack=$!
  ok=0
  for _ in $(seq 1 60); do
    if rosservice list 2>/dev/null | grep -q "^/fleet/leave$"; then ok=1; break; fi
    sleep 1
  done
  if [[ ${ok} != 1 ]]; then
    echo "demo.sh: formation scene did not start (${report}/formation_stack.log)" >&2
    kill -INT "${stack}" 2>/dev/null; wait "${stack}" 2>/dev/null
    return 1
  fi
  sleep 5
  /usr/bin/python3 "${root}/scripts/formation_demo.py" --report "${report}" --duration 60 --settle 12 &
  demo=$!
  sleep 28   # takeoff, TRACK, the ring settled around the person
  if [[ -x "${root}/test/render/screenshot.sh" ]]; then
    bash "${root}/test/render/screenshot.sh" "${report}/formation_rviz.png" --wait 40 --settle 3 --width 1280 \
      && echo "demo.sh: formation rviz screenshot: ${report}/formation_rviz.png" \
      || echo "demo.sh: formation screenshot failed (see above)" >&2
  fi
  wait "${demo}"
  local rc=$?
  kill -INT "${stack}" 2>/dev/null
  wait "${stack}" 2>/dev/null
  return ${rc}
}

if [[ "${1:-}" == "--formation" ]]; then
  formation_demo
  exit $?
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

if [[ "${1:-}" != "--screenshot" ]]; then
  formation_demo || status=1
fi

echo "demo.sh: report in ${report} (summary.md, exp*.json, exp*.png, formation.png, formation_rviz.png)"
exit ${status}
