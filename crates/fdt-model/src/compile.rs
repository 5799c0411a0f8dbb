//! The compile driver: every FAP of the implementation table through its modeler, in parallel,
//! collected in FAP order into FaceDefTables with provenance and coverage.
//!
//! # The modeler interface
//!
//! Each skin modeler (`slide`, `translate`) has the form
//! `fn build(ctx: &Context, fap: u8, entry: &FapImpl) -> Result<FapOutput, NotImplemented>`.
//! The rotation modeler (`rotate::build`) takes the weighted region this driver computes with
//! [`crate::region::build`]; the object-transform modeler plans all transform FAPs of a model at
//! once (`object_transform::plan`), because eyes and the head share nested Transforms; the
//! high-level modeler combines the compiled low-level tables into visemes and expressions.
//! Outputs are collected in FAP order, so the result does not depend on the thread count.

use crate::context::Context;
use crate::pivot::PivotTransform;
use crate::provenance::{FapProvenance, Provenance, Target, VertexWhy, Why};
use crate::region;
use fdt_semantics::FaceModel;
use fdt_semantics::fap_impl::{FapImpl, MoveKind};
use fdt_table::{FaceDefTables, FapTable};
use rayon::prelude::*;
use serde::Serialize;

/// What to compile.
#[derive(Debug, Clone, PartialEq)]
pub struct CompileOptions {
    /// Only these low-level FAPs (all 3..=68 with an entry when `None`).
    pub faps: Option<Vec<u8>>,
    /// Also compile visemes and expressions (FAPs 1 and 2).
    pub high_level: bool,
    /// Number of worker threads (rayon's global pool when `None`). The output is the same for any.
    pub threads: Option<usize>,
    /// Keep why each vertex moves (the vertex lists of [`Compiled::provenance`]), which reports
    /// and `explain` read. Without it the records keep their region and notes but list no
    /// vertices: a build that only writes tables saves an entry per table entry (≈ 1.4 GB on
    /// a 2 M-vertex scan). The tables are the same either way.
    pub provenance: bool,
}

impl Default for CompileOptions {
    fn default() -> CompileOptions {
        CompileOptions {
            faps: None,
            high_level: true,
            threads: None,
            provenance: true,
        }
    }
}

/// Why a FAP has no table on this model.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct NotImplemented {
    /// In words, for the coverage report.
    pub reason: String,
}

impl NotImplemented {
    /// A reason.
    pub fn new(reason: impl Into<String>) -> NotImplemented {
        NotImplemented {
            reason: reason.into(),
        }
    }
}

impl std::fmt::Display for NotImplemented {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.reason)
    }
}

/// What a modeler produced for one FAP.
#[derive(Debug, Clone, PartialEq)]
pub struct FapOutput {
    /// The table (fapID, meshes, transforms).
    pub table: FapTable,
    /// Why each vertex moves.
    pub provenance: FapProvenance,
    /// Decisions and warnings, in words.
    pub notes: Vec<String>,
    /// Transforms the scene must get for this FAP's FaceDefTransforms.
    pub pivots: Vec<PivotTransform>,
}

/// Whether one FAP is implemented on this model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FapCoverage {
    /// The FAP (1 and 2 once per viseme/expression: see `high_level_select`).
    pub fap: u8,
    /// The viseme/expression for FAPs 1 and 2, else 1.
    pub high_level_select: u8,
    /// The kind of movement from the table (none for high-level FAPs).
    pub kind: Option<MoveKind>,
    /// True when a table was written.
    pub implemented: bool,
    /// Why not, or what it acts on.
    pub reason: String,
}

/// A remark of the compiler about one FAP or the whole model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Note {
    /// The FAP it concerns, if one.
    pub fap: Option<u8>,
    /// The remark.
    pub message: String,
}

/// The result of compiling a model.
#[derive(Debug, Clone, Default)]
pub struct Compiled {
    /// The FaceDefTables, sorted by (fapID, highLevelSelect).
    pub tables: FaceDefTables,
    /// Why each vertex moves, per table.
    pub provenance: Provenance,
    /// One entry per low-level FAP 3..=68 considered, then per viseme/expression.
    pub coverage: Vec<FapCoverage>,
    /// Decisions and warnings.
    pub notes: Vec<Note>,
    /// Transforms the written scene must get for the object-transform FAPs.
    pub added_pivots: Vec<PivotTransform>,
}

