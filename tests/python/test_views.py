"""sim.de and sim.fe (views of the subsystems; the flat names of Simulation are aliases of
sim.de's) and the material objects FrictMat, ConcreteMat, SteelMat (YADE's CpmMat(...) style)."""

import gc
import math

import numpy as np
import pytest

import fracas
from fracas import bond, calibrate
from conftest import small_scene

#: what sim.de has, each also a flat name of Simulation
DE_PROPERTIES = ("positions", "velocities", "angular_velocities", "forces", "torques", "radii", "ids",
                 "damage", "num_spheres", "wall_forces", "wall_positions", "wall_ids", "num_contacts",
                 "neighbour_builds", "num_links")
DE_METHODS = ("links", "cracks", "beams", "interfaces")

FRICT = dict(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600.0)
STEEL = dict(young=200e9, poisson=0.3, density=7850.0, yieldStress=500e6, tangentModulus=2e9, ultimateStress=620e6,
             ruptureStrain=0.05)
CONCRETE = calibrate.default_params(**calibrate.IDENTIFIED)


def rc_scene(objects):
    """A 5×5×5 lattice of concrete DEs (spacing 10 mm) with a bar (d = 8 mm) along its axis,
    bonded by the interface law, pulled at 1 m/s, pressed on a floor, with a FrictMat ball on top:
    links, beams, interfaces and contacts. Materials as objects or as keywords."""
    sc = fracas.Scene()
    if objects:
        mc = sc.add_material(fracas.ConcreteMat(**CONCRETE))
        ms = sc.add_material(fracas.SteelMat(**STEEL, name="bar"))
        mf = sc.add_material(fracas.FrictMat(**FRICT))
    else:
        mc = sc.add_concrete_material(**CONCRETE)
        ms = sc.add_steel_material(**STEEL, name="bar")
        mf = sc.add_material(**FRICT)
    g = np.arange(5) * 0.01
    pos = np.array([(x, y, z) for z in g for y in g for x in g])
    pos = pos[np.hypot(pos[:, 0] - 0.02, pos[:, 1] - 0.02) > 0.009]
    sc.add_spheres(pos, np.full(len(pos), 0.005), mc)
    bar = sc.add_bar([[0.02, 0.02, 0.0], [0.02, 0.02, 0.04]], 0.008, ms)
    sc.set_motion(bar, vel=np.tile([0.0, 0.0, 1.0], (len(bar), 1)), blocked="xyzXYZ")
    sc.add_interface(ms, mc, **fracas.interface_defaults(40e6, 0.008))
    sc.add_spheres([[0.0, 0.0, 0.04999]], [0.005], mf, vel=[[0.0, 0.0, -0.5]])
    sc.add_wall(-0.00499, axis=2, sense=1, material=mf)
    sc.gravity = (0.0, 0.0, -9.81)
    return sc, bar


