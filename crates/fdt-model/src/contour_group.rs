//! Contour groups: the slide FAPs that share one lip contour, and their shares along it.
//!
//! The lip FAPs come in threes along each contour (mid, left, right: 5, 10, 11 on the lower
//! inner lip, 52, 57, 58 on the lower outer lip, and the same above), with the corner FAPs
//! (12, 13 inner, 59, 60 outer) at its ends, and streams send them together (the Xface fear
//! stream gives the six lower-lip FAPs −870 and the corners −400). The decoder adds their
//! tables, so where each FAP's weights overlap its neighbours' the lip moves by more than the
//! value. Along the contour the group therefore shares the lip as a partition of unity: between
//! two neighbouring FPs of the group, the weight of one falls from 1 to 0 as the other's rises
//! from 0 to 1 (smoothstep hats in the frontal x), so the group at one value moves the lip as
//! one piece by that value, each FAP alone still moves its own FP fully, and no FAP moves a
//! neighbour's FP. Beyond the group's outermost FP (a corner FAP towards the cheek, a side FAP
//! of a group without corners) a member keeps its own falloff.
//!
//! A group is the slides whose FPs lie on one lip contour of the FAP implementation table
//! (`[lip_contours]` of `semantics/mpeg4/fap_impl.toml`, which a model's semantics may change:
//! [`fdt_semantics::fap_impl::FapImplTable::lip_contours`]) and that move them alike: the same axis, sense and unit. The corner FAPs raise their FPs
//! and the upper lip FAPs lower theirs, so the corners join the lower lips' groups only.
//! Across the lower lip (inner contour to outer) the inner and outer groups share the band
//! between the contours in the same way ([`crate::lip_band`]); across the upper lip each inner
//! FAP alone still drags the outer contour along, or the lip band between them folds.

use crate::context::Context;
use fdt_semantics::FpId;
use fdt_semantics::fap_impl::{FapImpl, MoveKind};

/// Where a group member's share along its contour is 1 and where it reaches 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Share {
    /// The frontal x of the member's FP (the share is 1 there).
    pub x: f64,
    /// The x of the neighbouring member's FP towards −x (the share is 0 there and beyond), if
    /// the group has one on that side.
    pub below: Option<f64>,
    /// The x of the neighbouring member's FP towards +x, if any.
    pub above: Option<f64>,
}

/// The smoothstep `3s² − 2s³` of `s` clamped to [0, 1]; `h(s) + h(1 − s) = 1`.
pub fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

impl Share {
    /// The member's share at frontal x: 1 at its FP, falling to 0 at a neighbour's FP, and
    /// `None` on a side where the group has no further member (the member's own falloff holds).
    pub fn at(&self, x: f64) -> Option<f64> {
        let (n, dx) = if x >= self.x {
            (self.above?, x - self.x)
        } else {
            (self.below?, self.x - x)
        };
        let span = (n - self.x).abs();
        if span.is_nan() || span <= 0.0 {
            return Some(if dx == 0.0 { 1.0 } else { 0.0 });
        }
        Some(smoothstep(1.0 - dx / span))
    }
}

/// True when `a` and `b` move their FPs alike: slides along one axis, same sense and unit.
fn alike(a: &FapImpl, b: &FapImpl) -> bool {
    a.kind == MoveKind::Slide
        && b.kind == MoveKind::Slide
        && a.axis == b.axis
        && a.sign == b.sign
        && a.fapu == b.fapu
}

/// The FAPs of `fap`'s contour group (itself included, in FAP order): the slides that move
/// their FPs alike (along one axis, same sense and unit) whose FPs lie on a lip contour with
/// `fap`'s FP, and whose FP the model has. Empty when the FAP belongs to no group of two or
/// more.
pub fn members(ctx: &Context, fap: u8, entry: &FapImpl) -> Vec<u8> {
    let Some(own) = entry.fp.filter(|_| entry.kind == MoveKind::Slide) else {
        return Vec::new();
    };
    let on = |f: FpId| {
        ctx.model
            .fap_table
            .lip_contours
            .values()
            .filter(|c| c.contains(&own))
            .any(|c| c.contains(&f))
    };
    let found: Vec<u8> = ctx
        .model
        .fap_table
        .faps
        .iter()
        .filter(|(n, e)| {
            **n == fap
                || (alike(entry, e)
                    && e.fp
                        .is_some_and(|f| f != own && on(f) && ctx.fp(f).is_some()))
        })
        .map(|(n, _)| *n)
        .collect();
    if found.len() < 2 || !found.contains(&fap) {
        return Vec::new();
    }
    found
}

/// The share of FAP `fap` along its contour, when it belongs to a group: its FP's frontal x and
/// its nearest neighbours' on either side. Members whose FP shares this one's x (within a
/// millionth of the face) are not neighbours.
pub fn share(ctx: &Context, fap: u8, entry: &FapImpl) -> Option<Share> {
    let own = ctx.fp_face(entry.fp?)?.x;
    let eps = 1e-6 * ctx.face_scale();
    let mut share = Share {
        x: own,
        below: None,
        above: None,
    };
    for n in members(ctx, fap, entry) {
        if n == fap {
            continue;
        }
        let Some(x) = ctx
            .model
            .fap_table
            .get(n)
            .and_then(|e| e.fp)
            .and_then(|f| ctx.fp_face(f))
            .map(|p| p.x)
        else {
            continue;
        };
        if x > own + eps && share.above.is_none_or(|a| x < a) {
            share.above = Some(x);
        } else if x < own - eps && share.below.is_none_or(|b| x > b) {
            share.below = Some(x);
        }
    }
    (share.above.is_some() || share.below.is_some()).then_some(share)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbouring_shares_sum_to_one() {
        let mid = Share {
            x: 0.0,
            below: Some(-1.0),
            above: Some(2.0),
        };
        let left = Share {
            x: 2.0,
            below: Some(0.0),
            above: None,
        };
        let right = Share {
            x: -1.0,
            below: None,
            above: Some(0.0),
        };
        // Between the outermost FPs (at them, the outer members' own falloffs hold).
        for i in 1..40 {
            let x = -1.0 + 3.0 * f64::from(i) / 40.0;
            let sum: f64 = [mid, left, right].iter().filter_map(|s| s.at(x)).sum();
            assert!((sum - 1.0).abs() < 1e-12, "x = {x}: {sum}");
        }
        // Each FP gets its own FAP fully and none of its neighbours'.
        assert_eq!(mid.at(0.0), Some(1.0));
        assert_eq!(mid.at(2.0), Some(0.0));
        assert_eq!(mid.at(-1.0), Some(0.0));
        assert_eq!(mid.at(3.0), Some(0.0));
        assert_eq!(left.at(0.0), Some(0.0));
        // Beyond the outermost FP the member's own falloff holds.
        assert_eq!(left.at(2.5), None);
        assert_eq!(right.at(-1.5), None);
    }

    #[test]
    fn smoothstep_is_flat_at_both_ends() {
        assert_eq!(smoothstep(0.0), 0.0);
        assert_eq!(smoothstep(1.0), 1.0);
        assert_eq!(smoothstep(0.5), 0.5);
        assert_eq!(smoothstep(-1.0), 0.0);
        assert!((smoothstep(1e-4) - 0.0).abs() < 1e-7);
    }
}
