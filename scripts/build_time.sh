#!/usr/bin/env bash
# Times a clean build by CPU, robust on a shared machine: every compile and link step runs
# under cmake/time_step.sh (user+sys per step), ccache off. Prints the CPU-seconds summed,
# that sum / nproc (the ideal wall time on this machine), the measured wall time, the UTC
# time and load average (sampled every 10 s), the costliest steps and the CPU per target.
#   scripts/build_time.sh DIR [TARGET...] [-- CMAKE_ARGS...]   e.g.
#   scripts/build_time.sh /tmp/bt percal -- -DPERCAL_UNITY_BUILD=OFF
#   scripts/build_time.sh --resume DIR [TARGET...]   after fixing a step that failed: builds
#     on in DIR and reports again (a step's last run counts; wall and load cover the last run).
# DIR is deleted first (it must be new or a directory this script made). The generator is
# scripts/build.sh's (Ninja when installed) unless CMAKE_GENERATOR says otherwise.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
resume=0
if [ "${1:-}" = "--resume" ]; then resume=1; shift; fi
if [ $# -lt 1 ]; then echo "usage: build_time.sh [--resume] DIR [TARGET...] [-- CMAKE_ARGS...]" >&2; exit 2; fi
dir="$1"; shift
targets=(); cmake_args=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then shift; cmake_args=("$@"); break; fi
  targets+=(--target "$1"); shift
done
if [ -e "$dir" ] && [ ! -f "$dir/.build_time" ]; then
  echo "build_time: $dir exists and was not made by this script; give a new directory" >&2; exit 2
fi
if [ "$resume" = 0 ]; then rm -rf "$dir"; mkdir -p "$dir"; touch "$dir/.build_time"; fi
dir="$(cd "$dir" && pwd)"
export CCACHE_DISABLE=1 PERCAL_TIME_LOG="$dir/steps.log"
if [ -z "${CMAKE_GENERATOR:-}" ] && command -v ninja >/dev/null; then export CMAKE_GENERATOR=Ninja; fi
launcher="$here/cmake/time_step.sh"
(while sleep 10; do cut -d' ' -f1 /proc/loadavg; done) >"$dir/load.log" &
sampler=$!
trap 'kill "$sampler" 2>/dev/null' EXIT
load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
utc_start="$(date -u +'%Y-%m-%d %H:%M')"
start=$(date +%s.%N)
if [ "$resume" = 0 ]; then
  cmake -S "$here" -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" \
    -DCMAKE_CXX_LINKER_LAUNCHER="$launcher" "${cmake_args[@]}" >"$dir/configure.out"
fi
configured=$(date +%s.%N)
cmake --build "$dir" -j"$(nproc)" "${targets[@]}" >>"$dir/build.out"
end=$(date +%s.%N)
load_after="$(cut -d' ' -f1-3 /proc/loadavg)"
generator="$(sed -n 's/^CMAKE_GENERATOR:INTERNAL=//p' "$dir/CMakeCache.txt")"
python3 - "$dir" "$(nproc)" "$start" "$configured" "$end" "$load_before" "$load_after" \
  "$utc_start" "$(date -u +'%H:%M')" "$generator" <<'PY'
import collections, re, sys
folder, cores, start, configured, end, load_before, load_after, utc_start, utc_end, generator = sys.argv[1:]
cores = int(cores)
last = {}  # output -> (cpu, wall): a step re-run after a fix replaces its failed try
for line in open(folder + '/steps.log'):
    user, sys_, wall, out = line.split(maxsplit=3)
    last[out.strip()] = (float(user) + float(sys_), float(wall))
steps = [(c, w, o) for o, (c, w) in last.items()]
loads = [float(x) for x in open(folder + '/load.log').read().split()]
is_obj = lambda out: out.endswith('.o')
compile_s = sum(c for c, _, o in steps if is_obj(o))
link_s = sum(c for c, _, o in steps if not is_obj(o))
total = compile_s + link_s
print(f"generator: {generator}; {utc_start}-{utc_end} UTC")
print(f"steps: {sum(is_obj(o) for _, _, o in steps)} compiles, {sum(not is_obj(o) for _, _, o in steps)} links")
print(f"CPU-seconds (user+sys): compile {compile_s:.0f}, link {link_s:.0f}, total {total:.0f}; "
      f"total / {cores} cores = {total / cores / 60:.1f} min ideal wall")
print(f"wall: configure {float(configured) - float(start):.0f} s, build {float(end) - float(configured):.0f} s; "
      f"load average before {load_before}, after {load_after}")
if loads:
    print(f"load average (1 min) during the build, every 10 s: min {min(loads):.1f}, "
          f"mean {sum(loads) / len(loads):.1f}, max {max(loads):.1f}")
print("\ncostliest steps (CPU s, wall s, output):")
for c, w, o in sorted(steps, reverse=True)[:15]:
    print(f"  {c:6.1f} {w:6.1f}  {o}")
per_target = collections.defaultdict(lambda: [0.0, 0])
for c, _, o in steps:
    m = re.search(r'CMakeFiles/([^/]+)\.dir/', o)
    entry = per_target[m.group(1) if m else 'link: ' + o.split('/')[-1]]
    entry[0] += c
    entry[1] += 1
print("\nCPU s per target (compile units; links listed apart):")
for t, (c, n) in sorted(per_target.items(), key=lambda kv: -kv[1][0]):
    print(f"  {c:7.1f}  {n:3d}  {t}")
PY
