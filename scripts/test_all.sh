#!/usr/bin/env bash
# On a fresh Debian 12 machine: installs what percal needs, builds it, runs every test:
#   1. the fast tier (`ctest -L fast`: unit tests, seconds each, no Blender, browser or Slurm),
#   2. the slow tier (`ctest -L slow`: Blender renders, the browser, Slurm, end-to-end runs),
#   3. with PERCAL_SANITIZE_TIER=1: the fast tier again under ASan/UBSan (PERCAL_SANITIZE=ON,
#      -O1), built in build-asan/ (only what the fast tier needs: target fast_tests). Not by
#      default: it builds nearly all of percal a second time at about 1.7x the CPU of the
#      Release build, which takes CI from ~15 to an estimated 30-40 minutes on two cores
#      (README, Tests), past the ~20 minutes the suite keeps to.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
"$here/scripts/build.sh"
cd "$here/build"
# Every test belongs to exactly one tier; an untiered test would silently run in neither.
untiered="$(ctest -N -LE '^(fast|slow)$' | sed -n 's/^Total Tests: //p')"
if [ "$untiered" != "0" ]; then
  echo "test_all: $untiered test(s) carry neither the fast nor the slow label:" >&2
  ctest -N -LE '^(fast|slow)$' >&2
  exit 1
fi
# In CI the single-node Slurm cluster must start (these machines can run it): a skip there
# would hide a broken set-up, so it fails instead. Elsewhere the Slurm tests skip with a reason.
if [ "${CI:-}" = "true" ]; then export PERCAL_REQUIRE_SLURM=1; fi
# Serial: the Blender, browser and Slurm tests each use both cores.
ctest -L '^fast$' --output-on-failure --timeout 600
ctest -L '^slow$' --output-on-failure --timeout 1500

if [ "${PERCAL_SANITIZE_TIER:-0}" = "1" ]; then
  # -O1: the usual level for sanitizer runs, and cheaper to compile than -O3.
  cmake -S "$here" -B "$here/build-asan" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
    -DPERCAL_SANITIZE=ON -DPERCAL_BUILD_BENCH=OFF >/dev/null
  cmake --build "$here/build-asan" -j"$(nproc)" --target fast_tests
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir "$here/build-asan" -L '^fast$' --output-on-failure --timeout 1200
fi
