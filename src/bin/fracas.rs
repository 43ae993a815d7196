//! `fracas`: the command-line driver.
//!
//! ```text
//! fracas check SCENE [--dt DT] [--allow-unstable]
//! fracas run SCENE --steps N --out DIR [--vtk-every K] [--checkpoint-every K]
//!            [--threads T] [--dt DT] [--allow-unstable] [--no-energy]
//! fracas run --restart CHECKPOINT --steps N --out DIR [...]
//! ```
//! Errors are one line on stderr and a non-zero exit (2: usage, 1: anything else).
//!
//! Built with the `mpi` feature, `mpirun -np N fracas run ...` (N > 1) splits the run over N
//! ranks ([`fracas::parallel::distributed`]): every rank reads the scene or checkpoint, rank 0
//! writes the outputs (VTK frames, checkpoints and `final.fracas`, gathered: a checkpoint
//! restarts with any number of ranks) and a per-rank table (owned DEs, ghosts, migrations,
//! bytes exchanged per step, load imbalance). The positions are those of the serial run, bit
//! for bit; `energy.csv` sums the ranks' accounts (the serial values to round-off).

use fracas::io::{checkpoint, scene_file, vtk::Series};
use fracas::{FracasError, SimOptions, Simulation};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

const USAGE: &str = "usage:
  fracas check SCENE [--dt DT] [--allow-unstable]
  fracas run SCENE --steps N --out DIR [--vtk-every K] [--checkpoint-every K]
             [--threads T] [--dt DT] [--allow-unstable] [--no-energy]
  fracas run --restart CHECKPOINT --steps N --out DIR [same options]";

enum Failure {
    Usage(String),
    Run(FracasError),
}

impl From<FracasError> for Failure {
    fn from(e: FracasError) -> Self {
        Failure::Run(e)
    }
}

#[derive(Default)]
struct Args {
    scene: Option<PathBuf>,
    restart: Option<PathBuf>,
    out: Option<PathBuf>,
    steps: Option<u64>,
    vtk_every: Option<u64>,
    checkpoint_every: Option<u64>,
    threads: Option<usize>,
    dt: Option<f64>,
    allow_unstable: bool,
    no_energy: bool,
}

fn parse<T: std::str::FromStr>(flag: &str, v: Option<String>) -> Result<T, Failure> {
    let v = v.ok_or_else(|| Failure::Usage(format!("{flag} needs a value")))?;
    v.parse()
        .map_err(|_| Failure::Usage(format!("{flag}: cannot read '{v}'")))
}

fn parse_args(mut it: impl Iterator<Item = String>) -> Result<Args, Failure> {
    let mut a = Args::default();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--restart" => a.restart = Some(parse("--restart", it.next())?),
            "--out" => a.out = Some(parse("--out", it.next())?),
            "--steps" => a.steps = Some(parse("--steps", it.next())?),
            "--vtk-every" => a.vtk_every = Some(parse("--vtk-every", it.next())?),
            "--checkpoint-every" => {
                a.checkpoint_every = Some(parse("--checkpoint-every", it.next())?)
            }
            "--threads" => a.threads = Some(parse("--threads", it.next())?),
            "--dt" => a.dt = Some(parse("--dt", it.next())?),
            "--allow-unstable" => a.allow_unstable = true,
            "--no-energy" => a.no_energy = true,
            s if s.starts_with("--") => return Err(Failure::Usage(format!("unknown option {s}"))),
            s if a.scene.is_none() => a.scene = Some(PathBuf::from(s)),
            s => return Err(Failure::Usage(format!("unexpected argument {s}"))),
        }
    }
    Ok(a)
}

