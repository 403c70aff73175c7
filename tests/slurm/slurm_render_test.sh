#!/usr/bin/env bash
# The Slurm path end to end, on a real cluster (run it inside single_node_cluster.sh):
#   1. render a tiny design on one machine (the reference),
#   2. submit the same design as a 3-task array job (`percal slurm submit`),
#   3. cancel one task mid-render (scancel) and SIGKILL the renderer of another,
#   4. check status reports both, and merge refuses, naming the missing pairs and shards,
#   5. `percal slurm resubmit --wait --merge`: the stopped shards resume (pairs finished
#      before the kill are not rendered again) and the merged set equals the reference:
#      same pairs, same manifest lines, byte-identical images.
#
#   slurm_render_test.sh stand-in|blender PERCAL
# stand-in: tests/slurm/stand_in_render.py, a STAND-IN renderer with percal render's
# command line and file behaviour (it writes hash images, no Blender): tests the Slurm
# machinery alone. blender: the real `percal render` with Blender.
set -euo pipefail
renderer="$1"
percal="$(realpath "$2")"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
[ -n "${SLURM_CONF:-}" ] || { echo "run me inside single_node_cluster.sh" >&2; exit 2; }

work="$(mktemp -d "${TMPDIR:-/tmp}/percal-slurm-test.XXXXXX")"
trap 'rm -rf "$work"' EXIT
run="$work/run"
shards=3
fail() { echo "FAIL: $*" >&2; [ -d "$run" ] && "$percal" slurm status "$run" >&2 || true; exit 1; }
step() { echo "--- $*"; }

# Waits (up to $2 s) until `percal slurm status --json` satisfies the jq-free python predicate $1.
wait_for() {
  local predicate="$1" limit="$2" t=0
  until "$percal" slurm status "$run" --json | /usr/bin/python3 -c "import json,sys; s=json.load(sys.stdin); sys.exit(0 if ($predicate) else 1)"; do
    t=$((t + 1))
    [ "$t" -le "$((limit * 5))" ] || fail "timed out waiting for: $predicate"
    sleep 0.2
  done
}
shard_field() {  # shard_field K FIELD
  "$percal" slurm status "$run" --json | /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['shards'][$1-1]['$2'])"
}

case "$renderer" in
  stand-in)
    # A real design (percal design reads the panorama list, not the pixels); the stand-in renders nothing.
    for name in street forest; do echo "placeholder: the design never reads the pixels" >"$work/$name.exr"; done
    printf '%s urban outdoor street\n%s nature outdoor\n' "$work/street.exr" "$work/forest.exr" >"$work/panoramas.txt"
    design="$work/design.json"
    "$percal" design --pairs 12 --width 160 --height 120 --seed 3 --panoramas "$work/panoramas.txt" --out "$design"
    export STAND_IN_SECONDS_PER_PAIR=1.5
    render_command="$here/stand_in_render.py {design} --out {out} --shard {shard}/{shards} --workers {workers} --threads {threads} --resume"
    step "reference: single-machine render (stand-in renderer)"
    "$here/stand_in_render.py" "$design" --out "$work/reference" --shard 1/1 --seconds-per-pair 0
    ;;
  blender)
    # Debian's blender-data panoramas (CC0), 160x120 px, 32 samples: small, yet slow enough
    # (about a second a render on an idle 2-core machine) that a shard is still running when
    # the test stops it after its first pair (at 96x72 and 8 samples a shard finished in
    # under a second on an idle machine, before the test could stop it). --retries 0 so the
    # killed Blender fails its pairs instead of being retried (the retry path is the render's own test).
    world=/usr/share/blender/datafiles/studiolights/world
    [ -f "$world/city.exr" ] || fail "blender-data panoramas missing ($world)"
    printf '%s urban outdoor street\n%s nature outdoor\n' "$world/city.exr" "$world/forest.exr" >"$work/panoramas.txt"
    design="$work/design.json"
    "$percal" design --pairs 12 --width 160 --height 120 --seed 3 --panoramas "$work/panoramas.txt" --out "$design"
    render_args="--samples 32 --retries 0"
    render_command="$percal render {design} --out {out} --shard {shard}/{shards} --workers {workers} --threads {threads} --resume --no-progress $render_args"
    step "reference: single-machine render (percal render, Blender; 1 thread per worker like each task)"
    "$percal" render "$design" --out "$work/reference" --workers 2 --threads 1 --no-progress $render_args
    ;;
  *) echo "unknown renderer $renderer" >&2; exit 2 ;;
