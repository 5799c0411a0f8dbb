//! Generated shapes: lofts through closed rings of points, from which the eyeballs, iris and
//! pupil caps, teeth arches, tongue, mouth cavity and shoulders are made.

use crate::scene::TriMesh;
use crate::vrml::snap;
use glam::DVec3;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// A loft through closed rings of equal length. Vertex order: the start pole (if any) at
/// index 0, then ring `k` point `j` at `start + k·m + j`, then the end pole (if any).
/// Triangles face away from `inside` (a function giving, for a surface point, a point the
/// surface encloses), so every lofted surface has consistent outward normals.
pub fn loft(
    rings: &[Vec<DVec3>],
    start_pole: Option<DVec3>,
    end_pole: Option<DVec3>,
    inside: impl Fn(DVec3) -> DVec3,
) -> TriMesh {
    let m = rings.first().map_or(0, Vec::len) as u32;
    let mut positions = Vec::new();
    let start = u32::from(start_pole.is_some());
    if let Some(p) = start_pole {
        positions.push(p);
    }
    for r in rings {
        positions.extend(r.iter().copied());
    }
    let idx = |k: usize, j: u32| start + k as u32 * m + (j % m);
    let mut triangles = Vec::new();
    for k in 0..rings.len().saturating_sub(1) {
        for j in 0..m {
            let (a, b, c, d) = (idx(k, j), idx(k, j + 1), idx(k + 1, j + 1), idx(k + 1, j));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    if start_pole.is_some() && !rings.is_empty() {
        for j in 0..m {
            triangles.push([0, idx(0, j + 1), idx(0, j)]);
        }
    }
    if let Some(p) = end_pole
        && !rings.is_empty()
    {
        let e = positions.len() as u32;
        positions.push(p);
        let last = rings.len() - 1;
        for j in 0..m {
            triangles.push([e, idx(last, j), idx(last, j + 1)]);
        }
    }
    let positions: Vec<DVec3> = positions.into_iter().map(snap).collect();
    orient_outward(&positions, &mut triangles, inside);
    TriMesh {
        positions,
        triangles,
        tex_coords: None,
        colors: None,
        crease_angle: 1.2,
    }
}

/// Flips every triangle whose normal points towards the enclosed point `inside(centroid)`.
pub fn orient_outward(
    positions: &[DVec3],
    triangles: &mut [[u32; 3]],
    inside: impl Fn(DVec3) -> DVec3,
) {
    for t in triangles.iter_mut() {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let n = (b - a).cross(c - a);
        let g = (a + b + c) / 3.0;
        if n.dot(g - inside(g)) < 0.0 {
            t.swap(1, 2);
        }
    }
}

/// A point on the sphere of `radius` around `center` at polar angle `theta` from the +z axis
/// and azimuth `phi` (from +x towards +y).
fn on_sphere(center: DVec3, radius: f64, theta: f64, phi: f64) -> DVec3 {
    center
        + radius
            * DVec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            )
}

/// A UV sphere with its poles on the z axis; vertex 0 is the front pole (+z).
pub fn uv_sphere(center: DVec3, radius: f64, rings: usize, segments: usize) -> TriMesh {
    let rs: Vec<Vec<DVec3>> = (1..rings)
        .map(|k| {
            let th = PI * k as f64 / rings as f64;
            (0..segments)
                .map(|j| on_sphere(center, radius, th, TAU * j as f64 / segments as f64))
                .collect()
        })
        .collect();
    loft(
        &rs,
        Some(center + DVec3::Z * radius),
        Some(center - DVec3::Z * radius),
        |_| center,
    )
}

/// The part of a sphere between polar angles `theta0` and `theta1` around +z (a disc cap
/// with its pole as vertex 0 when `theta0` is 0, else a ring band).
pub fn sphere_band(
    center: DVec3,
    radius: f64,
    theta0: f64,
    theta1: f64,
    rings: usize,
    segments: usize,
) -> TriMesh {
    let first = usize::from(theta0 <= 0.0);
    let rs: Vec<Vec<DVec3>> = (first..=rings)
        .map(|k| {
            let th = theta0 + (theta1 - theta0) * k as f64 / rings as f64;
            (0..segments)
                .map(|j| on_sphere(center, radius, th, TAU * j as f64 / segments as f64))
                .collect()
        })
        .collect();
    let pole = (theta0 <= 0.0).then(|| center + DVec3::Z * radius);
    loft(&rs, pole, None, |_| center)
}

/// Parameters of a teeth arch: the front face runs along
/// `x = width·sin t, z = front_z − depth·(1 − cos t)` for `t` in `[−max_angle, max_angle]`.
#[derive(Debug, Clone, Copy)]
pub struct Arch {
    /// Half width of the arch (cm).
    pub width: f64,
    /// How far the arch runs back at ±90° (cm).
    pub depth: f64,
    /// z of the front of the incisors.
    pub front_z: f64,
    /// Top of the teeth.
    pub top_y: f64,
    /// Bottom of the teeth.
    pub bottom_y: f64,
    /// Thickness front to back at the incisors; grows towards the molars.
    pub thickness: f64,
    /// End angle of the arch (radians).
    pub max_angle: f64,
    /// Segments along the arch (even, so one ring lies on the midline).
    pub segments: usize,
}

/// Where the landmark vertices of a teeth arch are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ArchLandmarks {
    /// Midline, front, top.
    pub front_top: u32,
    /// Midline, front, bottom.
    pub front_bottom: u32,
}

