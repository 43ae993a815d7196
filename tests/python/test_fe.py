"""The finite elements from Python: parts from numpy arrays and gmsh meshes, conditions, the
`sim.fe` arrays, VTK output and named errors."""
import numpy as np
import pytest

import fracas
import fracas.calibrate

STEEL = dict(density=7850.0, young=210e9, poisson=0.3)


def cube_tets():
    """A unit cube split into 6 tetrahedra around its diagonal (nodes: the 8 corners)."""
    corners = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], float)
    tets = np.array([[0, 1, 3, 7], [0, 3, 2, 7], [0, 2, 6, 7], [0, 6, 4, 7], [0, 4, 5, 7], [0, 5, 1, 7]])
    return corners, tets


def test_a_tet_part_from_arrays_runs_and_reports_its_arrays(tmp_path):
    scene = fracas.Scene()
    nodes, tets = cube_tets()
    first = scene.add_fe_part("cube", "tet4", 0.1 * nodes, tets, STEEL)
    assert first == 0 and scene.num_fe == (8, 6)
    scene.add_node_set("bottom", np.flatnonzero(nodes[:, 2] == 0))
    scene.add_node_set("top", np.flatnonzero(nodes[:, 2] == 1))
    scene.fix("bottom", "xyz")
    scene.add_load("top", (0.0, 0.0, -1e4), history=([0.0, 1e-5], [0.0, 1.0]))
    sim = fracas.Simulation(scene, track_energy=True)
    sim.run(200)
    fe = sim.fe
    assert (fe.num_nodes, fe.num_elements) == (8, 6)
    assert fe.positions.shape == (8, 3) and fe.velocities.shape == (8, 3)
    assert abs(fe.masses.sum() - 7850.0 * 1e-3) < 1e-9
    top = nodes[:, 2] == 1
    assert (fe.displacements[top, 2] < 0).all(), "the load pushes the top down"
    assert np.all(fe.displacements[~top] == 0)
    s = fe.stresses("cube")
    assert s.shape == (6, 1, 6) and s[:, 0, 2].mean() < 0, "compression along z"
    parts = fe.parts()
    assert parts[0]["kind"] == "tet4" and parts[0]["elements"].shape == (6, 4)
    assert fe.energy()["elastic"] > 0 and fe.critical_dt > sim.dt
    e = sim.energy()
    assert abs(e["balance_error"]) < 1e-6, e
    sim.write_vtk(tmp_path)
    assert (tmp_path / "fe_tet4.pvd").exists()


def test_bad_fe_input_names_the_field():
    scene = fracas.Scene()
    nodes, tets = cube_tets()
    with pytest.raises(fracas.SceneError, match="elements"):
        scene.add_fe_part("cube", "tet4", nodes, tets + 5, STEEL)
    with pytest.raises(fracas.SceneError, match="part.kind"):
        scene.add_fe_part("cube", "hex8", nodes, tets, STEEL)
    with pytest.raises(fracas.SceneError, match="material.poisson"):
        scene.add_fe_part("cube", "tet4", nodes, tets, dict(STEEL, poisson=0.6))
    with pytest.raises(fracas.SceneError, match="thickness"):
        scene.add_fe_part("plate", "shell4", nodes[:4], [[0, 1, 3, 2]], STEEL, thickness=-1.0)
    scene.add_fe_part("cube", "tet4", nodes, tets, STEEL)
    with pytest.raises(fracas.SceneError, match="fix.set"):
        scene.fix("nowhere")
    inverted = tets.copy()
    inverted[:, [0, 1]] = inverted[:, [1, 0]]
    bad = fracas.Scene()
    bad.add_fe_part("cube", "tet4", nodes, inverted, STEEL)
    with pytest.raises(fracas.SceneError, match="inverted"):
        fracas.Simulation(bad)


