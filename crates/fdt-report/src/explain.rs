//! `explain`: which FAPs move one vertex, with what weight, and why.
//!
//! The answer comes from the compiler's provenance ([`fdt_model::Provenance::why`]), the FAP
//! implementation table (region bounds, weight function) and the evaluator (how far the
//! vertex actually goes at the ends of each FAP's range).

use crate::collect::{describe_weight, high_level_values};
use fdt_model::{Compiled, Why, metrics};
use fdt_scene::MeshId;
use fdt_semantics::{FaceModel, FpId, FpSource};
use fdt_table::Evaluator;
use serde::Serialize;

/// The vertex to explain.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Query {
    /// `OBJECT:N`: a vertex of a mesh, by table target name, object name or role key.
    Vertex {
        /// The mesh, object or role.
        object: String,
        /// The vertex index in that mesh.
        vertex: u32,
    },
    /// A feature point (`8.3`): its vertex, or the nearest skin vertex to it.
    Fp(FpId),
}

impl std::str::FromStr for Query {
    type Err = String;

    /// Parses `OBJECT:N` (the last `:` splits, so object names may hold colons).
    fn from_str(s: &str) -> Result<Query, String> {
        let (object, n) = s
            .rsplit_once(':')
            .ok_or_else(|| format!("`{s}` is not OBJECT:N (e.g. `face:152`)"))?;
        let vertex = n
            .parse()
            .map_err(|_| format!("`{n}` in `{s}` is not a vertex number"))?;
        if object.is_empty() {
            return Err(format!("`{s}` names no object (write OBJECT:N)"));
        }
        Ok(Query::Vertex {
            object: object.to_string(),
            vertex,
        })
    }
}

/// Why one vertex moves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Explanation {
    /// The mesh (table target name).
    pub mesh: String,
    /// The vertex.
    pub vertex: u32,
    /// Its neutral world position.
    pub position: [f64; 3],
    /// The feature points it is (vertex FPs).
    pub feature_points: Vec<String>,
    /// How the vertex was chosen, when not given directly (an FP without a vertex).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chosen: Option<String>,
    /// Every table that moves it, in (fap, select) order.
    pub moved_by: Vec<Mover>,
}

/// One table that moves the vertex.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mover {
    /// The FAP.
    pub fap: u8,
    /// The viseme/expression number for FAPs 1 and 2, else 1.
    pub select: u8,
    /// The FAP's (or viseme's, expression's) name.
    pub name: String,
    /// `slide`, `rotate`, `translate` (none for FAPs 1 and 2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// The provenance (none for an object transform: see `transform`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub why: Option<Why>,
    /// The Transform node that carries the vertex's mesh, for object-transform FAPs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transform: Option<String>,
    /// The weight it follows the FP with (1 for the FP itself and rigid objects).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weight: Option<f64>,
    /// The region (bounds, seam, excluded contours), as the compiler describes it.
    pub region: String,
    /// The weight function and its parameters.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weight_function: Option<String>,
    /// The FAP's amplitude range (none for FAPs 1 and 2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<[i32; 2]>,
    /// How far the vertex moves (world units) at the low and high end of the range (FAPs 1
    /// and 2: at full intensity, in `high`).
    pub displacement: [f64; 2],
}

