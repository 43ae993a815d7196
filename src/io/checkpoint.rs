//! Checkpoints: a [`container`](super::container) of kind 2 holding the scene in its current
//! state (the sphere arrays, positions and half-step velocities, as a scene file has them,
//! `beam_pairs` the bars' rows), `link_counts` (u32 n×2: each DE's cohesive links at t = 0 and
//! broken), `pair_records` (u8: the DE subsystem's [`PairRecords`] — contacts in force, every
//! store's pairs with constants and history, the rupture logs — postcard-encoded, every float
//! bit for bit), `energy` (f64 1×19, [`Energy::to_row`]) and, in the header, the run counters
//! (`run`: step, time, dt, dt_crit, energy tracking, `layout`). Restarting rebuilds the
//! neighbour lists, re-attaches the history and continues bit-identically (see
//! [`Simulation::resume`]).

use super::container::{Kind, Reader, Writer};
use super::scene_file::{read_scene_parts, scene_meta, write_fe, write_spheres};
use crate::core::error::Result;
use crate::de::records::PairRecords;
use crate::model::CheckSchedule;
use crate::simulation::{RunState, Simulation};
use crate::state::energy::Energy;
use std::path::Path;

/// Layout of the checkpoint arrays this version writes (1: the per-store arrays of fracas
/// before the pair records; 5: the FE state with its time-step tripwire's anchor).
const LAYOUT: u32 = 8;

#[derive(serde::Serialize, serde::Deserialize)]
struct RunMeta {
    step: u64,
    time: f64,
    dt: f64,
    dt_crit: f64,
    track_energy: bool,
    #[serde(default = "first_layout")]
    layout: u32,
    /// The stability checks' schedule (layout 3 on).
    checks: Option<CheckSchedule>,
    /// The largest dt/dt_crit of the run's steps so far (absent: 0, an earlier fracas).
    #[serde(default)]
    worst_ratio: f64,
}

fn first_layout() -> u32 {
    1
}

/// Writes the state of `sim` to `path`.
pub fn write_checkpoint(sim: &Simulation, path: &Path) -> Result<()> {
    let scene = sim.to_scene();
    let de = sim.de();
    let mut w = Writer::default();
    write_spheres(&mut w, &scene.spheres, Some(&scene.beams));
    write_fe(&mut w, &scene.fe);
    if !scene.fe.is_empty() {
        let st = postcard::to_allocvec(&sim.fe().state()).expect("the FE state serialises");
        w.u8s("fe_state", &st);
    }
    if sim.model().contact.spec.is_some() {
        let st = postcard::to_allocvec(&sim.model().contact.state())
            .expect("the contact state serialises");
        w.u8s("contact_state", &st);
    }
    let counts: Vec<[u32; 2]> = (0..scene.spheres.len())
        .map(|k| de.row(k).link_counts)
        .collect();
    w.u32s("link_counts", &counts);
    let records = postcard::to_allocvec(&de.records()).expect("records serialise");
    w.u8s("pair_records", &records);
    let run = sim.run_state();
    w.f64_rows("energy", &[run.energy.to_row()]);
    let meta = RunMeta {
        step: run.step,
        time: run.time,
        dt: run.dt,
        dt_crit: run.dt_crit,
        track_energy: run.track_energy,
        layout: LAYOUT,
        checks: Some(run.checks),
        worst_ratio: run.worst_ratio,
    };
    let mut header = scene_meta(&scene);
    header["run"] = serde_json::to_value(&meta).expect("run metadata serialises");
    w.write(path, Kind::Checkpoint, header)?;
    log::info!(
        "checkpoint of step {} written to {}",
        run.step,
        path.display()
    );
    Ok(())
}

/// Reads a checkpoint and rebuilds the simulation; `threads` as in
/// [`crate::simulation::SimOptions`].
pub fn read_checkpoint(path: &Path, threads: Option<usize>) -> Result<Simulation> {
    let r = Reader::open(path)?;
    if r.kind != Kind::Checkpoint {
        return Err(r.error("this is a scene file, not a checkpoint"));
    }
    let scene = read_scene_parts(&r)?;
    let run: RunMeta = r.field("run")?;
    if run.layout != LAYOUT {
        return Err(r.error(format!(
            "checkpoint layout {} (an earlier fracas); this version reads layout {LAYOUT}: \
             rerun from the scene",
            run.layout
        )));
    }
    let counts = r.u32s::<2>("link_counts", Some(scene.spheres.len()))?;
    let bytes = r.u8s("pair_records", None)?;
    let records: PairRecords = postcard::from_bytes(&bytes)
        .map_err(|e| r.error(format!("pair_records cannot be decoded: {e}")))?;
    let [e] = r.f64_rows::<19>("energy", Some(1))?[..] else {
        unreachable!("one row checked")
    };
    let state = RunState {
        step: run.step,
        time: run.time,
        dt: run.dt,
        dt_crit: run.dt_crit,
        energy: Energy::from_row(&e),
        track_energy: run.track_energy,
        checks: run
            .checks
            .ok_or_else(|| r.error("the run's check schedule is missing".to_string()))?,
        worst_ratio: run.worst_ratio,
    };
    let fe_state = if r.has("fe_state") {
        Some(
            postcard::from_bytes::<crate::fe::FeState>(&r.u8s("fe_state", None)?)
                .map_err(|e| r.error(format!("fe_state cannot be decoded: {e}")))?,
        )
    } else {
        None
    };
    let mut sim = Simulation::resume(scene, &counts, records, state, threads, true)?;
    if let Some(st) = fe_state {
        sim.fe_mut().restore(st)?;
    }
    if r.has("contact_state") {
        let st = postcard::from_bytes(&r.u8s("contact_state", None)?)
            .map_err(|e| r.error(format!("contact_state cannot be decoded: {e}")))?;
        sim.model_mut().contact.restore(st);
    }
    sim.estimate_dt_crit();
    Ok(sim)
}
