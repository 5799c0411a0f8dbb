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
use fdt_table::decode::offset_weights;
use fdt_table::{FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, TransformField};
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
                skip: ctx.guard_openings(m).clone(),
                fap_fps,
            },
        );
    }
    out
}

/// The least orientation `n·n′/|n|²` a skin triangle keeps in a viseme or expression: clear of
/// the fold (0) by a margin, for the streams that blend them with other FAPs.
pub const MIN_ORIENTATION: f64 = 0.2;

/// The looser least orientations tried, in turn, where the rounds towards [`MIN_ORIENTATION`]
/// stop with triangles still turned over: there the bound cannot be met, the rounds never
/// settle, and one the combination can meet may settle with none turned (as the weight
/// guard's `region::LOOSER_LADDER` does for single FAPs). Each starts from the factors the
/// last rounds stopped at; the first that turns none is kept, else the one that turns fewest,
/// if fewer. On the 30k bench face the anger and fear expressions turn 12 and 14 triangles
/// without it and none with it (from the exact sums instead, fear kept 2 and anger 12).
pub const LOOSER_ORIENTATIONS: &[f64] = &[0.1, 0.05, 0.02];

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
    build_definitions(low, defs, fap_id, tolerance, shapes, SIDE_BY_SIDE_BYTES)
}

/// [`compile_guarded`] with definitions side by side when the widest one's samples, times
/// the threads, fit in `side_by_side_bytes`.
fn build_definitions(
    low: &FaceDefTables,
    defs: &[HighLevelDef],
    fap_id: u8,
    tolerance: f64,
    shapes: &BTreeMap<String, TargetShape>,
    side_by_side_bytes: usize,
) -> HighLevelOutput {
    let mut out = HighLevelOutput::default();
    let by_fap: BTreeMap<u8, &FapTable> = low
        .tables
        .iter()
        .filter(|t| t.fap_id >= 3)
        .map(|t| (t.fap_id, t))
        .collect();
    let kind = if fap_id == 1 { "viseme" } else { "expression" };
    // A definition's samples are 64 offsets of every vertex it moves: gigabytes on a dense
    // scan, where definitions go one at a time (each parallel inside, `combine_mesh`) so that
    // the phase's peak is one definition's. On smaller meshes they also run side by side: the
    // inner loops have few blocks of rows there and the fold guard is serial. Either way
    // each definition is built alone, so the tables are the same.
    let defs: Vec<&HighLevelDef> = defs.iter().filter(|def| def.number != 0).collect();
    let sample_bytes = |def: &HighLevelDef| -> usize {
        let rows: usize = def
            .faps
            .iter()
            .filter_map(|(fap, _)| by_fap.get(fap))
            .flat_map(|t| &t.meshes)
            .map(|m| m.indices.len())
            .sum();
        rows * (FULL as usize + 1) * std::mem::size_of::<[f64; 3]>()
    };
    let widest = defs.iter().map(|d| sample_bytes(d)).max().unwrap_or(0);
    let side_by_side = widest.saturating_mul(rayon::current_num_threads()) <= side_by_side_bytes;
    let build = |def: &&HighLevelDef| {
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
    };
    let built: Vec<(Vec<String>, Option<FapTable>)> = if side_by_side {
        defs.par_iter().map(build).collect()
    } else {
        defs.iter().map(build).collect()
    };
    for (notes, table) in built {
        out.notes.extend(notes);
        out.tables.extend(table);
    }
    out.tables.sort_by_key(|t| (t.fap_id, t.high_level_select));
    out
}

/// Most bytes of samples (an upper bound: the rows of every part, 64 offsets each) that the
/// definitions being built side by side may hold at once.
const SIDE_BY_SIDE_BYTES: usize = 1 << 30;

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
    let mut after = crate::fold::limit_scales(
        &shape.positions,
        &shape.triangles,
        &offsets,
        &mut scale,
        &free,
        &shape.skip,
        MIN_ORIENTATION,
    );
    for &bound in LOOSER_ORIENTATIONS {
        if after == 0 {
            break;
        }
        let mut looser = scale.clone();
        let left = crate::fold::limit_scales(
            &shape.positions,
            &shape.triangles,
            &offsets,
            &mut looser,
            &free,
            &shape.skip,
            bound,
        );
        if left < after {
            (scale, after) = (looser, left);
        }
    }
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

