//! Lip bands: a lip's inner and outer contour, whose FAPs share the lip across it.
//!
//! The FAP implementation table pairs two lip contours as a band (`[lip_bands]` of
//! `semantics/mpeg4/fap_impl.toml`: `lower = { inner = "lower_inner", outer = "lower_outer" }`).
//! Streams send a lip's inner and outer FAPs with one value (the Xface fear stream: FAPs 5, 10,
//! 11, 52, 57, 58 at −870), and the decoder adds their tables, so the modelers make the two
//! share the skin between the contours as a partition of unity (`fdt_model::lip_band`): an
//! inner FAP moves nothing beyond the outer contour. An inner FAP alone then compresses the
//! band as it moves its FP towards the outer contour (and an outer FAP alone as it moves its FP
//! towards the inner one), so the range such a FAP is built for on one model is what the
//! band's height there allows, [`MAX_COMPRESSION`] of it ([`fit_ranges`]). Its table still
//! follows the skin out to the default range ([`FapImpl::extent`]), where the FAPs of the
//! other contour, sent with it, keep the band whole.
//!
//! Only FAPs whose FP lies strictly inside a contour (not at a mouth corner, where the two
//! contours meet and the band has no height) belong to a band.

use crate::fap_impl::{FapImpl, FapImplTable, MoveKind};
use crate::model::{FaceFrame, Fapu, FpId};
use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// The largest compression (the fraction by which the skin along the FP's displacement may
/// shorten) the fold guard lets a FAP alone give a triangle at its range ends; the band's
/// ranges are fitted to it, so that the guard leaves a band's partition as it is.
pub const MAX_COMPRESSION: f64 = 0.35;

/// A band of `[lip_bands]`: the names of its two contours in `[lip_contours]`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LipBand {
    /// The inner contour (the lip's opening).
    pub inner: String,
    /// The outer contour (the lip's border with the skin).
    pub outer: String,
}

/// Which contour of its band a FAP's FP lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The inner contour.
    Inner,
    /// The outer contour.
    Outer,
}

/// A FAP's place in a band: its role and both contours' FPs, each from one corner to the other.
#[derive(Debug, Clone, PartialEq)]
pub struct Membership {
    /// The band's name.
    pub band: String,
    /// The FAP's contour.
    pub role: Role,
    /// The inner contour's FPs.
    pub inner: Vec<FpId>,
    /// The outer contour's FPs.
    pub outer: Vec<FpId>,
}

impl FapImplTable {
    /// The band FAP `fap` belongs to: a slide whose FP lies strictly inside one contour of a
    /// band (not at a corner).
    pub fn band_of(&self, fap: u8) -> Option<Membership> {
        let e = self.get(fap)?;
        let own = e.fp.filter(|_| e.kind == MoveKind::Slide)?;
        let inside = |fps: &[FpId]| fps.len() > 2 && fps[1..fps.len() - 1].contains(&own);
        for (name, b) in &self.lip_bands {
            let (Some(inner), Some(outer)) = (
                self.lip_contours.get(&b.inner),
                self.lip_contours.get(&b.outer),
            ) else {
                continue;
            };
            let role = if inside(inner) {
                Role::Inner
            } else if inside(outer) {
                Role::Outer
            } else {
                continue;
            };
            return Some(Membership {
                band: name.clone(),
                role,
                inner: inner.clone(),
                outer: outer.clone(),
            });
        }
        None
    }
}

/// The frontal polyline (face x, y) of the FPs of `fps` that `at` knows, in order.
fn polyline(fps: &[FpId], at: &dyn Fn(FpId) -> Option<DVec2>) -> Vec<DVec2> {
    fps.iter().filter_map(|f| at(*f)).collect()
}

/// The y of a polyline at `x`, with `x` held within its extent.
fn y_at(line: &[DVec2], x: f64) -> Option<f64> {
    let (lo, hi) = line
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.x), h.max(p.x))
        });
    if line.len() < 2 || !lo.is_finite() {
        return None;
    }
    let x = x.clamp(lo, hi);
    line.windows(2).find_map(|w| {
        let (a, b) = if w[0].x <= w[1].x {
            (w[0], w[1])
        } else {
            (w[1], w[0])
        };
        (x >= a.x && x <= b.x).then(|| {
            if b.x > a.x {
                a.y + (b.y - a.y) * (x - a.x) / (b.x - a.x)
            } else {
                a.y.max(b.y)
            }
        })
    })
}

/// Where a band member's FP is, the band's height there and the y direction in which the FP
/// moving compresses the band (towards the other contour): `(height, towards)`.
fn height_and_towards(
    m: &Membership,
    fp: DVec2,
    at: &dyn Fn(FpId) -> Option<DVec2>,
) -> Option<(f64, f64)> {
    let other = match m.role {
        Role::Inner => polyline(&m.outer, at),
        Role::Outer => polyline(&m.inner, at),
    };
    let y = y_at(&other, fp.x)?;
    let h = (y - fp.y).abs();
    (h.is_finite() && h > 0.0).then(|| (h, (y - fp.y).signum()))
}

