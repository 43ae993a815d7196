//! `fracas`: the command-line driver (`fracas --help`, `fracas run --help`).
//!
//! Errors are one line on stderr and a non-zero exit (2: usage, 1: anything else). Log
//! messages of the library go to stderr (`-v`: info, `-vv`: debug; `RUST_LOG` overrides);
//! on a terminal, a run shows a progress bar with its ETA.
//!
//! Built with the `mpi` feature, `mpirun -np N fracas run ...` (N > 1) splits the run over N
//! ranks ([`fracas::parallel::distributed`]): every rank reads the scene or checkpoint, rank 0
//! writes the outputs (VTK frames, checkpoints and `final.fracas`, gathered: a checkpoint
//! restarts with any number of ranks) and a per-rank table (owned DEs, ghosts, migrations,
//! bytes exchanged per step, load imbalance). The positions are those of the serial run, bit
//! for bit; `energy.csv` sums the ranks' accounts (the serial values to round-off).

use clap::{ArgAction, Args, Parser, Subcommand};
use fracas::io::container::{Kind, Reader};
use fracas::io::{checkpoint, scene_file, vtk::Series};
use fracas::pipeline::Pipeline;
use fracas::scene::DtPolicy;
use fracas::{FracasError, SimOptions, Simulation};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Discrete/finite element simulation of impacts on reinforced-concrete structures.
#[derive(Parser)]
#[command(name = "fracas", version, propagate_version = true)]
struct Cli {
    /// More log output on stderr (-v: info, -vv: debug); RUST_LOG overrides.
    #[arg(short, long, action = ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scene or checkpoint; print its stages (with the rule that admits or leaves
    /// out each one) and dt/dt_crit.
    Check {
        /// Scene or checkpoint file (.fracas).
        file: PathBuf,
        #[command(flatten)]
        step: StepArgs,
    },
    /// Run a scene (or continue a checkpoint), writing VTK frames, energy.csv, checkpoints and
    /// final.fracas into the output directory.
    Run(RunArgs),
    /// Run the stability suite (hard cases: impacts, stiffness and radius ratios, dt near
    /// dt_crit, a long undamped run, 2 ranks) and print its table; exit status 1 if a case
    /// misses a threshold.
    Stability {
        /// The small versions (seconds each) instead of the full ones (minutes in all).
        #[arg(long)]
        small: bool,
        /// Also write the table (Markdown) to this file.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Only the cases whose name contains this text (case-sensitive).
        #[arg(long, value_name = "TEXT")]
        only: Option<String>,
    },
}

#[derive(Args)]
struct RunArgs {
    /// Scene file (.fracas).
    #[arg(required_unless_present = "restart", conflicts_with = "restart")]
    scene: Option<PathBuf>,
    /// Continue the run saved in this checkpoint (with any rank count).
    #[arg(long, value_name = "CHECKPOINT")]
    restart: Option<PathBuf>,
    /// Steps to make.
    #[arg(long)]
    steps: u64,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Steps between VTK frames and energy.csv rows, at least 1 (default: steps/10).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    vtk_every: Option<u64>,
    /// Steps between checkpoints (0: only final.fracas).
    #[arg(long, value_name = "K", default_value_t = 0)]
    checkpoint_every: u64,
    /// Threads (per rank under MPI; default: all cores).
    #[arg(long, value_name = "T")]
    threads: Option<usize>,
    #[command(flatten)]
    step: StepArgs,
    /// Do not track the energy terms.
    #[arg(long, conflicts_with = "restart")]
    no_energy: bool,
}

/// How the time step is chosen and checked (a checkpoint keeps its own dt and policy).
#[derive(Args)]
struct StepArgs {
    /// Time step [s] (default: the scene's, else dt_safety x dt_crit).
    #[arg(long, conflicts_with = "restart")]
    dt: Option<f64>,
    /// Fraction of dt_crit taken without --dt and kept by the adapt policy (default: the
    /// scene's, else 0.5).
    #[arg(long, value_name = "S", conflicts_with = "restart")]
    dt_safety: Option<f64>,
    /// What a new estimate of dt_crit does: adapt dt, or stop with an error when dt exceeds
    /// dt_crit (default: the scene's, else adapt without --dt, stop with it).
    #[arg(long, value_name = "POLICY", value_parser = ["adapt", "stop"], conflicts_with = "restart")]
    dt_policy: Option<String>,
    /// Accept dt > dt_crit (the guards against blow-ups stay on).
    #[arg(long)]
    allow_unstable: bool,
}

