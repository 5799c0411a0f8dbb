//! The form in which glTF holds tables (see `fdt_formats::gltf_tables`), for comparing a
//! read-back glTF with the tables written.
#![allow(dead_code)]

use fdt_scene::{MeshId, Scene};
use fdt_table::{FaceDefMesh, FaceDefTables, FapTable};
use std::collections::{BTreeMap, BTreeSet};

/// Borders, and per interval the offsets by source vertex.
type Run = (Vec<i32>, Vec<BTreeMap<u32, [f32; 3]>>);

/// Vertices of each mesh (by label) that a triangle uses: the ones glTF writes.
fn used_vertices(scene: &Scene) -> BTreeMap<String, BTreeSet<u32>> {
    let mut out = BTreeMap::new();
    for (i, m) in scene.meshes.iter().enumerate() {
        let label = scene.mesh_label(MeshId(i as u32));
        let tris = if m.triangles.is_empty() {
            fdt_scene::triangulate::triangulate(&m.positions, &m.polygons).0
        } else {
            m.triangles.clone()
        };
        let used: BTreeSet<u32> = tris
            .iter()
            .flatten()
            .copied()
            .filter(|&v| (v as usize) < m.positions.len())
            .collect();
        out.entry(label).or_insert(used);
    }
    out
}

/// The tables as glTF can hold them, computed the way the writer and reader round: per
/// interval, the offset `f32(D·width)` summed over a vertex's entries, then `f32(offset/width)`.
pub fn normalised(tables: &FaceDefTables, scene: &Scene) -> FaceDefTables {
    let used = used_vertices(scene);
    let order: Vec<String> = (0..scene.meshes.len())
        .map(|i| scene.mesh_label(MeshId(i as u32)))
        .collect();
    let mut out = Vec::new();
    for t in &tables.tables {
        let mut meshes: Vec<FaceDefMesh> = Vec::new();
        // glTF groups a table's FaceDefMeshes by mesh (in scene order), and consecutive
        // FaceDefMeshes of one mesh whose borders join read back as one.
        let mut first_of: Vec<&String> = Vec::new();
        for l in &order {
            if !first_of.contains(&l) {
                first_of.push(l);
            }
        }
        for label in first_of {
            let mut runs: Vec<Run> = Vec::new();
            for fm in t.meshes.iter().filter(|m| &m.target == label) {
                let n = fm.borders.len() - 1;
                let mut offs: Vec<BTreeMap<u32, [f32; 3]>> = vec![BTreeMap::new(); n];
                for (j, &v) in fm.indices.iter().enumerate() {
                    if !used.get(label).is_some_and(|u| u.contains(&v)) {
                        continue;
                    }
                    for (k, o) in offs.iter_mut().enumerate() {
                        let w = (i64::from(fm.borders[k + 1]) - i64::from(fm.borders[k])) as f32;
                        let d = fm.displacements[j * n + k];
                        let s = o.entry(v).or_insert([0.0; 3]);
                        for c in 0..3 {
                            s[c] += d[c] * w;
                        }
                    }
                }
                match runs.last_mut() {
                    Some((b, o)) if b.last() == fm.borders.first() => {
                        b.extend_from_slice(&fm.borders[1..]);
                        o.extend(offs);
                    }
                    _ => runs.push((fm.borders.clone(), offs)),
                }
            }
            for (borders, offs) in runs {
                let mut verts: BTreeSet<u32> = BTreeSet::new();
                for o in &offs {
                    verts.extend(o.iter().filter(|(_, d)| **d != [0.0; 3]).map(|(v, _)| *v));
                }
                let mut displacements = Vec::new();
                for v in &verts {
                    for (k, o) in offs.iter().enumerate() {
                        let w = f64::from(borders[k + 1]) - f64::from(borders[k]);
                        let d = o.get(v).copied().unwrap_or([0.0; 3]);
                        displacements.push(d.map(|c| (f64::from(c) / w) as f32));
                    }
                }
                meshes.push(FaceDefMesh {
                    target: label.clone(),
                    borders,
                    indices: verts.into_iter().collect(),
                    displacements,
                });
            }
        }
        if !meshes.is_empty() || !t.transforms.is_empty() {
            out.push(FapTable {
                fap_id: t.fap_id,
                high_level_select: t.high_level_select,
                meshes,
                transforms: t.transforms.clone(),
            });
        }
    }
    FaceDefTables { tables: out }
}
