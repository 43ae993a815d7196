//! What the DEs tell a stability check ([`crate::system::Health`]): the fastest DE and the
//! deepest frictional contact (sphere–sphere or sphere–wall) among the rows counted, and the
//! speed scale of the scene (wave speeds of the materials, initial and imposed speeds).

use crate::core::vec3::{norm2, sub};
use crate::laws::Material;
use crate::state::spheres::{Spheres, Wall};
use crate::system::{Deepest, Fastest, Health};

/// Speed of the fastest material point of DE `i`: |v| + |ω|·r [m/s].
fn speed(s: &Spheres, i: usize) -> f64 {
    norm2(s.vel[i]).sqrt() + norm2(s.ang_vel[i]).sqrt() * s.radius[i]
}

/// The fastest of the `counted` DEs (None: all).
pub fn fastest(s: &Spheres, counted: Option<&[bool]>) -> Fastest {
    let mut best = Health::default();
    for i in (0..s.len()).filter(|&i| counted.is_none_or(|c| c[i])) {
        let f = Fastest {
            speed: speed(s, i),
            id: s.id[i],
            fe: false,
        };
        best = best.worse(Health {
            fastest: f,
            ..Health::default()
        });
    }
    best.fastest
}

/// The deepest contact among the candidate `pairs` and `wall_pairs` ([wall, row]) with a
/// counted DE (None: all), bonded pairs being absent from the candidates.
pub fn deepest(
    s: &Spheres,
    walls: &[Wall],
    pairs: &[[u32; 2]],
    wall_pairs: &[[u32; 2]],
    counted: Option<&[bool]>,
) -> Deepest {
    let counts = |i: usize| counted.is_none_or(|c| c[i]);
    let mut best = Health::default();
    let mut offer = |d: Deepest| {
        if d.fraction > 0.0 {
            best = best.worse(Health {
                deepest: d,
                ..Health::default()
            });
        }
    };
    for &[i, j] in pairs {
        let (i, j) = (i as usize, j as usize);
        if !(counts(i) || counts(j)) {
            continue;
        }
        let (ri, rj) = (s.radius[i], s.radius[j]);
        let un = ri + rj - norm2(sub(s.pos[j], s.pos[i])).sqrt();
        let (a, b) = if s.id[i] < s.id[j] { (i, j) } else { (j, i) };
        offer(Deepest {
            fraction: un / ri.min(rj),
            id: s.id[a],
            partner: s.id[b],
            wall: false,
        });
    }
    for &[w, i] in wall_pairs {
        let (wall, i) = (&walls[w as usize], i as usize);
        if !counts(i) {
            continue;
        }
        let r = s.radius[i];
        let un = r - (s.pos[i][wall.axis as usize] - wall.position).abs();
        offer(Deepest {
            fraction: un / r,
            id: s.id[i],
            partner: wall.id,
            wall: true,
        });
    }
    best.deepest
}

/// The fastest wave speed √(E/ρ) of the materials (E of their contact law) plus the fastest
/// DE and wall speeds now [m/s].
pub fn speed_scale(s: &Spheres, walls: &[Wall], mats: &[Material]) -> f64 {
    let wave = mats
        .iter()
        .map(|m| (m.as_frict().young / m.density()).sqrt())
        .fold(0.0, f64::max);
    let des = (0..s.len()).map(|i| speed(s, i)).fold(0.0, f64::max);
    let moving = walls.iter().map(|w| w.velocity.abs()).fold(0.0, f64::max);
    wave + des.max(moving)
}