impl StepArgs {
    fn options(&self) -> Result<SimOptions, FracasError> {
        Ok(SimOptions {
            dt: self.dt,
            dt_safety: self.dt_safety,
            dt_policy: self.dt_policy.as_deref().map(DtPolicy::parse).transpose()?,
            allow_unstable: self.allow_unstable,
            ..Default::default()
        })
    }
}

impl RunArgs {
    fn vtk_every(&self) -> u64 {
        self.vtk_every.unwrap_or((self.steps / 10).max(1)).max(1)
    }
}

/// A simulation from a scene or checkpoint file (whichever `path` holds); a checkpoint keeps
/// its dt and policy (`opts.allow_unstable` applies to it too).
fn open(path: &Path, opts: SimOptions) -> Result<Simulation, FracasError> {
    if Reader::open(path)?.kind == Kind::Checkpoint {
        let mut sim = checkpoint::read_checkpoint(path, opts.threads)?;
        sim.set_allow_unstable(opts.allow_unstable);
        return Ok(sim);
    }
    Simulation::new(scene_file::load_scene(path)?, opts)
}

fn build(a: &RunArgs) -> Result<Simulation, FracasError> {
    let opts = SimOptions {
        track_energy: !a.no_energy,
        threads: a.threads,
        ..a.step.options()?
    };
    match (&a.restart, &a.scene) {
        (Some(ck), _) => open(ck, opts),
        (None, Some(sc)) => open(sc, opts),
        (None, None) => unreachable!("clap requires SCENE or --restart"),
    }
}

fn summary(sim: &Simulation) -> String {
    let de = sim.de();
    let (c, w) = de.contact_count();
    let stages: Vec<&str> = sim
        .pipeline()
        .stages
        .iter()
        .map(|s| s.stage.name())
        .collect();
    let l = de.links();
    format!(
        "DEs: {}  walls: {}  materials: {}  contacts: {} + {} with walls  cohesive links: {} intact of {} ({:.2} per DE)\n\
         gravity: {:?} m/s2  damping: {}\n\
         dt = {:.6e} s  dt_crit = {:.6e} s  dt/dt_crit = {:.4}  (dt policy: {}, safety {}, checked every {} steps)\n\
         stages (+ called for by the scene, - not):\n{}\
         pipeline: {}",
        de.spheres.len(),
        de.walls.len(),
        de.materials().len(),
        c,
        w,
        l.intact,
        l.len(),
        2.0 * l.len() as f64 / de.spheres.len().max(1) as f64,
        sim.settings().gravity,
        sim.settings().damping,
        sim.dt(),
        sim.dt_crit(),
        sim.dt() / sim.dt_crit(),
        sim.model().clock.policy.name(),
        sim.model().clock.safety(),
        sim.settings().check_interval,
        Pipeline::explain(&sim.model().facts()),
        stages.join(" -> ")
    )
}

/// Header of `energy.csv`, units in the names: the time step and dt_crit at the last
/// estimate, the energy terms, the work of the pair forces and the contact switching energy
/// ([`fracas::Energy`]), the balance error absolute (invariant − initial − switching, J) and
/// relative to the largest term.
const ENERGY_HEADER: &str =
    "step,time_s,dt_s,dt_crit_s,kinetic_trans_J,kinetic_rot_J,elastic_J,friction_J,fracture_J,plastic_J,hourglass_J,contact_J,damping_J,gravity_work_J,imposed_work_J,pair_work_J,switching_J,balance_error_J,balance_error_rel\n";

/// One row of `energy.csv`: the state of `s` (a rank's local simulation has the run's clock)
/// with the energy accounts `e` (the run's).
fn energy_line(s: &Simulation, e: &fracas::Energy) -> String {
    format!(
        "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
        s.step_count(),
        s.time(),
        s.dt(),
        s.dt_crit(),
        e.kinetic_trans,
        e.kinetic_rot,
        e.elastic,
        e.friction,
        e.fracture,
        e.plastic,
        e.hourglass,
        e.contact,
        e.damping,
        e.gravity_work,
        e.imposed_work,
        e.pair_work,
        e.switching(),
        e.balance_absolute(),
        e.balance_error()
    )
}

