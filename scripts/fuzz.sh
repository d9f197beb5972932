#!/usr/bin/env bash
# libFuzzer harnesses (test/fuzz/) for the AT decoder, the navdata parser, the YAML loaders and the
# service requests (map and controller), built with clang, AddressSanitizer and UndefinedBehaviorSanitizer,
# and an atheris harness (libFuzzer for Python) for the fleet YAML loader; seeded from the repository's
# own files.
#
#   scripts/fuzz.sh [--budget S] [--junit FILE] [--work DIR] [--seed N] [--build-only]
#
# --build-only compiles the harnesses and exits: `make test` starts it at the lowest CPU priority
# (nice 19) while the real-time rostests run, which leave about one core idle, and the smoke run at the
# end reuses its binaries. Both hold <work>/.build.lock while they build, so the smoke run waits for a
# build under way; a binary is rebuilt only when a file under include/, src/core/, test/fuzz/ or this
# script is newer than it.
#
# --seed fixes libFuzzer's random seed (make test's smoke uses 1, so a CI run mutates the same way as a
# local one); test/fuzz/regressions/<harness>/ holds every past finding and is always replayed first.
# Runs each harness for S seconds (default 60: `make fuzz`; `make test` runs a 10 s smoke) and prints a
# table; a crash, a sanitizer report or an unexpected exception is a finding: its input is kept in
# <work>/findings/<harness>/ and the script exits 1. --junit writes one test case per harness.
set -euo pipefail
cd "$(dirname "$0")/.."
BUDGET=60
JUNIT=""
WORK=".ws/fuzz"
SEED_ARGS=()
BUILD_ONLY=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-only) BUILD_ONLY=1; shift ;;
    --budget) BUDGET="$2"; shift 2 ;;
    --junit) JUNIT="$2"; shift 2 ;;
    --work) WORK="$2"; shift 2 ;;
    --seed) SEED_ARGS=(-seed="$2"); shift 2 ;;
    *) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
CXX=$(command -v clang++-14 || command -v clang++ || true)
if [[ -z "$CXX" ]]; then
  echo "fuzz.sh: clang++ not found (scripts/install_deps.sh installs clang-14 and libclang-rt-14-dev)" >&2
  exit 2
fi
mkdir -p "$WORK/bin" "$WORK/corpus" "$WORK/findings"
exec 9> "$WORK/.build.lock"
flock 9  # a build under way (make test's background --build-only) finishes first
rm -rf "$WORK/obj"  # objects are shared between harnesses within one run only
FLAGS=(-std=c++17 -g1 -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
       -Iinclude -Isrc/core/map -I/usr/include/eigen3)

# harness name | sources | libraries | seed files
declare -A SOURCES=(
  [at_decoder]="test/fuzz/fuzz_at_decoder.cpp src/core/ardrone/at_command.cpp src/core/util/validation.cpp"
  [navdata]="test/fuzz/fuzz_navdata.cpp src/core/ardrone/navdata.cpp src/core/util/validation.cpp"
  [yaml_loaders]="test/fuzz/fuzz_yaml_loaders.cpp src/core/map/map_config.cpp src/core/mocap/body_config.cpp
                  src/core/faults/link_faults.cpp src/core/faults/mocap_faults.cpp src/core/util/validation.cpp"
  [service_requests]="test/fuzz/fuzz_service_requests.cpp $(echo src/core/{control,safety,map,ident,util}/*.cpp)"
)
declare -A LIBS=([at_decoder]="" [navdata]="" [yaml_loaders]="-lyaml-cpp"
                 [service_requests]="-loctomap -loctomath -lfcl -lyaml-cpp")
PYTHON_HARNESSES=(fleet_yaml)  # test/fuzz/fuzz_<name>.py, atheris from the workspace (install_deps.sh)
THIRD_PARTY_PY="${PF_THIRD_PARTY_DIR:-$(pwd)/.ws/third_party}/python"

