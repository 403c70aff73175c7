#!/usr/bin/env bash
# Run by install_test.sh in a private mount namespace: WORK PREFIX PYTHON_DIR SOURCE BUILD.
set -euo pipefail
work="$1"; prefix="$2"; python_dir="$3"; src="$4"; build="$5"
fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "== $*"; }

cd "$work"
# The build tree first: it is usually inside the source tree, which hides it once covered.
for d in "$build" "$src"; do mount -t tmpfs -o size=1m percal-hidden "$d"; done
[ ! -e "$src/renderer_scripts" ] && [ ! -e "$build/bin/percal" ] || fail "the source or build tree is still visible"
unset PERCAL_SHARE_DIR PERCAL_RENDERER_SCRIPTS
percal="$prefix/bin/percal"

step "percal --help"
"$percal" --help >help.txt || fail "percal --help failed"
grep -q "render" help.txt || fail "percal --help does not list the subcommands"

step "a tiny render (2 pairs, 64x48, Blender)"
world=/usr/share/blender/datafiles/studiolights/world
[ -f "$world/city.exr" ] || fail "blender-data panoramas missing ($world; scripts/setup.sh installs them)"
printf '%s urban outdoor street\n' "$world/city.exr" >panoramas.txt
"$percal" design --pairs 2 --width 64 --height 48 --seed 5 --sentinels 0 --objects sphere --panoramas panoramas.txt \
  --out design.json || fail "percal design"
"$percal" render design.json --out set --workers 1 --samples 16 --retries 0 --no-progress >render.log 2>&1 ||
  { cat render.log >&2; fail "percal render from the prefix"; }
[ "$(wc -l <set/manifest.jsonl)" = 2 ] || fail "the render did not write 2 pairs"

step "percal serve (the web client from the prefix)"
printf '{"hit": {"pairs_per_hit": 1, "sentinels_per_hit": 0, "target_answers_per_stimulus": 1}}\n' >study.json
"$percal" serve set --db study.sqlite --config study.json --port 0 --admin-token 0123456789abcdef0123456789abcdef \
  >serve.log 2>&1 &
serve_pid=$!
trap 'kill "$serve_pid" 2>/dev/null || true' EXIT
url=""
for _ in $(seq 1 100); do
  url="$(sed -n 's|^percal serve: listening on \(http://[^ ]*\)$|\1|p' serve.log)"
  [ -n "$url" ] && break
  kill -0 "$serve_pid" 2>/dev/null || { cat serve.log >&2; fail "percal serve exited"; }
  sleep 0.1
done
[ -n "$url" ] || { cat serve.log >&2; fail "percal serve did not start within 10 s"; }
/usr/bin/python3 - "$url" <<'PY' || fail "the study page or a script of the web client was not served"
import sys, urllib.request
base = sys.argv[1]
for page, needle in (("", b"<html"), ("static/study.js", b"function")):
    with urllib.request.urlopen(base + page, timeout=10) as r:
        body = r.read()
        assert r.status == 200 and needle in body.lower(), (page, r.status, body[:200])
print("served", base)
PY
kill "$serve_pid"; wait "$serve_pid" 2>/dev/null || true

step "the Python module"
PYTHONPATH="$prefix/$python_dir" /usr/bin/python3 -c "import percal, sys; print('percal module from', percal.__file__)" ||
  fail "import percal from $prefix/$python_dir"
echo "PASS: percal runs from a moved prefix without its source and build trees"
