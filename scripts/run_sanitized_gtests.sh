#!/usr/bin/env bash
# Runs unit gtest binaries built with AddressSanitizer (LeakSanitizer on) and
# UndefinedBehaviorSanitizer, as `catkin run_tests` runs them: from the package's build folder, in
# the workspace's environment, writing gtest XML. Fails when a binary fails or crashes, or when any
# sanitizer reported, in the binary or in a process it forked: AddressSanitizer and LeakSanitizer
# reports go to files (one per process), UndefinedBehaviorSanitizer's to the binary's log.
#   usage: run_sanitized_gtests.sh WORKSPACE PACKAGE SOURCE_DIR TEST...
set -euo pipefail
ws=$1 pkg=$2 src=$3
shift 3
build=$ws/build/$pkg
bin=$ws/devel/lib/$pkg
results=$build/test_results/$pkg
reports=$ws/sanitizer_reports
logs=$ws/sanitize_logs
rm -rf "$results" "$reports" "$logs"
mkdir -p "$results" "$reports" "$logs"

# Third-party suppressions are in test/sanitize/ (each says why); a suppressed leak is not printed.
# PP_ASAN_OPTIONS adds options, e.g. detect_stack_use_after_return=1 (clean, but it doubles the time).
export ASAN_OPTIONS="detect_leaks=1:check_initialization_order=1:strict_init_order=1:log_path=$reports/asan:${PP_ASAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$src/test/sanitize/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$src/test/sanitize/ubsan.supp"
set +u
# shellcheck disable=SC1091
source "$ws/devel/setup.bash"
set -u

bad=()
start=$(date +%s)
for t in "$@"; do
  t0=$(date +%s)
  before=$(ls "$reports" | wc -l)
  rc=0
  (cd "$build" && "$bin/$t" --gtest_output="xml:$results/gtest-$t.xml") >"$logs/$t.log" 2>&1 || rc=$?
  after=$(ls "$reports" | wc -l)
  after=$((after + $(grep -cE 'runtime error:|ERROR: [A-Za-z]+Sanitizer' "$logs/$t.log" || true)))
  tail=$(grep -E '^\[  (PASSED|FAILED)  \]|tests? ran' "$logs/$t.log" | tr '\n' ' ' || true)
  echo "sanitize: $t: exit $rc, $((after - before)) sanitizer report(s), $(($(date +%s) - t0)) s; $tail"
  if [ "$rc" -ne 0 ] || [ "$after" -ne "$before" ]; then
    bad+=("$t")
    grep -E -A20 '^\[  FAILED  \]|runtime error:|ERROR: [A-Za-z]+Sanitizer' "$logs/$t.log" | head -n 80 || true
  fi
done
for f in "$reports"/*; do
  [ -e "$f" ] || continue
  echo "==== $f"
  head -n 80 "$f"
done
/usr/bin/python3 "$src/scripts/test_summary.py" "$results" --expected $# || bad+=(summary)
echo "sanitize: $# test binaries in $(($(date +%s) - start)) s (logs in $logs)"
if [ ${#bad[@]} -ne 0 ]; then
  echo "sanitize: FAILED: ${bad[*]}"
  exit 1
fi
echo "sanitize: clean (no test failed, no sanitizer report)"
