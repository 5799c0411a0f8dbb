//! The face frame, derived from feature points (design.md §3) or given explicitly.
//!
//! +x is the face's own left (the viewer's right), +y up, +z forward, out of the face. Derived:
//! x from the right pupil (3.6) to the left pupil (3.5); y from the chin (2.1) up to the pupils'
//! midpoint, made perpendicular to x; z = x × y; the origin is the pupils' midpoint. So a model
//! in any orientation and any units needs no configuration.

use crate::model::{FaceFrame, FpId, Role, RoleObject};
use fdt_scene::Scene;
use glam::DVec3;
use std::collections::BTreeMap;

/// Where a pupil position came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PupilSource {
    /// The feature point itself (3.5 or 3.6).
    FeaturePoint,
    /// The midpoint of the eyelid centres (3.1/3.3 or 3.2/3.4).
    Eyelids,
    /// The centre of the eyeball object's bounding box.
    EyeObject,
}

/// A pupil position and how it was found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pupil {
    /// World position.
    pub position: DVec3,
    /// How it was found.
    pub source: PupilSource,
}

/// The face's left (`left = true`, FP 3.5) or right (3.6) pupil: the FP, else the midpoint of
/// the eyelid centres, else the centre of the eyeball object.
pub fn pupil(
    fps: &BTreeMap<FpId, DVec3>,
    roles: &BTreeMap<Role, RoleObject>,
    scene: &Scene,
    left: bool,
) -> Option<Pupil> {
    let (p, up, low, role) = if left {
        (
            FpId::new(3, 5),
            FpId::new(3, 1),
            FpId::new(3, 3),
            Role::LeftEye,
        )
    } else {
        (
            FpId::new(3, 6),
            FpId::new(3, 2),
            FpId::new(3, 4),
            Role::RightEye,
        )
    };
    if let Some(&pos) = fps.get(&p) {
        return Some(Pupil {
            position: pos,
            source: PupilSource::FeaturePoint,
        });
    }
    if let (Some(&a), Some(&b)) = (fps.get(&up), fps.get(&low)) {
        return Some(Pupil {
            position: (a + b) * 0.5,
            source: PupilSource::Eyelids,
        });
    }
    let obj = roles.get(&role)?;
    bbox_centre(scene, &obj.meshes).map(|c| Pupil {
        position: c,
        source: PupilSource::EyeObject,
    })
}

/// Both pupils, found as [`pupil`] does; when one side falls back to its eyeball object, the other
/// side uses its eyeball too (if it has one), so that x is not tilted by mixing the centre of an
/// eyeball with a point on the cornea.
pub fn pupils(
    fps: &BTreeMap<FpId, DVec3>,
    roles: &BTreeMap<Role, RoleObject>,
    scene: &Scene,
) -> (Option<Pupil>, Option<Pupil>) {
    let left = pupil(fps, roles, scene, true);
    let right = pupil(fps, roles, scene, false);
    let centre = |role: Role| {
        roles
            .get(&role)
            .and_then(|o| bbox_centre(scene, &o.meshes))
            .map(|c| Pupil {
                position: c,
                source: PupilSource::EyeObject,
            })
    };
    let is_eye = |p: Option<Pupil>| p.is_some_and(|p| p.source == PupilSource::EyeObject);
    match (is_eye(left), is_eye(right)) {
        (true, false) => (left, centre(Role::RightEye).or(right)),
        (false, true) => (centre(Role::LeftEye).or(left), right),
        _ => (left, right),
    }
}

/// The centre of the world bounding box of some meshes (`None` when they have no vertices).
pub fn bbox_centre(scene: &Scene, meshes: &[fdt_scene::MeshId]) -> Option<DVec3> {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for &m in meshes {
        for p in scene.world_positions(m) {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    (lo.x <= hi.x).then(|| (lo + hi) * 0.5)
}

/// Midline points below the eyes that can stand in for the chin, in order of preference.
pub const CHIN_CANDIDATES: &[(u8, u8)] =
    &[(2, 1), (2, 10), (8, 2), (2, 3), (2, 2), (8, 1), (9, 15)];

/// Why the frame could not be derived.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameError {
    /// No way to place this pupil (`true` = left).
    NoPupil(bool),
    /// The pupils coincide.
    PupilsCoincide,
    /// No midline point below the eyes.
    NoChin,
    /// The chin lies on the line through the pupils.
    ChinOnEyeLine(FpId),
}

/// A derived frame with the facts a diagnostic should mention.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivedFrame {
    /// The frame.
    pub frame: FaceFrame,
    /// The left pupil used.
    pub left: Pupil,
    /// The right pupil used.
    pub right: Pupil,
    /// The point used for "down".
    pub chin: FpId,
}

