#!/usr/bin/env bash
# Configures and builds percal (Release) into build/. Arguments: targets to build (default all).
# A new build folder uses Ninja when it is installed (scripts/setup.sh installs ninja-build):
# it starts any compile whose inputs are ready, where Make waits for each library's link
# before compiling the next target's files (docs/build.md). An existing folder keeps its
# generator; CMAKE_GENERATOR=... chooses another for a new one.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -z "${CMAKE_GENERATOR:-}" ] && command -v ninja >/dev/null; then export CMAKE_GENERATOR=Ninja; fi
cmake -S "$here" -B "$here/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$here/build" -j"$(nproc)" "${targets[@]}"
