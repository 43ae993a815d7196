//! gmsh meshes (MSH 4.1, ASCII or binary), read with the `mshio` crate: the nodes, the element
//! blocks (gmsh element type, the geometric entity they mesh and that entity's physical groups)
//! and the physical groups' names (`$PhysicalNames`, always ASCII, which `mshio` skips: read
//! here). The FE subsystem maps physical groups to parts (element type, material, shell
//! thickness) and to node and face sets; connectivity is given as 0-based node indices.

use crate::core::error::{FracasError, Result};
use crate::core::vec3::V3;
use std::collections::HashMap;
use std::path::Path;

/// A gmsh physical group's name.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalName {
    /// Dimension of the group (0 points, 1 curves, 2 surfaces, 3 volumes).
    pub dim: u8,
    /// Its tag.
    pub tag: i32,
    /// Its name.
    pub name: String,
}

/// Elements of one gmsh type meshing one geometric entity.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// Dimension of the entity.
    pub dim: u8,
    /// Tag of the entity.
    pub entity: i32,
    /// Physical groups the entity belongs to.
    pub physical: Vec<i32>,
    /// gmsh element type (2 triangle, 3 quadrangle, 4 tetrahedron, 11 10-node tetrahedron, …).
    pub gmsh_type: u8,
    /// Nodes per element.
    pub nodes_per_element: usize,
    /// gmsh element tags.
    pub tags: Vec<u64>,
    /// Node indices (into [`Mesh::nodes`]), `nodes_per_element` per element.
    pub connectivity: Vec<u32>,
}

/// A mesh as a gmsh file holds it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Node coordinates [m].
    pub nodes: Vec<V3>,
    /// gmsh node tags, one per node.
    pub node_tags: Vec<u64>,
    /// Element blocks, in file order.
    pub blocks: Vec<Block>,
    /// Names of the physical groups.
    pub physical_names: Vec<PhysicalName>,
}

/// Reads the gmsh file at `path`.
pub fn read_msh(path: &Path) -> Result<Mesh> {
    let bytes = std::fs::read(path).map_err(|e| FracasError::io(path, e))?;
    parse_msh(&bytes, &path.display().to_string())
}

/// Parses the bytes of a gmsh MSH 4.1 file; `name` names it in errors.
pub fn parse_msh(bytes: &[u8], name: &str) -> Result<Mesh> {
    let bad = |why: String| FracasError::format(name.to_string(), why);
    let file =
        mshio::parse_msh_bytes(bytes).map_err(|e| bad(format!("not a gmsh MSH 4.1 mesh: {e}")))?;
    let data = file.data;
    let mut mesh = Mesh {
        physical_names: physical_names(bytes).map_err(bad)?,
        ..Mesh::default()
    };
    let mut index: HashMap<u64, u32> = HashMap::new();
    // dense tags (min..=max, no gaps): mshio keeps no map, the tags follow the file order
    let first_tag = data.nodes.as_ref().map_or(1, |n| n.min_node_tag);
    for block in data.nodes.iter().flat_map(|n| &n.node_blocks) {
        let tags: Vec<u64> = match &block.node_tags {
            Some(map) => {
                let mut t = vec![0; block.nodes.len()];
                for (&tag, &k) in map {
                    t[k] = tag;
                }
                t
            }
            None => Vec::new(),
        };
        for (k, node) in block.nodes.iter().enumerate() {
            let tag = tags
                .get(k)
                .copied()
                .unwrap_or(first_tag + mesh.node_tags.len() as u64);
            if index.insert(tag, mesh.nodes.len() as u32).is_some() {
                return Err(bad(format!("node tag {tag} appears twice")));
            }
            mesh.node_tags.push(tag);
            mesh.nodes.push([node.x, node.y, node.z]);
        }
    }
    let mut physical: HashMap<(i32, i32), Vec<i32>> = HashMap::new();
    if let Some(e) = &data.entities {
        let groups = e
            .points
            .iter()
            .map(|p| ((0, p.tag), &p.physical_tags))
            .chain(e.curves.iter().map(|c| ((1, c.tag), &c.physical_tags)))
            .chain(e.surfaces.iter().map(|s| ((2, s.tag), &s.physical_tags)))
            .chain(e.volumes.iter().map(|v| ((3, v.tag), &v.physical_tags)));
        for (key, tags) in groups {
            physical.insert(key, tags.clone());
        }
    }
    for block in data.elements.iter().flat_map(|e| &e.element_blocks) {
        let gmsh_type = block.element_type as u8;
        let per = block.element_type.nodes().map_err(|_| {
            bad(format!(
                "element type {gmsh_type} (gmsh) has no fixed node count"
            ))
        })?;
        let mut b = Block {
            dim: block.entity_dim as u8,
            entity: block.entity_tag,
            physical: physical
                .get(&(block.entity_dim, block.entity_tag))
                .cloned()
                .unwrap_or_default(),
            gmsh_type,
            nodes_per_element: per,
            tags: Vec::with_capacity(block.elements.len()),
            connectivity: Vec::with_capacity(per * block.elements.len()),
        };
        for el in &block.elements {
            if el.nodes.len() != per {
                return Err(bad(format!(
                    "element {} has {} nodes; expected {per} for gmsh type {gmsh_type}",
                    el.element_tag,
                    el.nodes.len()
                )));
            }
            b.tags.push(el.element_tag);
            for tag in &el.nodes {
                let k = index.get(tag).ok_or_else(|| {
                    bad(format!(
                        "element {} refers to node {tag}, which the file does not define",
                        el.element_tag
                    ))
                })?;
                b.connectivity.push(*k);
            }
        }
        mesh.blocks.push(b);
    }
    Ok(mesh)
}

