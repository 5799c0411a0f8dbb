//! Lip bands: the skin between a lip's inner and outer contour, shared across the lip by the
//! FAPs of the two contours ([`fdt_semantics::lip_band`] says which FAPs, and fits their ranges).
//!
//! With `s` the band coordinate at a vertex (0 on the inner contour, 1 on the outer, linear in
//! the frontal y between the two contours at the vertex's x), an inner FAP's y term is `1 − s`
//! and an outer FAP's is `s` ([`crate::weights::WeightField::with_band`]). The inner FAP moves
//! nothing beyond the outer contour; the outer FAP keeps its own falloff beyond it, measured
//! from the contour. Along the contour each group already shares the lip
//! ([`crate::contour_group`]), so both groups at one value move the band as one piece by that
//! value, and each FAP alone still moves its own FP fully. Linear in `s`, the band's
//! compression by one FAP alone is its displacement over the band's height, which is what the
//! fitted range keeps within the fold guard's limit.

use crate::context::Context;
use crate::region::{Chain, chain};
use fdt_scene::MeshId;
pub use fdt_semantics::lip_band::Role;
use glam::DVec2;

/// One FAP's lip band: the two contours on its FP's mesh and the FAP's role.
#[derive(Debug, Clone)]
pub struct Band {
    /// The inner contour.
    pub inner: Chain,
    /// The outer contour.
    pub outer: Chain,
    /// The FAP's contour.
    pub role: Role,
}

/// Where a point lies across a band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Across {
    /// 0 on the inner contour, 1 on the outer, linear in y between them (beyond: < 0 on the
    /// inner contour's far side, > 1 beyond the outer contour).
    pub s: f64,
    /// The outer contour's y at the point's x.
    pub outer_y: f64,
}

impl Band {
    /// The band coordinate of frontal point `p`, when `p.x` lies within the outer contour's
    /// extent (the inner contour, usually a little shorter, is held at its end beyond its own
    /// extent) and the contours are apart there.
    pub fn across(&self, p: DVec2) -> Option<Across> {
        let (olo, ohi) = self.outer.x_span();
        if p.x < olo || p.x > ohi {
            return None;
        }
        let (ilo, ihi) = self.inner.x_span();
        let yi = self.inner.y_at(p.x.clamp(ilo, ihi), p.y)?;
        let yo = self.outer.y_at(p.x, p.y)?;
        let h = yo - yi;
        if !h.is_finite() || h.abs() < 1e-12 {
            return None;
        }
        Some(Across {
            s: (p.y - yi) / h,
            outer_y: yo,
        })
    }

    /// The band's height (frontal y, inner to outer contour) at frontal x `x`.
    pub fn height_at(&self, x: f64, near_y: f64) -> Option<f64> {
        let (ilo, ihi) = self.inner.x_span();
        let yi = self.inner.y_at(x.clamp(ilo, ihi), near_y)?;
        let yo = self.outer.y_at(x, near_y)?;
        Some((yo - yi).abs())
    }
}

/// The band of FAP `fap` on mesh `home` (its FP's mesh), when the FAP belongs to one
/// ([`fdt_semantics::fap_impl::FapImplTable::band_of`]) and both contours are found on the mesh
/// as edge chains.
pub fn band(ctx: &Context, fap: u8, home: MeshId) -> Option<Band> {
    let m = ctx.model.fap_table.band_of(fap)?;
    let inner = chain(ctx, home, &m.inner)?;
    let outer = chain(ctx, home, &m.outer)?;
    Some(Band {
        inner,
        outer,
        role: m.role,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(mesh: MeshId, pts: &[(f64, f64)]) -> Chain {
        Chain {
            mesh,
            fps: Vec::new(),
            vertices: (0..pts.len() as u32).collect(),
            polyline: pts.iter().map(|&(x, y)| DVec2::new(x, y)).collect(),
        }
    }

    /// A lower lip: inner contour at y = 0 from x −2 to 2, outer contour a bow from (−3, 0)
    /// down to (0, −1) and back.
    fn lower_lip(role: Role) -> Band {
        let m = MeshId(0);
        Band {
            inner: line(m, &[(-2.0, 0.0), (0.0, 0.0), (2.0, 0.0)]),
            outer: line(m, &[(-3.0, 0.0), (0.0, -1.0), (3.0, 0.0)]),
            role,
        }
    }

    #[test]
    fn the_band_coordinate_runs_from_the_inner_contour_to_the_outer() {
        let b = lower_lip(Role::Inner);
        let at = |x: f64, y: f64| b.across(DVec2::new(x, y)).unwrap().s;
        assert_eq!(at(0.0, 0.0), 0.0);
        assert_eq!(at(0.0, -1.0), 1.0);
        assert!((at(0.0, -0.25) - 0.25).abs() < 1e-12);
        assert!(at(0.0, -1.5) > 1.0);
        assert!(at(0.0, 0.5) < 0.0);
        // Half way to the corner the outer contour is at y = −0.5.
        assert!((at(1.5, -0.25) - 0.5).abs() < 1e-12);
        // Beyond the outer contour's extent there is no band.
        assert!(b.across(DVec2::new(3.5, -0.1)).is_none());
        assert_eq!(b.height_at(0.0, 0.0), Some(1.0));
    }

    #[test]
    fn inner_and_outer_terms_sum_to_one_across_the_band() {
        let b = lower_lip(Role::Inner);
        for i in 0..=20 {
            let y = -f64::from(i) / 20.0;
            let s = b.across(DVec2::new(0.3, y * 0.9)).unwrap().s;
            let (inner, outer) = (1.0 - s.clamp(0.0, 1.0), s.clamp(0.0, 1.0));
            assert!((inner + outer - 1.0).abs() < 1e-12);
        }
    }
}
