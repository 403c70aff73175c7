#!/usr/bin/env bash
# Times a clean build by CPU, robust on a shared machine: every compile and link step runs
# under cmake/time_step.sh (user+sys per step), ccache off. Prints the CPU-seconds summed,
# that sum / nproc (the ideal wall time on this machine), the measured wall time, the load
# average, the costliest steps and the CPU per target.
#   scripts/build_time.sh DIR [TARGET...] [-- CMAKE_ARGS...]   e.g.
#   scripts/build_time.sh /tmp/bt percal -- -DPERCAL_UNITY_BUILD=OFF
# DIR is deleted first (it must be new or a directory this script made).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ $# -lt 1 ]; then echo "usage: build_time.sh DIR [TARGET...] [-- CMAKE_ARGS...]" >&2; exit 2; fi
dir="$1"; shift
targets=(); cmake_args=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then shift; cmake_args=("$@"); break; fi
  targets+=(--target "$1"); shift
done
if [ -e "$dir" ] && [ ! -f "$dir/.build_time" ]; then
  echo "build_time: $dir exists and was not made by this script; give a new directory" >&2; exit 2
fi
rm -rf "$dir"; mkdir -p "$dir"; touch "$dir/.build_time"
dir="$(cd "$dir" && pwd)"
export CCACHE_DISABLE=1 PERCAL_TIME_LOG="$dir/steps.log"
launcher="$here/cmake/time_step.sh"
load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
start=$(date +%s.%N)
cmake -S "$here" -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" \
  -DCMAKE_CXX_LINKER_LAUNCHER="$launcher" "${cmake_args[@]}" >"$dir/configure.out"
configured=$(date +%s.%N)
cmake --build "$dir" -j"$(nproc)" "${targets[@]}" >"$dir/build.out"
end=$(date +%s.%N)
load_after="$(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$dir/steps.log" "$(nproc)" "$start" "$configured" "$end" "$load_before" "$load_after" <<'PY'
import collections, re, sys
log, cores, start, configured, end, load_before, load_after = sys.argv[1:]
cores = int(cores)
steps = []
for line in open(log):
    user, sys_, wall, out = line.split(maxsplit=3)
    steps.append((float(user) + float(sys_), float(wall), out.strip()))
is_obj = lambda out: out.endswith('.o')
compile_s = sum(c for c, _, o in steps if is_obj(o))
link_s = sum(c for c, _, o in steps if not is_obj(o))
total = compile_s + link_s
print(f"steps: {sum(is_obj(o) for _, _, o in steps)} compiles, {sum(not is_obj(o) for _, _, o in steps)} links")
print(f"CPU-seconds (user+sys): compile {compile_s:.0f}, link {link_s:.0f}, total {total:.0f}; "
      f"total / {cores} cores = {total / cores / 60:.1f} min ideal wall")
print(f"wall: configure {float(configured) - float(start):.0f} s, build {float(end) - float(configured):.0f} s; "
      f"load average before {load_before}, after {load_after}")
print("\ncostliest steps (CPU s, wall s, output):")
for c, w, o in sorted(steps, reverse=True)[:15]:
    print(f"  {c:6.1f} {w:6.1f}  {o}")
per_target = collections.defaultdict(float)
for c, _, o in steps:
    m = re.search(r'CMakeFiles/([^/]+)\.dir/', o)
    per_target[m.group(1) if m else 'link: ' + o.split('/')[-1]] += c
print("\nCPU s per target (compiles; links listed apart):")
for t, c in sorted(per_target.items(), key=lambda kv: -kv[1]):
    print(f"  {c:7.1f}  {t}")
PY