# Compiles a harness's sources in parallel (one object per source, as many jobs as cores), then links.
# The flags are the same for every harness, so a source shared by several (validation.cpp, map_config.cpp)
# is compiled once per run: $WORK/obj is emptied when the script starts.
build() {
  local name=$1 bin=$2 objdir="$WORK/obj" jobs
  jobs=$(nproc)
  mkdir -p "$objdir"
  local pids=() src objs=() obj
  for src in ${SOURCES[$name]}; do
    obj="$objdir/$(echo "$src" | tr / _).o"
    objs+=("$obj")
    [[ -f "$obj" ]] && continue
    "$CXX" "${FLAGS[@]}" -c "$src" -o "$obj" &
    pids+=($!)
    if [[ ${#pids[@]} -ge $jobs ]]; then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
  done
  for p in "${pids[@]}"; do wait "$p"; done
  # shellcheck disable=SC2086
  "$CXX" "${FLAGS[@]}" "${objs[@]}" ${LIBS[$name]} -o "$bin"
}

# A harness binary is current when no source it may be built from, nor this script (its flags), is newer.
up_to_date() {
  local bin=$1
  [[ -x "$bin" ]] && [[ -z "$(find include src/core test/fuzz scripts/fuzz.sh -newer "$bin" -print -quit)" ]]
}

build_if_needed() {
  local name=$1 bin="$WORK/bin/fuzz_$1"
  if up_to_date "$bin"; then echo "fuzz $name: $bin is up to date"; return; fi
  build "$name" "$bin"
}

if [[ $BUILD_ONLY -eq 1 ]]; then
  for name in at_decoder navdata yaml_loaders service_requests; do build_if_needed "$name"; done
  echo "fuzz: harnesses built in $WORK/bin"
  exit 0
fi

seed() {
  local name=$1 dir="$WORK/corpus/$1"
  mkdir -p "$dir"
  if [[ -d "test/fuzz/regressions/$name" ]]; then cp test/fuzz/regressions/"$name"/* "$dir/"; fi
  case "$name" in
    at_decoder)
      printf 'AT*REF=1,290718208\rAT*PCMD=2,1,0,-1102263091,0,0\r' > "$dir/seed_ref_pcmd"
      printf 'AT*CONFIG=3,"control:altitude_max","3000"\rAT*CTRL=4,5,0\r' > "$dir/seed_config"
      printf 'AT*CONFIG_IDS=5,"ad1efdac","992f7f4f","510acf97"\rAT*COMWDG=6\rAT*FTRIM=7,\r' > "$dir/seed_ids" ;;
    navdata)
      [[ -f ../shared/data/navdata.bin ]] && cp ../shared/data/navdata.bin "$dir/seed_capture"
      printf '\x88\x77\x66\x55\x00\x00\x00\x00\x01\x00\x00\x00\x00\x00\x00\x00' > "$dir/seed_header" ;;
    yaml_loaders)
      for f in config/*.yaml config/scenarios/*.yaml config/faults/*.yaml; do cp "$f" "$dir/seed_$(basename "$f")"; done ;;
    fleet_yaml)
      for f in config/fleet*.yaml config/faults/fleet*.yaml; do [[ -f "$f" ]] && cp "$f" "$dir/seed_$(basename "$f")"; done ;;
    service_requests)
      head -c 4096 /dev/zero > "$dir/seed_zeros" ;;
  esac
}

results=()
status=0
for name in at_decoder navdata yaml_loaders service_requests "${PYTHON_HARNESSES[@]}"; do
  seed "$name"
  mkdir -p "$WORK/findings/$name"
  log="$WORK/fuzz_$name.log"
  if [[ -f "test/fuzz/fuzz_$name.py" ]]; then
    run=(env PYTHONPATH="$THIRD_PARTY_PY" /usr/bin/python3 "test/fuzz/fuzz_$name.py")
  else
    bin="$WORK/bin/fuzz_$name"
    build_if_needed "$name"
    run=("$bin")
  fi
  set +e
  "${run[@]}" "${SEED_ARGS[@]}" -max_total_time="$BUDGET" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$WORK/findings/$name/" "$WORK/corpus/$name" > "$log" 2>&1
  code=$?
  set -e
  runs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo 0)
  findings=$(find "$WORK/findings/$name" -type f | wc -l)
  verdict=pass
  if [[ $code -ne 0 || $findings -ne 0 ]]; then verdict=FINDING; status=1; fi
  results+=("$name|$BUDGET|$runs|$findings|$verdict|$log")
  printf 'fuzz %-16s %4s s  %10s runs  %d findings  %s\n' "$name" "$BUDGET" "$runs" "$findings" "$verdict"
done

echo
echo "| harness | budget [s] | executions | findings | verdict |"
echo "|---|---|---|---|---|"
for r in "${results[@]}"; do IFS='|' read -r n b e f v _ <<< "$r"; echo "| $n | $b | $e | $f | $v |"; done

if [[ -n "$JUNIT" ]]; then
  mkdir -p "$(dirname "$JUNIT")"
  {
    echo '<?xml version="1.0" encoding="utf-8"?>'
    failures=0
    for r in "${results[@]}"; do [[ "$r" == *"|FINDING|"* ]] && failures=$((failures + 1)); done
    echo "<testsuite name=\"fuzz\" tests=\"${#results[@]}\" failures=\"$failures\" errors=\"0\">"
    for r in "${results[@]}"; do
      IFS='|' read -r n b e f v l <<< "$r"
      echo "  <testcase classname=\"fuzz\" name=\"$n\" time=\"$b\">"
      [[ "$v" == pass ]] || echo "    <failure message=\"$f finding(s), see $l\"/>"
      echo "  </testcase>"
    done
    echo "</testsuite>"
  } > "$JUNIT"
fi
exit $status
