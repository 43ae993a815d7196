//! Scene files (`.fracas`): a [`container`](super::container) of kind 1 whose header holds
//! `materials`, `walls`, `settings` and `interfaces` (fields as in [`crate::scene`], SI units) and whose
//! arrays are the sphere fields `id` (u64), `pos`, `vel`, `ang_vel`, `inertia` (f64, n×3),
//! `radius`, `mass` (f64), `material` (u32), `blocked` (u8), and the bars' beam links
//! `beam_pairs` (u32 n×2, sphere rows); with finite elements, `fe_scene` (u8: the
//! [`crate::scene::fe::FeScene`] as JSON: its conditions are tagged enums).

use super::container::{Kind, Reader, Writer};
use crate::core::error::Result;
use crate::laws::Material;
use crate::scene::{Scene, Settings};
use crate::state::spheres::{Spheres, Wall};
use std::path::Path;

pub(crate) fn scene_meta(scene: &Scene) -> serde_json::Value {
    serde_json::json!({
        "fracas_format": super::container::VERSION,
        "materials": scene.materials,
        "walls": scene.walls,
        "settings": scene.settings,
        "interfaces": scene.interfaces,
    })
}

/// The sphere arrays, and the bars' `beam_pairs` if given (a checkpoint writes them with their
/// state).
pub(crate) fn write_spheres(w: &mut Writer, s: &Spheres, beams: Option<&[[u32; 2]]>) {
    if let Some(b) = beams {
        w.u32s("beam_pairs", b);
    }
    w.u64s("id", &s.id);
    w.v3("pos", &s.pos);
    w.v3("vel", &s.vel);
    w.v3("ang_vel", &s.ang_vel);
    w.f64s("radius", &s.radius);
    w.f64s("mass", &s.mass);
    w.v3("inertia", &s.inertia);
    let mat: Vec<[u32; 1]> = s.material.iter().map(|&m| [m]).collect();
    w.u32s("material", &mat);
    w.u8s("blocked", &s.blocked);
}

/// The finite elements of a scene (nodes at t = 0, parts, sets, conditions), when it has any.
pub(crate) fn write_fe(w: &mut Writer, fe: &crate::scene::fe::FeScene) {
    if !fe.is_empty() {
        w.u8s("fe_scene", &serde_json::to_vec(fe).expect("the FE scene serialises"));
    }
}

pub(crate) fn read_scene_parts(r: &Reader) -> Result<Scene> {
    let materials: Vec<Material> = r.field("materials")?;
    let walls: Vec<Wall> = r.field("walls")?;
    let settings: Settings = r.field("settings")?;
    let id = r.u64s("id", None)?;
    let n = Some(id.len());
    let spheres = Spheres {
        pos: r.v3("pos", n)?,
        vel: r.v3("vel", n)?,
        ang_vel: r.v3("ang_vel", n)?,
        radius: r.f64s("radius", n)?,
        mass: r.f64s("mass", n)?,
        inertia: r.v3("inertia", n)?,
        material: r
            .u32s::<1>("material", n)?
            .into_iter()
            .map(|[m]| m)
            .collect(),
        blocked: r.u8s("blocked", n)?,
        id,
    };
    let fe = if r.has("fe_scene") {
        serde_json::from_slice(&r.u8s("fe_scene", None)?)
            .map_err(|e| r.error(format!("fe_scene cannot be decoded: {e}")))?
    } else {
        Default::default()
    };
    Ok(Scene {
        materials,
        spheres,
        walls,
        settings,
        beams: r.u32s::<2>("beam_pairs", None)?,
        interfaces: r.field("interfaces")?,
        fe,
    })
}

/// Validates the values of `scene` and writes it to `path` (a description: its geometry is
/// checked when a run is set up from it, [`Scene::validate`]).
pub fn save_scene(scene: &Scene, path: &Path) -> Result<()> {
    scene.validate_values()?;
    let mut w = Writer::default();
    write_spheres(&mut w, &scene.spheres, Some(&scene.beams));
    write_fe(&mut w, &scene.fe);
    w.write(path, Kind::Scene, scene_meta(scene))
}

/// Reads a scene file (or the scene part of a checkpoint) and validates its values (its
/// geometry is checked when a run is set up from it, [`Scene::validate`]: a scene whose DEs
/// overlap can be loaded and mended).
pub fn load_scene(path: &Path) -> Result<Scene> {
    let r = Reader::open(path)?;
    let scene = read_scene_parts(&r)?;
    scene.validate_values()?;
    Ok(scene)
}
