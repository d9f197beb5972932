#!/usr/bin/env bash
# `make demo` (with the workspace's devel/setup.sh sourced): for now the core-only closed loop of the
# paper's experiments 1 and 2 with both command mappings. The full-stack demo replaces this later.
set -euo pipefail

find_demo() {
  local found
  found="$(catkin_find --first-only pf_tracker pf_demo_core 2>/dev/null || true)"
  if [[ -n "${found}" && -x "${found}" ]]; then
    echo "$(dirname "${found}")/pf_demo_core"
    return
  fi
  local prefix="${CMAKE_PREFIX_PATH%%:*}"
  if [[ -n "${prefix}" && -x "${prefix}/lib/pf_tracker/pf_demo_core" ]]; then
    echo "${prefix}/lib/pf_tracker/pf_demo_core"
    return
  fi
  return 1
}

if ! demo="$(find_demo)"; then
  echo "demo.sh: pf_demo_core not found (catkin_find and \$CMAKE_PREFIX_PATH/lib/pf_tracker); run 'make build' first" >&2
  exit 1
fi
echo "demo.sh: running ${demo}"
exec "${demo}" "$@"
