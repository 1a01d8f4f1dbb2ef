#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan; tests/fuzz) in build-fuzz and runs each for
# SECONDS (default 30) from its committed seed corpus, tests/fuzz/corpus/<target>, as many targets
# at a time as there are cores. New inputs go
# to build-fuzz/corpus/<target> (kept between runs, never into the repository); a crash, leak, UB
# report, timeout (10 s) or allocation beyond the limits stops the script with the input that
# caused it in build-fuzz/findings/<target>/.
#   tools/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=($(cd tests/fuzz/corpus && ls))
fi

# -O2 with line tables only (-g1): reports keep file and line, and the build takes 79 s instead of 85.
cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DBCCRAY_WERROR=ON \
  -DBCCRAY_FUZZ=ON -DBCCRAY_BUILD_TESTS=OFF
cmake --build build-fuzz -j2 --target "${targets[@]}"

export ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# One target: its log in build-fuzz/findings/<target>/log, exit status non-zero on a finding.
fuzz_one() {
  local t=$1
  mkdir -p "build-fuzz/corpus/$t" "build-fuzz/findings/$t"
  local log="build-fuzz/findings/$t/log"
  # Memory: the readers bound a volume at 4 GiB, but no input of at most max_len (4 KiB by default)
  # can legitimately need more than a few MiB (gzip expands at most 1032:1); malloc_limit_mb makes
  # a larger allocation a finding.
  "build-fuzz/tests/fuzz/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=512 \
    -print_final_stats=1 -artifact_prefix="build-fuzz/findings/$t/" \
    "build-fuzz/corpus/$t" "tests/fuzz/corpus/$t" < /dev/null > "$log" 2>&1
}
# Targets run as many at a time as there are cores (each fuzzes on one thread, for the full time).
jobs=$(nproc)
failed=()
for ((i = 0; i < ${#targets[@]}; i += jobs)); do
  batch=("${targets[@]:i:jobs}")
  pids=()
  for t in "${batch[@]}"; do
    fuzz_one "$t" &
    pids+=($!)
  done
  for k in "${!batch[@]}"; do
    t=${batch[$k]}
    if ! wait "${pids[$k]}"; then
      failed+=("$t")
      continue
    fi
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "build-fuzz/findings/$t/log")
    echo "fuzz: $t: $runs executions in $seconds s, corpus $(ls "build-fuzz/corpus/$t" | wc -l) inputs"
  done
done
for t in "${failed[@]}"; do
  tail -n 60 "build-fuzz/findings/$t/log"
  echo "fuzz: $t failed; reproduce with build-fuzz/tests/fuzz/$t build-fuzz/findings/$t/<file>" >&2
done
[ ${#failed[@]} -eq 0 ]
