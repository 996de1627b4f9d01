#!/usr/bin/env bash
# Runs every libFuzzer target in build-fuzz for a bounded time, starting from its saved seed corpus
# (tests/fuzz/corpus/<target>/), and prints the executions and crashes that docs/robustness.md quotes.
# Usage: tests/fuzz/run.sh BUILD_DIR TOTAL_SECONDS [RUNS_PER_TARGET]
# A fixed seed and a fixed number of runs make the inputs the same on every machine (a faster machine
# does not reach further into the sequence than the one that passed); the time is only a cap.
set -uo pipefail
build=${1:-build-fuzz}
total=${2:-120}
runs=${3:-60000}
cd "$(dirname "$0")/../.."
mapfile -t targets < <(cd tests/fuzz && ls fuzz_*.cpp | sed 's/\.cpp$//')
n=${#targets[@]}
[ "$n" -gt 0 ] || { echo "fuzz: no targets"; exit 1; }
per=$(( total / n )); [ "$per" -ge 5 ] || per=5
execs_total=0; crashes=0; failed=0
mkdir -p "$build/artifacts"
for t in "${targets[@]}"; do
  seeds="tests/fuzz/corpus/$t"; work="$build/corpus-$t"
  mkdir -p "$seeds" "$work"
  log="$build/$t.log"
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=detect_leaks=1 \
    "$build/$t" -seed=1968 -runs="$runs" -max_total_time="$per" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$build/artifacts/$t-" "$work" "$seeds" >"$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  execs=${execs:-0}
  execs_total=$(( execs_total + execs ))
  if [ "$rc" -ne 0 ]; then
    crashes=$(( crashes + 1 )); failed=1
    echo "fuzz: $t FAILED (exit $rc) after $execs executions; artifact and stack in $log:"
    grep -E 'ERROR|SUMMARY|runtime error|Test unit written' "$log" | head -8
  else
    echo "fuzz: $t $execs executions in ${per}s, no crash"
  fi
done
echo "fuzz: $n targets, $execs_total executions, $crashes crashes"
exit $failed