/// A teeth arch: a band of rectangular cross-section swept along the arch, ends capped.
pub fn teeth_arch(a: &Arch) -> (TriMesh, ArchLandmarks) {
    let n = a.segments.max(2) & !1;
    let mut rings = Vec::new();
    for k in 0..=n {
        let t = a.max_angle * (2.0 * k as f64 / n as f64 - 1.0);
        let c = DVec3::new(
            a.width * t.sin(),
            0.0,
            a.front_z - a.depth * (1.0 - t.cos()),
        );
        let out = DVec3::new(a.depth * t.sin(), 0.0, a.width * t.cos()).normalize();
        let th = a.thickness * (1.0 + 1.2 * (t / a.max_angle).powi(2));
        let back = c - out * th;
        rings.push(vec![
            DVec3::new(c.x, a.top_y, c.z),
            DVec3::new(c.x, a.bottom_y, c.z),
            DVec3::new(back.x, a.bottom_y, back.z),
            DVec3::new(back.x, a.top_y, back.z),
        ]);
    }
    let centre = |r: &Vec<DVec3>| r.iter().copied().sum::<DVec3>() / r.len() as f64;
    let (s, e) = (centre(&rings[0]), centre(&rings[n]));
    let mid_y = 0.5 * (a.top_y + a.bottom_y);
    // The enclosed point of a surface point: the centre of the cross-section nearest to it.
    let sections: Vec<DVec3> = rings.iter().map(centre).collect();
    let mesh = loft(&rings, Some(s), Some(e), move |p| {
        let q = DVec3::new(p.x, mid_y, p.z);
        sections
            .iter()
            .copied()
            .min_by(|u, v| u.distance_squared(q).total_cmp(&v.distance_squared(q)))
            .unwrap_or(q)
    });
    let mid = 1 + 4 * (n / 2) as u32;
    (
        mesh,
        ArchLandmarks {
            front_top: mid,
            front_bottom: mid + 1,
        },
    )
}

/// Parameters of the tongue: a body of half length `length` along z centred at `center_z`,
/// half width `width`, dome height `height` above its centre line, whose front rises by `lift`.
#[derive(Debug, Clone, Copy)]
pub struct TongueSpec {
    /// z of the body's centre.
    pub center_z: f64,
    /// Half length along z.
    pub length: f64,
    /// Half width.
    pub width: f64,
    /// y of the centre line at the body's centre.
    pub center_y: f64,
    /// Height of the dome above the centre line.
    pub height: f64,
    /// Depth of the underside below the centre line.
    pub under: f64,
    /// Rise of the centre line at the tip.
    pub lift: f64,
    /// Rings along the body (odd, so one ring lies at the centre).
    pub rings: usize,
    /// Points per ring (a multiple of 4: left border, top, right border, bottom).
    pub segments: usize,
}