/// The exact offsets of the vertices `indices` (sorted, distinct; all below `size`) at every
/// whole amplitude the decoder can be given: `exact[s][row] = Σ_j table_j(a_j · s / 63)`.
///
/// Tables come from this build and are valid; a malformed one adds nothing. Each part is read
/// once, vertex by vertex, for all 64 amplitudes while its row is in cache; every offset is the
/// decode rule's (`vertex_offset`, the bits `eval_mesh_table` gives) and each sum adds the
/// parts in their order, so the result does not depend on the loop order or the threads.
fn sampled_sums(parts: &[(&FaceDefMesh, f64)], indices: &[u32], size: usize) -> Vec<Vec<[f64; 3]>> {
    let mut slot = vec![u32::MAX; size];
    for (j, &i) in indices.iter().enumerate() {
        slot[i as usize] = j as u32;
    }
    let mut exact: Vec<Vec<[f64; 3]>> = vec![vec![[0.0; 3]; indices.len()]; FULL as usize + 1];
    // The valid parts, with the decode rule's weights at each whole `s` (`offset_weights`, the
    // terms `vertex_offset` adds, in its order), the weight of each whole interval (the same
    // at every `s`), and whether their indices are sorted (as the modelers write them).
    struct Part<'a> {
        mesh: &'a FaceDefMesh,
        n: usize,
        at: Vec<Vec<(usize, f64)>>,
        whole: Vec<f64>,
        sorted: bool,
    }
    let valid: Vec<Part> = parts
        .iter()
        .filter_map(|(m, amp)| {
            let n = m.interval_count();
            let z = m.zero_index()?;
            if n == 0 || m.validate().is_err() {
                return None;
            }
            let at: Vec<Vec<(usize, f64)>> = (0..=FULL)
                .map(|s| offset_weights(&m.borders, z, amp * f64::from(s) / f64::from(FULL)))
                .collect();
            let mut whole = vec![0.0; n];
            for &(i, w) in at.iter().flat_map(|a| a.iter().skip(1)) {
                whole[i] = w;
            }
            Some(Part {
                mesh: m,
                n,
                at,
                whole,
                sorted: m.indices.is_sorted(),
            })
        })
        .collect();
    // In parallel over blocks of rows, each block of every amplitude's samples written by one
    // worker; a row's sum adds the parts in their order, as one loop would.
    let mut blocks: Vec<Vec<&mut [[f64; 3]]>> = Vec::new();
    for e in exact.iter_mut() {
        for (b, piece) in e.chunks_mut(ROW_BLOCK).enumerate() {
            if b == blocks.len() {
                blocks.push(Vec::with_capacity(FULL as usize + 1));
            }
            blocks[b].push(piece);
        }
    }
    blocks.into_par_iter().enumerate().for_each(|(b, mut at)| {
        let (lo, hi) = (b * ROW_BLOCK, (b + 1) * ROW_BLOCK);
        // The block's vertices are `indices[lo..hi]` (slots follow the sorted indices).
        let (first, last) = (indices[lo], indices[hi.min(indices.len()) - 1]);
        // A row's whole-interval terms `w·D_i`: the same products at every amplitude, so
        // made once per row.
        let mut terms: Vec<[f64; 3]> = Vec::new();
        for part in &valid {
            let (m, n) = (part.mesh, part.n);
            // A part's rows for these vertices: a range where its indices are sorted, else
            // every row, filtered.
            let rows = if part.sorted {
                m.indices.partition_point(|i| *i < first)..m.indices.partition_point(|i| *i <= last)
            } else {
                0..m.indices.len()
            };
            for r in rows {
                let i = m.indices[r];
                let Some(&j) = slot.get(i as usize).filter(|j| **j != u32::MAX) else {
                    continue;
                };
                let j = j as usize;
                if j < lo || j >= hi {
                    continue;
                }
                let row = &m.displacements[r * n..(r + 1) * n];
                terms.clear();
                terms.extend(
                    row.iter()
                        .zip(&part.whole)
                        .map(|(d, w)| d.map(|x| w * f64::from(x))),
                );
                for (e, weights) in at.iter_mut().zip(&part.at) {
                    // `vertex_offset`: the own interval's term, then the whole intervals'.
                    let Some((&(k, w), rest)) = weights.split_first() else {
                        continue;
                    };
                    let mut o = [0.0f64; 3];
                    for c in 0..3 {
                        o[c] += w * f64::from(row[k][c]);
                    }
                    for &(i, _) in rest {
                        for c in 0..3 {
                            o[c] += terms[i][c];
                        }
                    }
                    let acc = &mut e[j - lo];
                    for c in 0..3 {
                        acc[c] += o[c];
                    }
                }
            }
        }
    });
    exact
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
    let mut exact = sampled_sums(parts, &indices, size);
    if let Some((shape, fixed)) = guard {
        *guarded = guard_combination(&indices, &mut exact, shape, fixed);
    }
    // A maximum is the same in any order (NaN is ignored by `f64::max` either way).
    let full_max = exact
        .par_iter()
        .flat_map_iter(|e| e.iter().map(|d| norm(*d)))
        .reduce(|| 0.0_f64, f64::max);
    if full_max <= 0.0 || full_max.is_nan() {
        return None;
    }
    let tol = tolerance * full_max;
    let borders = integer_borders(&exact, tol);
    let n = borders.len() - 1;
    let mut displacements = vec![[0.0f32; 3]; indices.len() * n];
    displacements
        .par_chunks_mut(n)
        .enumerate()
        .with_min_len(ROW_BLOCK)
        .for_each(|(v, out)| {
            for (d, w) in out.iter_mut().zip(borders.windows(2)) {
                let (a, b) = (w[0] as usize, w[1] as usize);
                let width = (b - a) as f64;
                *d = [0, 1, 2].map(|c| ((exact[b][v][c] - exact[a][v][c]) / width) as f32);
            }
        });
    Some(FaceDefMesh {
        target: target.to_string(),
        borders,
        indices,
        displacements,
    })
}

