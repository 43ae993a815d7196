//! VTK output for ParaView: every subsystem hands its output as pieces
//! ([`crate::system::Piece`]: points, cells, point and cell fields; the DEs give `des` and
//! `contacts`, see [`crate::de::DeSystem`]'s `output`), and each piece becomes one `.vtu` (XML
//! UnstructuredGrid, raw appended binary) per frame, `SERIES_STEP.vtu`, indexed by
//! `SERIES.pvd`. A distributed run writes one piece per rank and frame (`SERIES_STEP_RANK.vtu`:
//! the rank's own points) joined by `SERIES_STEP.pvtu`, which the `.pvd` index. The `.pvd`
//! files are rewritten (atomically) after every frame, so a run stopped at any point leaves a
//! readable series.

use crate::core::error::{FracasError, Result};
use crate::core::vec3::V3;
use crate::simulation::Simulation;
use crate::system::{Field, Piece, Values};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A growing VTK time series in a directory: per series name, the (time, file) of each frame.
#[derive(Debug)]
pub struct Series {
    dir: PathBuf,
    frames: Vec<(&'static str, Vec<(f64, String)>)>,
}

struct Appended {
    xml: String,
    data: Vec<u8>,
}

impl Appended {
    fn new() -> Self {
        Appended {
            xml: String::new(),
            data: Vec::new(),
        }
    }
    fn array(&mut self, vtk_type: &str, name: &str, comps: usize, bytes: Vec<u8>) {
        let _ = writeln!(
            self.xml,
            r#"<DataArray type="{vtk_type}" Name="{name}" NumberOfComponents="{comps}" format="appended" offset="{}"/>"#,
            self.data.len()
        );
        self.data
            .extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        self.data.extend_from_slice(&bytes);
    }
}

fn f64_bytes(it: impl Iterator<Item = f64>) -> Vec<u8> {
    it.flat_map(|x| x.to_le_bytes()).collect()
}

fn v3_bytes(a: &[V3]) -> Vec<u8> {
    f64_bytes(a.iter().flat_map(|v| v.iter().copied()))
}

/// Writes a .vtu whose cells all have `per_cell` points, listed in `conn`.
fn write_vtu(
    path: &Path,
    points: &[V3],
    conn: &[i64],
    per_cell: usize,
    cell_type: u8,
    point_data: Appended,
    cell_data: Appended,
) -> Result<()> {
    let ncells = conn.len() / per_cell;
    let mut a = Appended::new();
    let mut xml = String::new();
    let _ = writeln!(xml, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        xml,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    );
    let _ = writeln!(
        xml,
        r#"<UnstructuredGrid><Piece NumberOfPoints="{}" NumberOfCells="{}">"#,
        points.len(),
        ncells
    );
    // point and cell data first (their offsets are relative to the shared appended block)
    let base = 0usize;
    let shift = |xml: &str, by: usize| -> String {
        xml.lines()
            .map(|l| {
                if let Some(p) = l.find("offset=\"") {
                    let rest = &l[p + 8..];
                    let q = rest.find('"').expect("offset closes");
                    let off: usize = rest[..q].parse().expect("offset is a number");
                    format!("{}offset=\"{}\"{}\n", &l[..p], off + by, &rest[q + 1..])
                } else {
                    format!("{l}\n")
                }
            })
            .collect()
    };
    let _ = write!(
        xml,
        "<PointData>\n{}</PointData>\n",
        shift(&point_data.xml, base)
    );
    a.data.extend_from_slice(&point_data.data);
    let _ = write!(
        xml,
        "<CellData>\n{}</CellData>\n",
        shift(&cell_data.xml, a.data.len())
    );
    a.data.extend_from_slice(&cell_data.data);
    let mut geo = Appended::new();
    geo.array("Float64", "Points", 3, v3_bytes(points));
    let _ = write!(
        xml,
        "<Points>\n{}</Points>\n",
        shift(&geo.xml, a.data.len())
    );
    a.data.extend_from_slice(&geo.data);
    let offsets: Vec<u8> = (1..=ncells as i64)
        .flat_map(|c| (c * per_cell as i64).to_le_bytes())
        .collect();
    let mut topo = Appended::new();
    topo.array(
        "Int64",
        "connectivity",
        1,
        conn.iter().flat_map(|x| x.to_le_bytes()).collect(),
    );
    topo.array("Int64", "offsets", 1, offsets);
    topo.array("UInt8", "types", 1, vec![cell_type; ncells]);
    let _ = write!(xml, "<Cells>\n{}</Cells>\n", shift(&topo.xml, a.data.len()));
    a.data.extend_from_slice(&topo.data);
    let _ = write!(
        xml,
        "</Piece></UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_"
    );
    let mut out = xml.into_bytes();
    out.extend_from_slice(&a.data);
    out.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    std::fs::write(path, out).map_err(|e| FracasError::io(path, e))
}

/// The `.pvtu` joining `pieces` with the given point- and cell-data declarations (those of
/// the pieces' `DataArray`s).
fn write_pvtu(path: &Path, point_decl: &str, cell_decl: &str, pieces: &[String]) -> Result<()> {
    let p = |decl: &str| -> String {
        decl.lines()
            .map(|l| {
                let l = l.replace("<DataArray", "<PDataArray");
                match l.find(" format=") {
                    Some(k) => format!("{}/>\n", &l[..k]),
                    None => format!("{l}\n"),
                }
            })
            .collect()
    };
    let mut x = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PUnstructuredGrid GhostLevel=\"0\">\n",
    );
    let _ = write!(
        x,
        "<PPointData>\n{}</PPointData>\n<PCellData>\n{}</PCellData>\n",
        p(point_decl),
        p(cell_decl)
    );
    x.push_str("<PPoints>\n<PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n</PPoints>\n");
    for s in pieces {
        let _ = writeln!(x, r#"<Piece Source="{s}"/>"#);
    }
    x.push_str("</PUnstructuredGrid>\n</VTKFile>\n");
    std::fs::write(path, x).map_err(|e| FracasError::io(path, e))
}

/// The appended arrays of `fields`.
fn arrays(fields: &[Field]) -> Appended {
    let mut a = Appended::new();
    for f in fields {
        match &f.values {
            Values::Scalar(v) => a.array("Float64", f.name, 1, f64_bytes(v.iter().copied())),
            Values::Vector(v) => a.array("Float64", f.name, 3, v3_bytes(v)),
            Values::Id(v) => a.array(
                "UInt64",
                f.name,
                1,
                v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            ),
        }
    }
    a
}

impl Series {
    /// A series writing into `dir` (created if missing).
    pub fn new(dir: &Path) -> Result<Series> {
        std::fs::create_dir_all(dir).map_err(|e| FracasError::io(dir, e))?;
        Ok(Series {
            dir: dir.to_path_buf(),
            frames: Vec::new(),
        })
    }

