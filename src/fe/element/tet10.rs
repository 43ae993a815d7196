//! The 10-node tetrahedron (being written on its own branch; refused until then).
use super::{Solid, Work};
use crate::core::vec3::V3;
use crate::laws::solid::{PointState, Prepared};
/// The T10 element.
pub struct Tet10;
impl Solid for Tet10 {
    const NAME: &'static str = "tet10";
    const NODES: usize = 10;
    const POINTS: usize = 4;
    const VTK_CELL: u8 = 24;
    fn volume(_: &[V3]) -> Result<f64, &'static str> { Err("not available in this build") }
    fn lumped_masses(_: &[V3], _: f64, _: &mut [f64]) {}
    fn critical_dt(_: &[V3], _: &Prepared) -> f64 { f64::INFINITY }
    fn forces(_: &[V3], _: &[V3], _: f64, _: &Prepared, _: &mut [PointState], _: bool, _: &mut [V3]) -> Result<Work, &'static str> { Err("not available") }
}
