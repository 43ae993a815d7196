//! `fracas`: the command-line driver.
//!
//! ```text
//! fracas check SCENE [--dt DT] [--allow-unstable]
//! fracas run SCENE --steps N --out DIR [--vtk-every K] [--checkpoint-every K]
//!            [--threads T] [--dt DT] [--allow-unstable] [--no-energy]
//! fracas run --restart CHECKPOINT --steps N --out DIR [...]
//! ```
//! Errors are one line on stderr and a non-zero exit (2: usage, 1: anything else).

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
    let (c, w) = sim.contact_count();
    let stages: Vec<&str> = sim
        .pipeline()
        .stages
        .iter()
        .map(|s| s.stage.name())
        .collect();
    let l = sim.links();
    format!(
        "DEs: {}  walls: {}  materials: {}  contacts: {} + {} with walls  cohesive links: {} intact of {} ({:.2} per DE)\n\
         gravity: {:?} m/s2  damping: {}\n\
         dt = {:.6e} s  dt_crit = {:.6e} s  dt/dt_crit = {:.4}\n\
         pipeline: {}",
        sim.spheres.len(),
        sim.walls.len(),
        sim.materials().len(),
        c,
        w,
        l.intact,
        l.len(),
        2.0 * l.len() as f64 / sim.spheres.len().max(1) as f64,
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

fn energy_line(sim: &Simulation) -> String {
    let e = sim.energy();
    format!(
        "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
        sim.step_count(),
        sim.time(),
        e.kinetic_trans,
        e.kinetic_rot,
        e.elastic,
        e.friction,
        e.damping,
        e.gravity_work,
        e.imposed_work,
        e.balance_error()
    )
}

fn run(a: &Args) -> Result<(), Failure> {
    let steps = a
        .steps
        .ok_or_else(|| Failure::Usage("run needs --steps N".into()))?;
    let out = a
        .out
        .clone()
        .ok_or_else(|| Failure::Usage("run needs --out DIR".into()))?;
    let mut sim = build(a)?;
    println!("{}", summary(&sim));
    let mut series = Series::new(&out)?;
    let energy_path = out.join("energy.csv");
    let mut energy_csv = String::from(
        "step,time,kinetic_trans,kinetic_rot,elastic,friction,damping,gravity_work,imposed_work,balance_error\n",
    );
    let vtk_every = a.vtk_every.unwrap_or((steps / 10).max(1));
    let ck_every = a.checkpoint_every.unwrap_or(0);
    let first = sim.step_count();
    series.write(&sim)?;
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
            series.write(s)?;
            energy_csv.push_str(&energy_line(s));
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
    let de_steps = (sim.spheres.len() as f64) * steps as f64;
    println!("{}", sim.pipeline().report(de_steps));
    let e = sim.energy();
    println!(
        "ran {steps} steps in {wall:.3} s ({:.4} us per DE-step), t = {:.6e} s, neighbour builds: {}",
        1e6 * wall / de_steps.max(1.0),
        sim.time(),
        sim.neighbour_builds()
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
    let mut it = std::env::args().skip(1);
    let cmd = it.next();
    let result = match cmd.as_deref() {
        Some("check") => parse_args(it).and_then(|a| check(&a)),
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
    match result {
        Ok(()) => {}
        Err(Failure::Usage(m)) => {
            eprintln!("fracas: error: {m}\n{USAGE}");
            std::process::exit(2);
        }
        Err(Failure::Run(e)) => {
            eprintln!("fracas: error: {e}");
            std::process::exit(1);
        }
    }
}