fn summary(sim: &Simulation) -> String {
    let (c, w) = sim.de().contact_count();
    let stages: Vec<&str> = sim
        .pipeline()
        .stages
        .iter()
        .map(|s| s.stage.name())
        .collect();
    let l = sim.de().links();
    format!(
        "DEs: {}  walls: {}  materials: {}  contacts: {} + {} with walls  cohesive links: {} intact of {} ({:.2} per DE)\n\
         gravity: {:?} m/s2  damping: {}\n\
         dt = {:.6e} s  dt_crit = {:.6e} s  dt/dt_crit = {:.4}\n\
         pipeline: {}",
        sim.de().spheres.len(),
        sim.de().walls.len(),
        sim.de().materials().len(),
        c,
        w,
        l.intact,
        l.len(),
        2.0 * l.len() as f64 / sim.de().spheres.len().max(1) as f64,
        sim.settings().gravity,
        sim.settings().damping,
        sim.dt(),
        sim.dt_crit(),
        sim.dt() / sim.dt_crit(),
        stages.join(" -> ")
    )
}

fn build(a: &Args) -> Result<Simulation, Failure> {
    if let Some(ckpt) = &a.restart {
        if a.scene.is_some() {
            return Err(Failure::Usage(
                "give either SCENE or --restart CHECKPOINT, not both".into(),
            ));
        }
        if a.dt.is_some() || a.no_energy || a.allow_unstable {
            return Err(Failure::Usage(
                "--dt, --no-energy and --allow-unstable cannot change a restart: it continues the same run".into(),
            ));
        }
        return Ok(checkpoint::read_checkpoint(ckpt, a.threads)?);
    }
    let path = a
        .scene
        .as_ref()
        .ok_or_else(|| Failure::Usage("no SCENE given".into()))?;
    let scene = scene_file::load_scene(path)?;
    let opts = SimOptions {
        dt: a.dt,
        allow_unstable: a.allow_unstable,
        track_energy: !a.no_energy,
        threads: a.threads,
        ..Default::default()
    };
    Ok(Simulation::new(scene, opts)?)
}

struct Progress {
    tty: bool,
    start: Instant,
    total: u64,
    last: Instant,
}

impl Progress {
    fn show(&mut self, done: u64) {
        if !self.tty || (self.last.elapsed().as_secs_f64() < 0.2 && done < self.total) {
            return;
        }
        self.last = Instant::now();
        let f = done as f64 / self.total.max(1) as f64;
        let el = self.start.elapsed().as_secs_f64();
        let eta = if done > 0 { el * (1.0 - f) / f } else { 0.0 };
        let w = 30;
        let fill = (f * w as f64) as usize;
        eprint!(
            "\r[{}{}] {:5.1}%  step {done}/{}  elapsed {el:.0} s  ETA {eta:.0} s ",
            "=".repeat(fill),
            " ".repeat(w - fill),
            100.0 * f,
            self.total
        );
        if done >= self.total {
            eprintln!();
        }
        let _ = std::io::stderr().flush();
    }
}

/// Header of `energy.csv` (energies in J, time in s).
const ENERGY_HEADER: &str =
    "step,time,kinetic_trans,kinetic_rot,elastic,friction,fracture,plastic,damping,gravity_work,imposed_work,balance_error\n";

/// One row of `energy.csv`.
fn energy_line(step: u64, time: f64, e: &fracas::Energy) -> String {
    format!(
        "{step},{time:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
        e.kinetic_trans,
        e.kinetic_rot,
        e.elastic,
        e.friction,
        e.fracture,
        e.plastic,
        e.damping,
        e.gravity_work,
        e.imposed_work,
        e.balance_error()
    )
}

/// The `--steps` and `--out` a run needs.
fn steps_and_out(a: &Args) -> Result<(u64, PathBuf), Failure> {
    let steps = a
        .steps
        .ok_or_else(|| Failure::Usage("run needs --steps N".into()))?;
    let out = a
        .out
        .clone()
        .ok_or_else(|| Failure::Usage("run needs --out DIR".into()))?;
    Ok((steps, out))
}

