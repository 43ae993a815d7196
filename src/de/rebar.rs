//! The bonds of the bars, made once at t = 0 from the scene: the beam links along each bar
//! ([`crate::laws::steel`]) and the steel–concrete interface links around it
//! ([`crate::laws::interface`]).

use crate::core::vec3::{dot, norm2, scale, sub, V3};
use crate::de::bonds::Bonds;
use crate::laws::interface::{
    InterfaceBond, InterfaceBondState, InterfaceLaw, InterfaceParams, InterfaceState,
};
use crate::laws::steel::{BeamLaw, BeamParams, BeamState};
use crate::laws::Material;
use crate::neighbour::NeighbourList;
use crate::scene::InterfaceSpec;
use crate::state::spheres::Spheres;

/// The beam links of the scene's bars (rows validated by [`crate::scene::Scene::validate`]): constants of the
/// pair's steel, bar radius the smaller of the two DEs', length the centre distance at t = 0.
pub fn beam_links(s: &Spheres, mats: &[Material], beams: &[[u32; 2]]) -> Bonds<BeamLaw> {
    let mut pairs: Vec<[u32; 2]> = beams.iter().map(|&[a, b]| [a.min(b), a.max(b)]).collect();
    pairs.sort_unstable();
    let mut store = Bonds::default();
    for [i, j] in pairs {
        let (iu, ju) = (i as usize, j as usize);
        let Material::Steel(m) = &mats[s.material[iu] as usize] else {
            unreachable!("validated: beam links join steel DEs");
        };
        let l0 = norm2(sub(s.pos[ju], s.pos[iu])).sqrt();
        let p = BeamParams::new(
            m.young,
            m.poisson,
            s.radius[iu].min(s.radius[ju]),
            l0,
            m.yield_stress,
            m.tangent_modulus,
            m.ultimate_stress,
            m.rupture_strain,
        );
        store.push([i, j], p, BeamState::default());
    }
    store.index(s.len());
    store
}

/// The interface links of the scene's bars: a steel DE of a bar and a concrete DE whose
/// materials have an [`InterfaceSpec`], with centre distance ≤ range·(Rs + Rc) and the
/// concrete centre outside the bar's cylinder (radial distance to the bar axis > Rs; DEs
/// beyond a bar's end only touch it by contact). A steel DE's lateral surface π·2Rs·L (L half
/// the length of its beam links) is shared equally among its links. The bar axis at a DE is
/// the direction between its two bar neighbours (or to its one); lone steel DEs (no bar) get
/// no interface links.
pub fn interface_links(
    s: &Spheres,
    mats: &[Material],
    beams: &Bonds<BeamLaw>,
    specs: &[InterfaceSpec],
) -> Bonds<InterfaceLaw> {
    let mut store = Bonds::default();
    let n = s.len();
    if specs.is_empty() || beams.is_empty() {
        store.index(n);
        return store;
    }
    // bar neighbours and lengths of each steel DE
    let mut nb: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut length = vec![0.0; n];
    for (k, &[i, j]) in beams.pairs.iter().enumerate() {
        let (i, j) = (i as usize, j as usize);
        nb[i].push(j);
        nb[j].push(i);
        length[i] += 0.5 * beams.params[k].l0;
        length[j] += 0.5 * beams.params[k].l0;
    }
    let axis = |i: usize| -> Option<V3> {
        let d = match nb[i][..] {
            [] => return None,
            [a] => sub(s.pos[a], s.pos[i]),
            [a, b, ..] => sub(s.pos[b], s.pos[a]),
        };
        Some(scale(d, 1.0 / norm2(d).sqrt()))
    };
    let spec = |ms: u32, mc: u32| specs.iter().find(|x| x.steel == ms && x.concrete == mc);
    let range = specs.iter().map(|x| x.law.range).fold(1.0, f64::max);
    let mut nl = NeighbourList::new(0.0, range);
    nl.build(&s.pos, &s.radius, &[]);
    let is_steel = |i: usize| matches!(mats[s.material[i] as usize], Material::Steel(_));
    let is_concrete = |i: usize| matches!(mats[s.material[i] as usize], Material::Concrete(_));
    // candidate links: (pair, steel row, radial distance, axis, law)
    let mut found = Vec::new();
    for &[i, j] in &nl.pairs {
        let (iu, ju) = (i as usize, j as usize);
        let (st, co) = if is_steel(iu) && is_concrete(ju) {
            (iu, ju)
        } else if is_steel(ju) && is_concrete(iu) {
            (ju, iu)
        } else {
            continue;
        };
        let (Some(sp), Some(a)) = (spec(s.material[st], s.material[co]), axis(st)) else {
            continue;
        };
        let dx = sub(s.pos[co], s.pos[st]);
        let d = norm2(dx).sqrt();
        let z = dot(dx, a);
        let dr = (d * d - z * z).max(0.0).sqrt();
        if d > sp.law.range * (s.radius[st] + s.radius[co]) || dr <= s.radius[st] {
            continue;
        }
        found.push(([i, j], st, dr, a, &sp.law));
    }
    let mut count = vec![0u32; n];
    for f in &found {
        count[f.1] += 1;
    }
    for ([i, j], st, dr, a, law) in found {
        let area = std::f64::consts::PI * 2.0 * s.radius[st] * length[st] / count[st] as f64;
        let p = InterfaceParams::new(law, area, dr);
        let bond = InterfaceBond {
            law: p,
            steel_first: st == i as usize,
        };
        let state = InterfaceBondState {
            law: InterfaceState::new(&p),
            axis: a,
        };
        store.push([i, j], bond, state);
    }
    store.index(n);
    store
}
