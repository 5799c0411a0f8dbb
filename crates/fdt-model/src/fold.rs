//! Fold guard: weights whose gradient never turns a triangle over.
//!
//! A group of vertices that moves by `w_i · D` (a weight times one displacement vector, as
//! translations and, in the frontal plane, slides do) keeps a triangle's orientation exactly
//! when `1 + D·∇w > 0`, where `∇w` is the gradient of the weights interpolated linearly over the
//! triangle, taken in the triangle's own plane: with edges `e1, e2`, normal `n` and the moved
//! edges `e_k + Δw_k D`, the cross term `D × D` vanishes and
//! `n · n' = |n|² (1 + D·∇w)`. The condition is linear in the weights, so it can be enforced by
//! projection: every triangle whose compression `−D·∇w` exceeds [`MAX_COMPRESSION`] at either end
//! of the FAP's range has its free weights moved (least norm) onto the limit, all triangles at
//! once (Jacobi, so the result does not depend on the triangle order and a symmetric mesh keeps
//! symmetric weights), until none exceeds it or the rounds stall ([`crate::projection`]). The
//! FP keeps weight 1 and vertices outside the region keep 0, so the falloff stretches inside the
//! region wherever the region is short along `D`.

use crate::projection::{self, Verdict};
use glam::DVec3;
use std::collections::BTreeSet;

/// The largest compression `−D·∇w` a triangle may get at a range end (1 would be the fold).
/// Below 1 by a margin so that FAPs combined in visemes and expressions, and the depth that
/// slides add, stay clear of the fold too.
pub const MAX_COMPRESSION: f64 = fdt_semantics::lip_band::MAX_COMPRESSION;

/// What a weight guard's coverage note says after "N weights lowered": the compression the
/// weights keep, `worst` (the largest over the range ends), against [`MAX_COMPRESSION`] and the
/// fold at 1. `triangle` names what is guarded ("triangle", "skin triangle"), `group` what moves
/// ("region", "group").
pub fn compression_note(worst: f64, triangle: &str, group: &str) -> String {
    let max = MAX_COMPRESSION;
    if worst <= max * 1.001 {
        format!("so that no {triangle} folds at the range ends (compression ≤ {max})")
    } else if worst < 1.0 {
        format!(
            "so that no {triangle} folds at the range ends (compression ≤ {worst:.2}: the {group} leaves no room for {max})"
        )
    } else {
        format!(
            "against folds at the range ends; a {triangle}'s compression stays {worst:.2} (1 is the fold)"
        )
    }
}

/// A triangle's weight-gradient basis: `∇w = Σ w_i c_i` in the triangle's plane.
fn gradient_basis(a: DVec3, b: DVec3, c: DVec3) -> Option<[DVec3; 3]> {
    let (e1, e2) = (b - a, c - a);
    let n = e1.cross(e2);
    let nn = n.length_squared();
    let scale = e1.length_squared().max(e2.length_squared());
    if nn.is_nan() || nn <= 1e-18 * scale * scale || !nn.is_finite() {
        return None;
    }
    let c1 = e2.cross(n) / nn;
    let c2 = n.cross(e1) / nn;
    Some([-(c1 + c2), c1, c2])
}

/// The worst compression `−D·∇w` over the triangles of `g` (those not in `skip`) for each `D`.
pub fn worst_compression(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    weights: &[f64],
    displacements: &[DVec3],
    skip: &BTreeSet<u32>,
) -> f64 {
    compressions(positions, triangles, weights, displacements, skip)
        .map(|(_, c)| c)
        .fold(0.0, f64::max)
}

/// Each triangle of the group (a corner with a weight, not in `skip`) with its worst
/// compression `−D·∇w` over `displacements`, in triangle order.
pub fn compressions<'a>(
    positions: &'a [DVec3],
    triangles: &'a [[u32; 3]],
    weights: &'a [f64],
    displacements: &'a [DVec3],
    skip: &'a BTreeSet<u32>,
) -> impl Iterator<Item = (usize, f64)> + 'a {
    triangles.iter().enumerate().filter_map(move |(t, tri)| {
        let [i, j, k] = tri.map(|v| v as usize);
        let (wi, wj, wk) = (weights.get(i)?, weights.get(j)?, weights.get(k)?);
        // Most triangles lie outside the group: test that before the set lookup.
        if (*wi == 0.0 && *wj == 0.0 && *wk == 0.0) || skip.contains(&(t as u32)) {
            return None;
        }
        let (a, b, c) = (positions.get(i)?, positions.get(j)?, positions.get(k)?);
        let c = gradient_basis(*a, *b, *c)?;
        let grad = c[0] * *wi + c[1] * *wj + c[2] * *wk;
        let worst = displacements
            .iter()
            .map(|d| -d.dot(grad))
            .fold(0.0_f64, f64::max);
        Some((t, worst))
    })
}

/// Lowers the weight gradients of one mesh's group until no triangle's compression exceeds
/// `limit` for any of `displacements` (vectors in the frame of `positions`: the group's
/// displacement at weight 1 at each end of the range). `weights` holds every vertex of the
/// mesh (0 outside the group);
/// `free` says which may change (the group's members but the FP); `skip` are triangles that
/// are not skin (those closing an opening). Returns the worst compression left.
///
/// The rounds are those of [`crate::projection::run`]: each a Jacobi step over the triangles
/// that can be violated, so a round costs what the moving front costs, not the region; where
/// the limit cannot be met they stop after [`projection::STALL_ROUNDS`] without progress, at
/// the best weights found.
pub fn limit_weights(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    weights: &mut [f64],
    free: &[bool],
    displacements: &[DVec3],
    skip: &BTreeSet<u32>,
    limit: f64,
) -> f64 {
    let n = weights.len().min(free.len()).min(positions.len());
    // The triangles that touch a free vertex, in triangle order, with the slope `D·c_k` of
    // each corner for each displacement.
    let nd = displacements.len();
    let mut idx: Vec<[usize; 3]> = Vec::new();
    let mut slopes: Vec<[f64; 3]> = Vec::new();
    // Per triangle, which corners are free; per slope, the squared norm over the free
    // corners that a push divides by (the same sum as where it is used, made once).
    let mut frees: Vec<[bool; 3]> = Vec::new();
    let mut denoms: Vec<f64> = Vec::new();
    for (t, tri) in triangles.iter().enumerate() {
        let tri = tri.map(|v| v as usize);
        if tri.iter().any(|&i| i >= n) || !tri.iter().any(|&i| free[i]) {
            continue;
        }
        if skip.contains(&(t as u32)) {
            continue;
        }
        let Some(c) = gradient_basis(positions[tri[0]], positions[tri[1]], positions[tri[2]])
        else {
            continue;
        };
        idx.push(tri);
        let f = tri.map(|i| free[i]);
        frees.push(f);
        for d in displacements {
            let s = c.map(|ci| d.dot(ci));
            slopes.push(s);
            denoms.push((0..3).filter(|&k| f[k]).map(|k| s[k] * s[k]).sum());
        }
    }
    // Project onto a slightly stricter limit so that the rounds converge from inside.
    let target = limit * 0.98;
    projection::run(
        &idx,
        weights,
        (0.0, 1.0),
        Some(projection::STALL_ROUNDS),
        |r, w, pushes| {
            let tri = &idx[r];
            let f = &frees[r];
            let wt = tri.map(|i| w[i]);
            let mut verdict = Verdict::default();
            let range = r * nd..(r + 1) * nd;
            for (s, &denom) in slopes[range.clone()].iter().zip(&denoms[range]) {
                let val: f64 = (0..3).map(|k| wt[k] * s[k]).sum();
                if val >= -limit {
                    continue;
                }
                verdict.violated = true;
                verdict.flipped |= val <= -1.0;
                verdict.excess = verdict.excess.max(-limit - val);
                let need = -target - val;
                if denom <= 0.0 {
                    continue;
                }
                for k in 0..3 {
                    if f[k] {
                        pushes.push(tri[k], need * s[k] / denom);
                    }
                }
            }
            verdict
        },
    );
    worst_compression(positions, triangles, weights, displacements, skip)
}

/// The normal of a moved triangle must stay within this cosine of its neutral normal (a
/// little short of the fold at 0, for combined FAPs).
pub const MIN_NORMAL_COSINE: f64 = 0.7;

/// Blend steps per round of [`blend_until_unfolded`].
const BLEND_STEP: f64 = 0.25;

/// Makes a group's displacement paths fold-free by blending vertices towards a fold-free
/// fallback.
///
/// `ids` are the group's vertices of the mesh (`positions`, `triangles`), `paths[i][k]` the
/// displacement (in the frame of `positions`) of
/// `ids[i]` at border `k`, `safe[i]` a fallback known not to fold (a common displacement vector
/// times the vertex's weight, which the weight guard cleared). Wherever a triangle's normal at
/// some border turns further than [`MIN_NORMAL_COSINE`] allows, its vertices that are not
/// `fixed` move a step towards their fallback, at every border alike so each path stays one
/// path; rounds repeat until no triangle does. Returns how many vertices were blended.
pub fn blend_until_unfolded(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    ids: &[u32],
    fixed: &[bool],
    paths: &mut [Vec<DVec3>],
    safe: &[Vec<DVec3>],
    skip: &BTreeSet<u32>,
) -> usize {
    blend_on_surface(
        positions, triangles, ids, fixed, paths, safe, skip, None, true,
    )
    .changed
}