/// Compiles the FaceDefTables of a model.
///
/// Low-level FAPs run in parallel (rayon) and are collected in FAP order; a FAP that cannot be
/// implemented on this model (a missing FP or object) is listed in `coverage` with the reason.
pub fn compile(model: &FaceModel, opts: &CompileOptions) -> Compiled {
    in_pool(opts.threads, || compile_in_pool(model, opts))
}

/// Runs `work` on a rayon pool of `threads` workers (`None`: the global pool, all cores).
///
/// Where the pool cannot be built, `work` runs on the caller's pool: the result is the same,
/// since everything parallel here collects in a fixed order.
///
/// ```
/// let sum: u32 = fdt_model::in_pool(Some(2), || (1..=4).sum());
/// assert_eq!(sum, 10);
/// ```
pub fn in_pool<T: Send>(threads: Option<usize>, work: impl FnOnce() -> T + Send) -> T {
    match threads {
        Some(n) => match rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
        {
            Ok(pool) => pool.install(work),
            Err(_) => work(),
        },
        None => work(),
    }
}

fn wanted(opts: &CompileOptions, fap: u8) -> bool {
    opts.faps.as_ref().is_none_or(|l| l.contains(&fap))
}

fn compile_in_pool(model: &FaceModel, opts: &CompileOptions) -> Compiled {
    let ctx = Context::new(model);
    let mut out = Compiled::default();
    let faps: Vec<u8> = (3..=68u8).filter(|&n| wanted(opts, n)).collect();

    // Object transforms are planned together (shared nested Transforms).
    let any_transform = faps.iter().any(|&n| {
        model
            .fap_table
            .get(n)
            .is_some_and(|e| e.kind == MoveKind::Transform)
    });
    let transform_plan = any_transform.then(|| crate::object_transform::plan(model));

    let results: Vec<(u8, Option<MoveKind>, Result<FapOutput, NotImplemented>)> = faps
        .par_iter()
        .map(|&n| {
            let Some(entry) = model.fap_table.get(n) else {
                return (
                    n,
                    None,
                    Err(NotImplemented::new(
                        "the FAP implementation table has no entry for this FAP",
                    )),
                );
            };
            let r = match entry.kind {
                MoveKind::Slide => crate::slide::build(&ctx, n, entry),
                MoveKind::Translate => crate::translate::build(&ctx, n, entry),
                MoveKind::Rotate => build_rotation(&ctx, n, entry),
                MoveKind::Transform => match &transform_plan {
                    Some(p) => transform_output(p, n, entry),
                    None => Err(NotImplemented::new("object transforms were not planned")),
                },
            };
            // Sheets that close an opening follow its contours in every table.
            let r = r.map(|mut o| {
                crate::opening::follow_contours(&ctx, &mut o.table, &mut o.provenance);
                o
            });
            (n, Some(entry.kind), r)
        })
        .collect();

    if let Some(p) = &transform_plan {
        out.added_pivots = p.pivots.clone();
        out.notes.extend(p.notes.iter().map(|m| Note {
            fap: None,
            message: m.clone(),
        }));
    }

    let mut low: Vec<FapOutput> = Vec::new();
    for (n, kind, r) in results {
        match r {
            Ok(o) => {
                let moved: usize = o.table.meshes.iter().map(|m| m.indices.len()).sum();
                let objects: Vec<&str> = o
                    .table
                    .meshes
                    .iter()
                    .map(|m| m.target.as_str())
                    .chain(o.table.transforms.iter().map(|t| t.target.as_str()))
                    .collect();
                out.coverage.push(FapCoverage {
                    fap: n,
                    high_level_select: 1,
                    kind,
                    implemented: true,
                    reason: format!("moves {moved} vertices; acts on {}", objects.join(", ")),
                });
                out.notes.extend(o.notes.iter().map(|m| Note {
                    fap: Some(n),
                    message: m.clone(),
                }));
                low.push(o);
            }
            Err(e) => out.coverage.push(FapCoverage {
                fap: n,
                high_level_select: 1,
                kind,
                implemented: false,
                reason: e.reason,
            }),
        }
    }

    // The tables are moved, never copied: on a dense scan each copy is gigabytes.
    let mut low_tables = FaceDefTables {
        tables: Vec::with_capacity(low.len()),
    };
    let mut low_provenance = Vec::with_capacity(low.len());
    for mut o in low {
        low_tables.tables.push(o.table);
        if !opts.provenance {
            o.provenance.vertices = Vec::new();
        }
        low_provenance.push(o.provenance);
    }
    let mut high: Vec<(FapTable, FapProvenance)> = Vec::new();
    if opts.high_level {
        high_level(&ctx, &low_tables, opts.provenance, &mut out, &mut high);
    }
    let mut tables: Vec<(FapTable, FapProvenance)> = low_tables
        .tables
        .into_iter()
        .zip(low_provenance)
        .chain(high)
        .collect();
    tables.sort_by_key(|(t, _)| (t.fap_id, t.high_level_select));
    for (t, p) in tables {
        out.tables.tables.push(t);
        out.provenance.faps.push(p);
    }
    out
}

