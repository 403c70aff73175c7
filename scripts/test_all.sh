#!/usr/bin/env bash
# On a fresh Debian 12 machine: installs what percal needs, builds it, runs every test:
#   1. the fast tier (`ctest -L fast`: unit tests, seconds each, no Blender, browser or Slurm),
#   2. the slow tier (`ctest -L slow`: Blender renders, the browser, Slurm, end-to-end runs),
#   3. the fast tier again under ASan/UBSan (docs/build.md, Sanitizer tier): the libraries and
#      the fast test binaries built in build-asan/ with PERCAL_SANITIZE=ON at -O1; the tests
#      that run the percal executable run build/'s Release one (PERCAL_EXECUTABLES_FROM).
#      Any ASan or UBSan report fails the test. PERCAL_SANITIZE_TIER=0 leaves it out.
# Each step's wall time is printed at the end.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
timings=()
step() {  # step NAME COMMAND...: runs the command and records its wall time
  local name="$1" start=$SECONDS; shift
  "$@"
  timings+=("$name $((SECONDS - start)) s")
}
# Every test belongs to exactly one tier; an untiered test would silently run in neither.
check_tiers() {
  local untiered
  untiered="$(ctest --test-dir "$here/build" -N -LE '^(fast|slow)$' | sed -n 's/^Total Tests: //p')"
  if [ "$untiered" != "0" ]; then
    echo "test_all: $untiered test(s) carry neither the fast nor the slow label:" >&2
    ctest --test-dir "$here/build" -N -LE '^(fast|slow)$' >&2
    exit 1
  fi
}
sanitized_build() {
  # -O1: the usual level for sanitizer runs, and cheaper to compile than -O3.
  cmake -S "$here" -B "$here/build-asan" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
    -DPERCAL_SANITIZE=ON -DPERCAL_BUILD_BENCH=OFF -DPERCAL_EXECUTABLES_FROM="$here/build" >/dev/null
  cmake --build "$here/build-asan" -j"$(nproc)" --target fast_tests
}
sanitized_fast_tier() {
  # halt_on_error: the first report ends the test with a failure (UBSan also has
  # -fno-sanitize-recover, CMakeLists.txt); the Release percal the tests start ignores these.
  ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=0 \
    UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    ctest --test-dir "$here/build-asan" -L '^fast$' --output-on-failure --timeout 1200
}

step setup "$here/scripts/setup.sh"
if command -v ninja >/dev/null; then export CMAKE_GENERATOR="${CMAKE_GENERATOR:-Ninja}"; fi
step build "$here/scripts/build.sh"
check_tiers
# In CI the single-node Slurm cluster must start (these machines can run it): a skip there
# would hide a broken set-up, so it fails instead. Elsewhere the Slurm tests skip with a reason.
if [ "${CI:-}" = "true" ]; then export PERCAL_REQUIRE_SLURM=1; fi
# Serial: the Blender, browser and Slurm tests each use both cores.
step fast_tier ctest --test-dir "$here/build" -L '^fast$' --output-on-failure --timeout 600
step slow_tier ctest --test-dir "$here/build" -L '^slow$' --output-on-failure --timeout 1500
if [ "${PERCAL_SANITIZE_TIER:-1}" = "1" ]; then
  step sanitized_build sanitized_build
  step sanitized_fast_tier sanitized_fast_tier
fi
printf 'test_all: %s\n' "${timings[@]}"
