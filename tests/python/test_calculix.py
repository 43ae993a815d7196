"""Cross-check against CalculiX explicit (ccx) on the same gmsh mesh: the bench
`benches/fe_vs_calculix.py` on coarse meshes (a block clamped at x = 0, step load along x on
its free end, gauge u_x at the free end over two periods of the first longitudinal mode).
The ≥ 5 000-tet runs are the bench's (docs/validation/calculix.md)."""
import importlib.util
import os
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

slow = pytest.mark.skipif(not os.environ.get("FRACAS_SLOW"),
                          reason="ccx's C3D10 runs take 12 min here (set FRACAS_SLOW=1)")


def test_tet4_matches_calculix_c3d4_within_one_percent(tmp_path):
    # same lumping (¼ρV per node) and the same constant-strain element in both codes
    r = bench.compare(1, 0.025, tmp_path, verbose=True)
    assert r["elements"] > 150
    assert r["max_rel_diff"] < 0.01, r  # measured 0.179 % (218 tets)
    assert abs(r["period_diff"]) < 0.001, r  # measured −0.001 %


def test_tet10_matches_calculix_c3d10_with_the_same_lumped_masses(tmp_path):
    # ccx given fracas' lumped masses (density × 0.98026 and corner point masses): the
    # stiffness and the integrator compared alone
    r = bench.compare(2, 0.05, tmp_path, match_lumping=True, verbose=True)
    assert r["elements"] > 50
    assert r["max_rel_diff"] < 0.01, r  # measured 0.084 % (84 tets)
    assert abs(r["period_diff"]) < 0.001, r  # measured −0.004 %


@slow
def test_tet10_lumping_difference_fades_with_the_mesh(tmp_path):
    # each code its own C3D10 lumping (fracas: corners 1/32, mid-edge nodes 7/48 of ρV,
    # OpenRadioss; ccx 2.20: 0.02685 and 0.14877): the step load rings the higher modes, whose
    # frequencies depend on the lumping; the gap shrinks as the mesh resolves the wave front
    coarse = bench.compare(2, 0.05, tmp_path / "coarse", verbose=True)
    fine = bench.compare(2, 0.025, tmp_path / "fine", verbose=True)
    assert fine["elements"] > 2 * coarse["elements"]
    # at least first order in h (size halved); measured 1.70 % against 5.35 % (218, 84 tets;
    # the gauge, the loaded node, is a corner in the coarse mesh and a mid-edge node in the
    # fine one: the structured corner-gauge series halves, docs/validation/calculix.md)
    assert fine["max_rel_diff"] < 0.5 * coarse["max_rel_diff"], (coarse, fine)
