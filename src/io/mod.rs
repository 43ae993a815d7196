//! Files: the container format ([`container`]), scene files ([`scene_file`]), checkpoints
//! ([`checkpoint`]) and VTK output for ParaView ([`vtk`]).

pub mod checkpoint;
pub mod container;
pub mod scene_file;
pub mod vtk;