    /// Writes one frame of `pieces` at `step`, `time` [s] and updates the `.pvd` indexes.
    pub fn write(&mut self, step: u64, time: f64, pieces: &[Piece]) -> Result<()> {
        for p in pieces {
            let name = format!("{}_{step:09}.vtu", p.series);
            self.write_piece_file(p, &name)?;
            self.add_frame(p.series, time, name);
        }
        self.write_pvd()
    }

    /// Writes one frame of every subsystem of `sim`.
    pub fn write_frame(&mut self, sim: &Simulation) -> Result<()> {
        self.write(sim.step_count(), sim.time(), &sim.output(None))
    }

    /// Writes this rank's pieces of a frame of a distributed run (each subsystem's piece of its
    /// own points), as `SERIES_STEP_RANK.vtu`; rank 0 also writes the `.pvtu` that join the
    /// `ranks` pieces and updates the `.pvd` indexes. Every rank calls it, with pieces of the
    /// same series and fields.
    pub fn write_ranks(
        &mut self,
        step: u64,
        time: f64,
        pieces: &[Piece],
        rank: usize,
        ranks: usize,
    ) -> Result<()> {
        for p in pieces {
            let file = |r: usize| format!("{}_{step:09}_{r}.vtu", p.series);
            let (pd, cd) = self.write_piece_file(p, &file(rank))?;
            let joined = format!("{}_{step:09}.pvtu", p.series);
            if rank == 0 {
                let all: Vec<String> = (0..ranks).map(file).collect();
                write_pvtu(&self.dir.join(&joined), &pd, &cd, &all)?;
            }
            self.add_frame(p.series, time, joined);
        }
        if rank == 0 {
            self.write_pvd()?;
        }
        Ok(())
    }

    fn add_frame(&mut self, series: &'static str, time: f64, file: String) {
        match self.frames.iter_mut().find(|(s, _)| *s == series) {
            Some((_, f)) => f.push((time, file)),
            None => self.frames.push((series, vec![(time, file)])),
        }
    }

    /// Writes one piece; returns its point- and cell-data array declarations.
    fn write_piece_file(&self, p: &Piece, name: &str) -> Result<(String, String)> {
        let (pd, cd) = (arrays(&p.point_fields), arrays(&p.cell_fields));
        let decl = (pd.xml.clone(), cd.xml.clone());
        write_vtu(
            &self.dir.join(name),
            &p.points,
            &p.cells,
            p.per_cell,
            p.cell_type,
            pd,
            cd,
        )?;
        Ok(decl)
    }

    fn write_pvd(&self) -> Result<()> {
        for (series, frames) in &self.frames {
            let mut x = String::from(
                "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
            );
            for (t, f) in frames {
                let _ = writeln!(
                    x,
                    r#"<DataSet timestep="{t:e}" group="" part="0" file="{f}"/>"#
                );
            }
            x.push_str("</Collection>\n</VTKFile>\n");
            let name = format!("{series}.pvd");
            let path = self.dir.join(&name);
            let tmp = self.dir.join(format!(".{name}.partial"));
            std::fs::write(&tmp, x).map_err(|e| FracasError::io(&tmp, e))?;
            std::fs::rename(&tmp, &path).map_err(|e| FracasError::io(&path, e))?;
        }
        Ok(())
    }

    /// Frames written so far (of the series with the most).
    pub fn frames(&self) -> usize {
        self.frames.iter().map(|(_, f)| f.len()).max().unwrap_or(0)
    }
}
