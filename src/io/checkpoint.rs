//! Checkpoints: a [`container`](super::container) of kind 2 holding the scene in its current
//! state (positions, half-step velocities), the time step, counters, the energy accounts
//! (`energy`, f64 1×14: kinetic trans, rot, elastic, friction, fracture, damping, gravity work,
//! imposed work, initial, started, carried ×3, plastic), the history of every contact in force
//! (`contact_pairs` u32 n×2, `contact_normal`, `contact_shear` f64 n×3, `contact_k` f64 n×3 =
//! kn, ks, tan φ; the same with `wall_` for (wall, sphere) contacts), the cohesive links
//! (`link_pairs` u32 n×2, `link_params` f64 n×7 = kn, ks, D_init, S·T, S·C0, tan Φi, ζ,
//! `link_state` f64 n×8 = D0, Fn, shear ×3, normal ×3, `link_flags` u8 = sliding | broken << 1 |
//! started << 2, `link_counts` u32 per DE ×2 = links at t = 0, broken) and the crack log (`crack_step` u64, `crack_ids` f64 n×2 as exact integers,
//! `crack_mode` u8 (0 tension, 1 shear), `crack_time_position` f64 n×4), and the beam links of
//! the bars and the steel–concrete links with their history and rupture log (`beam_…`,
//! `interface_…`, see `write_bonds`). Restarting rebuilds the
//! neighbour lists and re-attaches the history, and continues bit-identically (see
//! [`crate::simulation`]).

use super::container::{Kind, Reader, Writer};
use super::scene_file::{read_scene_parts, scene_meta, write_spheres};
use crate::core::error::Result;
use crate::de::bonds::{BondBreak, Bonds};
use crate::de::contacts::SavedContacts;
use crate::de::links::{Crack, Links};
use crate::laws::concrete::{LinkLaw, LinkParams, LinkState, Rupture};
use crate::laws::contact::ContactHistory;
use crate::laws::interface::InterfaceLaw;
use crate::laws::steel::BeamLaw;
use crate::laws::BondLaw;
use crate::simulation::{SimOptions, Simulation};
use crate::state::energy::Energy;
use std::path::Path;

