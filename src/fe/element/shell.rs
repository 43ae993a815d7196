//! Shells (being written on their own branch; refused until then).
use super::{Shell, ShellProps, ShellState, Work};
use crate::core::vec3::V3;
use crate::laws::solid::{PointState, Prepared};
/// BLT quad.
pub struct Blt4;
/// C0 triangle.
pub struct C0Tri;
macro_rules! placeholder { ($t:ty, $n:expr, $name:expr, $c:expr) => {
impl Shell for $t {
    const NAME: &'static str = $name;
    const NODES: usize = $n;
    const VTK_CELL: u8 = $c;
    fn area(_: &[V3]) -> Result<f64, &'static str> { Err("not available in this build") }
    fn lumped_masses(_: &[V3], _: f64, _: &ShellProps, _: &mut [f64], _: &mut [f64]) {}
    fn critical_dt(_: &[V3], _: &Prepared, _: &ShellProps) -> f64 { f64::INFINITY }
    fn forces(_: &[V3], _: &[V3], _: &[V3], _: f64, _: &Prepared, _: &ShellProps, _: &mut [PointState], _: &mut ShellState, _: bool, _: &mut [V3], _: &mut [V3]) -> Result<Work, &'static str> { Err("not available") }
}}}
placeholder!(Blt4, 4, "shell4", 9);
placeholder!(C0Tri, 3, "shell3", 5);