fn run(a: &Args) -> Result<(), Failure> {
    let (steps, out) = steps_and_out(a)?;
    let mut sim = build(a)?;
    println!("{}", summary(&sim));
    let mut series = Series::new(&out)?;
    let energy_path = out.join("energy.csv");
    let mut energy_csv = String::from(ENERGY_HEADER);
    let vtk_every = a.vtk_every.unwrap_or((steps / 10).max(1));
    let ck_every = a.checkpoint_every.unwrap_or(0);
    let first = sim.step_count();
    series.write_frame(&sim)?;
    let mut progress = Progress {
        tty: std::io::stderr().is_terminal(),
        start: Instant::now(),
        total: steps,
        last: Instant::now(),
    };
    let every = if progress.tty {
        vtk_every.min((steps / 200).max(1))
    } else {
        vtk_every
    };
    let every = if ck_every > 0 {
        gcd(every, ck_every)
    } else {
        every
    };
    let every = gcd(every, vtk_every);
    let t0 = Instant::now();
    let result = sim.run_with(steps, every, |s| {
        let done = s.step_count() - first;
        if done % vtk_every == 0 || done == steps {
            series.write_frame(s)?;
            energy_csv.push_str(&energy_line(s.step_count(), s.time(), &s.energy()));
            std::fs::write(&energy_path, &energy_csv)
                .map_err(|e| FracasError::io(&energy_path, e))?;
        }
        if ck_every > 0 && done % ck_every == 0 {
            checkpoint::write_checkpoint(
                s,
                &out.join(format!("checkpoint_{:09}.fracas", s.step_count())),
            )?;
        }
        progress.show(done);
        Ok(())
    });
    let wall = t0.elapsed().as_secs_f64();
    if let Err(e) = result {
        if progress.tty {
            eprintln!();
        }
        let dump = out.join("failed_state.fracas");
        let _ = checkpoint::write_checkpoint(&sim, &dump);
        eprintln!(
            "fracas: output so far in {} ({} VTK frames); state at failure in {}",
            out.display(),
            series.frames(),
            dump.display()
        );
        return Err(e.into());
    }
    let last = out.join("final.fracas");
    checkpoint::write_checkpoint(&sim, &last)?;
    let de_steps = (sim.de().spheres.len() as f64) * steps as f64;
    println!("{}", sim.pipeline().report(de_steps));
    let e = sim.energy();
    println!(
        "ran {steps} steps in {wall:.3} s ({:.4} us per DE-step), t = {:.6e} s, neighbour builds: {}",
        1e6 * wall / de_steps.max(1.0),
        sim.time(),
        sim.de().neighbour_builds()
    );
    if sim.tracks_energy() {
        println!(
            "energy [J]: kinetic {:.6e} + {:.6e} rot, elastic {:.6e}, friction {:.6e}, damping {:.6e}, gravity work {:.6e}, imposed work {:.6e}; balance error {:.3e}",
            e.kinetic_trans, e.kinetic_rot, e.elastic, e.friction, e.damping, e.gravity_work, e.imposed_work, e.balance_error()
        );
    }
    println!(
        "output: {} ({} VTK frames, final checkpoint {})",
        out.display(),
        series.frames(),
        last.display()
    );
    Ok(())
}

/// Writes the one-line error (in one write, so that a launcher relaying several processes'
/// output keeps it whole); returns the exit code: 2 for usage, 1 otherwise.
fn report(f: &Failure) -> i32 {
    let (line, code) = match f {
        Failure::Usage(m) => (format!("fracas: error: {m}\n{USAGE}\n"), 2),
        Failure::Run(e) => (format!("fracas: error: {e}\n"), 1),
    };
    let _ = std::io::stderr().write_all(line.as_bytes());
    code
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a.max(1)
    } else {
        gcd(b, a % b)
    }
}

fn check(a: &Args) -> Result<(), Failure> {
    let sim = build(a)?;
    println!("{}", summary(&sim));
    println!(
        "scene OK: {}",
        a.scene
            .as_deref()
            .or(a.restart.as_deref())
            .unwrap_or(Path::new("?"))
            .display()
    );
    Ok(())
}