def same(a, b):
    """Equal values and bits (arrays: dtype, shape, bytes; dicts recursively)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b


@pytest.fixture(scope="module")
def rc():
    sc, bar = rc_scene(objects=True)
    sim = fracas.Simulation(sc)
    sim.run(100)
    return sim


def test_rc_scene_has_every_kind_of_pair(rc):
    assert rc.de.num_links[1] > 0 and len(rc.de.beams()["length"]) > 0 and len(rc.de.interfaces()["area"]) > 0
    assert rc.de.num_contacts[0] > 0 and rc.de.num_contacts[1] > 0


@pytest.mark.parametrize("name", DE_PROPERTIES)
def test_de_view_properties_are_the_flat_aliases(rc, name):
    assert same(getattr(rc.de, name), getattr(rc, name)), name


@pytest.mark.parametrize("name", DE_METHODS)
def test_de_view_methods_are_the_flat_aliases(rc, name):
    assert same(getattr(rc.de, name)(), getattr(rc, name)()), name


def test_views_stay_valid_across_runs_and_keep_the_simulation():
    sim = fracas.Simulation(small_scene())
    de, fe = sim.de, sim.fe
    p0 = de.positions
    sim.run(50)
    p1 = de.positions
    assert not same(p0, p1) and same(p1, sim.positions) and same(de.velocities, sim.velocities)
    assert de.num_spheres == sim.num_spheres == 50
    del sim
    gc.collect()
    assert de.positions.tobytes() == p1.tobytes(), "the view holds the simulation"
    assert fe.num_nodes == 0
    assert "50 spheres" in repr(de)


def test_de_view_changes_the_simulation():
    sim = fracas.Simulation(small_scene(walls=False, gravity=(0.0, 0.0, 0.0)))
    ids = sim.de.ids
    sim.de.set_motion(ids[:1], vel=[[1.0, 2.0, 3.0]])
    assert sim.velocities[0].tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(fracas.SceneError, match="ids of id 999"):
        sim.de.set_motion([999], vel=[[0.0, 0.0, 0.0]])
    with pytest.raises(fracas.SceneError, match="link kn shape"):
        sim.de.set_link_constants(kn=np.ones(3))


def test_fe_view_is_empty_in_a_de_only_scene():
    sim = fracas.Simulation(small_scene())
    assert sim.fe.num_nodes == 0 and sim.fe.num_elements == 0
    assert "0 nodes, 0 elements" in repr(sim.fe)
    assert isinstance(sim.de, fracas.DeView) and isinstance(sim.fe, fracas.FeView)


def test_material_objects_construction_and_attributes():
    f = fracas.FrictMat(**FRICT, name="sand")
    assert (f.young, f.poisson, f.frictionAngle, f.density, f.name) == (1e7, 0.3, 0.5, 2600.0, "sand")
    c = fracas.ConcreteMat(**CONCRETE)
    assert c.name is None and c.tensileStrength == calibrate.IDENTIFIED["tensileStrength"]
    assert c.interactionRange == 1.345 and c.residualFrictionAngle == math.radians(30.0)
    s = fracas.SteelMat(**bond.STEEL)
    assert s.frictionAngle == 0.5 and s.ultimateStress == bond.STEEL["ultimateStress"]
    s.yieldStress = 450e6
    assert s.yieldStress == 450e6 and s != fracas.SteelMat(**bond.STEEL)
    s.yieldStress = bond.STEEL["yieldStress"]
    assert s == fracas.SteelMat(**bond.STEEL)
    assert repr(f) == "FrictMat(young=10000000.0, poisson=0.3, frictionAngle=0.5, density=2600.0, name='sand')"
    assert repr(c).startswith("ConcreteMat(young=30000000000.0, poisson=0.2, density=2400.0, alpha=3.99838")
    assert "ruptureStrain=0.05" in repr(s)
    with pytest.raises(TypeError, match="density"):
        fracas.FrictMat(young=1e7, poisson=0.3, frictionAngle=0.5)
    with pytest.raises(TypeError):
        fracas.FrictMat(1e7, 0.3, 0.5, 2600.0)  # keywords only, as the keyword forms
    with pytest.raises(TypeError):
        c.young = "stiff"


@pytest.mark.parametrize(
    "make, field, value",
    [
        (lambda: fracas.FrictMat(**dict(FRICT, young=-1.0)), "material.young of id 0", "-1"),
        (lambda: fracas.FrictMat(**dict(FRICT, frictionAngle=2.0)), "friction_angle of id 0", "2"),
        (lambda: fracas.ConcreteMat(**dict(CONCRETE, interactionRange=0.5)), "interaction_range of id 0", "0.5"),
        (lambda: fracas.ConcreteMat(**dict(CONCRETE, poisson=0.3)), "poisson of id 0", "0.3"),
        (lambda: fracas.SteelMat(**dict(STEEL, ultimateStress=400e6)), "ultimate_stress of id 0", "400000000"),
        (lambda: fracas.SteelMat(**dict(STEEL, density=np.nan)), "density of id 0", "NaN"),
    ],
)
def test_bad_material_values_name_the_field_at_add_material(make, field, value):
    m = make()  # built: values are checked when added, as the keyword forms do
    sc = fracas.Scene()
    with pytest.raises(fracas.SceneError) as e:
        sc.add_material(m)
    assert field in str(e.value) and value in str(e.value), str(e.value)
    assert sc.materials == [], "nothing added"
    # the keyword forms give the same message
    add = {fracas.FrictMat: sc.add_material, fracas.ConcreteMat: sc.add_concrete_material,
           fracas.SteelMat: sc.add_steel_material}[type(m)]
    with pytest.raises(fracas.SceneError) as e2:
        add(**keywords_of(m))
    assert str(e2.value) == str(e.value)


def keywords_of(m):
    """The keywords of a material object (its attributes but name)."""
    names = {fracas.FrictMat: FRICT, fracas.ConcreteMat: CONCRETE, fracas.SteelMat: dict(STEEL, frictionAngle=0.5)}
    return {k: getattr(m, k) for k in names[type(m)]}


def test_a_bad_value_set_after_construction_is_refused_at_add_material():
    m = fracas.ConcreteMat(**CONCRETE)
    m.softening = -1.0
    sc = fracas.Scene()
    sc.add_material(fracas.FrictMat(**FRICT))
    with pytest.raises(fracas.SceneError, match=r"softening of id 1 is -1"):
        sc.add_material(m)
    assert len(sc.materials) == 1


def test_add_material_takes_an_object_or_keywords_not_both():
    sc = fracas.Scene()
    with pytest.raises(TypeError, match="not both"):
        sc.add_material(fracas.FrictMat(**FRICT), young=1.0)
    with pytest.raises(TypeError, match="FrictMat, ConcreteMat or SteelMat"):
        sc.add_material(3)
    with pytest.raises(TypeError):
        sc.add_concrete_material(**dict(CONCRETE, yung=1.0))
    assert sc.materials == []


def test_scene_materials_and_material_objects_back():
    sc = fracas.Scene()
    m = fracas.ConcreteMat(**CONCRETE)
    assert sc.add_material(m) == 0 and sc.add_material(fracas.SteelMat(**STEEL)) == 1
    assert sc.add_material(**FRICT, name="ball") == 2
    assert m.name is None, "the scene keeps a copy"
    assert [d["name"] for d in sc.materials] == ["concrete0", "steel1", "ball"]
    assert [d["kind"] for d in sc.materials] == ["Concrete", "Steel", "FrictMat"]
    back = sc.material(0)
    assert isinstance(back, fracas.ConcreteMat) and back.name == "concrete0"
    back.name = None
    assert back == m
    assert sc.material(2) == fracas.FrictMat(**FRICT, name="ball")
    # a dict of Scene.materials is the keywords of its class (with kind)
    d = {k: v for k, v in sc.materials[1].items() if k != "kind"}
    assert fracas.SteelMat(**d) == sc.material(1)
    with pytest.raises(fracas.SceneError, match=r"material is 3; expected an index in \[0, 2\]"):
        sc.material(3)


def test_scene_from_objects_runs_bit_identical_to_keywords():
    """The same RC scene, materials as objects or keywords, driven through sim.de or the flat
    aliases: the same bits after 200 steps."""
    (a, bar), (b, _) = rc_scene(objects=True), rc_scene(objects=False)
    assert a.materials == b.materials
    sa, sb = fracas.Simulation(a), fracas.Simulation(b)
    assert sa.dt == sb.dt
    sa.de.break_links([0, 1])
    sb.break_links([0, 1])
    sa.run(100)
    sb.run(100)
    sa.de.set_motion(bar, vel=np.tile([0.0, 0.0, -1.0], (len(bar), 1)))
    sb.set_motion(bar, vel=np.tile([0.0, 0.0, -1.0], (len(bar), 1)))
    sa.run(100)
    sb.run(100)
    assert sa.step == sb.step == 200
    for name in DE_PROPERTIES:
        assert same(getattr(sa.de, name), getattr(sb, name)), name
    for name in DE_METHODS:
        assert same(getattr(sa.de, name)(), getattr(sb, name)()), name
    assert sa.energy() == sb.energy()
    assert sa.de.num_links[0] < sa.de.num_links[1]