/// The narrowed range of a band member: the end that moves its FP towards the other contour
/// limited to `MAX_COMPRESSION` of the band's height (in FAP units, at least 1).
pub fn fitted_range(entry: &FapImpl, height: f64, towards: f64, unit: f64) -> [i32; 2] {
    let safe = (MAX_COMPRESSION * height / unit).floor();
    let safe = if safe.is_finite() { safe.max(1.0) } else { 1.0 };
    let dy = entry.direction()[1];
    entry.range.map(|f| {
        let v = f64::from(f);
        if v != 0.0 && (dy * v).signum() == towards && v.abs() > safe {
            (v.signum() * safe) as i32
        } else {
            f
        }
    })
}

/// Narrows the range of every band member of `table` to what its band's height on this model
/// allows ([`fitted_range`]), keeping the old range as the table's [`FapImpl::extent`]. FAPs
/// in `keep` (a model's semantics gave their range) are left alone.
pub fn fit_ranges(
    table: &mut FapImplTable,
    positions: &BTreeMap<FpId, DVec3>,
    frame: &FaceFrame,
    fapu: &Fapu,
    keep: &BTreeSet<u8>,
) {
    let at = |f: FpId| positions.get(&f).map(|p| frame.to_face(*p).truncate());
    let members: Vec<(u8, Membership)> = table
        .faps
        .keys()
        .filter(|n| !keep.contains(n))
        .filter_map(|&n| table.band_of(n).map(|m| (n, m)))
        .collect();
    for (n, m) in members {
        let Some(entry) = table.faps.get_mut(&n) else {
            continue;
        };
        let Some(fp) = entry.fp.and_then(at) else {
            continue;
        };
        let Some((height, towards)) = height_and_towards(&m, fp, &at) else {
            continue;
        };
        let unit = fapu.get(entry.fapu);
        if !(unit.is_finite() && unit > 0.0) {
            continue;
        }
        let range = fitted_range(entry, height, towards, unit);
        if range != entry.range {
            entry.extent = Some(entry.range);
            entry.range = range;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_standard_table_pairs_the_lower_lip_contours() {
        let t = FapImplTable::standard();
        for (fap, role) in [
            (5, Role::Inner),
            (10, Role::Inner),
            (11, Role::Inner),
            (52, Role::Outer),
            (57, Role::Outer),
            (58, Role::Outer),
        ] {
            let m = t.band_of(fap).unwrap_or_else(|| panic!("FAP {fap}"));
            assert_eq!(m.role, role, "FAP {fap}");
            assert_eq!(m.band, "lower");
        }
        // The corners, where the contours meet, and the upper lip (no band) are not members.
        for fap in [12, 13, 59, 60, 4, 8, 9, 51, 55, 56, 3, 31] {
            assert!(t.band_of(fap).is_none(), "FAP {fap}");
        }
    }

    #[test]
    fn the_end_towards_the_other_contour_is_narrowed_to_the_bands_height() {
        let t = FapImplTable::standard();
        // raise_b_midlip: +1 raises the inner lower lip, away from the outer contour below.
        let e = t.get(5).unwrap();
        assert_eq!(e.range, [-1000, 300]);
        // A band 1.0 high at a unit of 0.002: 0.35 / 0.002 = 175, rounded down.
        let safe = (MAX_COMPRESSION / 0.002).floor() as i32;
        assert!((174..=175).contains(&safe));
        assert_eq!(fitted_range(e, 1.0, -1.0, 0.002), [-safe, 300]);
        // Moving away from the outer contour is not limited.
        assert_eq!(fitted_range(e, 1.0, 1.0, 0.002), [-1000, safe.min(300)]);
        // raise_b_midlip_o: raising the outer lip moves it towards the inner contour above.
        let e = t.get(52).unwrap();
        assert_eq!(fitted_range(e, 1.0, 1.0, 0.002), [-1000, safe]);
        // Never empty.
        assert_eq!(fitted_range(e, 1e-9, 1.0, 0.002), [-1000, 1]);
    }

    #[test]
    fn polyline_heights_hold_the_ends() {
        let line = [
            DVec2::new(-1.0, 0.0),
            DVec2::new(0.0, -1.0),
            DVec2::new(1.0, 0.0),
        ];
        assert_eq!(y_at(&line, 0.5), Some(-0.5));
        assert_eq!(y_at(&line, 3.0), Some(0.0));
        assert_eq!(y_at(&line[..1], 0.0), None);
    }
}
