#!/usr/bin/env bash
# The whole test suite: installs what is needed (.ci/setup.sh), then the Rust tests (unit and
# integration, release mode) and the Python tests (API, bad input, CLI, YADE cross-checks run in
# real `yade -n -x` processes).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash .ci/setup.sh
echo "== Rust tests"
cargo test --release --features cli,mpi  # (the same features as the binary setup built)
echo "== Python tests (incl. YADE cross-checks)"
.venv/bin/python -m pytest tests/python -q
echo "== the same wheel in a plain CPython (not Debian's)"
plain=$(command -v python3.11 || command -v python3)
if [[ "$(readlink -f "$plain")" != /usr/bin/python3* ]]; then
  "$plain" -m venv --clear target/venv-plain
  target/venv-plain/bin/python -m pip install -q numpy target/wheels/fracas-*.whl
  target/venv-plain/bin/python tests/python/plain_cpython_smoke.py
else
  echo "no CPython besides Debian's on PATH; skipped"
fi