/// Whether triangle `t`'s normal at some border `k < borders` turns from its neutral normal
/// to a cosine that `turned` accepts. The corners' rows and the neutral normal are looked up
/// once per triangle, not per border (the same values, so the same cosines).
fn turns(
    positions: &[DVec3],
    row: &[usize],
    paths: &[Vec<DVec3>],
    t: &[usize; 3],
    borders: usize,
    turned: impl Fn(f64) -> bool,
) -> bool {
    let p0 = t.map(|v| positions[v]);
    let n0 = (p0[1] - p0[0]).cross(p0[2] - p0[0]);
    let l0 = n0.length();
    let path = t.map(|v| row.get(v).and_then(|r| paths.get(*r)));
    (0..borders).any(|k| {
        // A corner without a row (or past its path's end) stays: it moves by zero.
        let p1: [DVec3; 3] = std::array::from_fn(|c| {
            p0[c]
                + path[c]
                    .and_then(|p| p.get(k))
                    .copied()
                    .unwrap_or(DVec3::ZERO)
        });
        turned(cosine_to(n0, l0, p1))
    })
}

/// The cosine between a triangle's neutral normal `n0` (of length `l0`) and its normal with
/// corners `p1`; 1 where either is degenerate.
fn cosine_to(n0: DVec3, l0: f64, p1: [DVec3; 3]) -> f64 {
    let n1 = (p1[1] - p1[0]).cross(p1[2] - p1[0]);
    let len = l0 * n1.length();
    if len == 0.0 { 1.0 } else { n0.dot(n1) / len }
}

/// Row `r`'s fallback on the surface: `safe[r]` projected by `project` (made on first use and
/// kept in `projected`), or `safe[r]` itself without a projection.
fn on_surface<'a>(
    projected: &'a mut [Option<Vec<DVec3>>],
    safe: &'a [Vec<DVec3>],
    project: Option<&dyn Fn(usize, DVec3) -> DVec3>,
    r: usize,
) -> Option<&'a Vec<DVec3>> {
    let s = safe.get(r)?;
    let Some(project) = project else {
        return Some(s);
    };
    let p = projected.get_mut(r)?;
    Some(p.get_or_insert_with(|| s.iter().map(|d| project(r, *d)).collect()))
}

/// A row's path at blend parameter `l` ≤ 1 from its original path `o` towards its fallback
/// `s`, put on the surface by `project`.
fn along_surface(o: &[DVec3], s: &[DVec3], l: f64, project: impl Fn(DVec3) -> DVec3) -> Vec<DVec3> {
    o.iter()
        .zip(s)
        .map(|(a, b)| project(a.lerp(*b, l)))
        .collect()
}

/// A row's path at blend parameter `l` > 1: from its fallback projected onto the surface `p`
/// towards the fallback `s` itself.
fn off_surface(p: &[DVec3], s: &[DVec3], l: f64) -> Vec<DVec3> {
    p.iter().zip(s).map(|(c, b)| c.lerp(*b, l - 1.0)).collect()
}

/// Cosines and shortfalls closer than this count as equal in [`Tilt`]'s comparisons, so that
/// a mirror image of the mesh, whose numbers differ in the last bits, takes the same steps.
const TILT_TIE: f64 = 1e-9;

/// How far a row's triangles tilt: the least cosine between a triangle's neutral and moved
/// normal over its borders, and the summed shortfall below [`MIN_NORMAL_COSINE`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Tilt {
    least: f64,
    shortfall: f64,
}

impl Tilt {
    /// Better in the least cosine, or as good there and no more short of the limit in sum;
    /// "as good" within [`TILT_TIE`] (see there).
    fn no_worse_than(self, before: Tilt) -> bool {
        self.least > before.least + TILT_TIE
            || (self.least >= before.least - TILT_TIE
                && self.shortfall <= before.shortfall + TILT_TIE)
    }
}

/// The [`Tilt`] of the triangles `of_row` (indices into `tris`) of row `r`, with `alt` in place
/// of that row's path when given.
fn row_tilt(
    positions: &[DVec3],
    row: &[usize],
    paths: &[Vec<DVec3>],
    tris: &[[usize; 3]],
    of_row: &[u32],
    r: usize,
    alt: Option<&[DVec3]>,
) -> Tilt {
    let borders = paths.first().map_or(0, Vec::len);
    let offset = |v: usize, k: usize| -> DVec3 {
        let rv = row[v];
        let path = if rv == r { alt } else { None };
        path.or_else(|| paths.get(rv).map(Vec::as_slice))
            .and_then(|p| p.get(k))
            .copied()
            .unwrap_or(DVec3::ZERO)
    };
    let mut tilt = Tilt {
        least: f64::INFINITY,
        shortfall: 0.0,
    };
    for t in of_row.iter().map(|&i| &tris[i as usize]) {
        let p0 = t.map(|v| positions[v]);
        let n0 = (p0[1] - p0[0]).cross(p0[2] - p0[0]);
        let l0 = n0.length();
        for k in 0..borders {
            let c = cosine_to(n0, l0, t.map(|v| positions[v] + offset(v, k)));
            tilt.least = tilt.least.min(c);
            tilt.shortfall += (MIN_NORMAL_COSINE - c).max(0.0);
        }
    }
    tilt
}