/// Derives the face frame from the pupils and the chin.
pub fn derive(
    fps: &BTreeMap<FpId, DVec3>,
    left: Option<Pupil>,
    right: Option<Pupil>,
) -> Result<DerivedFrame, FrameError> {
    let left = left.ok_or(FrameError::NoPupil(true))?;
    let right = right.ok_or(FrameError::NoPupil(false))?;
    let across = left.position - right.position;
    if across.length() < 1e-9 {
        return Err(FrameError::PupilsCoincide);
    }
    let x = across.normalize();
    let origin = (left.position + right.position) * 0.5;
    let (chin, chin_pos) = CHIN_CANDIDATES
        .iter()
        .map(|&(g, i)| FpId::new(g, i))
        .find_map(|id| fps.get(&id).map(|&p| (id, p)))
        .ok_or(FrameError::NoChin)?;
    let up = origin - chin_pos;
    let up = up - x * up.dot(x);
    if up.length() < 1e-6 * across.length() {
        return Err(FrameError::ChinOnEyeLine(chin));
    }
    let y = up.normalize();
    Ok(DerivedFrame {
        frame: FaceFrame {
            origin,
            x,
            y,
            z: x.cross(y),
        },
        left,
        right,
        chin,
    })
}

/// An explicit frame from two world directions: x normalised, y made perpendicular to x.
///
/// `None` when the axes are zero or parallel (the parser rejects those already).
pub fn from_axes(x: DVec3, y: DVec3, origin: DVec3) -> Option<FaceFrame> {
    let x = x.try_normalize()?;
    let y = (y - x * y.dot(x)).try_normalize()?;
    Some(FaceFrame {
        origin,
        x,
        y,
        z: x.cross(y),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fp(list: &[((u8, u8), [f64; 3])]) -> BTreeMap<FpId, DVec3> {
        list.iter()
            .map(|&((g, i), p)| (FpId::new(g, i), DVec3::from_array(p)))
            .collect()
    }

    fn pupil_at(p: [f64; 3]) -> Option<Pupil> {
        Some(Pupil {
            position: DVec3::from_array(p),
            source: PupilSource::FeaturePoint,
        })
    }

    #[test]
    fn upright_face_gives_the_world_axes() {
        let f = fp(&[((2, 1), [0.0, -8.0, 1.0])]);
        let d = derive(&f, pupil_at([3.0, 0.0, 0.0]), pupil_at([-3.0, 0.0, 0.0])).unwrap();
        assert!((d.frame.x - DVec3::X).length() < 1e-12);
        // The chin is 1 forward: y tilts back a little but stays perpendicular to x.
        assert!(d.frame.y.dot(DVec3::Y) > 0.99);
        assert!(d.frame.x.dot(d.frame.y).abs() < 1e-12);
        assert!(d.frame.z.dot(DVec3::Z) > 0.99);
        assert_eq!(d.frame.origin, DVec3::ZERO);
    }

    #[test]
    fn lying_face_in_metres_is_found() {
        // A face looking up (+y), top of the head towards -z, in metres.
        let f = fp(&[((2, 1), [0.0, 0.0, 0.08])]);
        let d = derive(&f, pupil_at([0.03, 0.0, 0.0]), pupil_at([-0.03, 0.0, 0.0])).unwrap();
        assert!((d.frame.y - DVec3::NEG_Z).length() < 1e-12);
        assert!((d.frame.z - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn chin_falls_back_along_the_midline() {
        let f = fp(&[((9, 15), [0.0, -3.0, 0.0])]);
        let d = derive(&f, pupil_at([3.0, 0.0, 0.0]), pupil_at([-3.0, 0.0, 0.0])).unwrap();
        assert_eq!(d.chin, FpId::new(9, 15));
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let f = fp(&[((2, 1), [1.0, 0.0, 0.0])]);
        assert_eq!(
            derive(&f, None, pupil_at([0.0; 3])),
            Err(FrameError::NoPupil(true))
        );
        assert_eq!(
            derive(&f, pupil_at([0.0; 3]), pupil_at([0.0; 3])),
            Err(FrameError::PupilsCoincide)
        );
        assert_eq!(
            derive(&f, pupil_at([3.0, 0.0, 0.0]), pupil_at([-3.0, 0.0, 0.0])),
            Err(FrameError::ChinOnEyeLine(FpId::new(2, 1)))
        );
        let none = BTreeMap::new();
        assert_eq!(
            derive(&none, pupil_at([3.0, 0.0, 0.0]), pupil_at([-3.0, 0.0, 0.0])),
            Err(FrameError::NoChin)
        );
    }

    #[test]
    fn explicit_axes_are_orthonormalised() {
        let f = from_axes(
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.1, 3.0, 0.0),
            DVec3::ONE,
        )
        .unwrap();
        assert!((f.y - DVec3::Y).length() < 1e-12);
        assert!((f.z - DVec3::Z).length() < 1e-12);
        assert!(from_axes(DVec3::X, DVec3::X, DVec3::ZERO).is_none());
    }
}
