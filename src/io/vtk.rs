//! VTK output for ParaView: one `.vtu` (XML UnstructuredGrid, raw appended binary) per frame
//! for the DEs — points at the centres, one vertex cell each, point data `radius` [m],
//! `velocity` [m/s], `angular_velocity` [rad/s], `force` [N], `id`, `damage` (when links
//! exist), `steel_stress` (when bars exist: the axial stress of the DE's most stressed beam
//! link, tension positive [Pa]) — and one for the contact
//! network — lines between the centres of bodies in contact, cell data `normal_force` [N] —
//! indexed by `des.pvd` and `contacts.pvd`. A distributed run writes one piece per rank and
//! frame (`des_STEP_RANK.vtu`: the rank's own DEs) joined by `des_STEP.pvtu` (likewise the
//! contacts), which the `.pvd` index. The `.pvd` files are rewritten (atomically) after
//! every frame, so a run stopped at any point leaves a readable series.

use crate::core::error::{FracasError, Result};
use crate::core::vec3::{dot, V3};
use crate::simulation::Simulation;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A growing VTK time series in a directory.
#[derive(Debug)]
pub struct Series {
    dir: PathBuf,
    frames: Vec<(f64, String, String)>,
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

/// The optional point-data arrays of the DE files (every piece of a distributed frame must
/// have the same).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fields {
    /// `damage` (the scene has cohesive links).
    pub damage: bool,
    /// `steel_stress` (the scene has bars).
    pub steel: bool,
}

impl Fields {
    /// What a (serial) simulation has.
    pub fn of(sim: &Simulation) -> Fields {
        Fields {
            damage: !sim.links().is_empty(),
            steel: !sim.beams().is_empty(),
        }
    }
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

    /// Writes one frame of `sim` and updates the `.pvd` indexes.
    pub fn write(&mut self, sim: &Simulation) -> Result<()> {
        let step = sim.step_count();
        let rows: Vec<usize> = (0..sim.spheres.len()).collect();
        let des = format!("des_{step:09}.vtu");
        let contacts = format!("contacts_{step:09}.vtu");
        self.write_des(sim, &rows, &des, Fields::of(sim))?;
        self.write_contacts(sim, &rows, &contacts)?;
        self.frames.push((sim.time(), des, contacts));
        self.write_pvd()
    }

    /// Writes this rank's piece of a frame of a distributed run: its own DEs (`rows` of the
    /// local simulation) and the contacts whose first DE is one of them, as
    /// `des_STEP_RANK.vtu` and `contacts_STEP_RANK.vtu`; rank 0 also writes the `.pvtu` that
    /// join the `ranks` pieces and updates the `.pvd` indexes. Every rank calls it, with the same
    /// `fields` (what the scene has, on any rank).
    pub fn write_piece(
        &mut self,
        sim: &Simulation,
        rows: &[usize],
        rank: usize,
        ranks: usize,
        fields: Fields,
    ) -> Result<()> {
        let step = sim.step_count();
        let piece = |kind: &str, r: usize| format!("{kind}_{step:09}_{r}.vtu");
        let pd = self.write_des(sim, rows, &piece("des", rank), fields)?;
        let cd = self.write_contacts(sim, rows, &piece("contacts", rank))?;
        let des = format!("des_{step:09}.pvtu");
        let contacts = format!("contacts_{step:09}.pvtu");
        if rank == 0 {
            let pieces = |kind: &str| (0..ranks).map(|r| piece(kind, r)).collect::<Vec<_>>();
            write_pvtu(&self.dir.join(&des), &pd, "", &pieces("des"))?;
            write_pvtu(&self.dir.join(&contacts), "", &cd, &pieces("contacts"))?;
        }
        self.frames.push((sim.time(), des, contacts));
        if rank == 0 {
            self.write_pvd()?;
        }
        Ok(())
    }