#[derive(serde::Serialize, serde::Deserialize)]
struct RunMeta {
    step: u64,
    time: f64,
    dt: f64,
    dt_crit: f64,
    track_energy: bool,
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

fn write_links(w: &mut Writer, l: &Links) {
    w.u32s("link_pairs", &l.pairs);
    let params: Vec<[f64; 7]> = (0..l.len())
        .map(|k| {
            let (p, law) = (l.params(k), l.law(k));
            [
                p.kn,
                p.ks,
                p.d_init,
                p.tension,
                p.cohesion,
                law.tan_phi_i,
                law.zeta,
            ]
        })
        .collect();
    w.f64_rows("link_params", &params);
    let states = l.all_states();
    let state: Vec<[f64; 8]> = states
        .iter()
        .map(|s| {
            [
                s.d0,
                s.fn_last,
                s.shear[0],
                s.shear[1],
                s.shear[2],
                s.normal[0],
                s.normal[1],
                s.normal[2],
            ]
        })
        .collect();
    w.f64_rows("link_state", &state);
    let flags: Vec<u8> = states
        .iter()
        .map(|s| s.sliding as u8 | (s.broken as u8) << 1 | (s.started as u8) << 2)
        .collect();
    w.u8s("link_flags", &flags);
    // per-DE counts (initial, broken): a distributed run does not keep broken links between
    // DEs that have flown apart, the counts do
    let counts: Vec<[u32; 2]> = l
        .initial
        .iter()
        .zip(&l.broken)
        .map(|(&i, &b)| [i, b])
        .collect();
    w.u32s("link_counts", &counts);
    let c = &l.cracks;
    w.u64s("crack_step", &c.iter().map(|c| c.step).collect::<Vec<_>>());
    w.f64_rows(
        "crack_ids",
        &c.iter()
            .map(|c| [c.ids[0] as f64, c.ids[1] as f64])
            .collect::<Vec<_>>(),
    );
    w.u8s(
        "crack_mode",
        &c.iter()
            .map(|c| (c.mode == Rupture::Shear) as u8)
            .collect::<Vec<_>>(),
    );
    w.f64_rows(
        "crack_time_position",
        &c.iter()
            .map(|c| [c.time, c.position[0], c.position[1], c.position[2]])
            .collect::<Vec<_>>(),
    );
}

/// The bonds of one law under `prefix`: `{prefix}pairs` u32 n×2, `{prefix}data` f64 n×FLOATS
/// ([`BondLaw::pack`]), `{prefix}flags` u8, and the rupture log `{prefix}break_step` u64,
/// `{prefix}break_ids` f64 n×2, `{prefix}break_mode` u8, `{prefix}break_time_position` f64 n×4.
fn write_bonds<L: BondLaw>(w: &mut Writer, prefix: &str, b: &Bonds<L>) {
    let name = |s: &str| format!("{prefix}{s}");
    w.u32s(&name("pairs"), &b.pairs);
    let mut data = Vec::with_capacity(b.len() * L::FLOATS);
    let flags: Vec<u8> = b
        .params
        .iter()
        .zip(&b.state)
        .map(|(p, s)| L::pack(p, s, &mut data))
        .collect();
    w.f64_matrix(&name("data"), L::FLOATS, &data);
    w.u8s(&name("flags"), &flags);
    let k = &b.breaks;
    w.u64s(
        &name("break_step"),
        &k.iter().map(|c| c.step).collect::<Vec<_>>(),
    );
    w.f64_rows(
        &name("break_ids"),
        &k.iter()
            .map(|c| [c.ids[0] as f64, c.ids[1] as f64])
            .collect::<Vec<_>>(),
    );
    w.u8s(
        &name("break_mode"),
        &k.iter().map(|c| L::mode_code(c.mode)).collect::<Vec<_>>(),
    );
    w.f64_rows(
        &name("break_time_position"),
        &k.iter()
            .map(|c| [c.time, c.position[0], c.position[1], c.position[2]])
            .collect::<Vec<_>>(),
    );
}

fn read_bonds<L: BondLaw>(r: &Reader, prefix: &str, n_spheres: usize) -> Result<Bonds<L>> {
    let name = |s: &str| format!("{prefix}{s}");
    let pairs = r.u32s::<2>(&name("pairs"), None)?;
    let n = Some(pairs.len());
    let data = r.f64_matrix(&name("data"), L::FLOATS, n)?;
    let flags = r.u8s(&name("flags"), n)?;
    for (k, p) in pairs.iter().enumerate() {
        if p[0] >= p[1] || p[1] as usize >= n_spheres || (k > 0 && pairs[k - 1] >= *p) {
            return Err(r.error(format!(
                "{} row {k} is {p:?}: expected sorted pairs i < j of sphere rows below {n_spheres}",
                name("pairs")
            )));
        }
    }
    let step = r.u64s(&name("break_step"), None)?;
    let m = Some(step.len());
    let ids = r.f64_rows::<2>(&name("break_ids"), m)?;
    let mode = r.u8s(&name("break_mode"), m)?;
    let tp = r.f64_rows::<4>(&name("break_time_position"), m)?;
    let mut breaks = Vec::with_capacity(step.len());
    for k in 0..step.len() {
        let mode = L::mode_from(mode[k]).ok_or_else(|| {
            r.error(format!(
                "{} row {k} is {}: not a rupture mode",
                name("break_mode"),
                mode[k]
            ))
        })?;
        breaks.push(BondBreak {
            step: step[k],
            time: tp[k][0],
            ids: [ids[k][0] as u64, ids[k][1] as u64],
            mode,
            position: [tp[k][1], tp[k][2], tp[k][3]],
        });
    }
    let recs = pairs
        .iter()
        .enumerate()
        .map(|(k, &pair)| {
            let (p, s) = L::unpack(&data[k * L::FLOATS..(k + 1) * L::FLOATS], flags[k]);
            (pair, p, s)
        })
        .collect();
    Ok(Bonds::from_records(recs, breaks, n_spheres))
}

fn read_links(r: &Reader, n_spheres: usize) -> Result<Links> {
    let pairs = r.u32s::<2>("link_pairs", None)?;
    let n = Some(pairs.len());
    let params = r.f64_rows::<7>("link_params", n)?;
    let state = r.f64_rows::<8>("link_state", n)?;
    let flags = r.u8s("link_flags", n)?;
    let mut l = Links::default();
    for k in 0..pairs.len() {
        let [i, j] = pairs[k];
        if i >= j || j as usize >= n_spheres || (k > 0 && pairs[k - 1] >= pairs[k]) {
            return Err(r.error(format!(
                "link_pairs row {k} is {:?}: expected sorted rows i < j < {n_spheres}",
                pairs[k]
            )));
        }
        let p = &params[k];
        let s = &state[k];
        l.push(
            pairs[k],
            LinkParams {
                kn: p[0],
                ks: p[1],
                d_init: p[2],
                tension: p[3],
                cohesion: p[4],
            },
            LinkLaw {
                tan_phi_i: p[5],
                zeta: p[6],
            },
            LinkState {
                d0: s[0],
                fn_last: s[1],
                shear: [s[2], s[3], s[4]],
                normal: [s[5], s[6], s[7]],
                sliding: flags[k] & 1 != 0,
                broken: flags[k] & 2 != 0,
                started: flags[k] & 4 != 0,
            },
        );
    }
    let step = r.u64s("crack_step", None)?;
    let m = Some(step.len());
    let ids = r.f64_rows::<2>("crack_ids", m)?;
    let mode = r.u8s("crack_mode", m)?;
    let tp = r.f64_rows::<4>("crack_time_position", m)?;
    l.cracks = (0..step.len())
        .map(|k| Crack {
            step: step[k],
            time: tp[k][0],
            ids: [ids[k][0] as u64, ids[k][1] as u64],
            mode: if mode[k] == 1 {
                Rupture::Shear
            } else {
                Rupture::Tension
            },
            position: [tp[k][1], tp[k][2], tp[k][3]],
        })
        .collect();
    l.index(n_spheres);
    let counts = r.u32s::<2>("link_counts", Some(n_spheres))?;
    for (k, [i, b]) in counts.into_iter().enumerate() {
        if i < l.initial[k] || b > i {
            return Err(r.error(format!(
                "link_counts row {k} is [{i}, {b}]: expected at least the {} links held and broken <= initial",
                l.initial[k]
            )));
        }
        l.initial[k] = i;
        l.broken[k] = b;
    }
    Ok(l)
}

/// Writes the state of `sim` to `path`.
pub fn write_checkpoint(sim: &Simulation, path: &Path) -> Result<()> {
    let scene = sim.to_scene();
    let mut w = Writer::default();
    // the beam links with their state under beam_ (beam_pairs: the scene's bars)
    write_spheres(&mut w, &scene.spheres, None);
    write_bonds(&mut w, "beam_", sim.de().beams());
    write_bonds(&mut w, "interface_", sim.de().interfaces());
    let (sp, wp) = sim.de().saved_contacts();
    write_contacts(&mut w, "contact_", &sp);
    write_contacts(&mut w, "wall_contact_", &wp);
    write_links(&mut w, sim.de().links());
    w.f64_rows("energy", &[sim.energy().to_row()]);
    let run = RunMeta {
        step: sim.step_count(),
        time: sim.time(),
        dt: sim.dt(),
        dt_crit: sim.dt_crit(),
        track_energy: sim.tracks_energy(),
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
    let mut scene = read_scene_parts(&r)?;
    scene.beams.clear(); // installed with their state below, not built again from t = 0
    let run: RunMeta = r.field("run")?;
    let contacts = (
        read_contacts(&r, "contact_")?,
        read_contacts(&r, "wall_contact_")?,
    );
    let links = read_links(&r, scene.spheres.len())?;
    let beams = read_bonds::<BeamLaw>(&r, "beam_", scene.spheres.len())?;
    let interfaces = read_bonds::<InterfaceLaw>(&r, "interface_", scene.spheres.len())?;
    let [e] = r.f64_rows::<14>("energy", Some(1))?[..] else {
        unreachable!("one row checked")
    };
    let energy = Energy::from_row(&e);
    let opts = SimOptions {
        dt: Some(run.dt),
        allow_unstable: true, // the run that wrote it already accepted its dt
        track_energy: run.track_energy,
        threads,
        create_links: false, // the saved links replace those of t = 0
        ..Default::default()
    };
    let mut sim = Simulation::new(scene, opts)?;
    sim.replace_bar_bonds(beams, interfaces)?;
    sim.restore(run.step, run.time, run.dt_crit, energy, contacts, links)?;
    Ok(sim)
}
