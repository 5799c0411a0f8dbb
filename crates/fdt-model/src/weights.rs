//! Weights of region vertices: how much of the FP's displacement each one follows.
//!
//! Per axis of the frontal projection a vertex has a normalised position `t`: 1 at the FP's x
//! (or y), 0 at the region bound on the vertex's side, measured along the vertex's own row
//! (or column), as in the paper `W = (x_i − x_b)²/(x_f − x_b)²`. A falloff `f(t)` (quadratic
//! `t²` or exponential) is shaped per direction by the attenuation `a` (`f^a`), and the weight
//! is the product of the x and y terms. Two rules refine it:
//!
//! * openings: towards a seam, within the seam's x extent, the term is 1 (lips and lids move
//!   fully up to their opening rather than being pinned to it), fading to the ordinary term
//!   over a quarter of the seam's width beyond its ends;
//! * eyebrows: a parabola through the three brow FPs, widened by a half thickness up and down,
//!   bounds the brow; inside that band the y term is 1, so points with the same x get the same
//!   weight and the brow keeps its thickness; outside it the y term falls from the band's edge
//!   to the region bound.

use crate::context::Context;
use crate::contour_group::Share;
use crate::lip_band::{Band, Role};
use crate::region::Chain;
use fdt_semantics::FpId;
use fdt_semantics::fap_impl::{Attenuation, FapImpl, Side, WeightFn};
use glam::{DVec2, DVec3};

/// `(1 − (d/r)²)²` for `d < r`, else 0.
pub fn radial(d: f64, r: f64) -> f64 {
    if r.is_nan() || r <= 0.0 || d >= r {
        return 0.0;
    }
    let s = 1.0 - (d / r) * (d / r);
    s * s
}

/// The quadratic falloff `t²` (the paper's).
pub fn quadratic(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t
}

/// The exponential falloff, 1 at `t = 1` and 0 at `t = 0`.
pub fn exponential(t: f64, k: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    let k = k.max(1e-6);
    let e0 = (-k).exp();
    (((-k * (1.0 - t) * (1.0 - t)).exp() - e0) / (1.0 - e0)).clamp(0.0, 1.0)
}

/// Where the line through `p` along axis `axis` (0 = x, 1 = y) leaves the polygon in the
/// direction `sign`: the nearest crossing of a polygon edge beyond `p`.
pub fn bound_along(poly: &[DVec2], p: DVec2, axis: usize, sign: f64) -> Option<f64> {
    let other = 1 - axis;
    let n = poly.len();
    let mut best: Option<f64> = None;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let (ao, bo) = (a[other], b[other]);
        if (ao > p[other]) == (bo > p[other]) {
            continue;
        }
        let s = (p[other] - ao) / (bo - ao);
        let c = a[axis] + s * (b[axis] - a[axis]);
        let d = (c - p[axis]) * sign;
        if d >= 0.0 && best.is_none_or(|bd| d < (bd - p[axis]) * sign) {
            best = Some(c);
        }
    }
    best
}

/// A parabola `y = c0 + c1 x + c2 x²` through three points (None when two share an x).
pub fn parabola(p: [DVec2; 3]) -> Option<[f64; 3]> {
    let [a, b, c] = p;
    let d = (a.x - b.x) * (a.x - c.x) * (b.x - c.x);
    if d.abs() < 1e-12 {
        return None;
    }
    let c2 = (c.x * (b.y - a.y) + b.x * (a.y - c.y) + a.x * (c.y - b.y)) / d;
    let c1 = (c.x * c.x * (a.y - b.y) + b.x * b.x * (c.y - a.y) + a.x * a.x * (b.y - c.y)) / d;
    let c0 = (b.x * c.x * (b.x - c.x) * a.y
        + c.x * a.x * (c.x - a.x) * b.y
        + a.x * b.x * (a.x - b.x) * c.y)
        / d;
    Some([c0, c1, c2])
}

/// The brow FPs (inner, top, outer) on the side of a brow FP.
fn brow_fps(fp: FpId) -> Option<[FpId; 3]> {
    if fp.group != 4 {
        return None;
    }
    Some(if fp.index % 2 == 1 {
        [FpId::new(4, 1), FpId::new(4, 3), FpId::new(4, 5)]
    } else {
        [FpId::new(4, 2), FpId::new(4, 4), FpId::new(4, 6)]
    })
}