/// Visemes and expressions from the low-level tables (the high-level modeler), with coverage
/// and provenance (its vertex lists when `vertices`).
fn high_level(
    ctx: &Context,
    low: &FaceDefTables,
    vertices: bool,
    out: &mut Compiled,
    tables: &mut Vec<(FapTable, FapProvenance)>,
) {
    let std = fdt_semantics::standard::standard();
    let shapes = crate::high_level::target_shapes(ctx);
    for (fap_id, defs) in [(1u8, &std.visemes), (2u8, &std.expressions)] {
        let hl =
            crate::high_level::compile_guarded(low, defs, fap_id, HIGH_LEVEL_TOLERANCE, &shapes);
        out.notes.extend(hl.notes.into_iter().map(|m| Note {
            fap: Some(fap_id),
            message: m,
        }));
        let mut made: Vec<Option<FapTable>> = hl.tables.into_iter().map(Some).collect();
        for def in defs.iter().filter(|d| d.number != 0) {
            let table = made
                .iter_mut()
                .find(|t| {
                    t.as_ref()
                        .is_some_and(|t| t.high_level_select == def.number)
                })
                .and_then(Option::take);
            out.coverage.push(FapCoverage {
                fap: fap_id,
                high_level_select: def.number,
                kind: None,
                implemented: table.is_some(),
                reason: match table {
                    Some(_) => format!("{} ({})", def.name, def.description),
                    None => format!("{}: none of its low-level FAPs moves this model", def.name),
                },
            });
            if let Some(mut t) = table {
                let mut prov = FapProvenance::new(fap_id, None, None);
                prov.high_level_select = def.number;
                let faps: std::sync::Arc<[(u8, f64)]> =
                    def.faps.iter().map(|&(n, a)| (n, f64::from(a))).collect();
                prov.region = format!(
                    "{} {}: {}",
                    if fap_id == 1 { "viseme" } else { "expression" },
                    def.number,
                    def.name
                );
                let listed = if vertices { &t.meshes[..] } else { &[] };
                for m in listed {
                    let target = Target::from(m.target.as_str());
                    for &v in &m.indices {
                        prov.vertices.push(VertexWhy {
                            target: target.clone(),
                            vertex: v,
                            why: Why::Combined { faps: faps.clone() },
                        });
                    }
                }
                prov.sort();
                // The guard of the combination may have scaled contour vertices: the sheets
                // follow what the contours do in the combined table too.
                crate::opening::follow_contours(ctx, &mut t, &mut prov);
                tables.push((t, prov));
            }
        }
    }
}

/// Tolerance of the viseme and expression tables, as a fraction of their largest displacement.
pub const HIGH_LEVEL_TOLERANCE: f64 = 0.005;

