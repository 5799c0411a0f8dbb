//! The high-level compiler: visemes (FAP 1) and expressions (FAP 2) as FaceDefTables with
//! `highLevelSelect`, built from the model's own low-level tables.
//!
//! A viseme or expression is defined (in `semantics/mpeg4/visemes.toml` and
//! `expressions.toml`) as amplitudes `a_j` of low-level FAPs. Its table is driven by the blend or
//! intensity `s` in 0..=63, and at `s` the face must look like the low-level FAPs applied at
//! `a_j · s / 63`. Each low-level table is piecewise linear in its own amplitude, so the sum is
//! piecewise linear in `s` with kinks where some `a_j · s / 63` crosses a border of FAP `j`; the
//! decoder only ever evaluates whole `s`, so the borders are chosen among 0..=63 such that linear
//! interpolation matches the exact sum at every whole `s` within the tolerance.
//!
//! Transform FAPs in a definition (gaze, head) become FaceDefTransforms scaled by `a_j / 63`.

use fdt_semantics::standard::HighLevelDef;
use fdt_table::{
    FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, TransformField, vertex_offset,
};
use glam::DVec3;
use rayon::prelude::*;
use std::collections::{BTreeMap, BTreeSet};

/// The largest blend / intensity value (6 bits).
pub const FULL: i32 = 63;

/// The result of compiling the visemes and expressions.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HighLevelOutput {
    /// One table per viseme (fapID 1) and expression (fapID 2) that moves anything, sorted by
    /// (fapID, highLevelSelect).
    pub tables: Vec<FapTable>,
    /// What could not be honoured (low-level FAPs the model lacks, conflicting rotations).
    pub notes: Vec<String>,
}

/// Compiles visemes (`fap_id` 1) or expressions (`fap_id` 2) from the low-level tables.
///
/// `tolerance` is a fraction of each mesh's largest displacement at full intensity: the table
/// may depart from the exact combination by at most that much at any whole amplitude.
/// Definitions numbered 0 (neutral) are skipped. No fold check: see [`compile_guarded`].
pub fn compile(
    low: &FaceDefTables,
    defs: &[HighLevelDef],
    fap_id: u8,
    tolerance: f64,
) -> HighLevelOutput {
    compile_guarded(low, defs, fap_id, tolerance, &BTreeMap::new())
}

/// The neutral shape of one target mesh, for the fold check of the combined tables.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TargetShape {
    /// Neutral positions in the mesh's local coordinates (those of the table displacements).
    pub positions: Vec<DVec3>,
    /// Its triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Triangles that are not skin (those closing the mouth and the eyes).
    pub skip: BTreeSet<u32>,
    /// Each FAP's feature point, where it is a vertex of this mesh: in a combination, the FPs
    /// of its FAPs keep the exact sum.
    pub fap_fps: BTreeMap<u8, u32>,
}

/// The shapes of a model's skin meshes for [`compile_guarded`], by target name: the mouth and
/// eye openings skipped, each FAP's feature point where it is a vertex of the mesh.
pub fn target_shapes(ctx: &crate::context::Context) -> BTreeMap<String, TargetShape> {
    let mut out = BTreeMap::new();
    for m in ctx.role_meshes("skin") {
        let Some(g) = ctx.mesh(m) else { continue };
        let fap_fps = (3..=68u8)
            .filter_map(|n| {
                let fp = ctx.model.fap_table.get(n)?.fp?;
                match ctx.model.feature_points.get(&fp)?.source {
                    fdt_semantics::FpSource::Vertex { mesh, vertex } if mesh == m => {
                        Some((n, vertex))
                    }
                    _ => None,
                }
            })
            .collect();
        out.insert(
            g.target.clone(),
            TargetShape {
                positions: ctx.model.scene.mesh(m).positions.clone(),
                triangles: g.triangles.clone(),
                skip: crate::metrics::face_openings(ctx, m),
                fap_fps,
            },
        );
    }
    out
}

/// The least orientation `n·n′/|n|²` a skin triangle keeps in a viseme or expression: clear of
/// the fold (0) by a margin, for the streams that blend them with other FAPs.
pub const MIN_ORIENTATION: f64 = 0.2;