/// Rows per block of the parallel loops over a combination's vertices.
const ROW_BLOCK: usize = 4096;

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
            // In parallel over the vertices: a maximum does not depend on the order.
            let e = exact[s as usize]
                .par_iter()
                .enumerate()
                .with_min_len(ROW_BLOCK)
                .map(|(v, x)| {
                    let pa = exact[a as usize][v];
                    let pb = exact[b as usize][v];
                    norm([0, 1, 2].map(|c| pa[c] + (pb[c] - pa[c]) * t - x[c]))
                })
                .reduce(|| 0.0_f64, f64::max);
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

#[cfg(test)]
mod tests {
    use super::*;
    use fdt_table::vertex_offset;

    /// A deterministic stream of numbers in [-1, 1).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// A part over every `step`-th vertex from `first` below `size`, reversed when `reverse`.
    fn part(
        rng: &mut Lcg,
        borders: Vec<i32>,
        first: u32,
        step: u32,
        size: u32,
        reverse: bool,
    ) -> FaceDefMesh {
        let mut indices: Vec<u32> = (first..size).step_by(step as usize).collect();
        if reverse {
            indices.reverse();
        }
        let n = borders.len() - 1;
        let displacements = (0..indices.len() * n)
            .map(|_| [0, 1, 2].map(|_| (rng.next() * 1e-3) as f32))
            .collect();
        FaceDefMesh {
            target: "skin".into(),
            borders,
            indices,
            displacements,
        }
    }

    /// The sums as one loop over the parts, rows and amplitudes makes them.
    fn sums_in_one_loop(parts: &[(&FaceDefMesh, f64)], indices: &[u32]) -> Vec<Vec<[f64; 3]>> {
        let mut exact = vec![vec![[0.0; 3]; indices.len()]; FULL as usize + 1];
        for (m, amp) in parts {
            let (n, z) = (m.interval_count(), m.zero_index().unwrap());
            for (row, &i) in m.displacements.chunks_exact(n).zip(&m.indices) {
                let j = indices.binary_search(&i).unwrap();
                for (s, e) in exact.iter_mut().enumerate() {
                    let f = amp * s as f64 / f64::from(FULL);
                    let o = vertex_offset(&m.borders, z, row, f);
                    for c in 0..3 {
                        e[j][c] += o[c];
                    }
                }
            }
        }
        exact
    }

    #[test]
    fn sampled_sums_in_blocks_are_those_of_one_loop_bit_for_bit() {
        // More rows than a few blocks, parts that start and end inside blocks, one with its
        // indices in descending order.
        let mut rng = Lcg(7);
        let size = 3 * ROW_BLOCK as u32 + 1234;
        let parts = [
            part(&mut rng, vec![-400, -90, 0, 120, 700], 0, 1, size, false),
            part(&mut rng, vec![0, 35, 300, 1080], 5, 3, size - 700, false),
            part(&mut rng, vec![-600, 0, 600], 2, 2, size, true),
        ];
        let used: Vec<(&FaceDefMesh, f64)> = parts.iter().zip([0.7, -1.3, 0.25]).collect();
        let mut indices: Vec<u32> = parts.iter().flat_map(|m| m.indices.clone()).collect();
        indices.sort_unstable();
        indices.dedup();
        let want = sums_in_one_loop(&used, &indices);
        for threads in [1, 3] {
            let got = crate::in_pool(Some(threads), || {
                sampled_sums(&used, &indices, size as usize)
            });
            let bits = |e: &[Vec<[f64; 3]>]| -> Vec<u64> {
                e.iter().flatten().flatten().map(|x| x.to_bits()).collect()
            };
            assert!(bits(&got) == bits(&want), "{threads} threads");
        }
    }

