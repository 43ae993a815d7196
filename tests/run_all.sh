#!/usr/bin/env bash
# The whole test suite: installs what is needed (.ci/setup.sh), then the Rust tests (unit and
# integration, release mode) and the Python tests (API, bad input, CLI, YADE cross-checks run in
# real `yade -n -x` processes).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash .ci/setup.sh
echo "== Rust tests"
cargo test --release
echo "== Python tests (incl. YADE cross-checks)"
.venv/bin/python -m pytest tests/python -q