esac
ids=($(/usr/bin/python3 -c "
import json
print('\n'.join(p['id'] for p in json.load(open('$design'))['pairs']))"))
rendered_in() {  # rendered_in SET ID: in the manifest, or finished per percal render's pairs/ID.json
  [ -f "$1/pairs/$2.json" ] && return 0
  [ -f "$1/manifest.jsonl" ] && /usr/bin/python3 -c "import json,sys; sys.exit(0 if sys.argv[2] in [json.loads(l)['id'] for l in open(sys.argv[1]) if l.strip()] else 1)" "$1/manifest.jsonl" "$2"
}
owed_by() { local k="$1" i; for i in "${!ids[@]}"; do (( i % shards + 1 == k )) && echo "${ids[i]}"; done; }

step "submit $shards-task array job"
"$percal" slurm submit "$design" --run "$run" --shards "$shards" --cpus 1 --mem 256 --time 10 \
  --render-command "$render_command" | tee "$work/submit.out"
job="$(sed -n 's/^submitted array job \([0-9]*\).*/\1/p' "$work/submit.out")"
[ -n "$job" ] || fail "no job id printed"
grep -q -- '--cpus-per-task=1' "$run/job.sbatch" || fail "job script lacks the CPU request"

step "cancel shard 2 (scancel ${job}_2) once it has rendered a pair"
wait_for "s['shards'][1]['state']=='running' and s['shards'][1]['done']>=1" 60
scancel "${job}_2"
step "SIGKILL the renderer (Blender) of shard 3 once it has rendered a pair"
wait_for "s['shards'][2]['state']=='running' and s['shards'][2]['done']>=1" 90
renderer_pid="$(pgrep -o -f -- "--out $run/shards/shard-3.partial")" || fail "no renderer process for shard 3"
if [ "$renderer" = blender ]; then
  blender_pid="$(pgrep -n -P "$renderer_pid")" || fail "percal render of shard 3 has no Blender process"
  blender_cmdline="$(tr '\0' ' ' </proc/$blender_pid/cmdline)"
  echo "killing Blender $blender_pid: ${blender_cmdline:0:200}"
  [[ "$(tr '\0' ' ' </proc/$renderer_pid/cmdline)" == *"--threads 1 "* ]] || fail "percal render does not get the 1 thread Slurm granted"
  # Blender's last argument is its job list; render_jobs.py sets each job's thread count (FIXED).
  jobs_file="$(tr '\0' '\n' </proc/$blender_pid/cmdline | tail -n 1)"
  /usr/bin/python3 -c "import json,sys; t={j.get('threads') for j in json.load(open(sys.argv[1]))['jobs']}; sys.exit(t != {1})" "$jobs_file" ||
    fail "Blender's jobs do not run with the 1 thread Slurm granted ($jobs_file)"
  renderer_pid="$blender_pid"
fi
kill -KILL "$renderer_pid"

step "wait for the queue to drain"
wait_for "all(x['state'] in ('complete','cancelled','failed','lost') for x in s['shards'])" 120
"$percal" slurm status "$run" | tee "$work/status.out"
[ "$(shard_field 1 state)" = complete ] || fail "shard 1 should be complete"
[ "$(shard_field 2 state)" = cancelled ] || fail "shard 2 should be cancelled, is $(shard_field 2 state)"
[ "$(shard_field 3 state)" = failed ] || fail "shard 3 should be failed (renderer killed), is $(shard_field 3 state)"
for k in 2 3; do
  done_k="$(shard_field $k done)"
  (( done_k >= 1 && done_k < 4 )) || fail "shard $k should have 1..3 of 4 pairs done, has $done_k"
done
grep -q "renderer log" "$work/status.out" || fail "status shows no renderer log excerpt for the stopped shards"
[ "$(/usr/bin/python3 -c "import json; print(json.load(open('$run/tasks/shard-1.json'))['threads_per_worker'])")" = 1 ] ||
  fail "Blender threads should match the 1 CPU granted"

step "merge must refuse and name the missing pairs with their shards"
if "$percal" slurm merge "$run" --out "$work/merged" 2>"$work/merge.err"; then fail "merge accepted an incomplete run"; fi
cat "$work/merge.err"
[ ! -e "$work/merged" ] || fail "merge wrote something for an incomplete run"
for k in 2 3; do
  grep -q "^shard $k (" "$work/merge.err" || fail "merge does not name shard $k"
  for id in $(owed_by $k); do
    if ! rendered_in "$run/shards/shard-$k.partial" "$id"; then
      grep "^shard $k (" "$work/merge.err" | grep -qw "$id" || fail "merge does not list $id as owed by shard $k"
    else
      grep "^shard $k (" "$work/merge.err" | grep -qw "$id" && fail "merge lists $id, already rendered in shard $k.partial, as missing"
    fi
  done
done

step "remember the pairs finished before the kills (they must not be rendered again)"
(cd "$run/shards" && find shard-2.partial/images shard-3.partial/images -type f -printf '%p %T@\n' | sort) >"$work/before.txt"
[ -s "$work/before.txt" ] || fail "no rendered images in the stopped shards"

step "resubmit the stopped shards, wait, merge"
"$percal" slurm resubmit "$run" --wait --poll 1 --merge "$work/merged" | tee "$work/resubmit.out"
grep -q "shards 2-3 of 3" "$work/resubmit.out" || fail "resubmit should have submitted exactly shards 2 and 3"
while read -r path mtime; do
  now="$(stat -c %.Y "$run/shards/${path/.partial/}" 2>/dev/null || stat -c %Y "$run/shards/${path/.partial/}")"
  [ "$(/usr/bin/python3 -c "print(abs($now-$mtime)<1e-3)")" = True ] || fail "$path was rendered again after the resubmit"
done <"$work/before.txt"

step "compare the merged set with the single-machine render"
"$here/compare_stimulus_sets.py" "$work/reference" "$work/merged" || fail "merged set differs from the reference"
echo "PASS ($renderer renderer)"