/// Explains a vertex; `Err` says in words why the query names no vertex.
pub fn explain(model: &FaceModel, compiled: &Compiled, q: &Query) -> Result<Explanation, String> {
    let (mesh, vertex, chosen) = resolve(model, q)?;
    let scene = &model.scene;
    let target = scene.mesh_label(mesh);
    let positions = scene.world_positions(mesh);
    let Some(position) = positions.get(vertex as usize).copied() else {
        return Err(format!(
            "`{target}` has {} vertices; {vertex} is out of range",
            positions.len()
        ));
    };
    let feature_points = model
        .feature_points
        .values()
        .filter(|fp| {
            matches!(fp.source, FpSource::Vertex { mesh: m, vertex: v } if m == mesh && v == vertex)
        })
        .map(|fp| fp.id.to_string())
        .collect();
    let ctx = fdt_model::Context::new(model);
    let eval = Evaluator::new(&compiled.tables);
    let std = fdt_semantics::standard::standard();
    let displacement_at = |faps: &fdt_table::FapValues| -> f64 {
        let after = metrics::deform(&ctx, &eval, faps);
        after
            .get(mesh.0 as usize)
            .and_then(|m| m.get(vertex as usize))
            .map_or(0.0, |p| p.distance(position))
    };
    let mut moved_by = Vec::new();
    for rec in &compiled.provenance.faps {
        let Some(why) = compiled
            .provenance
            .why(rec.fap, rec.high_level_select, &target, vertex)
        else {
            continue;
        };
        let entry = model.fap_table.get(rec.fap).filter(|_| rec.fap >= 3);
        let name = if rec.fap <= 2 {
            let def = if rec.fap == 1 {
                std.viseme(rec.high_level_select)
            } else {
                std.expression(rec.high_level_select)
            };
            def.map_or_else(String::new, |d| d.name.clone())
        } else {
            std.fap(rec.fap)
                .map_or_else(String::new, |d| d.name.clone())
        };
        let weight = match why {
            Why::FeaturePoint { .. } | Why::Rigid { .. } => Some(1.0),
            Why::Weighted { weight, .. } | Why::Rotated { weight } => Some(*weight),
            Why::Combined { .. } | Why::Opening => None,
        };
        let displacement = match entry {
            Some(e) => e.range.map(|f| {
                if f == 0 {
                    0.0
                } else {
                    displacement_at(&metrics::single(rec.fap, f64::from(f)))
                }
            }),
            None => [
                0.0,
                displacement_at(&high_level_values(rec.fap, rec.high_level_select)),
            ],
        };
        moved_by.push(Mover {
            fap: rec.fap,
            select: rec.high_level_select,
            name,
            kind: rec.kind.map(|k| k.name().to_string()),
            why: Some(why.clone()),
            transform: None,
            weight,
            region: rec.region.clone(),
            weight_function: entry.map(|e| describe_weight(&e.weight)),
            range: entry.map(|e| e.range),
            displacement,
        });
    }
    // Object transforms (eyeballs, pupils, head) have no per-vertex provenance: a vertex moves
    // when its mesh lies below the driven Transform (with the compiler's pivots inserted).
    let mut pivoted = scene.clone();
    if fdt_model::pivot::insert_pivots(&mut pivoted, &compiled.added_pivots).is_ok() {
        for t in &compiled.tables.tables {
            for tr in &t.transforms {
                let Some(node) = pivoted.find_node(&tr.target) else {
                    continue;
                };
                if !pivoted.meshes_under(node).contains(&mesh) {
                    continue;
                }
                let entry = model.fap_table.get(t.fap_id);
                let displacement = entry.map_or([0.0; 2], |e| {
                    e.range.map(|f| {
                        if f == 0 {
                            return 0.0;
                        }
                        let posed = fdt_render::pose::posed_scene(
                            &pivoted,
                            &eval,
                            &metrics::single(t.fap_id, f64::from(f)),
                        );
                        posed
                            .world_positions(mesh)
                            .get(vertex as usize)
                            .map_or(0.0, |p| p.distance(position))
                    })
                });
                moved_by.push(Mover {
                    fap: t.fap_id,
                    select: t.high_level_select,
                    name: std
                        .fap(t.fap_id)
                        .map_or_else(String::new, |d| d.name.clone()),
                    kind: entry.map(|e| e.kind.name().to_string()),
                    why: None,
                    transform: Some(tr.target.clone()),
                    weight: Some(1.0),
                    region: format!("everything below the Transform `{}`", tr.target),
                    weight_function: None,
                    range: entry.map(|e| e.range),
                    displacement,
                });
            }
        }
    }
    moved_by.sort_by_key(|m| (m.fap, m.select));
    Ok(Explanation {
        mesh: target,
        vertex,
        position: position.to_array(),
        feature_points,
        chosen,
        moved_by,
    })
}