def test_a_gmsh_mesh_becomes_parts_and_node_sets(tmp_path):
    gmsh = pytest.importorskip("gmsh")
    path = tmp_path / "block.msh"
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        box = gmsh.model.occ.addBox(0, 0, 0, 0.2, 0.05, 0.05)
        gmsh.model.occ.synchronize()
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [box]), "block")
        faces = gmsh.model.getBoundary([(3, box)], oriented=False)
        xmin = [t for d, t in faces if abs(gmsh.model.occ.getCenterOfMass(d, t)[0]) < 1e-9]
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, xmin), "clamp")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.025)
        gmsh.model.mesh.generate(3)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    scene = fracas.Scene()
    scene.add_fe_mesh(path, {"block": dict(material=STEEL)})
    assert set(scene.node_sets) >= {"block", "clamp"}
    scene.fix("clamp", "xyz")
    scene.gravity = (0.0, 0.0, -9.81)
    sim = fracas.Simulation(scene)
    sim.run(100)
    assert sim.fe.num_elements > 50
    assert sim.fe.displacements[:, 2].min() < 0


def test_the_mesh_helpers_make_parts_of_the_right_mass_and_named_sets(tmp_path):
    pytest.importorskip("gmsh")
    from fracas import mesh

    rho, t = STEEL["density"], 2e-3
    # a T10 box: the lumped masses sum to ρV exactly; the face sets lie on their faces
    scene = fracas.Scene()
    path = mesh.box(tmp_path / "box.msh", (0.2, 0.05, 0.04), h=0.02, order=2)
    scene.add_fe_mesh(path, {"block": dict(material=STEEL)})
    assert {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"} <= set(scene.node_sets)
    sim = fracas.Simulation(scene)
    assert sim.fe.parts()[0]["kind"] == "tet10"
    assert abs(sim.fe.masses.sum() / (rho * 0.2 * 0.05 * 0.04) - 1) < 1e-12
    # a T4 cylinder: the tets inscribe the circle, the volume of a polygon of n ≥ 15 sides
    # (h = 0.02 on 2π·0.05) is 0.97–1 of πr²L
    scene = fracas.Scene()
    scene.add_fe_mesh(mesh.cylinder(tmp_path / "cyl.msh", 0.05, 0.2, h=0.02), {"cylinder": dict(material=STEEL)})
    ratio = fracas.Simulation(scene).fe.masses.sum() / (rho * np.pi * 0.05**2 * 0.2)
    assert 0.97 < ratio < 1.0, ratio
    # a plate of 10 × 5 quads (or 100 triangles): ρ·t·A
    for quads, kind, count in [(True, "shell4", 50), (False, "shell3", 100)]:
        scene = fracas.Scene()
        path = mesh.plate(tmp_path / f"plate{quads}.msh", (1.0, 0.5), h=0.1, quads=quads)
        scene.add_fe_mesh(path, {"plate": dict(material=STEEL, thickness=t)})
        assert {"xmin", "xmax", "ymin", "ymax"} <= set(scene.node_sets)
        sim = fracas.Simulation(scene)
        assert sim.fe.parts()[0]["kind"] == kind and sim.fe.num_elements == count
        assert abs(sim.fe.masses.sum() / (rho * t * 0.5) - 1) < 1e-12
    with pytest.raises(ValueError, match="h = -0.1"):
        mesh.plate(tmp_path / "bad.msh", (1.0, 0.5), h=-0.1)
    with pytest.raises(ValueError, match="order = 3"):
        mesh.box(tmp_path / "bad.msh", (1.0, 1.0, 1.0), h=0.5, order=3)


def test_a_mesh_helper_tube_crushed_at_its_top_yields_and_keeps_its_energy_balance(tmp_path):
    pytest.importorskip("gmsh")
    from fracas import mesh

    r, length, t = 0.05, 0.2, 1.5e-3
    path = mesh.tube(tmp_path / "tube.msh", r, length, h=0.01)
    j2 = dict(STEEL, yield_stress=300e6, hardening_modulus=1e9)
    scene = fracas.Scene()
    scene.add_fe_mesh(path, {"tube": dict(material=j2, thickness=t)})
    scene.fix("bottom")
    scene.impose_velocity("top", (0.0, 0.0, -50.0))
    sim = fracas.Simulation(scene, track_energy=True)
    n_around = round(2 * np.pi * r / 0.01)
    assert sim.fe.num_elements == n_around * round(length / 0.01)
    # the polygon of the rings: perimeter 2n·r·sin(π/n)
    perimeter = 2 * n_around * r * np.sin(np.pi / n_around)
    assert abs(sim.fe.masses.sum() / (STEEL["density"] * t * perimeter * length) - 1) < 1e-12
    steps = int(0.1 * length / 50.0 / sim.dt)  # 10 % shortening
    sim.run(steps)
    assert np.isfinite(sim.fe.positions).all()
    assert sim.fe.plastic_strains("tube").max() > 1e-3
    e = sim.energy()
    assert e["plastic"] > 0 and abs(e["balance_error"]) < 5e-3, e


def test_a_ball_meets_a_tet_block_by_contact_and_the_balance_books_it():
    scene = fracas.Scene()
    nodes, tets = cube_tets()
    scene.add_fe_part("cube", "tet4", 0.1 * nodes, tets, STEEL)
    scene.add_node_set("bottom", np.flatnonzero(nodes[:, 2] == 0))
    scene.fix("bottom", "xyz")
    ball = scene.add_material(young=210e9, poisson=0.3, frictionAngle=0.5, density=7850.0)
    scene.add_spheres([[0.04, 0.06, 0.1 + 0.01 + 5e-4]], [0.01], ball, vel=[[0.0, 0.0, -2.0]])
    with pytest.raises(fracas.SceneError, match="contact.method"):
        scene.set_contact(method="sticky")
    with pytest.raises(fracas.SceneError, match="contact.parts"):
        scene.set_contact(parts=["nowhere"])
    with pytest.raises(fracas.SceneError, match="contact.restitution"):
        scene.set_contact(method="penalty", restitution=0.5)
    scene.set_contact(parts=["cube"], method="lagrange", friction=0.2)
    sim = fracas.Simulation(scene, track_energy=True)
    worst = 0.0
    for _ in range(400):
        sim.run(1)
        worst = max(worst, sim.fe.contact()["deepest"])
    c = sim.fe.contact()
    e = sim.energy()
    assert worst <= 1e-3, worst
    assert e["contact"] > 0 and e["balance_error"] < 1e-9, e
    assert set(c) == {"rows", "active", "sweeps", "deepest", "deepest_fe", "on_part", "pairs"}
    assert set(c["pairs"]) <= {("DE", "cube")}
    # the ball's momentum went into the block and its support: the DEs push the cube down
    assert sim.de.velocities[0, 2] > -2.0


def test_a_tet_cube_dropped_on_a_shell_plate_meets_it_between_parts():
    scene = fracas.Scene()
    # a fixed 0.3 m plate of 2 × 2 quads (5 mm) in z = 0, a rigid 0.1 m cube 1 mm above it
    g = np.linspace(-0.15, 0.15, 3)
    plate = np.array([[x, y, 0.0] for y in g for x in g])
    quads = np.array([[j * 3 + i, j * 3 + i + 1, j * 3 + i + 4, j * 3 + i + 3] for j in range(2) for i in range(2)])
    scene.add_fe_part("plate", "shell4", plate, quads, STEEL, thickness=0.005)
    scene.fix("plate")
    nodes, tets = cube_tets()
    scene.add_fe_part("cube", "tet4", 0.1 * nodes + [-0.05, -0.05, 0.0035], tets, STEEL,
                      rigid=dict(velocity=(0.0, 0.0, -2.0)))
    scene.gravity = (0.0, 0.0, -9.81)
    with pytest.raises(fracas.SceneError, match="contact.apart"):
        scene.set_contact(between_parts=True, apart=[("cube", "nowhere")])
    scene.set_contact(between_parts=True)
    sim = fracas.Simulation(scene, track_energy=True)
    worst = 0.0
    for _ in range(600):
        sim.run(1)
        worst = max(worst, sim.fe.contact()["deepest_fe"])
    c = sim.fe.contact()
    e = sim.energy()
    assert worst <= 1e-6, worst
    assert e["contact"] > 0 and e["balance_error"] < 1e-9, e
    # the cube rests on the plate, its weight on it: the plate pushes it up, it pushes the
    # plate down
    weight = 7850.0 * 0.1**3 * 9.81
    assert abs(c["on_part"]["cube"][2] / weight - 1) < 1e-9, (c, weight)
    assert abs(c["pairs"][("plate", "cube")][2] / weight - 1) < 1e-9, c
    assert abs(c["pairs"][("cube", "plate")][2] / weight + 1) < 1e-9, c


def test_a_de_line_bridged_into_a_tet_cube_exchanges_its_momentum_exactly():
    scene = fracas.Scene()
    nodes, tets = cube_tets()
    scene.add_fe_part("cube", "tet4", 0.1 * nodes, tets, dict(density=2400.0, young=30e9, poisson=0.2))
    concrete = scene.add_concrete_material(**dict(fracas.calibrate.default_params(), interactionRange=1.2))
    # ten touching DEs along x through the cube's middle, the last five inside it
    x = np.arange(-0.045, 0.05, 0.01)
    pos = np.column_stack([x, np.full_like(x, 0.05), np.full_like(x, 0.05)])
    vel = np.zeros_like(pos)
    vel[:2, 0] = 1.0
    scene.add_spheres(pos, np.full(len(x), 0.005), concrete, vel=vel)
    with pytest.raises(fracas.SceneError, match="normal and width"):
        scene.add_bridge("cube", (0.0, 0.0, 0.0), normal=(1.0, 0.0, 0.0))
    with pytest.raises(fracas.SceneError, match="fe.bridges"):
        scene.add_bridge("nowhere", (0.0, 0.0, 0.0), normal=(1.0, 0.0, 0.0), width=0.05)
    scene.add_bridge("cube", (0.0, 0.0, 0.0), normal=(1.0, 0.0, 0.0), width=0.05)
    sim = fracas.Simulation(scene, track_energy=True)
    assert "bridging multipliers" in [s["stage"] for s in sim.pipeline()]
    def momentum():
        de, fe = sim.de, sim.fe
        return (de.masses[:, None] * de.velocities).sum(0) + (fe.masses[:, None] * fe.velocities).sum(0)
    p0 = momentum()
    sim.run(400)
    assert np.abs(momentum() - p0).max() <= 1e-12 * abs(p0[0]), (momentum(), p0)
    assert sim.energy()["balance_error"] < 1e-4, sim.energy()
    assert np.abs(sim.fe.velocities[:, 0]).max() > 0


def test_the_bridged_bar_example_builds_from_yade_and_gmsh_and_passes_the_wave(tmp_path):
    """examples/bridged_bar.py: a YADE packing and a gmsh mesh joined in a few lines."""
    pytest.importorskip("gmsh")
    from conftest import run_yade
    r = run_yade("examples/bridged_bar.py", "--steps", 4000, "--frames", 2, "--out", tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    line = next(x for x in r.stdout.splitlines() if x.startswith("t = "))
    balance = float(line.split("balance error ")[1].split()[0])
    kin = float(line.split("kinetic energy of the block ")[1].split()[0])
    assert balance < 1e-6 and kin > 0, line
    vtu = sorted(tmp_path.glob("fe_tet4*.vtu"))
    assert vtu and b"bridging_weight" in vtu[-1].read_bytes()
    assert b"bridging_weight" in sorted(tmp_path.glob("des*.vtu"))[-1].read_bytes()