fn main() {
    // MPI only under a launcher (mpirun sets these), so that plain runs need no MPI start-up
    #[cfg(feature = "mpi")]
    let comm = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
        .then(fracas::parallel::mpi::MpiComm::init)
        .flatten();
    // a binary without MPI started by mpirun would run N serial copies: refuse
    #[cfg(not(feature = "mpi"))]
    if let Some(n) = std::env::var("OMPI_COMM_WORLD_SIZE")
        .ok()
        .or(std::env::var("PMI_SIZE").ok())
    {
        if n.trim() != "1" {
            eprintln!("fracas: error: started on {n} MPI ranks, but this binary was built without MPI (cargo build --release --features mpi)");
            std::process::exit(1);
        }
    }
    let mut it = std::env::args().skip(1);
    let cmd = it.next();
    let result = match cmd.as_deref() {
        Some("check") => parse_args(it).and_then(|a| check(&a)),
        #[cfg(feature = "mpi")]
        Some("run")
            if comm
                .as_ref()
                .is_some_and(|c| fracas::parallel::Comm::size(c) > 1) =>
        {
            let comm = comm.expect("checked");
            let rank0 = fracas::parallel::Comm::rank(&comm) == 0;
            let r = parse_args(it).and_then(|a| distributed::run(&a, &comm));
            // every rank has the same outcome: rank 0 says it, and the others wait until it has
            // (exiting first would let mpirun kill rank 0 before it writes)
            let code = match (&r, rank0) {
                (Ok(()), _) => 0,
                (Err(f), true) => report(f),
                (Err(Failure::Usage(_)), false) => 2,
                (Err(Failure::Run(_)), false) => 1,
            };
            let _ = fracas::parallel::Comm::all_gather(&comm, vec![]);
            drop(comm); // MPI_Finalize
            std::process::exit(code)
        }
        Some("run") => parse_args(it).and_then(|a| run(&a)),
        Some("--version") | Some("-V") => {
            println!("fracas {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
        Some("help") | Some("--help") | Some("-h") => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(Failure::Usage(format!("unknown command {other}"))),
        None => Err(Failure::Usage("no command given".into())),
    };
    if let Err(f) = result {
        std::process::exit(report(&f));
    }
}

#[cfg(feature = "mpi")]
mod distributed {
    use super::{build, energy_line, summary, Args, Failure, ENERGY_HEADER};
    use fracas::io::{checkpoint, vtk::Series};
    use fracas::parallel::distributed::{Distributed, Imbalance, Rebalance};
    use fracas::parallel::mpi::MpiComm;
    use fracas::parallel::Comm;
    use fracas::{FracasError, SimOptions};
    use std::time::Instant;

    /// Rank 0's writes: a failure there stops every rank (the others would wait forever).
    fn on_rank0(d: &Distributed<&MpiComm>, what: impl FnOnce() -> Result<(), FracasError>) {
        if let Err(e) = what() {
            eprintln!("fracas: error: {e}");
            d.comm().abort(1);
        }
    }

    pub fn run(a: &Args, comm: &MpiComm) -> Result<(), Failure> {
        let (steps, out) = super::steps_and_out(a)?;
        let global = build(a)?;
        let rank0 = comm.rank() == 0;
        let size = comm.size();
        if rank0 {
            println!("{}", summary(&global));
        }
        let n = global.de().spheres.len();
        let opts = SimOptions {
            threads: a.threads,
            track_energy: !a.no_energy,
            ..Default::default()
        };
        let mut d = Distributed::new(&global, comm, opts)?;
        // production runs rebalance on the measured compute time (the cuts vary, not the bits)
        d.set_rebalance(Rebalance {
            measure: Imbalance::Time,
            ..Rebalance::default()
        });
        drop(global);
        let vtk_every = a.vtk_every.unwrap_or((steps / 10).max(1));
        let ck_every = a.checkpoint_every.unwrap_or(0);
        // VTK: one piece per rank and frame, joined by rank 0's .pvtu files
        let mut series = Series::new(&out)?;
        // energies (collective), written by rank 0 to energy.csv as the serial run does
        let energy_path = out.join("energy.csv");
        let mut energy_csv = String::from(ENERGY_HEADER);
        let track = !a.no_energy;
        let mut frame = |d: &Distributed<&MpiComm>, series: &mut Series| -> Result<(), Failure> {
            let sim = d.local();
            let r = series.write_ranks(
                sim.step_count(),
                sim.time(),
                &sim.output(Some(&d.owned_rows())),
                d.comm().rank(),
                d.comm().size(),
            );
            d.agree(r)?;
            if track {
                let e = d.energy();
                if d.comm().rank() == 0 {
                    energy_csv.push_str(&energy_line(d.local().step_count(), d.local().time(), &e));
                    on_rank0(d, || {
                        std::fs::write(&energy_path, &energy_csv)
                            .map_err(|e| FracasError::io(&energy_path, e))
                    });
                }
            }
            Ok(())
        };
        frame(&d, &mut series)?;
        let first = d.local().step_count();
        let t0 = Instant::now();
        let mut stepping = 0.0;
        for k in 1..=steps {
            let ts = Instant::now();
            let r = d.step();
            stepping += ts.elapsed().as_secs_f64();
            if let Err(e) = r {
                // every rank has the same error: gather what there is, for a look
                let dump = out.join("failed_state.fracas");
                match d.gather_simulation() {
                    Ok(Some(sim)) => on_rank0(&d, || checkpoint::write_checkpoint(&sim, &dump)),
                    Ok(None) => {}
                    Err(g) => eprintln!("fracas: the state at failure could not be gathered: {g}"),
                }
                if rank0 {
                    eprintln!(
                        "fracas: output so far in {}; state at failure in {}",
                        out.display(),
                        dump.display()
                    );
                }
                return Err(e.into());
            }
            if k % vtk_every == 0 || k == steps {
                frame(&d, &mut series)?;
            }
            if ck_every > 0 && k % ck_every == 0 {
                if let Some(sim) = d.gather_simulation()? {
                    let path = out.join(format!("checkpoint_{:09}.fracas", sim.step_count()));
                    on_rank0(&d, || checkpoint::write_checkpoint(&sim, &path));
                }
            }
        }
        let wall = t0.elapsed().as_secs_f64();
        let last = out.join("final.fracas");
        if let Some(sim) = d.gather_simulation()? {
            on_rank0(&d, || checkpoint::write_checkpoint(&sim, &last));
        }
        // per-rank statistics, gathered
        let st = d.stats();
        let line = format!(
            "{:>4} {:>9} {:>8} {:>9} {:>9} {:>14.0} {:>13.3e} {:>9.3e} {:>10.3}",
            d.comm().rank(),
            st.owned,
            st.ghosts,
            st.decompositions,
            st.migrated_in,
            st.ghost_bytes as f64 / steps.max(1) as f64,
            st.decomposition_bytes as f64,
            st.halo,
            st.compute_seconds
        );
        let lines = d.comm().all_gather(line.into_bytes());
        let imbalance = d.imbalance();
        if rank0 {
            println!(
                "rank    owned   ghosts  decomps  migrated  ghost B/step  decomp bytes      halo  compute s"
            );
            for l in &lines {
                println!("{}", String::from_utf8_lossy(l));
            }
            let de_steps = n as f64 * steps as f64;
            println!(
                "ran {steps} steps on {size} ranks in {wall:.3} s, {stepping:.3} s of steps ({:.4} us per DE-step), t = {:.6e} s (from step {first}); load max/mean {imbalance:.3} (compute time {:.3} at the last decomposition), {} repartitions{}",
                1e6 * stepping / de_steps.max(1.0),
                d.local().time(),
                st.time_imbalance,
                st.repartitions,
                if st.repartitions > 0 { format!(" (the last one to {:.3})", st.imbalance_after_repartition) } else { String::new() }
            );
            println!(
                "output: {} (final checkpoint {})",
                out.display(),
                last.display()
            );
        }
        Ok(())
    }
}