/// The weight function of one FAP's region, ready to evaluate.
#[derive(Debug, Clone)]
pub struct WeightField<'p> {
    func: WeightFn,
    poly: &'p [DVec2],
    fp: DVec2,
    unit: f64,
    seam: Option<(f64, f64, Side)>,
    brow: Option<([f64; 3], f64)>,
    share: Option<Share>,
    band: Option<Band>,
}

impl<'p> WeightField<'p> {
    /// The weights of `entry`'s function on the polygon `poly`, the FP at `fp_face`.
    pub fn new(
        ctx: &Context,
        entry: &FapImpl,
        poly: &'p [DVec2],
        fp_face: DVec3,
        seam: Option<&(Chain, Side)>,
    ) -> WeightField<'p> {
        let brow = match &entry.weight {
            WeightFn::Eyebrow { half_thickness, .. } => entry
                .fp
                .and_then(brow_fps)
                .and_then(|ids| {
                    let pts: Option<Vec<DVec2>> = ids
                        .iter()
                        .map(|&i| ctx.fp_face(i).map(|p| p.truncate()))
                        .collect();
                    let pts = pts?;
                    parabola([pts[0], pts[1], pts[2]])
                })
                .map(|c| (c, half_thickness * ctx.fapu.ens)),
            _ => None,
        };
        WeightField {
            func: entry.weight.clone(),
            poly,
            fp: fp_face.truncate(),
            unit: ctx.unit(entry),
            // A seam that the FAP does not reach still bounds the region, but not the falloff.
            seam: seam
                .filter(|_| {
                    entry
                        .region
                        .as_ref()
                        .and_then(|r| r.seam.as_ref())
                        .is_none_or(|s| s.reach)
                })
                .map(|(c, s)| {
                    let (lo, hi) = c.x_span();
                    (lo, hi, *s)
                }),
            brow,
            share: None,
            band: None,
        }
    }

    /// The field with the FAP's share along its contour group ([`crate::contour_group`]): where
    /// the share is defined it replaces the x term, so neighbouring members sum to 1.
    pub fn with_share(mut self, share: Option<Share>) -> WeightField<'p> {
        self.share = share;
        self
    }

    /// The field with the FAP's lip band ([`crate::lip_band`]): across the band the y term is
    /// `1 − s` for an inner FAP and `s` for an outer one, so the two groups sum to 1 there.
    pub fn with_band(mut self, band: Option<Band>) -> WeightField<'p> {
        self.band = band;
        self
    }

    /// The y term across the FAP's lip band at `p`, where the band decides it: between the
    /// contours, an inner FAP's on the outer contour's far side (0) and an outer FAP's on the
    /// inner contour's far side (0) or beyond its own contour (its falloff from the contour).
    fn band_term(&self, p: DVec2, a: Attenuation) -> Option<f64> {
        let band = self.band.as_ref()?;
        let at = band.across(p)?;
        match band.role {
            Role::Inner if at.s <= 0.0 => None,
            Role::Inner => Some((1.0 - at.s).max(0.0)),
            Role::Outer if at.s <= 0.0 => Some(0.0),
            Role::Outer if at.s < 1.0 => Some(at.s),
            Role::Outer => {
                let (t, s) = self.t_along(p, 1, at.outer_y);
                Some(self.falloff(t, if s > 0.0 { a.up } else { a.down }))
            }
        }
    }

    fn falloff(&self, t: f64, a: f64) -> f64 {
        let f = match &self.func {
            WeightFn::Exponential { k, .. } => exponential(t, *k),
            _ => quadratic(t),
        };
        if a <= 0.0 { 1.0 } else { f.powf(a) }
    }

    fn attenuation(&self) -> Attenuation {
        match &self.func {
            WeightFn::Quadratic { a }
            | WeightFn::Exponential { a, .. }
            | WeightFn::Eyebrow { a, .. } => *a,
            _ => Attenuation::default(),
        }
    }

    /// The normalised position of `p` between the bound (0) and the FP (1) along `axis`, with
    /// the side's direction.
    fn t_along(&self, p: DVec2, axis: usize, from: f64) -> (f64, f64) {
        let sign = if p[axis] >= from { 1.0 } else { -1.0 };
        match bound_along(self.poly, p, axis, sign) {
            Some(b) => {
                let den = b - from;
                let t = if den.abs() < 1e-15 {
                    0.0
                } else {
                    (b - p[axis]) / den
                };
                (t.clamp(0.0, 1.0), sign)
            }
            None => (0.0, sign),
        }
    }

    /// The weight of a vertex at face position `q` (world `w`; the FP at world `fp_world`).
    pub fn weight(&self, q: DVec3, w: DVec3, fp_world: DVec3) -> f64 {
        match &self.func {
            WeightFn::Constant => return 1.0,
            WeightFn::Radial { radius } => return radial(w.distance(fp_world), radius * self.unit),
            _ => {}
        }
        let p = q.truncate();
        let a = self.attenuation();
        let wx = match self.share.and_then(|s| s.at(p.x)) {
            Some(h) => h,
            None => {
                let (tx, sx) = self.t_along(p, 0, self.fp.x);
                self.falloff(tx, if sx > 0.0 { a.left } else { a.right })
            }
        };

        let wy = if let Some(term) = self.band_term(p, a) {
            term
        } else if let Some((c, half)) = self.brow {
            let yc = c[0] + c[1] * p.x + c[2] * p.x * p.x;
            let (top, bottom) = (yc + half, yc - half);
            if p.y <= top && p.y >= bottom {
                1.0
            } else {
                let edge = if p.y > top { top } else { bottom };
                let (t, s) = self.t_along(p, 1, edge);
                self.falloff(t, if s > 0.0 { a.up } else { a.down })
            }
        } else {
            let (ty, sy) = self.t_along(p, 1, self.fp.y);
            let mut term = self.falloff(ty, if sy > 0.0 { a.up } else { a.down });
            if let Some((lo, hi, side)) = self.seam {
                let towards = match side {
                    Side::Below => sy > 0.0,
                    Side::Above => sy < 0.0,
                };
                if towards {
                    let fade = 0.25 * (hi - lo).max(1e-12);
                    let out = (lo - p.x).max(p.x - hi).max(0.0);
                    let s = (out / fade).clamp(0.0, 1.0);
                    term = 1.0 + (term - 1.0) * s;
                }
            }
            term
        };
        (wx * wy).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falloffs_span_zero_to_one() {
        assert_eq!(quadratic(1.0), 1.0);
        assert_eq!(quadratic(0.0), 0.0);
        assert_eq!(quadratic(0.5), 0.25);
        assert!((exponential(1.0, 3.0) - 1.0).abs() < 1e-12);
        assert!(exponential(0.0, 3.0).abs() < 1e-12);
        let m = exponential(0.5, 3.0);
        assert!(m > 0.25 && m < 1.0, "{m}");
        assert_eq!(radial(0.0, 2.0), 1.0);
        assert_eq!(radial(2.0, 2.0), 0.0);
        assert!((radial(1.0, 2.0) - 0.5625).abs() < 1e-12);
    }

    #[test]
    fn bound_along_finds_the_nearest_edge() {
        let sq = [
            DVec2::new(-2.0, -1.0),
            DVec2::new(2.0, -1.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(-2.0, 1.0),
        ];
        assert_eq!(bound_along(&sq, DVec2::new(0.5, 0.0), 0, 1.0), Some(2.0));
        assert_eq!(bound_along(&sq, DVec2::new(0.5, 0.0), 0, -1.0), Some(-2.0));
        assert_eq!(bound_along(&sq, DVec2::new(0.5, 0.0), 1, 1.0), Some(1.0));
    }

    #[test]
    fn parabola_through_three_points() {
        let c = parabola([
            DVec2::new(-1.0, 1.0),
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 4.0),
        ])
        .unwrap();
        for (x, y) in [(-1.0, 1.0), (0.0, 0.0), (2.0, 4.0)] {
            assert!((c[0] + c[1] * x + c[2] * x * x - y).abs() < 1e-12);
        }
        assert!(parabola([DVec2::ZERO, DVec2::ZERO, DVec2::X]).is_none());
    }
}
