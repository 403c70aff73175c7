#!/usr/bin/env bash
# The Python module after the Quick start, as a new user gets it: a fresh clone of the
# committed source, the README's one-line build command for the module, then the README's
# import line, both run exactly as the README writes them (the test first checks that the
# README still contains them, so the docs and this test cannot drift apart).
# usage: python_quick_start_test.sh SOURCE_DIR WORK_DIR
set -euo pipefail
src="$1"; work="$2"
build_line='bash scripts/build.sh percal_python'
import_line='PYTHONPATH=build /usr/bin/python3 -c "import percal"'
for line in "$build_line" "$import_line"; do
  grep -qF -- "$line" "$src/README.md" || { echo "README.md no longer contains: $line" >&2; exit 1; }
done
# The main job must build the module too (README: "The main job builds ... the Python module").
grep -qE 'build\.sh"? .*percal_python' "$src/scripts/main_job.sh" ||
  { echo "scripts/main_job.sh no longer builds percal_python" >&2; exit 1; }
git -C "$src" rev-parse --verify -q HEAD >/dev/null ||
  { echo "$src is not a git checkout: this test clones the committed source" >&2; exit 1; }
rm -rf "$work"; mkdir -p "$work"
git clone -q --no-hardlinks "$src" "$work/percal"
cd "$work/percal"
eval "$build_line" >"$work/build.log" 2>&1 || { tail -30 "$work/build.log" >&2; exit 1; }
eval "$import_line"
# The module that loaded is the clone's, not one installed elsewhere on the machine.
loaded="$(PYTHONPATH=build /usr/bin/python3 -c "import percal; print(percal.__file__)")"
case "$loaded" in
  "$work/percal/build/"*) echo "percal module from the fresh clone: $loaded" ;;
  *) echo "import percal loaded $loaded, not the clone's build/" >&2; exit 1 ;;
esac
rm -rf "$work"