/// The mesh and vertex a query names.
fn resolve(model: &FaceModel, q: &Query) -> Result<(MeshId, u32, Option<String>), String> {
    let scene = &model.scene;
    match q {
        Query::Fp(id) => {
            let fp = model.feature_points.get(id).ok_or_else(|| {
                match model.absent_feature_points.get(id) {
                    Some(why) => format!("feature point {id} is declared absent: {why}"),
                    None => format!("the model has no feature point {id}"),
                }
            })?;
            if let FpSource::Vertex { mesh, vertex } = fp.source {
                return Ok((mesh, vertex, None));
            }
            // A centroid or explicit point: the nearest vertex of the skin (else any mesh).
            let skin = model
                .role(&fdt_semantics::Role::Skin)
                .map(|o| o.meshes.clone())
                .unwrap_or_default();
            let meshes: Vec<MeshId> = if skin.is_empty() {
                (0..scene.meshes.len()).map(|i| MeshId(i as u32)).collect()
            } else {
                skin
            };
            let mut best: Option<(f64, MeshId, u32)> = None;
            for m in meshes {
                for (i, p) in scene.world_positions(m).iter().enumerate() {
                    let d = p.distance(fp.position);
                    if best.is_none_or(|(bd, _, _)| d < bd) {
                        best = Some((d, m, i as u32));
                    }
                }
            }
            let (d, m, v) =
                best.ok_or_else(|| format!("feature point {id} has no mesh near it"))?;
            let how = match fp.source {
                FpSource::Centroid { .. } => "a centroid",
                _ => "a point",
            };
            Ok((
                m,
                v,
                Some(format!(
                    "feature point {id} is {how}, not a vertex: the nearest skin vertex is {}:{v}, {d:.4} away",
                    scene.mesh_label(m)
                )),
            ))
        }
        Query::Vertex { object, vertex } => {
            let labels: Vec<(MeshId, String)> = (0..scene.meshes.len())
                .map(|i| (MeshId(i as u32), scene.mesh_label(MeshId(i as u32))))
                .collect();
            if let Some((m, _)) = labels.iter().find(|(_, l)| l == object) {
                return Ok((*m, *vertex, None));
            }
            let by_role = model
                .roles
                .iter()
                .find(|(role, o)| o.name == *object || role.key() == object)
                .map(|(_, o)| o.meshes.clone());
            match by_role.as_deref() {
                Some([m]) => Ok((*m, *vertex, None)),
                Some([]) => Err(format!("`{object}` has no mesh")),
                Some(ms) => Err(format!(
                    "`{object}` has {} meshes; name one: {}",
                    ms.len(),
                    ms.iter()
                        .map(|m| scene.mesh_label(*m))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
                None => {
                    let mut names: Vec<String> = labels.into_iter().map(|(_, l)| l).collect();
                    names.extend(model.roles.values().map(|o| o.name.clone()));
                    names.sort();
                    names.dedup();
                    Err(format!(
                        "no mesh or object is called `{object}`; the model has: {}",
                        names.join(", ")
                    ))
                }
            }
        }
    }
}

/// The explanation as text for a terminal.
pub fn to_text(e: &Explanation) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "vertex {}:{} at ({})",
        e.mesh,
        e.vertex,
        e.position.map(|c| format!("{c:.4}")).join(", ")
    );
    if let Some(c) = &e.chosen {
        let _ = writeln!(s, "  ({c})");
    }
    if !e.feature_points.is_empty() {
        let _ = writeln!(s, "  feature point {}", e.feature_points.join(", "));
    }
    if e.moved_by.is_empty() {
        let _ = writeln!(s, "  no FAP moves this vertex");
        return s;
    }
    let low = e.moved_by.iter().filter(|m| m.fap >= 3).count();
    let _ = writeln!(
        s,
        "  moved by {low} low-level FAPs and {} visemes/expressions",
        e.moved_by.len() - low
    );
    for m in &e.moved_by {
        if m.fap <= 2 {
            continue;
        }
        let why = match (&m.why, &m.transform) {
            (Some(Why::FeaturePoint { fp }), _) => format!("it is the FAP's feature point {fp}"),
            (Some(Why::Weighted { weight, .. }), _) => format!("in the region, weight {weight:.4}"),
            (Some(Why::Rigid { role }), _) => format!("moves rigidly with the {role}"),
            (Some(Why::Rotated { weight }), _) => {
                format!("turns with the group, {weight:.4} of the angle")
            }
            (Some(Why::Combined { .. }), _) => "combined".to_string(),
            (Some(Why::Opening), _) => {
                "on the sheet that closes an opening: it follows the contours around it".to_string()
            }
            (None, Some(t)) => format!("its mesh is below the Transform `{t}` the FAP drives"),
            (None, None) => "moves".to_string(),
        };
        let _ = writeln!(
            s,
            "  FAP {} {} ({}): {why}",
            m.fap,
            m.name,
            m.kind.as_deref().unwrap_or("-")
        );
        if let Some(Why::Weighted {
            off_skin: Some(o), ..
        }) = &m.why
        {
            let _ = writeln!(s, "    off the skin: {}", o.describe());
        }
        if !m.region.is_empty() {
            let _ = writeln!(s, "    region: {}", m.region);
        }
        if let Some(w) = &m.weight_function {
            let _ = writeln!(s, "    weight function: {w}");
        }
        let ends: Vec<String> = m
            .range
            .unwrap_or([0, 0])
            .iter()
            .zip(m.displacement)
            .filter(|(f, _)| **f != 0)
            .map(|(f, d)| format!("{d:.4} at {f}"))
            .collect();
        let _ = writeln!(s, "    moves {}", ends.join(", "));
    }
    let hl: Vec<String> = e
        .moved_by
        .iter()
        .filter(|m| m.fap <= 2)
        .map(|m| {
            format!(
                "{} {} {} ({:.4})",
                if m.fap == 1 { "viseme" } else { "expression" },
                m.select,
                m.name,
                m.displacement[1]
            )
        })
        .collect();
    if !hl.is_empty() {
        let _ = writeln!(s, "  in: {}", hl.join("; "));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_queries_parse() {
        assert_eq!(
            "face:152".parse::<Query>(),
            Ok(Query::Vertex {
                object: "face".into(),
                vertex: 152
            })
        );
        assert_eq!(
            "a:b:3".parse::<Query>(),
            Ok(Query::Vertex {
                object: "a:b".into(),
                vertex: 3
            })
        );
        assert!("face".parse::<Query>().is_err());
        assert!("face:x".parse::<Query>().is_err());
        assert!(":3".parse::<Query>().is_err());
    }
}
