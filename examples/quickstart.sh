#!/usr/bin/env bash
# The main job on the small default scene: installs what is needed (.ci/setup.sh), builds the
# scene (examples/pour.py: 2000 spheres poured into a box), checks it and runs it with VTK
# output into examples/out/pour/ (open des.pvd in ParaView).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash .ci/setup.sh
.venv/bin/python examples/pour.py examples/out/pour.fracas
target/release/fracas check examples/out/pour.fracas
target/release/fracas run examples/out/pour.fracas --steps 20000 --vtk-every 1000 --out examples/out/pour
