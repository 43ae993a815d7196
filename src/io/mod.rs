//! Files: the container format ([`container`]), scene files ([`scene_file`]), checkpoints
//! ([`checkpoint`]), VTK output for ParaView ([`vtk`]) and gmsh meshes ([`msh`]).

pub mod checkpoint;
pub mod container;
pub mod msh;
pub mod scene_file;
pub mod vtk;
