"""Cross-check against CalculiX explicit (ccx) on the same gmsh mesh: the bench
`benches/fe_vs_calculix.py` on coarse meshes (a block clamped at x = 0, step load along x on
its free end, gauge u_x at the free end over two periods of the first longitudinal mode)."""
import importlib.util
import shutil
from pathlib import Path

import pytest

pytest.importorskip("gmsh")
if shutil.which("ccx") is None:
    pytest.skip("CalculiX (ccx) is not installed", allow_module_level=True)

_path = Path(__file__).resolve().parents[2] / "benches" / "fe_vs_calculix.py"
_spec = importlib.util.spec_from_file_location("fe_vs_calculix", _path)
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


def test_tet4_matches_calculix_c3d4_within_one_percent(tmp_path):
    # same lumping (¼ρV per node) and the same constant-strain element in both codes
    r = bench.compare(1, 0.025, tmp_path, verbose=True)
    assert r["elements"] > 150
    assert r["max_rel_diff"] < 0.01, r  # measured 0.18 % (218 tets)
    assert abs(r["period_diff"]) < 0.001, r  # measured +0.002 %


@pytest.mark.skipif(
    not __import__("os").environ.get("FRACAS_SLOW"),
    reason="ccx's C3D10 run takes about 4 min here (set FRACAS_SLOW=1)",
)
def test_tet10_against_calculix_c3d10(tmp_path):
    r = bench.compare(2, 0.05, tmp_path, verbose=True)
    assert r["elements"] > 50
    # Not 1 %: on this mesh (84 tets, two across the block) the step load rings the higher
    # modes, whose frequencies depend on the lumping, and the two codes lump C3D10 differently
    # (fracas: corners 1/32, mid-edge nodes 7/48 of ρV, OpenRadioss; ccx 2.20: corners
    # α/(1+α)/4 = 0.0268, mid-edge nodes 1/(6(1+α)) = 0.1488 of ρV, α = 0.1203). The main
    # wave agrees (the period of the half-level crossings below); the ringing drifts out of
    # phase in the second period. Measured 5.3 % max|Δu|/max|u| over two periods.
    assert r["max_rel_diff"] < 0.06, r
    assert abs(r["period_diff"]) < 0.01, r