/// What a gmsh physical group becomes in a scene: a part of its elements with a material (and
/// shell properties for surfaces).
#[derive(Debug, Clone, PartialEq)]
pub struct PartSpec {
    /// Name of the physical group.
    pub physical: String,
    /// Material of its elements.
    pub material: crate::laws::solid::SolidMat,
    /// Shell properties (a group of triangles or quadrangles).
    pub shell: Option<crate::scene::fe::ShellProps>,
}

/// gmsh element type → (kind, our node order as gmsh indices): 4 tet, 11 10-node tet (gmsh's
/// nodes 8 and 9 are the edges 2–3 and 1–3, VTK's 9 and 8), 3 quadrangle, 2 triangle.
fn kind_of(gmsh_type: u8) -> Option<(crate::scene::fe::ElementKind, &'static [usize])> {
    use crate::scene::fe::ElementKind::*;
    match gmsh_type {
        4 => Some((Tet4, &[0, 1, 2, 3])),
        11 => Some((Tet10, &[0, 1, 2, 3, 4, 5, 6, 7, 9, 8])),
        3 => Some((Shell4, &[0, 1, 2, 3])),
        2 => Some((Shell3, &[0, 1, 2])),
        _ => None,
    }
}

impl Mesh {
    /// The finite elements of the mesh: one part per spec (the elements of its physical group,
    /// one element type per group), every physical group's nodes as a node set of its name;
    /// node ids and element ids are gmsh's tags. A group that does not exist, that mixes
    /// element types, or holds a type fracas has no element for, is an error naming it.
    pub fn fe_scene(&self, parts: &[PartSpec]) -> Result<crate::scene::fe::FeScene> {
        use crate::scene::fe::{FePart, FeScene, NodeSet};
        let group = |name: &str| {
            self.physical_names
                .iter()
                .find(|p| p.name == name)
                .ok_or_else(|| {
                    let all: Vec<&str> =
                        self.physical_names.iter().map(|p| p.name.as_str()).collect();
                    FracasError::scene(
                        "part.physical",
                        None,
                        format!("{name:?}"),
                        format!("the name of a physical group of the mesh ({all:?})"),
                    )
                })
        };
        let mut out = FeScene {
            nodes: self.nodes.clone(),
            node_ids: self.node_tags.clone(),
            ..FeScene::default()
        };
        for spec in parts {
            let g = group(&spec.physical)?;
            let mut kind = None;
            let (mut conn, mut ids) = (vec![], vec![]);
            for b in self
                .blocks
                .iter()
                .filter(|b| b.dim == g.dim && b.physical.contains(&g.tag))
            {
                let Some((k, order)) = kind_of(b.gmsh_type) else {
                    return Err(FracasError::scene(
                        format!("part {:?}", spec.physical),
                        Some(b.tags.first().copied().unwrap_or(0)),
                        format!("gmsh element type {}", b.gmsh_type),
                        "4-node (4) or 10-node (11) tetrahedra, quadrangles (3) or triangles (2)",
                    ));
                };
                if kind.is_some_and(|x| x != k) {
                    return Err(FracasError::scene(
                        format!("part {:?}", spec.physical),
                        None,
                        "elements of two types",
                        "one element type per physical group (one part each)",
                    ));
                }
                kind = Some(k);
                for (e, c) in b.connectivity.chunks_exact(b.nodes_per_element).enumerate() {
                    conn.extend(order.iter().map(|&a| c[a]));
                    ids.push(b.tags[e]);
                }
            }
            let Some(kind) = kind else {
                return Err(FracasError::scene(
                    format!("part {:?}", spec.physical),
                    None,
                    "no element",
                    "a physical group with elements",
                ));
            };
            out.parts.push(FePart {
                name: spec.physical.clone(),
                kind,
                material: spec.material.clone(),
                connectivity: conn,
                ids,
                shell: spec.shell,
                rigid: None,
            });
        }
        for g in &self.physical_names {
            let mut nodes: Vec<u32> = self
                .blocks
                .iter()
                .filter(|b| b.dim == g.dim && b.physical.contains(&g.tag))
                .flat_map(|b| b.connectivity.iter().copied())
                .collect();
            nodes.sort_unstable();
            nodes.dedup();
            out.node_sets.push(NodeSet {
                name: g.name.clone(),
                nodes,
            });
        }
        Ok(out)
    }
}