/// [`blend_until_unfolded`] that keeps the blend on a surface where it can.
///
/// With `project` (`project(row, displacement)` returns the displacement of `ids[row]` moved
/// to the nearest point of the neutral surface) a vertex blends in two stages, λ ∈ [0, 2]:
/// up to 1 towards its fallback projected onto the surface (it slides along the skin), and
/// beyond 1, only where the projected fallback still turns a triangle and `may_leave` allows
/// it, off the surface towards the fallback itself (without it, what still turns is left to
/// [`unfold_paths`]). Each step is taken only where it leaves the vertex's own triangles no
/// more tilted (on a curved sheet a step towards the fallback can tilt them further: it would
/// leave the skin for nothing). Vertices of a triangle that stays turned over even there go
/// back to the surface: leaving it bought nothing. Without `project` this is
/// [`blend_until_unfolded`], which takes every step.
/// Returns how many vertices were blended and how many of them stepped off the surface.
#[allow(clippy::too_many_arguments)]
pub fn blend_on_surface(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    ids: &[u32],
    fixed: &[bool],
    paths: &mut [Vec<DVec3>],
    safe: &[Vec<DVec3>],
    skip: &BTreeSet<u32>,
    project: Option<&dyn Fn(usize, DVec3) -> DVec3>,
    may_leave: bool,
) -> Blended {
    let has_projection = project.is_some();
    let top = if has_projection && may_leave {
        2.0
    } else {
        1.0
    };
    let surface = project;
    let project = |r: usize, d: DVec3| project.map_or(d, |p| p(r, d));
    let n = positions.len();
    let row = rows(ids, n);
    // The group's triangles (the cheap test first: most of the mesh is outside the group).
    let tris: Vec<[usize; 3]> = triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| (t, tri.map(|v| v as usize)))
        .filter(|(_, t)| t.iter().all(|&v| v < n) && t.iter().any(|&v| row[v] != usize::MAX))
        .filter(|(t, _)| !skip.contains(&(*t as u32)))
        .map(|(_, t)| t)
        .collect();
    let borders = paths.first().map_or(0, Vec::len);
    // A row's path before its first blend step, kept only for the rows that blend: on a dense
    // scan a copy of every path is gigabytes, and most rows never move.
    let mut original: Vec<Option<Vec<DVec3>>> = vec![None; paths.len()];
    // A row's fallback projected onto the surface, made when the row first blends past 1
    // (most never do; each is a nearest-point query per border, whose answer does not depend
    // on the order of the queries). Without a projection it is the fallback itself.
    let mut projected: Vec<Option<Vec<DVec3>>> = vec![None; safe.len()];
    let mut lambda = vec![0.0f64; ids.len()];
    let rounds = (top / BLEND_STEP).ceil() as usize + 1;
    // The triangles of each row: after the first round only those with a corner that was
    // bumped can turn differently (one turned with no corner left to bump stays as it is).
    let mut of_row: Vec<Vec<u32>> = vec![Vec::new(); ids.len()];
    for (i, t) in tris.iter().enumerate() {
        for &v in t {
            if let Some(r) = of_row.get_mut(row[v]) {
                r.push(i as u32);
            }
        }
    }
    let mut check: Vec<u32> = (0..tris.len() as u32).collect();
    let mut queued = vec![false; tris.len()];
    // A row's next step, tested and not taken yet, with its blend parameter: the projection is
    // the costly part of a step, and a step depends only on the row and the parameter, so a
    // row turned down in one round is tested again on the same path in the next.
    let mut tested: Vec<Option<(f64, Vec<DVec3>)>> = vec![None; ids.len()];
    for _ in 0..rounds {
        let mut bump = vec![false; ids.len()];
        let bumpable = |v: usize| {
            let r = row[v];
            r != usize::MAX && !fixed[r] && lambda[r] < top
        };
        for t in check.iter().map(|&i| &tris[i as usize]) {
            // A triangle with no corner left to bump changes nothing: not measured.
            if t.iter().any(|&v| bumpable(v))
                && turns(positions, &row, paths, t, borders, |c| {
                    c < MIN_NORMAL_COSINE
                })
            {
                for &v in t {
                    if bumpable(v) {
                        bump[row[v]] = true;
                    }
                }
            }
        }
        if !bump.iter().any(|b| *b) {
            break;
        }
        if has_projection {
            // On the skin, a step towards the fallback is taken only where it does not make
            // the row's own triangles worse: on a curved sheet the fallback can tilt them
            // further, and then the step would leave the skin and buy nothing.
            for r in 0..ids.len() {
                if bump[r] {
                    let l = (lambda[r] + BLEND_STEP).min(top);
                    if tested[r].as_ref().is_none_or(|(at, _)| *at != l) {
                        let o = original[r].as_deref().unwrap_or(&paths[r]);
                        let step = if l <= 1.0 {
                            along_surface(o, &safe[r], l, |d| project(r, d))
                        } else if let Some(p) = on_surface(&mut projected, safe, surface, r) {
                            off_surface(p, &safe[r], l)
                        } else {
                            bump[r] = false;
                            continue;
                        };
                        tested[r] = Some((l, step));
                    }
                    let Some((_, step)) = &tested[r] else {
                        continue;
                    };
                    let now = row_tilt(positions, &row, paths, &tris, &of_row[r], r, None);
                    let next = row_tilt(positions, &row, paths, &tris, &of_row[r], r, Some(step));
                    bump[r] = next.no_worse_than(now);
                }
            }
            if !bump.iter().any(|b| *b) {
                break;
            }
        }
        let mut next = Vec::new();
        for r in 0..ids.len() {
            if !bump[r] {
                continue;
            }
            for &i in &of_row[r] {
                if !queued[i as usize] {
                    queued[i as usize] = true;
                    next.push(i);
                }
            }
            lambda[r] = (lambda[r] + BLEND_STEP).min(top);
            let l = lambda[r];
            let (Some(path), Some(s)) = (paths.get_mut(r), safe.get(r)) else {
                continue;
            };
            let o = original[r].get_or_insert_with(|| path.clone());
            if let Some((_, step)) = tested.get_mut(r).and_then(Option::take) {
                *path = step;
            } else if l <= 1.0 {
                *path = along_surface(o, s, l, |d| project(r, d));
            } else if let Some(p) = on_surface(&mut projected, safe, surface, r) {
                *path = off_surface(p, s, l);
            }
        }
        next.sort_unstable();
        for &i in &next {
            queued[i as usize] = false;
        }
        check = next;
    }
    // Counted before any goes back: the rows whose blend stepped off the surface.
    let stepped_off = if has_projection {
        lambda.iter().filter(|l| **l > 1.0).count()
    } else {
        lambda.iter().filter(|l| **l > 0.0).count()
    };
    let mut back = vec![false; ids.len()];
    let off_surface = |v: usize| row[v] != usize::MAX && lambda[row[v]] > 1.0;
    for t in &tris {
        // Only a triangle with a corner off the surface can send one back.
        if t.iter().any(|&v| off_surface(v))
            && turns(positions, &row, paths, t, borders, |c| c <= 0.0)
        {
            for &v in t {
                if off_surface(v) {
                    back[row[v]] = true;
                }
            }
        }
    }
    for r in 0..ids.len() {
        if back[r]
            && let (Some(p), Some(c)) = (
                paths.get_mut(r),
                on_surface(&mut projected, safe, surface, r),
            )
        {
            p.clone_from(c);
            lambda[r] = 1.0;
        }
    }
    let off_skin = if has_projection { 1.0 } else { 0.0 };
    Blended {
        changed: lambda.iter().filter(|l| **l > 0.0).count(),
        stepped_off,
        off: (0..ids.len()).filter(|&r| lambda[r] > off_skin).collect(),
    }
}

/// What [`blend_on_surface`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Blended {
    /// Vertices blended (any step).
    pub changed: usize,
    /// Of those, the vertices whose blend stepped off the surface (past their projected
    /// fallback; without a projection, all of them), including any that went back onto it
    /// because leaving bought nothing.
    pub stepped_off: usize,
    /// The rows whose paths end off the surface, towards their fallback (without a
    /// projection, every row blended), in row order.
    pub off: Vec<usize>,
}

/// The least orientation `n·n′/|n|²` [`unfold_paths`] leaves a triangle: clear of the fold.
pub const MIN_PATH_ORIENTATION: f64 = 0.1;

/// The final fold check of one FAP's table on one mesh: where the group's displacement paths
/// (`paths[r][k]`: vertex `ids[r]` at border `k`, in the frame of `positions`) still turn a
/// triangle over at some border (what the weight guard and the blend could not prevent: a
/// group that is not one vector times a weight, the depth a slide adds), each vertex's path is
/// scaled by a factor of its own ([`limit_scales`], every border alike) until no triangle keeps
/// less than [`MIN_PATH_ORIENTATION`] of its orientation. `fixed` rows (the FP) keep their
/// paths. The paths change only when that folds fewer triangles. Returns how many paths
/// changed and how many triangles are still turned over.
///
/// For a group that slides on a surface, `project(row, offset)` moves an offset to the nearest
/// point of the surface (as in [`blend_on_surface`]): the scaled paths are chords off it, and
/// each goes back onto it where that leaves every triangle the scaled rows touch at least
/// [`MIN_PATH_ORIENTATION`] of its orientation (or no less than the chords left it) and turns no
/// more triangles over.
///
/// Where the bounds conflict the rounds stop after `stall` rounds without progress
/// ([`projection::STALL_ROUNDS`] for most callers), at the best factors found.
#[allow(clippy::too_many_arguments)]
pub fn unfold_paths(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    ids: &[u32],
    fixed: &[bool],
    paths: &mut [Vec<DVec3>],
    skip: &BTreeSet<u32>,
    project: Option<&dyn Fn(usize, DVec3) -> DVec3>,
    stall: usize,
) -> Unfolded {
    // Nothing turned is the common case: counted from the rows, without the problem's copy
    // of every path (the same count as the problem's own).
    let before = turned_over_by_paths(positions, triangles, ids, paths, skip);
    let unchanged = Unfolded {
        changed: 0,
        turned: before,
        chords: Vec::new(),
    };
    if before == 0 {
        return unchanged;
    }
    let n = positions.len();
    let samples = paths.iter().map(Vec::len).max().unwrap_or(0);
    // The last row of a vertex listed twice is the one that counts.
    let row = rows(ids, n);
    let problem = ScaleProblem::new(positions, triangles, skip, samples, n, |v, k| {
        row_offset(&row, paths, v, k).map(|d| (d, !fixed.get(row[v]).copied().unwrap_or(true)))
    });
    let mut scale = vec![1.0; problem.vertex.len()];
    let after = problem.limit(&mut scale, MIN_PATH_ORIENTATION, stall);
    if after >= before {
        return unchanged;
    }
    let mut factor = vec![1.0; n];
    for (l, &v) in problem.vertex.iter().enumerate() {
        factor[v] = scale[l];
    }
    let mut scaled = Vec::new();
    for (r, &v) in ids.iter().enumerate() {
        let Some(k) = factor.get(v as usize).copied() else {
            continue;
        };
        if k != 1.0
            && let Some(p) = paths.get_mut(r)
        {
            scaled.push(r);
            for d in p.iter_mut() {
                *d *= k;
            }
        }
    }
    // The problem counts the scaled offsets with the arithmetic of `turned_over_by_paths`.
    let unfolded = Unfolded {
        changed: scaled.len(),
        turned: after,
        chords: scaled.clone(),
    };
    let Some(project) = project else {
        return unfolded;
    };
    // On a surface the scaled paths are chords off it: each goes back onto it where that
    // leaves the triangles as clear of the fold.
    let touched: Vec<[usize; 3]> = triangles
        .iter()
        .enumerate()
        .filter(|(t, _)| !skip.contains(&(*t as u32)))
        .map(|(_, t)| t.map(|v| v as usize))
        .filter(|t| {
            t.iter().all(|&v| v < n) && t.iter().any(|&v| scaled.binary_search(&row[v]).is_ok())
        })
        .collect();
    // The least orientation n·n′/|n|² of the touched triangles over the samples.
    let least = |paths: &[Vec<DVec3>]| -> f64 {
        let samples = paths.first().map_or(0, Vec::len);
        let mut least = f64::INFINITY;
        for t in &touched {
            let p0 = t.map(|v| positions[v]);
            let n0 = (p0[1] - p0[0]).cross(p0[2] - p0[0]);
            let nn = n0.length_squared();
            if nn == 0.0 {
                continue;
            }
            for k in 0..samples {
                let p1 =
                    t.map(|v| positions[v] + row_offset(&row, paths, v, k).unwrap_or_default());
                least = least.min(n0.dot((p1[1] - p1[0]).cross(p1[2] - p1[0])) / nn);
            }
        }
        least
    };
    let chords: Vec<Vec<DVec3>> = scaled.iter().map(|&r| paths[r].clone()).collect();
    let before = least(paths);
    for &r in &scaled {
        for d in paths[r].iter_mut() {
            *d = project(r, *d);
        }
    }
    let after = least(paths);
    let turned = turned_over_by_paths(positions, triangles, ids, paths, skip);
    if after >= before.min(MIN_PATH_ORIENTATION) && turned <= unfolded.turned {
        return Unfolded {
            changed: unfolded.changed,
            turned,
            chords: Vec::new(),
        };
    }
    for (&r, c) in scaled.iter().zip(chords) {
        paths[r] = c;
    }
    unfolded
}

