#!/usr/bin/env bash
# Installs everything fracas needs on Debian bookworm, idempotently:
#   Debian packages (YADE, its Python 3.11, numpy and matplotlib; the venv module), a venv in .venv that
#   sees YADE's system packages, maturin and pytest in it, the fracas wheel (abi3: the same
#   wheel also installs into any CPython >= 3.9), the fracas_yade package, a `yade` wrapper in
#   .venv/bin running YADE with that venv, and the release `fracas` binary (with MPI: `mpirun -np N
#   fracas run ...`) in target/release.
# Usage: bash .ci/setup.sh        (from anywhere; paths are relative to the repository)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

need_apt=()
# MPI (Open MPI) and libclang (for rsmpi's bindgen) build the `mpirun`-able binary
# gmsh (meshes, and its Python API for the mesh helpers) and CalculiX (FE cross-checks)
for p in yade python3-venv python3-pip python3-matplotlib gmsh python3-gmsh calculix-ccx openmpi-bin libopenmpi-dev libclang1-14 libclang-common-14-dev pkg-config; do
  dpkg -s "$p" >/dev/null 2>&1 || need_apt+=("$p")
done
if ((${#need_apt[@]})); then
  echo "setup: installing Debian packages: ${need_apt[*]}"
  sudo_=""; [[ $(id -u) -eq 0 ]] || sudo_="sudo"
  $sudo_ apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_ apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi
command -v cargo >/dev/null || { echo "setup: cargo (Rust >= 1.89) is required: https://rustup.rs" >&2; exit 1; }

venv="$root/.venv"
if [[ ! -x "$venv/bin/python" ]]; then
  echo "setup: creating $venv (Debian python3 with system site-packages, for YADE)"
  /usr/bin/python3 -m venv --system-site-packages "$venv"
fi
py="$venv/bin/python"
"$py" -m pip --version >/dev/null
"$py" -c "import maturin" 2>/dev/null || "$py" -m pip install -q "maturin>=1.9,<2"
"$py" -c "import pytest" 2>/dev/null || "$py" -m pip install -q "pytest>=7"

echo "setup: building the fracas wheel"
rm -rf "$root/target/wheels"
# one target directory for the wheel, the binary and the tests: the dependencies are built once
# (a separate one for the wheel cost a fresh CI run about 3 min; switching costs a pyo3 rebuild)
"$venv/bin/maturin" build --release --quiet -o "$root/target/wheels" >/dev/null
# --no-deps keeps Debian's numpy 1.24 that YADE and scipy are built against
"$py" -m pip install -q --no-deps --force-reinstall "$root"/target/wheels/fracas-*.whl
site=$("$py" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
echo "$root/yade_plugin" > "$site/fracas_yade.pth"
echo /usr/lib/x86_64-linux-gnu/yade-double/py > "$site/yade_double.pth"

cat > "$venv/bin/yade" <<WRAP
#!/usr/bin/env bash
# YADE run by the fracas venv's Python, so that 'import fracas, fracas_yade' work in scripts.
exec "$py" /usr/bin/yade "\$@"
WRAP
chmod +x "$venv/bin/yade"

echo "setup: building the fracas binary (with MPI)"
cargo build --release --quiet --features cli,mpi --bin fracas
"$py" -c "import fracas, fracas_yade; print('setup: fracas', fracas.__version__, 'ready in', '$venv')"