/// Where the tongue's feature-point vertices are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TongueLandmarks {
    /// FP 6.1, the tip.
    pub tip: u32,
    /// FP 6.2, the top of the body at its centre.
    pub body: u32,
    /// FP 6.3, the left (+x) border at the body's centre.
    pub left: u32,
    /// FP 6.4, the right border.
    pub right: u32,
}

/// The tongue: rings of a flattened ellipse along z, closed by a back pole and the tip.
pub fn tongue(t: &TongueSpec) -> (TriMesh, TongueLandmarks) {
    let k = t.rings | 1;
    let m = (t.segments / 4).max(1) * 4;
    let centre_y = |s: f64| t.center_y + t.lift * s.max(0.0).powi(2);
    let mut rings = Vec::new();
    for i in 1..=k {
        let s = -1.0 + 2.0 * i as f64 / (k + 1) as f64;
        let f = (1.0 - s * s).sqrt();
        let z = t.center_z + t.length * s;
        let yc = centre_y(s);
        rings.push(
            (0..m)
                .map(|j| {
                    let phi = TAU * j as f64 / m as f64;
                    let h = if phi.sin() >= 0.0 { t.height } else { t.under };
                    DVec3::new(t.width * f * phi.cos(), yc + h * f * phi.sin(), z)
                })
                .collect(),
        );
    }
    let back = DVec3::new(0.0, centre_y(-1.0), t.center_z - t.length);
    let tip = DVec3::new(0.0, centre_y(1.0), t.center_z + t.length);
    let mesh = loft(&rings, Some(back), Some(tip), |p| {
        let s = ((p.z - t.center_z) / t.length).clamp(-1.0, 1.0);
        DVec3::new(0.0, centre_y(s), p.z)
    });
    let mid = 1 + (k / 2) as u32 * m as u32;
    let lm = TongueLandmarks {
        tip: 1 + (k * m) as u32,
        body: mid + m as u32 / 4,
        left: mid,
        right: mid + m as u32 / 2,
    };
    (mesh, lm)
}

/// The back half of an ellipsoid (z ≤ center.z), open towards +z, normals pointing inwards
/// (it is seen from inside, through the mouth).
pub fn back_half_ellipsoid(center: DVec3, radii: DVec3, rings: usize, segments: usize) -> TriMesh {
    let rs: Vec<Vec<DVec3>> = (0..rings)
        .map(|k| {
            // From the rim (θ = 90°) to near the back pole.
            let th = FRAC_PI_2 * (1.0 - k as f64 / rings as f64);
            (0..segments)
                .map(|j| {
                    let phi = TAU * j as f64 / segments as f64;
                    center
                        + DVec3::new(
                            radii.x * th.sin() * phi.cos(),
                            radii.y * th.sin() * phi.sin(),
                            -radii.z * th.cos(),
                        )
                })
                .collect()
        })
        .collect();
    let mut mesh = loft(&rs, None, Some(center - DVec3::Z * radii.z), |_| center);
    for t in &mut mesh.triangles {
        t.swap(1, 2);
    }
    mesh
}

