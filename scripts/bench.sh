#!/usr/bin/env bash
# Runs every benchmark executable (bench_*) built into the workspace. Each prints its own
# figures and ratios against a baseline measured in the same run (bench_latency: the full stack with
# 1 and then 10 emulated drones, about 3 minutes).
set -euo pipefail
bin_dir=${1:?usage: bench.sh <devel/lib/pf_tracker>}
shopt -s nullglob
benches=("$bin_dir"/bench_*)
if [[ ${#benches[@]} -eq 0 ]]; then
  echo "bench: no benchmark executables in $bin_dir" >&2
  exit 1
fi
for b in "${benches[@]}"; do
  echo "=== $(basename "$b") ==="
  "$b"
  echo
done
