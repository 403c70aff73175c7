#!/usr/bin/env bash
# Compiler/linker launcher that records the CPU time of each build step, for measuring where
# a build's time goes on a shared machine (wall time there depends on the other users' load).
# Appends "user_s sys_s wall_s output" per step to $PERCAL_TIME_LOG (default
# build-time.log in the current directory). Used by scripts/build_time.sh.
set -euo pipefail
log="${PERCAL_TIME_LOG:-$PWD/build-time.log}"
out="?"
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
  if [ "${args[i]}" = "-o" ] && [ $((i + 1)) -lt ${#args[@]} ]; then out="${args[i + 1]}"; fi
done
times="$(mktemp)"
status=0
/usr/bin/time -f '%U %S %e' -o "$times" "$@" || status=$?
# One line per step, appended in one write so parallel steps do not interleave.
printf '%s %s\n' "$(tail -n 1 "$times")" "$out" >>"$log"
rm -f "$times"
exit "$status"