/// The rotation FAPs: the region and its weights from [`region::build`], the eyeball pivot
/// from the pivot module, the arcs and borders from the rotation modeler.
fn build_rotation(ctx: &Context, fap: u8, entry: &FapImpl) -> Result<FapOutput, NotImplemented> {
    let reg = region::build(ctx, fap, entry)?;
    let skin: Vec<crate::rotate::WeightedVertex> = reg
        .vertices
        .iter()
        .map(|v| crate::rotate::WeightedVertex {
            mesh: v.mesh,
            vertex: v.vertex,
            weight: v.weight,
        })
        .collect();
    let eye_side = match entry.rotate.as_ref().map(|r| &r.pivot) {
        Some(fdt_semantics::fap_impl::PivotSource::EyeCentre { object, .. })
        | Some(fdt_semantics::fap_impl::PivotSource::SphereFit { object }) => {
            if object.contains("left") {
                Some(crate::pivot::Side::Left)
            } else {
                Some(crate::pivot::Side::Right)
            }
        }
        _ => None,
    };
    let eye = eye_side.and_then(|s| {
        crate::pivot::eyeball_pivot(ctx.model, s)
            .or_else(|_| crate::pivot::eyelid_sphere(ctx.model, s))
            .ok()
    });
    let r = crate::rotate::build(ctx.model, fap, entry, &skin, eye.as_ref())
        .map_err(NotImplemented::new)?;
    let mut prov = FapProvenance::new(fap, Some(MoveKind::Rotate), entry.fp);
    prov.region = reg.describe();
    let weights: std::collections::BTreeMap<(u32, u32), f64> = r
        .rotation
        .group
        .iter()
        .map(|g| ((g.mesh.0, g.vertex), g.weight))
        .collect();
    for m in &r.meshes {
        let mesh_id = ctx
            .meshes
            .iter()
            .find(|g| g.target == m.target)
            .map(|g| g.id);
        let target = Target::from(m.target.as_str());
        for &v in &m.indices {
            let w = mesh_id
                .and_then(|id| weights.get(&(id.0, v)).copied())
                .unwrap_or(1.0);
            prov.vertices.push(VertexWhy {
                target: target.clone(),
                vertex: v,
                why: Why::Rotated { weight: w },
            });
        }
    }
    prov.sort();
    prov.notes = r.notes.clone();
    prov.reach = within_reach(entry.range, r.reachable);
    Ok(FapOutput {
        table: FapTable {
            fap_id: fap,
            high_level_select: 1,
            meshes: r.meshes,
            transforms: Vec::new(),
        },
        provenance: prov,
        notes: r.notes,
        pivots: Vec::new(),
    })
}

/// The whole amplitudes of `range` inside `reachable`, when that is less than the range.
fn within_reach(range: [i32; 2], reachable: (f64, f64)) -> Option<[i32; 2]> {
    let (lo, hi) = (f64::from(range[0]), f64::from(range[1]));
    if reachable.0 <= lo && reachable.1 >= hi {
        return None;
    }
    // Rounded inwards, so every amplitude of the result is reachable; 0 (the neutral face)
    // always is.
    Some([
        reachable.0.max(lo).ceil().min(0.0) as i32,
        reachable.1.min(hi).floor().max(0.0) as i32,
    ])
}

fn transform_output(
    plan: &crate::object_transform::TransformPlan,
    fap: u8,
    entry: &FapImpl,
) -> Result<FapOutput, NotImplemented> {
    if let Some(why) = plan.unavailable.get(&fap) {
        return Err(NotImplemented::new(why.clone()));
    }
    let Some(t) = plan.tables.get(&fap) else {
        return Err(NotImplemented::new(
            "the object-transform modeler made no table for this FAP",
        ));
    };
    let mut prov = FapProvenance::new(fap, Some(MoveKind::Transform), entry.fp);
    prov.region = format!("the Transform `{}`", t.target);
    Ok(FapOutput {
        table: FapTable {
            fap_id: fap,
            high_level_select: 1,
            meshes: Vec::new(),
            transforms: vec![t.clone()],
        },
        provenance: prov,
        notes: Vec::new(),
        pivots: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::within_reach;

    #[test]
    fn the_reach_is_given_only_where_it_is_less_than_the_range_and_rounded_inwards() {
        assert_eq!(within_reach([-1080, 1080], (-2000.0, 1500.0)), None);
        assert_eq!(within_reach([-1080, 1080], (-1080.0, 1080.0)), None);
        assert_eq!(
            within_reach([-1080, 1080], (-488.2, 1500.0)),
            Some([-488, 1080])
        );
        assert_eq!(within_reach([0, 800], (-5.0, 640.7)), Some([0, 640]));
        // A reach that ends on the wrong side of 0 still leaves the neutral face.
        assert_eq!(within_reach([-600, 600], (3.0, 700.0)), Some([0, 600]));
    }
}
