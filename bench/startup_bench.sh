#!/usr/bin/env bash
# bench_startup: where a short percal command's time goes (docs/startup.md). For each command,
# the best of N runs: wall and CPU seconds (user + sys), the shared objects it loads and the
# dynamic loader's cycles (LD_DEBUG=statistics, summed over percal and the percal-image it
# may exec; "objects" counts the first executable's). Yardsticks in the same run: /bin/true (a
# process start) and `oiiotool --version` (OpenImageIO's start-up alone).
# usage: bench/startup_bench.sh BUILD/bin/percal [runs]
set -euo pipefail
percal="$1"
runs="${2:-5}"
bin="$(dirname "$percal")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# A 4096x2048 half-float RGB EXR panorama (synthetic), and one crop of it.
oiiotool --pattern checker:width=64:height=64 4096x2048 3 -d half -o "$tmp/pano.exr"

best() {  # best wall, CPU of N runs of "$@": prints "wall cpu"
  local best_wall=1e9 best_cpu=0
  for ((k = 0; k < runs; ++k)); do
    /usr/bin/time -f "%e %U %S" -o "$tmp/t" "$@" >/dev/null 2>&1 || true
    read -r wall user sys < "$tmp/t"
    if awk -v a="$wall" -v b="$best_wall" 'BEGIN{exit !(a < b)}'; then best_wall=$wall; best_cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN{print u + s}'); fi
  done
  echo "$best_wall $best_cpu"
}
loader_share() {  # the dynamic loader's cycles, as a share of the run's (both from one run)
  LD_DEBUG=statistics "$@" 2>&1 >/dev/null | awk '/total startup time in dynamic loader/ {c += $(NF-1)} END {print c}'
}
objects() { LD_TRACE_LOADED_OBJECTS=1 "$1" 2>/dev/null | wc -l; }

printf "%-52s %8s %8s %9s %16s\n" "command" "wall s" "CPU s" "objects" "loader Mcycles"
row() {
  local name="$1" exe="$2"; shift 2
  read -r wall cpu < <(best "$exe" "$@")
  local cycles; cycles=$(loader_share "$exe" "$@")
  printf "%-52s %8.3f %8.3f %9s %16.0f\n" "$name" "$wall" "$cpu" "$(objects "$exe")" "$(awk -v c="${cycles:-0}" 'BEGIN{print c / 1e6}')"
}
row "yardstick: /bin/true" /bin/true
row "yardstick: oiiotool --version" "$(command -v oiiotool)" --version
row "percal --help" "$percal" --help
row "percal camera --width 640 --height 480 --hfov 60" "$percal" camera --width 640 --height 480 --hfov 60
row "percal score --help" "$percal" score --help
row "percal crop --help (runs percal-image)" "$percal" crop --help
row "percal-image --help (what every command paid before)" "$bin/percal-image" --help
row "percal crop 4096x2048 EXR -> 1024x768 JPEG" "$percal" crop "$tmp/pano.exr" --out "$tmp/crop.jpg" --width 1024 --height 768 --hfov 70
echo
echo "one crop, CPU seconds by stage (PERCAL_TIMINGS=1; start-up: the CPU time before main's work began):"
for ((k = 0; k < runs; ++k)); do PERCAL_TIMINGS=1 "$percal" crop "$tmp/pano.exr" --out "$tmp/crop.jpg" --width 1024 --height 768 --hfov 70 2>&1 | grep "CPU s"; done
echo "load average: $(cat /proc/loadavg)"
