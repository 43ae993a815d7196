//! Checkpoints: a [`container`](super::container) of kind 2 holding the scene in its current
//! state (positions, half-step velocities), the time step, counters, energy accumulators and
//! the history of every contact in force (`contact_pairs` u32 n×2, `contact_normal`,
//! `contact_shear` f64 n×3, `contact_k` f64 n×3 = kn, ks, tan φ; the same with `wall_` for
//! (wall, sphere) contacts). Restarting rebuilds the neighbour lists and re-attaches the
//! history, and continues bit-identically (see [`crate::simulation`]).

use super::container::{Kind, Reader, Writer};
use super::scene_file::{read_scene_parts, scene_meta, write_spheres};
use crate::error::Result;
use crate::laws::contact::ContactHistory;
use crate::simulation::{Energy, SavedContacts, SimOptions, Simulation};
use std::path::Path;

#[derive(serde::Serialize, serde::Deserialize)]
struct RunMeta {
    step: u64,
    time: f64,
    dt: f64,
    dt_crit: f64,
    track_energy: bool,
    energy: [f64; 8],
    energy_carried: [f64; 3],
    energy_started: bool,
}

fn write_contacts(w: &mut Writer, prefix: &str, c: &SavedContacts) {
    let pairs: Vec<[u32; 2]> = c.iter().map(|(p, _)| *p).collect();
    w.u32s(&format!("{prefix}pairs"), &pairs);
    let normal: Vec<[f64; 3]> = c.iter().map(|(_, h)| h.normal).collect();
    w.v3(&format!("{prefix}normal"), &normal);
    let shear: Vec<[f64; 3]> = c.iter().map(|(_, h)| h.shear).collect();
    w.v3(&format!("{prefix}shear"), &shear);
    let k: Vec<[f64; 3]> = c.iter().map(|(_, h)| [h.kn, h.ks, h.tan_phi]).collect();
    w.v3(&format!("{prefix}k"), &k);
}

fn read_contacts(r: &Reader, prefix: &str) -> Result<SavedContacts> {
    let pairs = r.u32s::<2>(&format!("{prefix}pairs"), None)?;
    let n = Some(pairs.len());
    let normal = r.v3(&format!("{prefix}normal"), n)?;
    let shear = r.v3(&format!("{prefix}shear"), n)?;
    let k = r.v3(&format!("{prefix}k"), n)?;
    Ok((0..pairs.len())
        .map(|i| {
            let h = ContactHistory {
                active: true,
                normal: normal[i],
                shear: shear[i],
                kn: k[i][0],
                ks: k[i][1],
                tan_phi: k[i][2],
            };
            (pairs[i], h)
        })
        .collect())
}

/// Writes the state of `sim` to `path`.
pub fn write_checkpoint(sim: &Simulation, path: &Path) -> Result<()> {
    let scene = sim.to_scene();
    let mut w = Writer::default();
    write_spheres(&mut w, &scene.spheres);
    let (sp, wp) = sim.saved_contacts();
    write_contacts(&mut w, "contact_", &sp);
    write_contacts(&mut w, "wall_contact_", &wp);
    let e = sim.energy();
    let run = RunMeta {
        step: sim.step_count(),
        time: sim.time(),
        dt: sim.dt(),
        dt_crit: sim.dt_crit(),
        track_energy: sim.tracks_energy(),
        energy: [
            e.kinetic_trans,
            e.kinetic_rot,
            e.elastic,
            e.friction,
            e.damping,
            e.gravity_work,
            e.imposed_work,
            e.initial,
        ],
        energy_carried: e.carried,
        energy_started: e.started,
    };
    let mut meta = scene_meta(&scene);
    meta["run"] = serde_json::to_value(&run).expect("run metadata serialises");
    w.write(path, Kind::Checkpoint, meta)
}

/// Reads a checkpoint and rebuilds the simulation; `threads` as in [`SimOptions`].
pub fn read_checkpoint(path: &Path, threads: Option<usize>) -> Result<Simulation> {
    let r = Reader::open(path)?;
    if r.kind != Kind::Checkpoint {
        return Err(r.error("this is a scene file, not a checkpoint"));
    }
    let scene = read_scene_parts(&r)?;
    let run: RunMeta = r.field("run")?;
    let contacts = (read_contacts(&r, "contact_")?, read_contacts(&r, "wall_contact_")?);
    let opts = SimOptions {
        dt: Some(run.dt),
        allow_unstable: true, // the run that wrote it already accepted its dt
        track_energy: run.track_energy,
        threads,
        ..Default::default()
    };
    let mut sim = Simulation::new(scene, opts)?;
    let e = run.energy;
    let energy = Energy {
        kinetic_trans: e[0],
        kinetic_rot: e[1],
        elastic: e[2],
        friction: e[3],
        damping: e[4],
        gravity_work: e[5],
        imposed_work: e[6],
        initial: e[7],
        started: run.energy_started,
        carried: run.energy_carried,
    };
    sim.restore(run.step, run.time, run.dt_crit, energy, contacts)?;
    Ok(sim)
}