/// The `$PhysicalNames` section (`n`, then `dim tag "name"` per line), empty if absent.
fn physical_names(bytes: &[u8]) -> std::result::Result<Vec<PhysicalName>, String> {
    let find = |what: &[u8]| bytes.windows(what.len()).position(|w| w == what);
    let (Some(a), Some(b)) = (find(b"$PhysicalNames"), find(b"$EndPhysicalNames")) else {
        return Ok(Vec::new());
    };
    let text = std::str::from_utf8(&bytes[a + 14..b])
        .map_err(|_| "$PhysicalNames is not UTF-8 text".to_string())?;
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let count: usize = lines
        .next()
        .and_then(|l| l.parse().ok())
        .ok_or("$PhysicalNames does not start with its count")?;
    let names: Vec<PhysicalName> = lines
        .map(|l| {
            let mut it = l.splitn(3, char::is_whitespace);
            let (dim, tag, name) = (it.next(), it.next(), it.next());
            match (
                dim.and_then(|d| d.parse().ok()),
                tag.and_then(|t| t.parse().ok()),
                name,
            ) {
                (Some(dim), Some(tag), Some(name)) => Ok(PhysicalName {
                    dim,
                    tag,
                    name: name.trim().trim_matches('"').to_string(),
                }),
                _ => Err(format!(
                    "$PhysicalNames line '{l}': expected dim tag \"name\""
                )),
            }
        })
        .collect::<std::result::Result<_, _>>()?;
    if names.len() != count {
        return Err(format!(
            "$PhysicalNames announces {count} names and holds {}",
            names.len()
        ));
    }
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tetrahedra sharing a face (volume 1, physical "block"), the face z = 0 of the first
    /// as a triangle (surface 1, physical "base"); node tags sparse.
    const TWO_TETS: &str = "$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
2
2 10 \"base\"
3 20 \"block\"
$EndPhysicalNames
$Entities
0 0 1 1
1 0 0 0 1 1 0 1 10 0
1 0 0 0 1 1 1 1 20 0
$EndEntities
$Nodes
1 5 1 50
3 1 0 5
1
2
3
4
50
0 0 0
1 0 0
0 1 0
0 0 1
0 0 -1
$EndNodes
$Elements
2 3 1 12
2 1 2 1
7 1 2 3
3 1 4 2
10 1 2 3 4
11 1 3 2 50
$EndElements
";

    #[test]
    fn reads_nodes_blocks_and_physical_names() {
        let m = parse_msh(TWO_TETS.as_bytes(), "two_tets.msh").unwrap();
        assert_eq!(m.node_tags, vec![1, 2, 3, 4, 50]);
        assert_eq!(m.nodes[4], [0.0, 0.0, -1.0]);
        assert_eq!(m.blocks.len(), 2);
        let (tri, tets) = (&m.blocks[0], &m.blocks[1]);
        assert_eq!((tri.dim, tri.gmsh_type, tri.nodes_per_element), (2, 2, 3));
        assert_eq!(tri.physical, vec![10]);
        assert_eq!(tri.connectivity, vec![0, 1, 2]);
        assert_eq!(
            (tets.dim, tets.gmsh_type, tets.nodes_per_element),
            (3, 4, 4)
        );
        assert_eq!(tets.tags, vec![10, 11]);
        assert_eq!(tets.connectivity, vec![0, 1, 2, 3, 0, 2, 1, 4]);
        assert_eq!(tets.physical, vec![20]);
        let names: Vec<_> = m
            .physical_names
            .iter()
            .map(|p| (p.dim, p.tag, p.name.as_str()))
            .collect();
        assert_eq!(names, vec![(2, 10, "base"), (3, 20, "block")]);
    }

    #[test]
    fn physical_groups_become_parts_and_node_sets() {
        let m = parse_msh(TWO_TETS.as_bytes(), "two_tets.msh").unwrap();
        let steel = crate::laws::solid::SolidMat::elastic(7850.0, 210e9, 0.3);
        let spec = |name: &str| PartSpec {
            physical: name.into(),
            material: steel.clone(),
            shell: None,
        };
        let fe = m.fe_scene(&[spec("block")]).unwrap();
        assert_eq!(fe.parts[0].kind, crate::scene::fe::ElementKind::Tet4);
        assert_eq!(fe.parts[0].connectivity, vec![0, 1, 2, 3, 0, 2, 1, 4]);
        assert_eq!(fe.parts[0].ids, vec![10, 11]);
        assert_eq!(fe.node_ids, vec![1, 2, 3, 4, 50]);
        let base = fe.node_sets.iter().find(|s| s.name == "base").unwrap();
        assert_eq!(base.nodes, vec![0, 1, 2]);
        let e = m.fe_scene(&[spec("nothing")]).unwrap_err().to_string();
        assert!(e.contains("part.physical") && e.contains("\"block\""), "{e}");
        let lines = TWO_TETS.replace("2 1 2 1\n7 1 2 3", "2 1 1 1\n7 1 2");
        let m = parse_msh(lines.as_bytes(), "l.msh").unwrap();
        let e = m.fe_scene(&[spec("base")]).unwrap_err().to_string();
        assert!(e.contains("gmsh element type 1"), "{e}");
    }

    #[test]
    fn bad_files_are_named_errors() {
        let e = parse_msh(b"not a mesh", "x.msh").unwrap_err().to_string();
        assert!(e.contains("x.msh") && e.contains("MSH 4.1"), "{e}");
        let dangling = TWO_TETS.replace("11 1 3 2 50", "11 1 3 2 99");
        let e = parse_msh(dangling.as_bytes(), "d.msh")
            .unwrap_err()
            .to_string();
        assert!(e.contains("element 11 refers to node 99"), "{e}");
        let names = TWO_TETS.replace("3 20 \"block\"\n", "");
        let e = parse_msh(names.as_bytes(), "n.msh")
            .unwrap_err()
            .to_string();
        assert!(e.contains("announces 2 names and holds 1"), "{e}");
    }
}