/// A ring of `segments` points of a superellipse (`exponent` 2 = ellipse, larger = boxier)
/// of half axes `rx`, `rz` at height `y` around `(cx, cz)`.
pub fn superellipse_ring(
    cx: f64,
    cz: f64,
    y: f64,
    rx: f64,
    rz: f64,
    exponent: f64,
    segments: usize,
) -> Vec<DVec3> {
    (0..segments)
        .map(|j| {
            let phi = TAU * j as f64 / segments as f64;
            let (c, s) = (phi.cos(), phi.sin());
            let e = 2.0 / exponent;
            DVec3::new(
                cx + rx * c.signum() * c.abs().powf(e),
                y,
                cz + rz * s.signum() * s.abs().powf(e),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn closed(m: &TriMesh) -> bool {
        crate::topology::edge_map(&m.triangles)
            .values()
            .all(|t| t.len() == 2)
    }

    fn outward(m: &TriMesh, c: DVec3) -> bool {
        m.triangles.iter().all(|t| {
            let [a, b, d] = t.map(|i| m.positions[i as usize]);
            (b - a).cross(d - a).dot((a + b + d) / 3.0 - c) > 0.0
        })
    }

    #[test]
    fn sphere_is_closed_outward_and_on_radius() {
        let c = DVec3::new(1.0, 2.0, 3.0);
        let s = uv_sphere(c, 1.5, 8, 12);
        assert_eq!(s.positions.len(), 7 * 12 + 2);
        assert!(closed(&s));
        assert!(outward(&s, c));
        assert!(
            s.positions
                .iter()
                .all(|p| (p.distance(c) - 1.5).abs() < 1e-5)
        );
        assert_eq!(s.positions[0], snap(c + DVec3::Z * 1.5));
    }

    #[test]
    fn cap_has_its_pole_first() {
        let m = sphere_band(DVec3::ZERO, 1.0, 0.0, 0.3, 2, 8);
        assert_eq!(m.positions[0], DVec3::Z);
        assert_eq!(m.positions.len(), 1 + 2 * 8);
        let band = sphere_band(DVec3::ZERO, 1.0, 0.1, 0.3, 2, 8);
        assert_eq!(band.positions.len(), 3 * 8);
    }

    #[test]
    fn arch_landmarks_are_on_the_midline_front() {
        let a = Arch {
            width: 2.0,
            depth: 2.5,
            front_z: 5.0,
            top_y: 1.0,
            bottom_y: 0.0,
            thickness: 0.4,
            max_angle: 1.6,
            segments: 10,
        };
        let (m, lm) = teeth_arch(&a);
        assert!(closed(&m));
        let (t, b) = (
            m.positions[lm.front_top as usize],
            m.positions[lm.front_bottom as usize],
        );
        assert_eq!(t, DVec3::new(0.0, 1.0, 5.0));
        assert_eq!(b, DVec3::new(0.0, 0.0, 5.0));
        let zmax = m.positions.iter().map(|p| p.z).fold(f64::MIN, f64::max);
        assert_eq!(zmax, 5.0);
    }

    #[test]
    fn tongue_landmarks() {
        let spec = TongueSpec {
            center_z: 0.0,
            length: 2.0,
            width: 1.0,
            center_y: 0.0,
            height: 0.5,
            under: 0.2,
            lift: 0.4,
            rings: 7,
            segments: 12,
        };
        let (m, lm) = tongue(&spec);
        assert!(closed(&m));
        let p = |i: u32| m.positions[i as usize];
        assert_eq!(p(lm.tip), DVec3::new(0.0, 0.4, 2.0));
        assert_eq!(p(lm.body), DVec3::new(0.0, 0.5, 0.0));
        assert_eq!(p(lm.left), DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(p(lm.right), DVec3::new(-1.0, 0.0, 0.0));
        let zmax = m.positions.iter().map(|q| q.z).fold(f64::MIN, f64::max);
        assert_eq!(p(lm.tip).z, zmax);
    }

    #[test]
    fn cavity_faces_inwards_and_stays_behind_its_rim() {
        let c = DVec3::new(0.0, 0.0, 1.0);
        let m = back_half_ellipsoid(c, DVec3::new(2.0, 1.0, 3.0), 5, 16);
        assert!(m.positions.iter().all(|p| p.z <= 1.0 + 1e-9));
        assert!(m.triangles.iter().all(|t| {
            let [a, b, d] = t.map(|i| m.positions[i as usize]);
            (b - a).cross(d - a).dot((a + b + d) / 3.0 - c) < 0.0
        }));
    }
}