    /// The DE file of `rows`; returns its point-data array declarations.
    fn write_des(
        &self,
        sim: &Simulation,
        rows: &[usize],
        name: &str,
        fields: Fields,
    ) -> Result<String> {
        let s = &sim.spheres;
        let pick = |a: &[V3]| rows.iter().map(|&i| a[i]).collect::<Vec<V3>>();
        let mut pd = Appended::new();
        pd.array(
            "Float64",
            "radius",
            1,
            f64_bytes(rows.iter().map(|&i| s.radius[i])),
        );
        pd.array("Float64", "velocity", 3, v3_bytes(&pick(&s.vel)));
        pd.array(
            "Float64",
            "angular_velocity",
            3,
            v3_bytes(&pick(&s.ang_vel)),
        );
        pd.array("Float64", "force", 3, v3_bytes(&pick(&sim.force)));
        pd.array(
            "UInt64",
            "id",
            1,
            rows.iter().flat_map(|&i| s.id[i].to_le_bytes()).collect(),
        );
        if fields.damage {
            let dmg = sim.damage();
            pd.array(
                "Float64",
                "damage",
                1,
                f64_bytes(rows.iter().map(|&i| dmg[i])),
            );
        }
        if fields.steel {
            let mut stress = vec![0.0f64; s.len()];
            let b = sim.beams();
            for (&[i, j], st) in b.pairs.iter().zip(&b.state) {
                for k in [i as usize, j as usize] {
                    if st.stress.abs() > stress[k].abs() {
                        stress[k] = st.stress;
                    }
                }
            }
            pd.array(
                "Float64",
                "steel_stress",
                1,
                f64_bytes(rows.iter().map(|&i| stress[i])),
            );
        }
        let decl = pd.xml.clone();
        let conn: Vec<i64> = (0..rows.len() as i64).collect();
        write_vtu(
            &self.dir.join(name),
            &pick(&s.pos),
            &conn,
            1,
            1,
            pd,
            Appended::new(),
        )?;
        Ok(decl)
    }

    /// The contact network of the pairs in force whose first DE is in `rows` (its points are
    /// all the DEs of `sim`); returns its cell-data array declarations.
    fn write_contacts(&self, sim: &Simulation, rows: &[usize], name: &str) -> Result<String> {
        let s = &sim.spheres;
        let mut first = vec![false; s.len()];
        for &i in rows {
            first[i] = true;
        }
        let (sp, _) = sim.saved_contacts();
        let mut lines = Vec::with_capacity(2 * sp.len());
        let mut fnorm = Vec::with_capacity(sp.len());
        for ([i, j], h) in sp.iter().filter(|(p, _)| first[p[0] as usize]) {
            let (i, j) = (*i as usize, *j as usize);
            let d = crate::core::vec3::sub(s.pos[j], s.pos[i]);
            let un = s.radius[i] + s.radius[j] - dot(d, d).sqrt();
            lines.extend([i as i64, j as i64]);
            fnorm.push(h.kn * un.max(0.0));
        }
        let mut cd = Appended::new();
        cd.array("Float64", "normal_force", 1, f64_bytes(fnorm.into_iter()));
        let decl = cd.xml.clone();
        write_vtu(
            &self.dir.join(name),
            &s.pos,
            &lines,
            2,
            3,
            Appended::new(),
            cd,
        )?;
        Ok(decl)
    }

    fn write_pvd(&self) -> Result<()> {
        for (name, pick) in [("des.pvd", 0), ("contacts.pvd", 1)] {
            let mut x = String::from(
                "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
            );
            for (t, d, c) in &self.frames {
                let f = if pick == 0 { d } else { c };
                let _ = writeln!(
                    x,
                    r#"<DataSet timestep="{t:e}" group="" part="0" file="{f}"/>"#
                );
            }
            x.push_str("</Collection>\n</VTKFile>\n");
            let path = self.dir.join(name);
            let tmp = self.dir.join(format!(".{name}.partial"));
            std::fs::write(&tmp, x).map_err(|e| FracasError::io(&tmp, e))?;
            std::fs::rename(&tmp, &path).map_err(|e| FracasError::io(&path, e))?;
        }
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames.len()
    }
}
