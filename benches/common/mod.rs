//! What the Rust benchmarks share: the concrete of the benchmark blocks, the bars' steel, the
//! suite's deterministic random draw, the process CPU time and medians.
#![allow(dead_code)]

use fracas::laws::concrete::ConcreteMat;
#[allow(unused_imports)]
pub use fracas::suite::scenes::lcg;

/// The concrete of `benches/cohesive_vs_yade.py` (the suite's concrete with interaction range
/// 1.2: the 12 nearest FCC neighbours are linked).
pub fn concrete() -> ConcreteMat {
    fracas::suite::scenes::concrete(1.2)
}

/// Reinforcing steel B500 (E 200 GPa, σy 500 MPa, Et = E/100, σr 620 MPa, εmax 5 %).
pub fn steel() -> fracas::laws::steel::SteelMat {
    fracas::laws::steel::SteelMat {
        name: "B500".into(),
        young: 200e9,
        poisson: 0.3,
        density: 7850.0,
        yield_stress: 500e6,
        tangent_modulus: 2e9,
        ultimate_stress: 620e6,
        rupture_strain: 0.05,
        friction_angle: 0.5,
    }
}

/// CPU time of this process (all threads), from /proc/self/stat (clock ticks of 10 ms) [s].
pub fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<f64> = after
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    // after the command name: state is not numeric, so utime, stime are fields 14, 15 → here 10, 11
    if f.len() > 12 {
        (f[10] + f[11]) / 100.0
    } else {
        f64::NAN
    }
}

/// Median (the upper one of an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    v[v.len() / 2]
}