/// What [`unfold_paths`] did: how many paths it scaled, and how many triangles the paths
/// still turn over at some border.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unfolded {
    /// Paths changed.
    pub changed: usize,
    /// Triangles (outside `skip`) still turned over at some border.
    pub turned: usize,
    /// The rows whose scaled paths stay chords (none went back onto a surface), in row order.
    pub chords: Vec<usize>,
}

/// The row of each mesh vertex among `ids` (the last, for a vertex listed twice), or
/// `usize::MAX` for a vertex not listed; `n` mesh vertices.
fn rows(ids: &[u32], n: usize) -> Vec<usize> {
    let mut row = vec![usize::MAX; n];
    for (r, &v) in ids.iter().enumerate() {
        if let Some(x) = row.get_mut(v as usize) {
            *x = r;
        }
    }
    row
}

/// Mesh vertex `v`'s offset in sample `k` by its row's path (zero past the path's end), or
/// `None` for a vertex without a row.
fn row_offset(row: &[usize], paths: &[Vec<DVec3>], v: usize, k: usize) -> Option<DVec3> {
    match row[v] {
        usize::MAX => None,
        r => Some(
            paths
                .get(r)
                .and_then(|p| p.get(k))
                .copied()
                .unwrap_or(DVec3::ZERO),
        ),
    }
}

/// The largest factor [`limit_scales`] gives an offset.
pub const MAX_SCALE: f64 = 2.0;

/// How far a triangle of a group moved by per-vertex offsets `β_v u_v` keeps its neutral
/// orientation `n0` (with `nn = |n0|²`): `n0·n′ / nn` (1 when it does not change, ≤ 0 when it
/// is turned over).
fn orientation(p: [DVec3; 3], n0: DVec3, nn: f64, u: [DVec3; 3], b: [f64; 3]) -> f64 {
    if nn.is_nan() || nn <= 0.0 {
        return 1.0;
    }
    // Written out: this runs for every triangle, sample and round.
    let q0 = p[0] + u[0] * b[0];
    let q1 = p[1] + u[1] * b[1];
    let q2 = p[2] + u[2] * b[2];
    n0.dot((q1 - q0).cross(q2 - q0)) / nn
}

/// The derivatives of [`orientation`] by the three factors (only needed where the bound is
/// broken): `d n′ / d β_k = u_k × (q_{k+1} − q_{k+2})`.
fn orientation_slopes(p: [DVec3; 3], n0: DVec3, nn: f64, u: [DVec3; 3], b: [f64; 3]) -> [f64; 3] {
    if nn.is_nan() || nn <= 0.0 {
        return [0.0; 3];
    }
    let q0 = p[0] + u[0] * b[0];
    let q1 = p[1] + u[1] * b[1];
    let q2 = p[2] + u[2] * b[2];
    [
        n0.dot(u[0].cross(q1 - q2)) / nn,
        n0.dot(u[1].cross(q2 - q0)) / nn,
        n0.dot(u[2].cross(q0 - q1)) / nn,
    ]
}

/// The part of a mesh that per-vertex offsets move: its triangles that have a moving corner
/// (in mesh order, over local vertex numbers), their corners, and the offsets by sample.
struct ScaleProblem {
    /// The mesh vertex of each local vertex.
    vertex: Vec<usize>,
    /// Corners, local.
    tris: Vec<[usize; 3]>,
    /// Each triangle's neutral normal and its squared length.
    normal: Vec<(DVec3, f64)>,
    /// Local positions.
    p: Vec<DVec3>,
    /// `u[l * samples + k]`: local vertex `l`'s offset in sample `k`.
    u: Vec<DVec3>,
    samples: usize,
    free: Vec<bool>,
}

