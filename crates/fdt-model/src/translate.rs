//! The translation modeler: a weighted vertex group moves by weight × the FP's displacement,
//! `F·FAPU` along the FAP's axis (jaw thrust and shift, lip pushes, cheeks, nose, ears, tongue).
//!
//! The movement is linear in F, so the table has one interval per side of 0. Objects listed as
//! `translate.rigid` (the lower teeth and the tongue with the jaw) move with weight 1; of the
//! `translate.lower_part` objects (the mouth cavity) the part below the mouth line does.

use crate::compile::{FapOutput, NotImplemented};
use crate::context::Context;
use crate::provenance::{FapProvenance, Target, VertexWhy, Why};
use crate::region;
use crate::table::mesh_table;
use fdt_scene::MeshId;
use fdt_semantics::FpId;
use fdt_semantics::fap_impl::{FapImpl, MoveKind};
use fdt_table::FapTable;
use glam::DVec3;
use std::collections::BTreeMap;

/// The borders of a linear table over `range`: `[lo, 0, hi]`, without an empty side.
pub fn linear_borders(range: [i32; 2]) -> Vec<i32> {
    let mut b = Vec::new();
    if range[0] < 0 {
        b.push(range[0]);
    }
    b.push(0);
    if range[1] > 0 {
        b.push(range[1]);
    }
    b
}

/// The weight of a lower-part vertex at face height `y`, the mouth line at `line` with a
/// blending band of half width `band`: 1 below, 0 above.
pub fn lower_part_weight(y: f64, line: f64, band: f64) -> f64 {
    if band <= 0.0 {
        return if y < line { 1.0 } else { 0.0 };
    }
    let t = ((line + band - y) / (2.0 * band)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Builds a translation FAP.
pub fn build(ctx: &Context, fap: u8, entry: &FapImpl) -> Result<FapOutput, NotImplemented> {
    let unit = ctx.unit(entry);
    if !(unit.is_finite() && unit > 0.0) {
        return Err(NotImplemented::new(format!(
            "its unit {:?} is {unit} on this model",
            entry.fapu
        )));
    }
    let reg = region::build(ctx, fap, entry)?;
    let dir = ctx.direction_world(entry) * unit;
    let borders = linear_borders(entry.range);
    let mut notes = reg.notes.clone();

    // (weight, why) per (mesh, vertex); a vertex in two groups keeps the larger weight.
    let mut group: BTreeMap<(MeshId, u32), (f64, Why)> = BTreeMap::new();
    let mut put = |k: (MeshId, u32), w: f64, why: Why| {
        let e = group.entry(k).or_insert((0.0, why.clone()));
        if w > e.0 {
            *e = (w, why);
        }
    };
    for v in &reg.vertices {
        let why = if (v.mesh, v.vertex) == reg.fp_vertex {
            Why::FeaturePoint { fp: reg.fp }
        } else {
            Why::Weighted {
                weight: v.weight,
                off_skin: None,
            }
        };
        put((v.mesh, v.vertex), v.weight, why);
    }
    if let Some(spec) = &entry.translate {
        for role in &spec.rigid {
            let meshes = ctx.role_meshes(role);
            if meshes.is_empty() {
                notes.push(format!("no `{role}` object to move with the FAP"));
            }
            for m in meshes {
                let Some(g) = ctx.mesh(m) else { continue };
                for i in 0..g.world.len() as u32 {
                    put((m, i), 1.0, Why::Rigid { role: role.clone() });
                }
            }
        }
        let upper = ctx.fp_face(FpId::new(2, 2));
        let lower = ctx.fp_face(FpId::new(2, 3));
        for role in &spec.lower_part {
            let meshes = ctx.role_meshes(role);
            let (Some(u), Some(l)) = (upper, lower) else {
                if !meshes.is_empty() {
                    notes.push(format!(
                        "the lower part of `{role}` stays: the mouth line needs FPs 2.2 and 2.3"
                    ));
                }
                continue;
            };
            let line = 0.5 * (u.y + l.y);
            let band = 0.1 * ctx.fapu.mns * 1024.0;
            for m in meshes {
                let Some(g) = ctx.mesh(m) else { continue };
                for (i, q) in g.face.iter().enumerate() {
                    let w = lower_part_weight(q.y, line, band);
                    if w > 0.0 {
                        put((m, i as u32), w, Why::Rigid { role: role.clone() });
                    }
                }
            }
        }
    }

    let mut table = FapTable {
        fap_id: fap,
        high_level_select: 1,
        meshes: Vec::new(),
        transforms: Vec::new(),
    };
    let mut prov = FapProvenance::new(fap, Some(MoveKind::Translate), Some(reg.fp));
    prov.region = reg.describe();
    let mut by_mesh: BTreeMap<MeshId, Vec<(u32, f64, Why)>> = BTreeMap::new();
    for ((m, v), (w, why)) in group {
        by_mesh.entry(m).or_default().push((v, w, why));
    }
    for (m, list) in by_mesh {
        let Some(g) = ctx.mesh(m) else { continue };
        let ids: Vec<u32> = list.iter().map(|x| x.0).collect();
        let mut paths: Vec<Vec<DVec3>> = list
            .iter()
            .map(|(_, w, _)| borders.iter().map(|b| dir * (w * f64::from(*b))).collect())
            .collect();
        // The rigid objects' lower parts blend over a band the region's weight guard does
        // not see; the final fold check covers every mesh the FAP moves.
        let fixed: Vec<bool> = list
            .iter()
            .map(|(v, _, _)| (m, *v) == reg.fp_vertex)
            .collect();
        let skip = ctx.guard_openings(m);
        let unfolded = crate::fold::unfold_paths(
            &g.world,
            &g.triangles,
            &ids,
            &fixed,
            &mut paths,
            skip,
            None,
            crate::projection::STALL_ROUNDS,
        )
        .changed;
        if unfolded > 0 {
            notes.push(format!(
                "{unfolded} vertices of `{}` move less (or more) than their weight says, where the paths would fold a triangle",
                g.target
            ));
        }
        if let Some(t) = mesh_table(g, &borders, &ids, &paths) {
            let target = Target::from(t.target.as_str());
            for (v, _, why) in &list {
                if t.indices.binary_search(v).is_ok() {
                    prov.vertices.push(VertexWhy {
                        target: target.clone(),
                        vertex: *v,
                        why: why.clone(),
                    });
                }
            }
            table.meshes.push(t);
        }
    }
    prov.sort();
    prov.notes = notes.clone();
    Ok(FapOutput {
        table,
        provenance: prov,
        notes,
        pivots: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn borders_cover_the_range() {
        assert_eq!(linear_borders([-600, 600]), vec![-600, 0, 600]);
        assert_eq!(linear_borders([0, 600]), vec![0, 600]);
        assert_eq!(linear_borders([-5, 0]), vec![-5, 0]);
    }

    #[test]
    fn lower_part_blends_across_the_mouth_line() {
        assert_eq!(lower_part_weight(-2.0, 0.0, 0.5), 1.0);
        assert_eq!(lower_part_weight(2.0, 0.0, 0.5), 0.0);
        assert!((lower_part_weight(0.0, 0.0, 0.5) - 0.5).abs() < 1e-12);
    }
}