/// A progress bar on stderr with the ETA (hidden when stderr is not a terminal).
fn progress(steps: u64) -> ProgressBar {
    let bar = ProgressBar::new(steps);
    bar.set_style(
        ProgressStyle::with_template(
            "[{bar:30}] {percent:>3}%  step {pos}/{len}  elapsed {elapsed}  ETA {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a.max(1)
    } else {
        gcd(b, a % b)
    }
}

fn run(a: &RunArgs) -> Result<(), FracasError> {
    let (steps, out) = (a.steps, &a.out);
    let mut sim = build(a)?;
    println!("{}", summary(&sim));
    let mut series = Series::new(out)?;
    let energy_path = out.join("energy.csv");
    let mut energy_csv = String::from(ENERGY_HEADER);
    let (vtk_every, ck_every) = (a.vtk_every(), a.checkpoint_every);
    let first = sim.step_count();
    series.write_frame(&sim)?;
    let bar = progress(steps);
    // the callback's period: every frame, checkpoint and (on a terminal) 1/200 of the run
    let mut every = gcd(vtk_every, ck_every);
    if !bar.is_hidden() {
        every = gcd(every, (steps / 200).max(1));
    }
    let t0 = Instant::now();
    let result = sim.run_with(steps, every, |s| {
        let done = s.step_count() - first;
        if done % vtk_every == 0 || done == steps {
            series.write_frame(s)?;
            energy_csv.push_str(&energy_line(s, &s.energy()));
            std::fs::write(&energy_path, &energy_csv)
                .map_err(|e| FracasError::io(&energy_path, e))?;
        }
        if ck_every > 0 && done % ck_every == 0 {
            checkpoint::write_checkpoint(
                s,
                &out.join(format!("checkpoint_{:09}.fracas", s.step_count())),
            )?;
        }
        bar.set_position(done);
        Ok(())
    });
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    if let Err(e) = result {
        let dump = out.join("failed_state.fracas");
        let _ = checkpoint::write_checkpoint(&sim, &dump);
        eprintln!(
            "fracas: output so far in {} ({} VTK frames); state at failure in {}",
            out.display(),
            series.frames(),
            dump.display()
        );
        return Err(e);
    }
    let last = out.join("final.fracas");
    checkpoint::write_checkpoint(&sim, &last)?;
    let de_steps = sim.model().points() as f64 * steps as f64;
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
            "energy [J]: kinetic {:.6e} + {:.6e} rot, elastic {:.6e}, friction {:.6e}, fracture {:.6e}, plastic {:.6e}, hourglass {:.6e}, contact {:.6e}, damping {:.6e}, gravity work {:.6e}, imposed work {:.6e}, contact switching {:.6e}; balance error {:.3e} J ({:.3e} of the largest term, {:.6e} J)",
            e.kinetic_trans, e.kinetic_rot, e.elastic, e.friction, e.fracture, e.plastic, e.hourglass, e.contact, e.damping, e.gravity_work, e.imposed_work, e.switching(), e.balance_absolute(), e.balance_error(), e.scale()
        );
    }
    println!(
        "dt = {:.6e} s, dt_crit = {:.6e} s at the last estimate (dt/dt_crit = {:.4}; the largest of the run's steps {:.4}, at the checks and at every contact formed)",
        sim.dt(),
        sim.dt_crit(),
        sim.dt() / sim.dt_crit(),
        sim.worst_dt_ratio()
    );
    println!(
        "output: {} ({} VTK frames, final checkpoint {})",
        out.display(),
        series.frames(),
        last.display()
    );
    Ok(())
}

/// Writes the one-line error (in one write, so that a launcher relaying several processes'
/// output keeps it whole); returns the exit code 1.
fn report(e: &FracasError) -> i32 {
    let _ = std::io::stderr().write_all(format!("fracas: error: {e}\n").as_bytes());
    1
}

/// Parses the command line; a usage error is printed as `fracas: error: …` with the usage and
/// exits with 2 (help and version print and exit 0).
fn parse() -> Cli {
    Cli::try_parse().unwrap_or_else(|e| {
        use clap::error::ErrorKind;
        if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
            e.exit()
        }
        let text = e.render().to_string();
        let text = text.strip_prefix("error: ").unwrap_or(&text);
        let _ = std::io::stderr().write_all(format!("fracas: error: {text}").as_bytes());
        std::process::exit(2)
    })
}