impl ScaleProblem {
    /// `offset(v, k)`: mesh vertex `v`'s offset in sample `k` and whether its factor may change,
    /// or `None` for a vertex outside the group (still, fixed). Vertices at or past `n` are
    /// not part of the problem, nor are triangles with such a corner or in `skip`.
    fn new(
        positions: &[DVec3],
        triangles: &[[u32; 3]],
        skip: &BTreeSet<u32>,
        samples: usize,
        n: usize,
        offset: impl Fn(usize, usize) -> Option<(DVec3, bool)>,
    ) -> Self {
        let n = n.min(positions.len());
        let moving: Vec<bool> = (0..n)
            .map(|v| (0..samples).any(|k| offset(v, k).is_some_and(|(d, _)| d != DVec3::ZERO)))
            .collect();
        let mut local = vec![usize::MAX; n];
        let mut vertex = Vec::new();
        let mut tris = Vec::new();
        for (t, tri) in triangles.iter().enumerate() {
            let tri = tri.map(|v| v as usize);
            if !tri.iter().all(|&v| v < n) || !tri.iter().any(|&v| moving[v]) {
                continue;
            }
            if skip.contains(&(t as u32)) {
                continue;
            }
            tris.push(tri.map(|v| {
                if local[v] == usize::MAX {
                    local[v] = vertex.len();
                    vertex.push(v);
                }
                local[v]
            }));
        }
        let p: Vec<DVec3> = vertex.iter().map(|&v| positions[v]).collect();
        let mut u = Vec::with_capacity(vertex.len() * samples);
        let mut free = Vec::with_capacity(vertex.len());
        for &v in &vertex {
            let f = offset(v, 0).is_some_and(|(_, f)| f);
            free.push(f);
            for k in 0..samples {
                u.push(offset(v, k).map_or(DVec3::ZERO, |(d, _)| d));
            }
        }
        let normal = tris
            .iter()
            .map(|t| {
                let n0 = (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
                (n0, n0.length_squared())
            })
            .collect();
        ScaleProblem {
            vertex,
            tris,
            normal,
            p,
            u,
            samples,
            free,
        }
    }

    fn offsets(&self, t: &[usize; 3], k: usize) -> [DVec3; 3] {
        let at = |v: usize| self.u[v * self.samples + k];
        [at(t[0]), at(t[1]), at(t[2])]
    }

    /// How many triangles the factors `scale` (local) turn over in some sample.
    fn turned_over(&self, scale: &[f64]) -> usize {
        (0..self.tris.len())
            .filter(|&i| {
                let t = &self.tris[i];
                let (n0, nn) = self.normal[i];
                let p = t.map(|v| self.p[v]);
                let b = t.map(|v| scale[v]);
                (0..self.samples).any(|k| {
                    let u = self.offsets(t, k);
                    u.iter().any(|d| *d != DVec3::ZERO) && orientation(p, n0, nn, u, b) <= 0.0
                })
            })
            .count()
    }

    /// [`limit_scales`] on the local factors; returns how many triangles stay turned over.
    fn limit(&self, scale: &mut [f64], min_orientation: f64, stall: usize) -> usize {
        self.project(scale, min_orientation, true, stall);
        self.turned_over(scale)
    }

    /// The projection rounds of [`ScaleProblem::limit`]; returns how many orientations they
    /// computed.
    ///
    /// With `certify`, a visit computes only the samples whose bound it cannot show to hold
    /// from what an earlier visit of the triangle found ([`Certificates`]): a sample left out
    /// is one whose computed orientation keeps its bound, which pushes nothing, so the rounds
    /// are the same, bit for bit, as when every sample is computed.
    fn project(
        &self,
        scale: &mut [f64],
        min_orientation: f64,
        certify: bool,
        stall: usize,
    ) -> usize {
        let target = min_orientation + 0.02 * (1.0 - min_orientation);
        let ns = self.samples;
        let mut certs = Certificates::new(self, min_orientation);
        let mut computed = 0;
        projection::run(
            &self.tris,
            scale,
            (0.0, MAX_SCALE),
            Some(stall),
            |i, b, pushes| {
                let t = &self.tris[i];
                let (n0, nn) = self.normal[i];
                let p = t.map(|v| self.p[v]);
                let bt = t.map(|v| b[v]);
                let renew = certify && certs.renew[i];
                let drift = certs.drift(i, bt);
                let mut verdict = Verdict::default();
                // Samples computed that kept their bound: the certificates' misses.
                let mut misses = 0u32;
                for lo in (0..ns).step_by(64) {
                    let hi = ns.min(lo + 64);
                    let mut open = if renew || !certify {
                        u64::MAX >> (64 - (hi - lo))
                    } else {
                        certs.open(i, lo..hi, drift)
                    };
                    computed += open.count_ones() as usize;
                    while open != 0 {
                        let k = lo + open.trailing_zeros() as usize;
                        open &= open - 1;
                        let u = self.offsets(t, k);
                        let g = orientation(p, n0, nn, u, bt);
                        if g >= min_orientation && !renew {
                            misses += 1;
                            continue;
                        }
                        let s = orientation_slopes(p, n0, nn, u, bt);
                        if renew {
                            certs.take(i, k, g, s, u, n0, nn);
                        }
                        if g >= min_orientation {
                            continue;
                        }
                        verdict.violated = true;
                        verdict.flipped |= g <= 0.0;
                        verdict.excess = verdict.excess.max(min_orientation - g);
                        let denom: f64 = (0..3)
                            .filter(|&c| self.free[t[c]])
                            .map(|c| s[c] * s[c])
                            .sum();
                        if denom.is_nan() || denom <= 0.0 {
                            continue;
                        }
                        for c in 0..3 {
                            if self.free[t[c]] {
                                pushes.push(t[c], (target - g) * s[c] / denom);
                            }
                        }
                    }
                }
                if renew {
                    certs.at[i] = bt;
                    certs.wasted[i] = 0;
                } else {
                    certs.wasted[i] = certs.wasted[i].saturating_add(misses);
                }
                // Certificates are taken again once the samples they left open to no purpose
                // have cost about what taking them costs.
                certs.renew[i] = certs.wasted[i] as usize >= ns;
                verdict
            },
        );
        computed
    }
}

/// What the visits of [`ScaleProblem::limit`] know of each triangle's samples: how far the
/// factors may move before a sample can break its bound.
///
/// A moved triangle's orientation `g(β)` is quadratic in its corners' factors with no square
/// terms (`n0·(q1 − q0)×(q2 − q0)/|n0|²`, each `q_c` affine in `β_c`), so from factors `r`
/// where it was computed, `|g(β) − g(r)| ≤ G·Σ|Δ_c| + C·Σ_{c<d}|Δ_c Δ_d|`, with `G` the
/// largest `|∂g/∂β_c|` at `r` and `C` the largest `|∂²g/∂β_c∂β_d| = |n0·(u_c × u_d)|/|n0|²`.
/// A sample whose room `g(r) − bound`, less a margin for the rounding of both orientations,
/// exceeds that keeps its bound. Stored as `f32`, each rounded towards the safe side, and
/// tested in `f32` with a guard factor for the test's own rounding.
struct Certificates {
    /// Per triangle, the factors where its certificates were taken (NaN: not yet).
    at: Vec<[f64; 3]>,
    /// Per triangle, whether its next visit takes its certificates again.
    renew: Vec<bool>,
    /// Per triangle, how many samples were computed and kept their bound since its
    /// certificates were taken.
    wasted: Vec<u32>,
    /// Per triangle, the margin for rounding.
    margin: Vec<f64>,
    /// Per triangle and sample: room, `G`, `C`.
    room: Vec<f32>,
    slope: Vec<f32>,
    curve: Vec<f32>,
    samples: usize,
    min_orientation: f64,
}

/// Covers the rounding of the `f32` test (three roundings of 2⁻²⁴ each).
const GUARD: f32 = 1.0 + 1.0 / 1_048_576.0;

fn round_down(x: f64) -> f32 {
    let r = x as f32;
    if f64::from(r) > x { r.next_down() } else { r }
}

fn round_up(x: f64) -> f32 {
    let r = x as f32;
    if f64::from(r) < x { r.next_up() } else { r }
}

impl Certificates {
    fn new(problem: &ScaleProblem, min_orientation: f64) -> Self {
        let ns = problem.samples;
        // How far each vertex's offset reaches.
        let reach: Vec<f64> = (0..problem.vertex.len())
            .map(|l| {
                let p = problem.p[l].length();
                let u = problem.u[l * ns..(l + 1) * ns]
                    .iter()
                    .fold(0.0f64, |m, d| m.max(d.length()));
                p + MAX_SCALE * u
            })
            .collect();
        // Every moved corner stays within `reach` of the origin over the factors' range; the
        // rounding of the orientations (and of the slopes and the test) is well below
        // 1e-13 of `reach² / |n0|`.
        let margin = problem
            .tris
            .iter()
            .zip(&problem.normal)
            .map(|(t, (_, nn))| {
                let r: f64 = t.iter().map(|&v| reach[v]).sum();
                1e-10 * r * r / nn.sqrt()
            })
            .collect();
        let n = problem.tris.len();
        Certificates {
            at: vec![[f64::NAN; 3]; n],
            renew: vec![false; n],
            wasted: vec![0; n],
            margin,
            room: vec![f32::NEG_INFINITY; n * ns],
            slope: vec![0.0; n * ns],
            curve: vec![0.0; n * ns],
            samples: ns,
            min_orientation,
        }
    }

    /// How far factors `b` are from where triangle `i`'s certificates were taken: the sums
    /// of `|Δ_c|` and of `|Δ_c Δ_d|`, rounded up.
    fn drift(&self, i: usize, b: [f64; 3]) -> (f32, f32) {
        let r = self.at[i];
        let d = [
            (b[0] - r[0]).abs(),
            (b[1] - r[1]).abs(),
            (b[2] - r[2]).abs(),
        ];
        (
            round_up(d[0] + d[1] + d[2]),
            round_up(d[0] * d[1] + d[0] * d[2] + d[1] * d[2]),
        )
    }

    /// The samples `range` (at most 64) of triangle `i` that the certificates leave open at
    /// that drift, as bits from the range's start.
    fn open(&self, i: usize, range: std::ops::Range<usize>, (s1, s2): (f32, f32)) -> u64 {
        let base = i * self.samples;
        let (lo, hi) = (base + range.start, base + range.end);
        let mut open = 0u64;
        for (k, ((r, g), c)) in self.room[lo..hi]
            .iter()
            .zip(&self.slope[lo..hi])
            .zip(&self.curve[lo..hi])
            .enumerate()
        {
            // NaN anywhere fails the test and leaves the sample open.
            let holds = *r > (g * s1 + c * s2) * GUARD;
            open |= u64::from(!holds) << k;
        }
        open
    }

