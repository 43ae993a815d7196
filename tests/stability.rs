//! Hard cases stay stable, or stop saying why: the critical time step followed as contacts
//! form (the adapt policy) or enforced (the stop policy), and the guards that stop a run
//! blowing up while its values stay finite (src/model/stability.rs); the small versions of the
//! stability suite (src/suite/stability.rs, `fracas stability --small`).

use crate::common::drop_into_box;
use fracas::scene::{DtPolicy, Scene};
use fracas::suite::stability::{cases, run, table, Size};
use fracas::{FracasError, SimOptions, Simulation};

/// What [`Simulation::step`] does, step by step through its parts (forces, tripwire, check,
/// advance), with the full estimate of dt_crit made after each step's forces (the stiffness
/// the step meets): the largest dt/dt_crit of the steps, the checks made, those tripped, and
/// the first step whose dt exceeded its dt_crit, if any.
struct Watched {
    worst: f64,
    checks: u64,
    trips: u64,
    first_unstable: Option<u64>,
}

fn watched(sim: &mut Simulation, steps: u64) -> Result<Watched, FracasError> {
    sim.set_checks_by_caller();
    let mut w = Watched {
        worst: 0.0,
        checks: 0,
        trips: 0,
        first_unstable: None,
    };
    for _ in 0..steps {
        sim.forces()?;
        let formed = sim.formed_dt_crit();
        let tripped = sim.tripwire(formed);
        if tripped || sim.check_due() {
            let (h, e) = (sim.health(), sim.energy());
            sim.check(&h, &e, tripped)?;
            w.checks += 1;
            w.trips += tripped as u64;
        }
        let crit = sim.health().dt_crit;
        w.worst = w.worst.max(sim.dt() / crit);
        if sim.dt() > crit && w.first_unstable.is_none() {
            w.first_unstable = Some(sim.step_count());
        }
        sim.advance()?;
    }
    Ok(w)
}

#[test]
fn the_adapted_time_step_stays_below_safety_times_dt_crit_at_every_step() {
    let mut sim = Simulation::new(drop_into_box(), SimOptions::default()).unwrap();
    let (dt0, crit0) = (sim.dt(), sim.dt_crit());
    assert_eq!(dt0, 0.5 * crit0, "starts at safety·dt_crit");
    let steps = 6000;
    let w = watched(&mut sim, steps).unwrap();
    let (c, walls) = sim.de().contact_count();
    println!(
        "dt {dt0:.4e} -> {:.4e} s, dt_crit {crit0:.4e} -> {:.4e} s, the steps' largest dt/dt_crit {:.6} (reported {:.6}), {} checks of which {} tripped by a contact formed, contacts {c} + {walls}",
        sim.dt(),
        sim.dt_crit(),
        w.worst,
        sim.worst_dt_ratio(),
        w.checks,
        w.trips
    );
    assert!(c > 512, "a heap formed: {c} contacts");
    assert!(
        sim.dt_crit() < 0.7 * crit0,
        "dt_crit fell as contacts formed"
    );
    assert!(w.trips > 0, "contacts formed between checks tripped some");
    assert!(w.worst <= 0.5, "every step kept dt ≤ 0.5·dt_crit: {}", w.worst);
    assert_eq!(
        sim.worst_dt_ratio(),
        w.worst,
        "the reported figure is the steps' largest"
    );
    assert!(sim.dt() >= 0.8 * 0.5 * sim.dt_crit(), "and within the band");
    // the parts make the same run as the steps
    let mut plain = Simulation::new(drop_into_box(), SimOptions::default()).unwrap();
    plain.run(steps).unwrap();
    let bits = |s: &Simulation| -> Vec<u64> {
        s.de().spheres.pos.iter().flatten().map(|x| x.to_bits()).collect()
    };
    assert_eq!(bits(&plain), bits(&sim));
    assert_eq!(plain.worst_dt_ratio(), sim.worst_dt_ratio());
}

