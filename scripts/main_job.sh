#!/usr/bin/env bash
# On a fresh Debian 12 machine: installs what percal needs, builds it, and runs the demo
# study (studies/demo.json): an exp1 design with sentinels on the eight CC0 HDR panoramas of
# Debian's blender-data, rendered small with Blender Cycles, then the study server at
# http://localhost:8080 with simulated participants and the analysis report. Ctrl-C stops
# the server; running it again reuses everything already built.
# Extra arguments go to `percal run` (e.g. --port 9000, --no-serve, or no --simulate: see below).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
# percal and its Python module (build/percal.cpython-*.so: PYTHONPATH=build /usr/bin/python3 -c "import percal").
"$here/scripts/build.sh" percal percal_python
exec "$here/build/bin/percal" run "$here/studies/demo.json" --simulate "$@"