    /// Takes sample `k` of triangle `i` from its orientation `g` and slopes `s` at the
    /// triangle's new reference factors (its offsets `u`, neutral normal `n0`, `nn = |n0|²`).
    #[allow(clippy::too_many_arguments)]
    fn take(&mut self, i: usize, k: usize, g: f64, s: [f64; 3], u: [DVec3; 3], n0: DVec3, nn: f64) {
        let c = i * self.samples + k;
        if nn.is_nan() || nn <= 0.0 {
            // `orientation` is 1 there whatever the factors.
            self.room[c] = round_down(1.0 - self.min_orientation);
            self.slope[c] = 0.0;
            self.curve[c] = 0.0;
            return;
        }
        if self.at[i][0].is_nan() {
            // The second derivatives do not depend on the factors: taken once.
            let h = [
                n0.dot(u[0].cross(u[1])),
                n0.dot(u[1].cross(u[2])),
                n0.dot(u[2].cross(u[0])),
            ]
            .map(|x| x.abs() / nn);
            self.curve[c] = if h.iter().any(|x| x.is_nan()) {
                f32::NAN
            } else {
                round_up(h[0].max(h[1]).max(h[2]))
            };
        }
        self.slope[c] = if s.iter().any(|x| x.is_nan()) {
            f32::NAN
        } else {
            round_up(s[0].abs().max(s[1].abs()).max(s[2].abs()))
        };
        self.room[c] = round_down(g - self.min_orientation - self.margin[i]);
    }
}

/// Scales the offsets of vertices (each by its own factor in [0, [`MAX_SCALE`]]) until no
/// triangle moved by them keeps less than `min_orientation` of its neutral orientation
/// `n·n′/|n|²`.
///
/// This is the fold guard for displacement fields that are not one vector times a weight:
/// the sum of several FAPs in a viseme or expression. Each FAP on its own was cleared by
/// [`limit_weights`], but compressions add up where FAPs overlap. `offsets[k][v]` is vertex
/// `v`'s offset in sample `k` (for example, several intensities); one factor per vertex
/// applies to all samples, so each vertex keeps one path. A factor below 1 holds back a vertex
/// that runs into slower neighbours; one above 1 lets a vertex that a faster one runs into
/// give way (the falloff stretches, as [`limit_weights`] stretches it). Only `free` vertices change
/// (feature points keep their full offsets, so every FAP's FP still moves as specified);
/// `skip` are triangles that are not skin. The violating triangles move their free factors
/// (least norm along the gradient of the orientation) onto the bound in projection rounds
/// ([`crate::projection`]); where the bounds conflict, the rounds stop after
/// [`projection::STALL_ROUNDS`] without progress at the best factors found (fewest triangles turned
/// over). Returns how many triangles still turn over in some sample.
pub fn limit_scales(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    offsets: &[Vec<DVec3>],
    scale: &mut [f64],
    free: &[bool],
    skip: &BTreeSet<u32>,
    min_orientation: f64,
) -> usize {
    let n = positions.len().min(scale.len()).min(free.len());
    let problem = ScaleProblem::new(positions, triangles, skip, offsets.len(), n, |v, k| {
        Some((offsets[k].get(v).copied().unwrap_or(DVec3::ZERO), free[v]))
    });
    let mut local: Vec<f64> = problem.vertex.iter().map(|&v| scale[v]).collect();
    let left = problem.limit(&mut local, min_orientation, projection::STALL_ROUNDS);
    for (l, &v) in problem.vertex.iter().enumerate() {
        scale[v] = local[l];
    }
    left
}

/// How many triangles (those not in `skip`) the offsets `scale_v · offsets[k][v]` turn over
/// in some sample `k`.
pub fn turned_over_by_offsets(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    offsets: &[Vec<DVec3>],
    scale: &[f64],
    skip: &BTreeSet<u32>,
) -> usize {
    let n = positions.len().min(scale.len());
    let problem = ScaleProblem::new(positions, triangles, skip, offsets.len(), n, |v, k| {
        Some((offsets[k].get(v).copied().unwrap_or(DVec3::ZERO), false))
    });
    let local: Vec<f64> = problem.vertex.iter().map(|&v| scale[v]).collect();
    problem.turned_over(&local)
}

/// How many triangles (those not in `skip`) turn over in some sample when the vertices `ids`
/// move by `paths` (`paths[r][k]`: the offset of `ids[r]` in sample `k`, every path with one
/// offset per sample; the last row of a vertex listed twice counts) and the rest stay:
/// [`turned_over_by_offsets`] with those offsets, without an offset per mesh vertex and sample
/// (on a dense scan, 64 borders of the whole mesh are gigabytes).
pub fn turned_over_by_paths(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    ids: &[u32],
    paths: &[Vec<DVec3>],
    skip: &BTreeSet<u32>,
) -> usize {
    let samples = paths.iter().map(Vec::len).max().unwrap_or(0);
    group_triangles(positions, triangles, ids, paths, skip)
        .filter(|(p, path)| {
            // The same arithmetic as `ScaleProblem::turned_over` with every factor 1.
            let n0 = (p[1] - p[0]).cross(p[2] - p[0]);
            let nn = n0.length_squared();
            (0..samples).any(|k| {
                let u = offsets_at(path, k);
                u.iter().any(|d| *d != DVec3::ZERO) && orientation(*p, n0, nn, u, [1.0; 3]) <= 0.0
            })
        })
        .count()
}

/// The least cosine between a triangle's neutral normal and its normal moved by `paths` (as
/// in [`turned_over_by_paths`]) over the triangles with a moved corner, outside `skip`, and
/// every sample: how near the group comes to a fold (1 when nothing tilts). [`MIN_NORMAL_COSINE`]
/// is the margin the blend keeps for combined FAPs.
pub fn least_cosine_by_paths(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    ids: &[u32],
    paths: &[Vec<DVec3>],
    skip: &BTreeSet<u32>,
) -> f64 {
    let samples = paths.iter().map(Vec::len).max().unwrap_or(0);
    let mut least = 1.0f64;
    for (p0, path) in group_triangles(positions, triangles, ids, paths, skip) {
        let n0 = (p0[1] - p0[0]).cross(p0[2] - p0[0]);
        let l0 = n0.length();
        for k in 0..samples {
            let u = offsets_at(&path, k);
            if u.iter().any(|d| *d != DVec3::ZERO) {
                least = least.min(cosine_to(n0, l0, std::array::from_fn(|c| p0[c] + u[c])));
            }
        }
    }
    least
}

/// The triangles outside `skip` with a corner in the group (`row`, from [`rows`]): each one's
/// neutral corners and its corners' paths (empty for a corner outside the group).
fn group_triangles<'a>(
    positions: &'a [DVec3],
    triangles: &'a [[u32; 3]],
    ids: &[u32],
    paths: &'a [Vec<DVec3>],
    skip: &'a BTreeSet<u32>,
) -> impl Iterator<Item = ([DVec3; 3], [&'a [DVec3]; 3])> + 'a {
    let n = positions.len();
    let row = rows(ids, n);
    triangles.iter().enumerate().filter_map(move |(t, tri)| {
        let tri = tri.map(|v| v as usize);
        if !tri.iter().all(|&v| v < n)
            || tri.iter().all(|&v| row[v] == usize::MAX)
            || skip.contains(&(t as u32))
        {
            return None;
        }
        // The corners' paths looked up once, not per sample.
        let path = tri.map(|v| paths.get(row[v]).map_or(&[][..], Vec::as_slice));
        Some((tri.map(|v| positions[v]), path))
    })
}

/// The corners' offsets in sample `k` (zero past a path's end, as `row_offset` gives).
fn offsets_at(path: &[&[DVec3]; 3], k: usize) -> [DVec3; 3] {
    path.map(|p| p.get(k).copied().unwrap_or(DVec3::ZERO))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_basis_reproduces_a_linear_field() {
        let (a, b, c) = (
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        );
        let basis = gradient_basis(a, b, c).unwrap();
        // w = 0.5 x + 2 y at the corners: 0, 1, 2.
        let g = basis[0] * 0.0 + basis[1] * 1.0 + basis[2] * 2.0;
        assert!((g - DVec3::new(0.5, 2.0, 0.0)).length() < 1e-12, "{g}");
        assert!(gradient_basis(a, a, c).is_none());
    }

    /// A strip of `n` columns and 2 rows at x = 0..1, triangulated.
    fn strip(n: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        for y in [0.0, 0.1] {
            for i in 0..n {
                p.push(DVec3::new(i as f64 / (n - 1) as f64, y, 0.0));
            }
        }
        let mut t = Vec::new();
        for i in 0..n as u32 - 1 {
            let (a, b, c, d) = (i, i + 1, i + n as u32, i + 1 + n as u32);
            t.push([a, b, d]);
            t.push([a, d, c]);
        }
        (p, t)
    }

    fn flips(p: &[DVec3], t: &[[u32; 3]], w: &[f64], d: DVec3) -> usize {
        t.iter()
            .filter(|tri| {
                let [a, b, c] = tri.map(|v| v as usize);
                let n0 = (p[b] - p[a]).cross(p[c] - p[a]);
                let q = |i: usize| p[i] + d * w[i];
                let n1 = (q(b) - q(a)).cross(q(c) - q(a));
                n0.dot(n1) <= 0.0
            })
            .count()
    }

    #[test]
    fn limited_weights_fold_nothing_and_keep_the_fp_and_the_outside() {
        let n = 21;
        let (p, t) = strip(n);
        // The FP column at x = 0 (weight 1), the last column outside the region (0), the
        // paper's quadratic in between: steepest at the FP.
        let mut w: Vec<f64> = p.iter().map(|q| (1.0 - q.x).powi(2)).collect();
        let free: Vec<bool> = p.iter().map(|q| q.x > 0.0 && q.x < 1.0).collect();
        for (x, q) in w.iter_mut().zip(&p) {
            if q.x >= 1.0 {
                *x = 0.0;
            }
        }
        // The FP pushed towards the bound by 0.6 and pulled back by 0.6: the quadratic's slope
        // at the FP is 2, a compression of 1.2; a linear falloff would give 0.6.
        let ds = [DVec3::new(0.6, 0.0, 0.0), DVec3::new(-0.6, 0.0, 0.0)];
        let limit = 0.9;
        let none = BTreeSet::new();
        assert!(worst_compression(&p, &t, &w, &ds, &none) > 1.0);
        assert!(flips(&p, &t, &w, ds[0]) > 0, "the quadratic folds");
        let left = limit_weights(&p, &t, &mut w, &free, &ds, &none, limit);
        assert!(left <= limit + 1e-9, "{left}");
        for d in ds {
            assert_eq!(flips(&p, &t, &w, d), 0);
        }
        for (i, q) in p.iter().enumerate() {
            if q.x == 0.0 {
                assert_eq!(w[i], 1.0);
            }
            if q.x >= 1.0 {
                assert_eq!(w[i], 0.0);
            }
        }
        // The falloff is stretched, not flattened: weights still fall from the FP to the bound.
        assert!(w[n / 2] > 0.0 && w[n / 2] < 1.0, "{}", w[n / 2]);
    }

    #[test]
    fn the_note_says_the_compression_kept() {
        let note = |w| compression_note(w, "triangle", "region");
        assert_eq!(
            note(0.35),
            "so that no triangle folds at the range ends (compression ≤ 0.35)"
        );
        assert_eq!(
            note(0.676),
            "so that no triangle folds at the range ends (compression ≤ 0.68: the region leaves no room for 0.35)"
        );
        assert_eq!(
            note(1.553),
            "against folds at the range ends; a triangle's compression stays 1.55 (1 is the fold)"
        );
    }

    #[test]
    fn an_infeasible_group_reports_what_is_left() {
        // The bound is closer to the FP than the FP travels: no weights can avoid the fold.
        let (p, t) = strip(5);
        let mut w: Vec<f64> = p.iter().map(|q| 1.0 - q.x).collect();
        let free: Vec<bool> = p.iter().map(|q| q.x > 0.0 && q.x < 1.0).collect();
        let ds = [DVec3::new(2.0, 0.0, 0.0)];
        let left = limit_weights(
            &p,
            &t,
            &mut w,
            &free,
            &ds,
            &BTreeSet::new(),
            MAX_COMPRESSION,
        );
        assert!(left > MAX_COMPRESSION, "{left}");
        assert!(w.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)));
    }

    #[test]
    fn blending_towards_the_fallback_unfolds_a_path() {
        let (p, t) = strip(5);
        let ids: Vec<u32> = (0..p.len() as u32).collect();
        // Column 0 is the FP (fixed); the safe paths are w·D with a gentle linear weight.
        let fixed: Vec<bool> = p.iter().map(|q| q.x == 0.0).collect();
        let d = DVec3::new(0.3, 0.0, 0.0);
        let safe: Vec<Vec<DVec3>> = p
            .iter()
            .map(|q| vec![DVec3::ZERO, d * (1.0 - q.x)])
            .collect();
        // The actual paths throw the second column far past the third: a fold.
        let mut paths = safe.clone();
        paths[1][1] = DVec3::new(0.9, 0.0, 0.0);
        paths[6][1] = DVec3::new(0.9, 0.0, 0.0);
        let fp_path = paths[0].clone();
        let moved = |paths: &[Vec<DVec3>]| -> Vec<f64> {
            // The weights that reproduce each path's x at the end (the test's flips helper
            // moves by w·D).
            paths.iter().map(|p| p[1].x / d.x).collect()
        };
        assert!(flips(&p, &t, &moved(&paths), d) > 0);
        let n = blend_until_unfolded(&p, &t, &ids, &fixed, &mut paths, &safe, &BTreeSet::new());
        assert!(n >= 2, "{n}");
        assert_eq!(flips(&p, &t, &moved(&paths), d), 0);
        assert_eq!(paths[0], fp_path, "the FP keeps its path");
        // Vertices no triangle needed stay on their own path.
        assert_eq!(paths[4], safe[4]);
    }

    #[test]
    fn blending_on_the_surface_unfolds_without_leaving_it() {
        // The strip lies in z = 0; the fallback also lifts the vertices off it (as following
        // the FP's depth does), and the projection puts a point back on the plane.
        let (p, t) = strip(5);
        let ids: Vec<u32> = (0..p.len() as u32).collect();
        let fixed: Vec<bool> = p.iter().map(|q| q.x == 0.0).collect();
        let d = DVec3::new(0.3, 0.0, 0.0);
        let safe: Vec<Vec<DVec3>> = p
            .iter()
            .map(|q| vec![DVec3::ZERO, d * (1.0 - q.x) + DVec3::Z * 0.2 * (1.0 - q.x)])
            .collect();
        let mut paths: Vec<Vec<DVec3>> = safe
            .iter()
            .map(|s| s.iter().map(|v| v.with_z(0.0)).collect())
            .collect();
        paths[1][1] = DVec3::new(0.9, 0.0, 0.0);
        paths[6][1] = DVec3::new(0.9, 0.0, 0.0);
        let flat = |_: usize, v: DVec3| v.with_z(0.0);
        let mut off = paths.clone();
        let none = BTreeSet::new();
        let n = blend_on_surface(
            &p,
            &t,
            &ids,
            &fixed,
            &mut paths,
            &safe,
            &none,
            Some(&flat),
            true,
        );
        // The plane holds an unfolded place: nothing leaves it.
        assert!(n.changed >= 2, "{n:?}");
        assert_eq!(n.stepped_off, 0);
        let moved =
            |paths: &[Vec<DVec3>]| -> Vec<f64> { paths.iter().map(|p| p[1].x / d.x).collect() };
        assert_eq!(flips(&p, &t, &moved(&paths), d), 0);
        assert!(
            paths.iter().flatten().all(|v| v.z == 0.0),
            "every vertex stays on the plane"
        );
        // The off-surface blend unfolds too, but lifts the blended vertices off the plane.
        blend_until_unfolded(&p, &t, &ids, &fixed, &mut off, &safe, &none);
        assert!(off[1][1].z > 0.0);
    }

    #[test]
    fn blending_on_the_surface_takes_no_step_that_tilts_further() {
        // Vertex 2 sits lifted off the strip (its triangles tilt past the limit), and its
        // fallback lifts it further: every step towards it would tilt them more, so none is
        // taken. Off the surface (no projection) every step is taken.
        let (p, t) = strip(5);
        let ids: Vec<u32> = (0..p.len() as u32).collect();
        let fixed = vec![false; p.len()];
        let mut paths: Vec<Vec<DVec3>> = vec![vec![DVec3::ZERO; 2]; p.len()];
        paths[2][1] = DVec3::new(0.0, 0.0, 0.15);
        let mut safe = paths.clone();
        safe[2][1] = DVec3::new(0.0, 0.0, 0.3);
        let row: Vec<usize> = (0..p.len()).collect();
        let tris: Vec<[usize; 3]> = t.iter().map(|x| x.map(|v| v as usize)).collect();
        assert!(
            tris.iter()
                .any(|t| turns(&p, &row, &paths, t, 2, |c| c < MIN_NORMAL_COSINE))
        );
        let start = paths.clone();
        let anywhere = |_: usize, v: DVec3| v;
        let none = BTreeSet::new();
        blend_on_surface(
            &p,
            &t,
            &ids,
            &fixed,
            &mut paths,
            &safe,
            &none,
            Some(&anywhere),
            true,
        );
        assert_eq!(paths, start);
        blend_until_unfolded(&p, &t, &ids, &fixed, &mut paths, &safe, &none);
        assert_eq!(paths[2][1], safe[2][1]);
    }

    #[test]
    fn scaled_paths_go_back_onto_the_surface_where_that_folds_nothing() {
        // Vertex 1 runs past vertex 2 (a fold) and lifts off the plane z = 0; the last check
        // scales its path, a chord that leaves the plane. On the surface the scaled path is put
        // back on the plane: the frontal motion, and so every orientation, is that of the chord.
        let (p, t) = strip(5);
        let ids: Vec<u32> = (0..p.len() as u32).collect();
        let fixed: Vec<bool> = p.iter().map(|q| q.x == 0.0).collect();
        let mut chords: Vec<Vec<DVec3>> = vec![vec![DVec3::ZERO; 2]; p.len()];
        chords[1][1] = DVec3::new(0.6, 0.0, 0.05);
        let mut on_plane = chords.clone();
        let none = BTreeSet::new();
        let scaled = unfold_paths(
            &p,
            &t,
            &ids,
            &fixed,
            &mut chords,
            &none,
            None,
            projection::STALL_ROUNDS,
        );
        assert_eq!((scaled.changed, scaled.turned), (1, 0));
        assert_eq!(scaled.chords, [1], "the scaled path is a chord");
        assert!(chords[1][1].z > 0.0, "the chord leaves the plane");
        let flat = |_: usize, v: DVec3| v.with_z(0.0);
        let put = unfold_paths(
            &p,
            &t,
            &ids,
            &fixed,
            &mut on_plane,
            &none,
            Some(&flat),
            projection::STALL_ROUNDS,
        );
        assert_eq!((put.changed, put.turned), (scaled.changed, scaled.turned));
        assert!(put.chords.is_empty(), "back on the plane, no chord is left");
        assert_eq!(on_plane[1][1], chords[1][1].with_z(0.0));
        // A "surface" whose nearest point undoes the scaling would fold again: the chords stay.
        let mut kept = vec![vec![DVec3::ZERO; 2]; p.len()];
        kept[1][1] = DVec3::new(0.6, 0.0, 0.05);
        let back = |r: usize, v: DVec3| if r == 1 { DVec3::new(0.6, 0.0, 0.0) } else { v };
        let put = unfold_paths(
            &p,
            &t,
            &ids,
            &fixed,
            &mut kept,
            &none,
            Some(&back),
            projection::STALL_ROUNDS,
        );
        assert_eq!(put, scaled, "the chords stay, and say so");
        assert_eq!(kept, chords);
    }

    #[test]
    fn blending_leaves_the_surface_only_where_it_must() {
        // A projection that undoes every blend (the surface offers no unfolded place): the
        // vertices go on to the fallback itself, and the fold is gone.
        let (p, t) = strip(5);
        let ids: Vec<u32> = (0..p.len() as u32).collect();
        let fixed: Vec<bool> = p.iter().map(|q| q.x == 0.0).collect();
        let d = DVec3::new(0.3, 0.0, 0.0);
        let safe: Vec<Vec<DVec3>> = p
            .iter()
            .map(|q| vec![DVec3::ZERO, d * (1.0 - q.x)])
            .collect();
        let mut paths = safe.clone();
        paths[1][1] = DVec3::new(0.6, 0.0, 0.0);
        paths[6][1] = DVec3::new(0.6, 0.0, 0.0);
        let original = paths.clone();
        let stuck = |r: usize, v: DVec3| {
            original[r]
                .get(1)
                .copied()
                .filter(|_| v != DVec3::ZERO)
                .unwrap_or(v)
        };
        let none = BTreeSet::new();
        // Told to stay on the surface, the blend keeps the stuck places and leaves the fold
        // to the last check (`unfold_paths`).
        let mut on_skin = paths.clone();
        let stayed = blend_on_surface(
            &p,
            &t,
            &ids,
            &fixed,
            &mut on_skin,
            &safe,
            &none,
            Some(&stuck),
            false,
        );
        assert_eq!(on_skin, original);
        assert_eq!(stayed.stepped_off, 0);
        assert!(stayed.off.is_empty(), "nothing ends off the surface");
        let lifted = |paths: &[Vec<DVec3>]| paths.iter().map(|p| p[1].x / d.x).collect::<Vec<_>>();
        assert!(flips(&p, &t, &lifted(&on_skin), d) > 0);
        let left = blend_on_surface(
            &p,
            &t,
            &ids,
            &fixed,
            &mut paths,
            &safe,
            &none,
            Some(&stuck),
            true,
        );
        assert_eq!(flips(&p, &t, &lifted(&paths), d), 0);
        assert!(left.stepped_off > 0 && left.stepped_off <= left.changed);
        assert_ne!(paths[1], original[1], "the vertex left its stuck place");
        assert!(
            left.off.contains(&1),
            "and says it ends off the surface: {:?}",
            left.off
        );
    }

    #[test]
    fn least_cosine_is_one_when_nothing_tilts_and_negative_for_a_fold() {
        let (p, t) = strip(5);
        let ids: Vec<u32> = (0..p.len() as u32).collect();
        let none = BTreeSet::new();
        let still = vec![vec![DVec3::ZERO, DVec3::X * 0.1]; p.len()];
        // A common translation tilts nothing.
        assert_eq!(least_cosine_by_paths(&p, &t, &ids, &still, &none), 1.0);
        let mut folded = vec![vec![DVec3::ZERO; 2]; p.len()];
        folded[1][1] = DVec3::new(0.9, 0.0, 0.0);
        folded[6][1] = DVec3::new(0.9, 0.0, 0.0);
        let c = least_cosine_by_paths(&p, &t, &ids, &folded, &none);
        assert!(c < 0.0, "{c}");
        assert_eq!(
            turned_over_by_paths(&p, &t, &ids, &folded, &none) > 0,
            c <= 0.0
        );
    }

    #[test]
    fn turned_triangles_counted_from_rows_are_those_of_the_dense_offsets() {
        let (p, t) = strip(9);
        // Every other vertex moves (one listed twice: its last row counts), some far enough
        // to turn triangles over at some borders; one triangle is skipped.
        let ids: Vec<u32> = vec![1, 3, 5, 7, 10, 12, 3];
        let paths: Vec<Vec<DVec3>> = ids
            .iter()
            .enumerate()
            .map(|(r, _)| {
                (0..4)
                    .map(|k| DVec3::new(0.07 * (k as f64) * (r as f64 - 2.5), 0.01 * k as f64, 0.0))
                    .collect()
            })
            .collect();
        let mut dense = vec![vec![DVec3::ZERO; p.len()]; 4];
        for (r, &v) in ids.iter().enumerate() {
            for (k, d) in paths[r].iter().enumerate() {
                dense[k][v as usize] = *d;
            }
        }
        for skip in [BTreeSet::new(), BTreeSet::from([2u32])] {
            let want = turned_over_by_offsets(&p, &t, &dense, &vec![1.0; p.len()], &skip);
            assert!(want > 0);
            assert_eq!(turned_over_by_paths(&p, &t, &ids, &paths, &skip), want);
        }
    }

    #[test]
    fn compression_predicts_the_normal_flip() {
        // n·n' = |n|² (1 + D·∇w): with D·∇w = −1.5 the moved triangle is turned over.
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.3),
        ];
        let w = [1.0, 0.0, 0.2];
        let d = DVec3::new(1.5, 0.1, -0.2);
        let basis = gradient_basis(p[0], p[1], p[2]).unwrap();
        let grad: DVec3 = (0..3).map(|k| basis[k] * w[k]).sum();
        let q: Vec<DVec3> = (0..3).map(|k| p[k] + d * w[k]).collect();
        let n0 = (p[1] - p[0]).cross(p[2] - p[0]);
        let n1 = (q[1] - q[0]).cross(q[2] - q[0]);
        assert!((n0.dot(n1) - n0.length_squared() * (1.0 + d.dot(grad))).abs() < 1e-12);
        assert!(n0.dot(n1) < 0.0);
    }

    #[test]
    fn certified_rounds_are_those_of_every_sample_bit_for_bit() {
        // A sum of two falloffs that folds the strip, sampled at 24 amplitudes that also swing
        // sideways, so that the samples differ in more than scale: the rounds with
        // certificates must end on the same factors, bit for bit, computing fewer samples.
        let (p, t) = strip(41);
        let ns = 24;
        let offsets: Vec<Vec<DVec3>> = (0..ns)
            .map(|k| {
                let a = (k + 1) as f64 / ns as f64;
                let side = (k as f64 * 0.7).sin() * 0.05;
                p.iter()
                    .map(|q| {
                        let f = (1.0 - q.x).powi(2);
                        DVec3::new(1.3 * a * f, side * f * q.y * 10.0, 0.02 * a * q.x)
                    })
                    .collect()
            })
            .collect();
        let free: Vec<bool> = p.iter().map(|q| q.x > 0.0).collect();
        let problem = ScaleProblem::new(&p, &t, &BTreeSet::new(), ns, p.len(), |v, k| {
            Some((offsets[k][v], free[v]))
        });
        let start = vec![1.0; problem.vertex.len()];
        assert!(problem.turned_over(&start) > 0, "the sum folds");
        let (mut every, mut certified) = (start.clone(), start);
        let all = problem.project(
            &mut every,
            MIN_PATH_ORIENTATION,
            false,
            projection::STALL_ROUNDS,
        );
        let some = problem.project(
            &mut certified,
            MIN_PATH_ORIENTATION,
            true,
            projection::STALL_ROUNDS,
        );
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&every), bits(&certified));
        assert!(
            every.iter().any(|b| *b != 1.0),
            "the rounds changed factors"
        );
        // 47 % today.
        assert!(3 * some < 2 * all, "{some} of {all} samples computed");
    }

    #[test]
    fn scaled_offsets_unfold_a_sum_of_fields_and_keep_the_fixed_vertices() {
        // Two quadratic falloffs that each compress the strip by 0.6 at the FP add up to 1.2:
        // a fold, though the FP travels only 0.6 of the strip's length.
        let (p, t) = strip(21);
        let d = DVec3::new(0.3, 0.0, 0.0);
        let u: Vec<DVec3> = p
            .iter()
            .map(|q| d * (1.0 - q.x).powi(2) + d * (1.0 - q.x).powi(2))
            .collect();
        let fp = |q: &DVec3| q.x == 0.0;
        let mut scale = vec![1.0; p.len()];
        let free: Vec<bool> = p.iter().map(|q| !fp(q)).collect();
        let moved = |scale: &[f64]| -> Vec<f64> {
            // flips() moves by w·D with D = (0.6, 0, 0): the weights that reproduce β·u.
            p.iter()
                .zip(&u)
                .zip(scale)
                .map(|((_, u), b)| b * u.x / 0.6)
                .collect()
        };
        let big = DVec3::new(0.6, 0.0, 0.0);
        assert!(flips(&p, &t, &moved(&scale), big) > 0);
        let none = BTreeSet::new();
        let left = limit_scales(
            &p,
            &t,
            std::slice::from_ref(&u),
            &mut scale,
            &free,
            &none,
            0.2,
        );
        assert_eq!(left, 0);
        assert_eq!(flips(&p, &t, &moved(&scale), big), 0);
        for (q, b) in p.iter().zip(&scale) {
            if fp(q) {
                assert_eq!(*b, 1.0, "the FP keeps its whole offset");
            }
            assert!((0.0..=MAX_SCALE).contains(b));
        }
        // Only the vertices near the fold change.
        assert!(scale.iter().filter(|b| **b != 1.0).count() < p.len() - 2);
    }
}