/// The drop into the box at a given dt = `factor`·dt_crit (of t = 0).
fn at(factor: f64, allow_unstable: bool) -> Simulation {
    let sc = drop_into_box();
    let crit0 = Simulation::new(sc.clone(), SimOptions::default())
        .unwrap()
        .dt_crit();
    Simulation::new(
        sc,
        SimOptions {
            dt: Some(factor * crit0),
            allow_unstable,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn a_given_time_step_stops_with_a_named_error_when_contacts_make_it_unstable() {
    let mut sim = at(0.95, false);
    assert_eq!(sim.model().clock.policy, DtPolicy::Stop);
    let err = sim.run(6000).unwrap_err();
    println!("{err}");
    // the first step whose dt exceeds the dt_crit of its forces, the run carried past it
    let mut free = at(0.95, true);
    let first = watched(&mut free, 6000).unwrap().first_unstable;
    match err {
        FracasError::TimeStep { step, dt, dt_crit } => {
            assert!(
                step > 0 && Some(step) == first && dt > dt_crit,
                "{step} ({first:?}) {dt} {dt_crit}"
            )
        }
        e => panic!("expected a time-step error, got {e}"),
    }
}

/// The bouncing box of the issue: the same scene at k·dt_crit with unstable steps allowed.
fn unstable(factor: f64) -> (Result<(), FracasError>, u64) {
    let mut sim = at(factor, true);
    let r = sim.run(20_000);
    (r, sim.step_count())
}

#[test]
fn unstable_steps_allowed_still_stop_at_a_guard_naming_what_where_and_when() {
    for factor in [2.0, 4.0, 8.0] {
        let (r, steps) = unstable(factor);
        let err = r.expect_err("a blow-up is stopped");
        println!("{factor} dt_crit: stopped after {steps} steps: {err}");
        match &err {
            FracasError::Guard {
                guard,
                step,
                detail,
                ..
            } => {
                assert!(["energy", "speed", "overlap"].contains(&guard.as_str()));
                assert!(detail.contains("id "), "names the DE: {detail}");
                assert_eq!(*step, steps);
            }
            FracasError::Numeric { .. } => panic!("a guard must stop it before a NaN: {err}"),
            e => panic!("expected a guard error, got {e}"),
        }
    }
}

#[test]
fn a_normal_run_never_trips_a_guard() {
    // the drop into the box at the default time step (adapt), every guard on: impacts,
    // contacts forming and opening, a heap at rest
    let mut sim = Simulation::new(drop_into_box(), SimOptions::default()).unwrap();
    sim.run(6000).unwrap();
    let e = sim.energy();
    assert!(
        e.balance_error() < 1e-10,
        "balance with the switching booked: {:e}",
        e.balance_error()
    );
}

#[test]
fn the_stability_suite_passes_its_thresholds() {
    let out: Vec<_> = cases(Size::Small).iter().map(run).collect();
    println!("{}", table(&out));
    for o in &out {
        assert!(o.failures().is_empty(), "{}: {:?}", o.name, o.failures());
    }
    // the cases are what they say: the impacts break the blocks, free systems report their
    // momentum, the 0.9 case runs at its limit, the 2-rank run is compared
    let by = |k: usize| &out[k];
    let ranks = out.iter().position(|o| o.name.contains("on 2 ranks")).unwrap();
    for k in [0, 1, 2, 3, ranks] {
        assert!(
            by(k).broken.unwrap() > 0.1 && by(k).momentum.is_some(),
            "{}",
            by(k).name
        );
    }
    assert!(
        (by(5).dt_ratio - 1.0).abs() < 1e-9,
        "the 0.9 case runs at its limit, never above: {}",
        by(5).dt_ratio
    );
    assert_eq!(by(ranks).identical, Some(true));
    // the finite elements' cases: free, at 0.9 of dt_crit at the start and at least that
    // after (dt_crit follows the elements as they deform), below 1
    // (the bridged bar's too: its coupled dt_crit)
    let fe: Vec<&_> = out.iter().filter(|o| o.name.contains("0.9·dt_crit (stop")).collect();
    assert_eq!(fe.len(), 4);
    for o in fe {
        let r = o.dt_ratio;
        assert!(o.momentum.is_some() && r >= 0.9 - 1e-12 && r < 1.0, "{}: {r}", o.name);
    }
    // the crushed bars and tube: driven to the end of their crush, dt followed the shortening
    // elements down (the exact dt/dt_crit at every step within the limit: the failures above)
    let crushed: Vec<&_> = out.iter().filter(|o| o.name.contains("crushed at")).collect();
    assert_eq!(crushed.len(), 3);
    for o in crushed {
        let end = if o.name.contains("tube") { 0.4 * 0.12 / 235.0 } else { 4e-4 };
        let fell = o.dt_change.unwrap();
        assert!(o.time > end && fell < 0.8, "{}: t {:e} s, dt end/start {fell}", o.name, o.time);
    }
    // the contact's cases: the projectile on the DEs is a free system (its momentum checked)
    let projectile = out.iter().find(|o| o.name.contains("projectile")).unwrap();
    assert!(projectile.momentum.is_some(), "{}", projectile.name);
    // the bridged bar at 10 m/s: a free system whose links break
    let breaking = out.iter().find(|o| o.name.contains("bridged bar at 10 m/s")).unwrap();
    assert!(breaking.momentum.is_some() && breaking.broken.unwrap() > 0.1, "{}", breaking.name);
    // the cube driven to inversion and the bridged bar above its critical time step stop,
    // naming why (checked by their failures()); every other case runs to its end
    let stopping: Vec<&_> = out.iter().filter(|o| o.stops_with.is_some()).collect();
    assert!(stopping.len() == 2 && stopping.iter().all(|o| o.error.is_some()));
    assert!(out
        .iter()
        .filter(|o| o.stops_with.is_none())
        .all(|o| o.steps >= 600 && o.error.is_none()));
}

#[test]
fn bad_stability_settings_are_named_errors() {
    let named = |f: &dyn Fn(&mut Scene), field: &str| {
        let mut sc = drop_into_box();
        f(&mut sc);
        match Simulation::new(sc, SimOptions::default()) {
            Err(FracasError::Scene { field: got, .. }) => assert_eq!(got, field),
            Err(e) => panic!("{field}: {e}"),
            Ok(_) => panic!("{field}: accepted"),
        }
    };
    named(&|s| s.settings.guards.energy = 0.0, "guards.energy");
    named(&|s| s.settings.guards.speed = -1.0, "guards.speed");
    named(&|s| s.settings.guards.overlap = f64::NAN, "guards.overlap");
    named(&|s| s.settings.check_interval = 0, "check_interval");
    named(&|s| s.settings.dt_safety = Some(1.5), "dt_safety");
    assert!(matches!(
        DtPolicy::parse("shrink"),
        Err(FracasError::Scene { field, .. }) if field == "dt_policy"
    ));
    // infinity turns a guard off
    let mut sc = drop_into_box();
    sc.settings.guards.energy = f64::INFINITY;
    assert!(Simulation::new(sc, SimOptions::default()).is_ok());
}
