#!/usr/bin/env bash
# install_test.sh SOURCE_DIR BUILD_DIR PYTHON_DIR: installs percal to a temporary prefix,
# moves the prefix elsewhere (so nothing may depend on the install path), hides the source and
# build trees, and runs percal from the moved prefix (install_test_inner.sh).
set -euo pipefail
src="$(realpath "$1")"; build="$(realpath "$2")"; python_dir="$3"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
work="$(mktemp -d "${TMPDIR:-/tmp}/percal-install-test.XXXXXX")"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$work/prefix" >"$work/install.log" || { cat "$work/install.log" >&2; fail "cmake --install"; }
for f in bin/percal share/percal/renderer_scripts/render_jobs.py share/percal/renderer_scripts/object_library.py \
         share/percal/study_server/web/index.html share/percal/study_server/web/study.js share/percal/analysis/plots.py \
         share/percal/measure/plot_cumulative.py "$python_dir"; do
  [ -e "$work/prefix/$f" ] || fail "the install lacks $f"
done
ls "$work/prefix/$python_dir"/percal*.so >/dev/null 2>&1 || fail "no Python module in $python_dir"
mv "$work/prefix" "$work/moved"
cp "$here/install_test_inner.sh" "$work/"

# Hiding needs a private mount namespace (unshare -rm: root, or unprivileged user namespaces,
# on by default on Debian 12).
unshare -rm true 2>/dev/null || fail "cannot create a mount namespace (unshare -rm) to hide the source and build trees"
unshare -rm bash "$work/install_test_inner.sh" "$work" "$work/moved" "$python_dir" "$src" "$build"