/// [`compile`] with the fold check of the combined tables.
///
/// Each low-level table is fold-free on its own (its weights were limited for its own
/// displacement), but a combination adds displacements, and where several FAPs compress the
/// same triangles their compressions add up. For the meshes in `shapes` (by target name), the
/// combined offsets of each vertex are scaled by a factor of its own (the same at every
/// intensity, so each vertex keeps one path), the least change that keeps every skin
/// triangle's orientation above [`MIN_ORIENTATION`] ([`crate::fold::limit_scales`]); the
/// feature points of the combination's FAPs keep the exact sum. The rest of the face is the exact sum of its FAPs.
pub fn compile_guarded(
    low: &FaceDefTables,
    defs: &[HighLevelDef],
    fap_id: u8,
    tolerance: f64,
    shapes: &BTreeMap<String, TargetShape>,
) -> HighLevelOutput {
    let mut out = HighLevelOutput::default();
    let by_fap: BTreeMap<u8, &FapTable> = low
        .tables
        .iter()
        .filter(|t| t.fap_id >= 3)
        .map(|t| (t.fap_id, t))
        .collect();
    let kind = if fap_id == 1 { "viseme" } else { "expression" };
    // The definitions are independent: build them in parallel, keep their notes in order.
    let built: Vec<(Vec<String>, Option<FapTable>)> = defs
        .par_iter()
        .filter(|def| def.number != 0)
        .map(|def| {
            let mut notes = Vec::new();
            let mut used: Vec<(&FapTable, f64)> = Vec::new();
            let mut missing: Vec<u8> = Vec::new();
            for &(fap, amp) in &def.faps {
                match by_fap.get(&fap) {
                    Some(t) => used.push((t, f64::from(amp))),
                    None if amp != 0 => missing.push(fap),
                    None => {}
                }
            }
            if !missing.is_empty() {
                notes.push(format!(
                    "{kind} {} ({}): the model does not implement FAP{} {}, left out",
                    def.number,
                    def.name,
                    if missing.len() > 1 { "s" } else { "" },
                    missing
                        .iter()
                        .map(|m| m.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            let table = combine(
                &used, fap_id, def.number, tolerance, &mut notes, kind, shapes,
            );
            let moves = !table.meshes.is_empty() || !table.transforms.is_empty();
            (notes, moves.then_some(table))
        })
        .collect();
    for (notes, table) in built {
        out.notes.extend(notes);
        out.tables.extend(table);
    }
    out.tables.sort_by_key(|t| (t.fap_id, t.high_level_select));
    out
}

fn combine(
    used: &[(&FapTable, f64)],
    fap_id: u8,
    select: u8,
    tolerance: f64,
    notes: &mut Vec<String>,
    kind: &str,
    shapes: &BTreeMap<String, TargetShape>,
) -> FapTable {
    let mut table = FapTable {
        fap_id,
        high_level_select: select,
        meshes: Vec::new(),
        transforms: Vec::new(),
    };
    // Meshes: group the parts by target.
    let mut by_target: BTreeMap<&str, Vec<(&FaceDefMesh, f64)>> = BTreeMap::new();
    for (t, amp) in used {
        for m in &t.meshes {
            by_target
                .entry(m.target.as_str())
                .or_default()
                .push((m, *amp));
        }
    }
    for (target, parts) in by_target {
        let mut guarded = 0;
        let shape = shapes.get(target);
        let fixed: BTreeSet<u32> = used
            .iter()
            .filter_map(|(t, _)| shape.and_then(|s| s.fap_fps.get(&t.fap_id)).copied())
            .collect();
        let guard = shape.map(|s| (s, &fixed));
        if let Some(m) = combine_mesh(target, &parts, tolerance, guard, &mut guarded) {
            table.meshes.push(m);
        }
        if guarded > 0 {
            notes.push(format!(
                "{kind} {select}: {guarded} vertices of `{target}` move by other than the sum of their FAPs, so that no triangle folds where the FAPs' compressions add up"
            ));
        }
    }
    // Transforms: scale each by a_j / 63; sum those on the same node and field.
    let mut by_slot: BTreeMap<(String, u8), FaceDefTransform> = BTreeMap::new();
    for (t, amp) in used {
        let k = amp / f64::from(FULL);
        for tr in &t.transforms {
            let key = (tr.target.clone(), field_no(tr.field));
            let scaled = scale_transform(tr, k);
            match by_slot.get_mut(&key) {
                None => {
                    by_slot.insert(key, scaled);
                }
                Some(prev) => {
                    if !merge_transform(prev, &scaled) {
                        notes.push(format!(
                            "{kind} {select}: two rotations about different axes drive `{}`; only FAP {}'s is kept",
                            tr.target, t.fap_id
                        ));
                        *prev = scaled;
                    }
                }
            }
        }
    }
    table.transforms = by_slot.into_values().collect();
    table
}

fn field_no(f: TransformField) -> u8 {
    match f {
        TransformField::Rotation => 1,
        TransformField::Scale => 2,
        TransformField::Translation => 3,
    }
}

fn scale_transform(tr: &FaceDefTransform, k: f64) -> FaceDefTransform {
    let mut s = tr.clone();
    s.rotation[3] = (f64::from(tr.rotation[3]) * k) as f32;
    for c in 0..3 {
        s.translation[c] = (f64::from(tr.translation[c]) * k) as f32;
        // scaleDef is a change per unit added to the neutral scale, so it scales like the others.
        s.scale[c] = (f64::from(tr.scale[c]) * k) as f32;
    }
    s
}

/// Adds `b` into `a` (same node and field). Rotations add only about the same axis.
fn merge_transform(a: &mut FaceDefTransform, b: &FaceDefTransform) -> bool {
    match a.field {
        TransformField::Rotation => {
            let same = (0..3).all(|c| (a.rotation[c] - b.rotation[c]).abs() < 1e-6);
            let opposite = (0..3).all(|c| (a.rotation[c] + b.rotation[c]).abs() < 1e-6);
            if same {
                a.rotation[3] += b.rotation[3];
            } else if opposite {
                a.rotation[3] -= b.rotation[3];
            } else {
                return false;
            }
        }
        TransformField::Scale => {
            for c in 0..3 {
                a.scale[c] += b.scale[c];
            }
        }
        TransformField::Translation => {
            for c in 0..3 {
                a.translation[c] += b.translation[c];
            }
        }
    }
    true
}

/// Scales the combined offsets (`exact[s][row]` of vertex `indices[row]`) per vertex so that no
/// skin triangle of `shape` folds (see [`compile_guarded`]). Returns how many vertices changed.
/// `fixed` are the feature points of the combination's FAPs.
fn guard_combination(
    indices: &[u32],
    exact: &mut [Vec<[f64; 3]>],
    shape: &TargetShape,
    fixed: &BTreeSet<u32>,
) -> usize {
    let n = shape.positions.len();
    if indices.iter().any(|i| *i as usize >= n) {
        return 0;
    }
    // The fold check at full intensity and at two intermediate ones.
    let samples: Vec<usize> = [FULL / 3, 2 * FULL / 3, FULL]
        .iter()
        .map(|s| *s as usize)
        .filter(|s| *s < exact.len())
        .collect();
    let offsets: Vec<Vec<DVec3>> = samples
        .iter()
        .map(|&s| {
            let mut o = vec![DVec3::ZERO; n];
            for (row, &v) in indices.iter().enumerate() {
                o[v as usize] = DVec3::from_array(exact[s][row]);
            }
            o
        })
        .collect();
    let mut scale = vec![1.0; n];
    let free: Vec<bool> = (0..n as u32).map(|v| !fixed.contains(&v)).collect();
    let before = crate::fold::turned_over_by_offsets(
        &shape.positions,
        &shape.triangles,
        &offsets,
        &scale,
        &shape.skip,
    );
    let after = crate::fold::limit_scales(
        &shape.positions,
        &shape.triangles,
        &offsets,
        &mut scale,
        &free,
        &shape.skip,
        MIN_ORIENTATION,
    );
    // Where the bound cannot be met (conflicting triangles), keep the exact sum unless the
    // rounds folded fewer triangles.
    if after > before || (after == before && before > 0) {
        return 0;
    }
    let mut changed = 0;
    for (row, &v) in indices.iter().enumerate() {
        let k = scale[v as usize];
        if k != 1.0 {
            changed += 1;
            for at in exact.iter_mut() {
                at[row] = at[row].map(|c| c * k);
            }
        }
    }
    changed
}

/// The combined table of one mesh, or `None` when nothing moves.
fn combine_mesh(
    target: &str,
    parts: &[(&FaceDefMesh, f64)],
    tolerance: f64,
    guard: Option<(&TargetShape, &BTreeSet<u32>)>,
    guarded: &mut usize,
) -> Option<FaceDefMesh> {
    let size = parts
        .iter()
        .flat_map(|(m, _)| m.indices.iter())
        .map(|i| *i as usize + 1)
        .max()?;
    let mut indices: Vec<u32> = parts
        .iter()
        .flat_map(|(m, _)| m.indices.iter().copied())
        .collect();
    indices.sort_unstable();
    indices.dedup();
    // Exact offsets at every whole amplitude the decoder can be given: Σ_j table_j(a_j · s / 63).
    // Tables come from this build and are valid; a malformed one adds nothing. Each part is
    // read once, vertex by vertex, for all 64 amplitudes while its row is in cache; every
    // offset is the decode rule's (`vertex_offset`, the bits `eval_mesh_table` gives) and each
    // amplitude's sum adds the parts in the same order, so the result does not depend on the
    // loop order.
    let mut slot = vec![u32::MAX; size];
    for (j, &i) in indices.iter().enumerate() {
        slot[i as usize] = j as u32;
    }
    let mut exact: Vec<Vec<[f64; 3]>> = vec![vec![[0.0; 3]; indices.len()]; FULL as usize + 1];
    for (m, amp) in parts {
        let n = m.interval_count();
        let Some(z) = m.zero_index() else { continue };
        if n == 0 || m.validate().is_err() {
            continue;
        }
        let fs: Vec<f64> = (0..=FULL)
            .map(|s| amp * f64::from(s) / f64::from(FULL))
            .collect();
        for (row, &i) in m.displacements.chunks_exact(n).zip(&m.indices) {
            let Some(&j) = slot.get(i as usize).filter(|j| **j != u32::MAX) else {
                continue;
            };
            for (e, f) in exact.iter_mut().zip(&fs) {
                let o = vertex_offset(&m.borders, z, row, *f);
                let acc = &mut e[j as usize];
                for c in 0..3 {
                    acc[c] += o[c];
                }
            }
        }
    }
    if let Some((shape, fixed)) = guard {
        *guarded = guard_combination(&indices, &mut exact, shape, fixed);
    }
    let full_max = exact
        .iter()
        .flatten()
        .map(|d| norm(*d))
        .fold(0.0_f64, f64::max);
    if full_max <= 0.0 || full_max.is_nan() {
        return None;
    }
    let tol = tolerance * full_max;
    let borders = integer_borders(&exact, tol);
    let n = borders.len() - 1;
    let mut displacements = Vec::with_capacity(indices.len() * n);
    for (v, _) in indices.iter().enumerate() {
        for w in borders.windows(2) {
            let (a, b) = (w[0] as usize, w[1] as usize);
            let width = (b - a) as f64;
            let d = [0, 1, 2].map(|c| ((exact[b][v][c] - exact[a][v][c]) / width) as f32);
            displacements.push(d);
        }
    }
    Some(FaceDefMesh {
        target: target.to_string(),
        borders,
        indices,
        displacements,
    })
}

fn norm(d: [f64; 3]) -> f64 {
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Borders among 0..=63 (always 0 and 63) so that interpolating `exact` between them is within
/// `tol` of it at every whole amplitude; splits the worst interval at its worst point.
pub fn integer_borders(exact: &[Vec<[f64; 3]>], tol: f64) -> Vec<i32> {
    let last = exact.len().saturating_sub(1) as i32;
    let mut borders = vec![0, last.max(1)];
    if exact.len() < 2 {
        return borders;
    }
    let err = |a: i32, b: i32| -> (f64, i32) {
        let mut worst = (0.0_f64, a);
        for s in a + 1..b {
            let t = f64::from(s - a) / f64::from(b - a);
            let e = exact[s as usize]
                .iter()
                .enumerate()
                .map(|(v, x)| {
                    let pa = exact[a as usize][v];
                    let pb = exact[b as usize][v];
                    norm([0, 1, 2].map(|c| pa[c] + (pb[c] - pa[c]) * t - x[c]))
                })
                .fold(0.0_f64, f64::max);
            if e > worst.0 {
                worst = (e, s);
            }
        }
        worst
    };
    // The error of each interval, kept: a split changes only the two intervals it makes.
    let mut errs: Vec<(f64, i32)> = vec![err(borders[0], borders[1])];
    loop {
        let mut split: Option<(f64, i32)> = None;
        for &(e, at) in &errs {
            if e > tol && split.is_none_or(|(x, _)| e > x) {
                split = Some((e, at));
            }
        }
        let Some((_, at)) = split else { break };
        let pos = borders.partition_point(|b| *b < at);
        borders.insert(pos, at);
        let (a, b) = (borders[pos - 1], borders[pos + 1]);
        errs.splice(pos - 1..pos, [err(a, at), err(at, b)]);
    }
    borders
}