    #[test]
    fn definitions_side_by_side_are_those_built_one_at_a_time() {
        // Low-level tables for the FAPs of the standard's visemes and expressions, each its
        // own part of one mesh; no fold guard (no target shape).
        let std = fdt_semantics::standard::standard();
        let mut rng = Lcg(11);
        let faps: BTreeSet<u8> = std
            .visemes
            .iter()
            .chain(&std.expressions)
            .flat_map(|d| d.faps.iter().map(|f| f.0))
            .collect();
        let low = FaceDefTables {
            tables: faps
                .iter()
                .map(|&fap| FapTable {
                    fap_id: fap,
                    high_level_select: 1,
                    meshes: vec![part(
                        &mut rng,
                        vec![-500, -120, 0, 80, 500],
                        u32::from(fap) % 7,
                        1 + u32::from(fap) % 3,
                        600,
                        false,
                    )],
                    transforms: Vec::new(),
                })
                .collect(),
        };
        let shapes = BTreeMap::new();
        for (fap_id, defs) in [(1u8, &std.visemes), (2u8, &std.expressions)] {
            let build = |bytes| {
                crate::in_pool(Some(3), || {
                    build_definitions(&low, defs, fap_id, 0.005, &shapes, bytes)
                })
            };
            let (alone, side) = (build(0), build(usize::MAX));
            assert!(!alone.tables.is_empty());
            assert!(
                alone.tables == side.tables,
                "FAP {fap_id}: the tables differ"
            );
            assert_eq!(alone.notes, side.notes);
        }
    }

    #[test]
    fn parallel_borders_are_those_of_one_loop() {
        // The worst error of an interval as one loop takes it, with the same splitting rule.
        fn in_one_loop(exact: &[Vec<[f64; 3]>], tol: f64) -> Vec<i32> {
            let err = |a: i32, b: i32| -> (f64, i32) {
                let mut worst = (0.0_f64, a);
                for s in a + 1..b {
                    let t = f64::from(s - a) / f64::from(b - a);
                    let e = exact[s as usize]
                        .iter()
                        .enumerate()
                        .map(|(v, x)| {
                            let (pa, pb) = (exact[a as usize][v], exact[b as usize][v]);
                            norm([0, 1, 2].map(|c| pa[c] + (pb[c] - pa[c]) * t - x[c]))
                        })
                        .fold(0.0_f64, f64::max);
                    if e > worst.0 {
                        worst = (e, s);
                    }
                }
                worst
            };
            let mut borders = vec![0, FULL];
            loop {
                let worst = borders.windows(2).map(|w| err(w[0], w[1])).fold(
                    None,
                    |best: Option<(f64, i32)>, (e, at)| {
                        if e > tol && best.is_none_or(|(x, _)| e > x) {
                            Some((e, at))
                        } else {
                            best
                        }
                    },
                );
                let Some((_, at)) = worst else { break };
                let pos = borders.partition_point(|b| *b < at);
                borders.insert(pos, at);
            }
            borders
        }
        let mut rng = Lcg(11);
        let parts = [
            part(&mut rng, vec![0, 5, 9, 20, 33, 40, 63], 0, 1, 20_000, false),
            part(&mut rng, vec![0, 17, 44, 63], 1, 2, 20_000, false),
        ];
        let used: Vec<(&FaceDefMesh, f64)> = parts.iter().zip([63.0, 40.0]).collect();
        let indices: Vec<u32> = (0..20_000).collect();
        let exact = sampled_sums(&used, &indices, 20_000);
        for tol in [1e-4, 3e-3, 2e-2] {
            let want = in_one_loop(&exact, tol);
            assert!(want.len() > 2, "{tol}: {want:?}");
            for threads in [1, 2] {
                let got = crate::in_pool(Some(threads), || integer_borders(&exact, tol));
                assert_eq!(got, want, "{tol}, {threads} threads");
            }
        }
    }
}