fn main() {
    let cli = parse();
    let level = ["warn", "info", "debug"][cli.verbose.min(2) as usize];
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(level)).init();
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
            eprintln!("fracas: error: started on {n} MPI ranks, but this binary was built without MPI (cargo build --release --features cli,mpi)");
            std::process::exit(1);
        }
    }
    let result = match &cli.command {
        Command::Check { file, step } => step.options().and_then(|o| open(file, o)).map(|sim| {
            println!("{}", summary(&sim));
            println!("scene OK: {}", file.display());
        }),
        #[cfg(feature = "mpi")]
        Command::Run(a)
            if comm
                .as_ref()
                .is_some_and(|c| fracas::parallel::Comm::size(c) > 1) =>
        {
            let comm = comm.expect("checked");
            let rank0 = fracas::parallel::Comm::rank(&comm) == 0;
            let r = distributed::run(a, &comm);
            // every rank has the same outcome: rank 0 says it, and the others wait until it has
            // (exiting first would let mpirun kill rank 0 before it writes)
            let code = match (&r, rank0) {
                (Ok(()), _) => 0,
                (Err(e), true) => report(e),
                (Err(_), false) => 1,
            };
            let _ = fracas::parallel::Comm::all_gather(&comm, vec![]);
            drop(comm); // MPI_Finalize
            std::process::exit(code)
        }
        Command::Run(a) => run(a),
        Command::Stability { small, out, only } => {
            stability(*small, out.as_deref(), only.as_deref())
        }
    };
    if let Err(e) = result {
        std::process::exit(report(&e));
    }
}

/// `fracas stability`: every case (or those whose name contains `only`) in turn, its row
/// printed as it ends, then the table.
fn stability(small: bool, out: Option<&Path>, only: Option<&str>) -> fracas::Result<()> {
    use fracas::suite::stability::{cases, run, table, Size};
    let size = if small { Size::Small } else { Size::Full };
    let chosen: Vec<_> = cases(size)
        .into_iter()
        .filter(|c| only.is_none_or(|t| c.name.contains(t)))
        .collect();
    if chosen.is_empty() {
        return Err(FracasError::format(
            "stability --only",
            format!("no case's name contains {:?}", only.unwrap_or_default()),
        ));
    }
    let mut outcomes = vec![];
    for case in chosen {
        eprintln!("running: {} ({} steps)", case.name, case.steps);
        let o = run(&case);
        eprint!(
            "{}",
            table(std::slice::from_ref(&o))
                .lines()
                .last()
                .unwrap_or_default()
        );
        eprintln!();
        outcomes.push(o);
    }
    let t = table(&outcomes);
    println!("{t}");
    if let Some(path) = out {
        std::fs::write(path, &t).map_err(|e| FracasError::io(path, e))?;
    }
    let failed: Vec<&str> = outcomes
        .iter()
        .filter(|o| !o.failures().is_empty())
        .map(|o| o.name.as_str())
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(FracasError::format(
            "stability suite",
            format!(
                "{} case(s) missed a threshold: {}",
                failed.len(),
                failed.join("; ")
            ),
        ))
    }
}

#[cfg(feature = "mpi")]
mod distributed {
    use super::{build, energy_line, summary, RunArgs, ENERGY_HEADER};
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

    pub fn run(a: &RunArgs, comm: &MpiComm) -> Result<(), FracasError> {
        let (steps, out) = (a.steps, &a.out);
        let global = build(a)?;
        let rank0 = comm.rank() == 0;
        let size = comm.size();
        if rank0 {
            println!("{}", summary(&global));
        }
        let n = global.model().points();
        let opts = SimOptions {
            threads: a.threads,
            track_energy: global.tracks_energy(),
            ..Default::default()
        };
        let mut d = Distributed::new(&global, comm, opts)?;
        // production runs rebalance on the measured compute time (the cuts vary, not the bits)
        d.set_rebalance(Rebalance {
            measure: Imbalance::Time,
            ..Rebalance::default()
        });
        drop(global);
        let (vtk_every, ck_every) = (a.vtk_every(), a.checkpoint_every);
        // VTK: one piece per rank and frame, joined by rank 0's .pvtu files
        let mut series = Series::new(out)?;
        // energies (collective), written by rank 0 to energy.csv as the serial run does
        let energy_path = out.join("energy.csv");
        let mut energy_csv = String::from(ENERGY_HEADER);
        let track = d.local().tracks_energy();
        let mut frame =
            |d: &Distributed<&MpiComm>, series: &mut Series| -> Result<(), FracasError> {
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
                        energy_csv.push_str(&energy_line(d.local(), &e));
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
        let bar = if rank0 {
            super::progress(steps)
        } else {
            indicatif::ProgressBar::hidden()
        };
        let t0 = Instant::now();
        let mut stepping = 0.0;
        for k in 1..=steps {
            let ts = Instant::now();
            let r = d.step();
            stepping += ts.elapsed().as_secs_f64();
            if let Err(e) = r {
                bar.finish_and_clear();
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
                return Err(e);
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
            bar.set_position(k);
        }
        bar.finish_and_clear();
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
                "dt = {:.6e} s, dt_crit = {:.6e} s at the last estimate (the largest dt/dt_crit of the run's steps {:.4}, at the checks and at every contact formed)",
                d.local().dt(),
                d.local().dt_crit(),
                d.worst_dt_ratio()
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
