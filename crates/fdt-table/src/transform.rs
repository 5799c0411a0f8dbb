//! The FaceDefTransform rule: how a FAP changes a Transform node's fields.
//!
//! The ISO text of these rules was not at hand when this was written (they are recalled, not
//! verified), so this crate states its assumptions and keeps them in this one file:
//!
//! * rotation (`fieldId 1`): the FAP rotation is `(axis, angle·F)`, with `angle` in radians per
//!   FAP unit (any AU factor is already folded into `rotationDef` by the compiler). It is
//!   expressed in the Transform's parent frame, like the `rotation` field itself, so it is
//!   applied after the neutral rotation: `R' = R_fap · R_neutral`. Several FAPs on one node
//!   compose in the order of the tables (the IR keeps them sorted by fapID): the later one is
//!   applied last.
//! * scale (`fieldId 2`): `scale' = scale_neutral + scaleDef·F` (summed over FAPs).
//! * translation (`fieldId 3`): `translation' = translation_neutral + translationDef·F`.

use crate::ir::{FaceDefTransform, TransformField};

/// The animatable fields of a Transform node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransformState {
    /// `translation`.
    pub translation: [f64; 3],
    /// `rotation` as VRML axis x, y, z and angle in radians.
    pub rotation: [f64; 4],
    /// `scale`.
    pub scale: [f64; 3],
}

impl Default for TransformState {
    /// The VRML defaults: no translation, rotation `0 0 1 0`, scale `1 1 1`.
    fn default() -> TransformState {
        TransformState {
            translation: [0.0; 3],
            rotation: [0.0, 0.0, 1.0, 0.0],
            scale: [1.0; 3],
        }
    }
}

impl TransformState {
    /// Applies the rotation to a vector (Rodrigues' formula); handy for tests and previews.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let q = Quat::from_axis_angle(self.rotation);
        q.rotate(v)
    }
}

/// Applies one FaceDefTransform at FAP value `f` to `state` (see the module docs for the rule).
///
/// ```
/// use fdt_table::{FaceDefTransform, TransformField, TransformState, apply_transform};
/// let eye = FaceDefTransform {
///     target: "LeftEye".into(),
///     field: TransformField::Rotation,
///     rotation: [0.0, 1.0, 0.0, 1e-5],
///     scale: [1.0; 3],
///     translation: [0.0; 3],
/// };
/// let s = apply_transform(&eye, 1000.0, TransformState::default());
/// assert_eq!(s.rotation[1], 1.0);
/// assert!((s.rotation[3] - 0.01).abs() < 1e-9);
/// ```
pub fn apply_transform(tr: &FaceDefTransform, f: f64, mut state: TransformState) -> TransformState {
    match tr.field {
        TransformField::Rotation => {
            let r = tr.rotation.map(f64::from);
            let fap = [r[0], r[1], r[2], r[3] * f];
            state.rotation = compose_rotations(fap, state.rotation);
        }
        TransformField::Scale => {
            for c in 0..3 {
                state.scale[c] += f64::from(tr.scale[c]) * f;
            }
        }
        TransformField::Translation => {
            for c in 0..3 {
                state.translation[c] += f64::from(tr.translation[c]) * f;
            }
        }
    }
    state
}

/// `a · b` as axis-angle rotations: `b` first, then `a`. Exact (no quaternion round trip) when
/// one of them is the identity or both share an axis, which is the common case of one FAP on a
/// Transform with identity neutral rotation.
pub fn compose_rotations(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let is_identity = |r: [f64; 4]| r[3] == 0.0 || (r[0] == 0.0 && r[1] == 0.0 && r[2] == 0.0);
    if is_identity(b) {
        return if is_identity(a) { b } else { a };
    }
    if is_identity(a) {
        return b;
    }
    if a[..3] == b[..3] {
        return [a[0], a[1], a[2], a[3] + b[3]];
    }
    Quat::from_axis_angle(a)
        .mul(Quat::from_axis_angle(b))
        .to_axis_angle()
}

/// A unit quaternion, just enough for composing rotations (this crate keeps no math dependency).
#[derive(Debug, Clone, Copy)]
struct Quat {
    w: f64,
    v: [f64; 3],
}

impl Quat {
    fn from_axis_angle(r: [f64; 4]) -> Quat {
        let len = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        if len == 0.0 || !len.is_finite() {
            return Quat {
                w: 1.0,
                v: [0.0; 3],
            };
        }
        let (s, c) = (r[3] * 0.5).sin_cos();
        Quat {
            w: c,
            v: [r[0] / len * s, r[1] / len * s, r[2] / len * s],
        }
    }

    fn mul(self, o: Quat) -> Quat {
        let [x1, y1, z1] = self.v;
        let [x2, y2, z2] = o.v;
        Quat {
            w: self.w * o.w - x1 * x2 - y1 * y2 - z1 * z2,
            v: [
                self.w * x2 + o.w * x1 + y1 * z2 - z1 * y2,
                self.w * y2 + o.w * y1 + z1 * x2 - x1 * z2,
                self.w * z2 + o.w * z1 + x1 * y2 - y1 * x2,
            ],
        }
    }

    fn to_axis_angle(self) -> [f64; 4] {
        let s = (self.v[0] * self.v[0] + self.v[1] * self.v[1] + self.v[2] * self.v[2]).sqrt();
        if s < 1e-300 {
            return [0.0, 0.0, 1.0, 0.0];
        }
        let angle = 2.0 * s.atan2(self.w);
        [self.v[0] / s, self.v[1] / s, self.v[2] / s, angle]
    }

    fn rotate(self, p: [f64; 3]) -> [f64; 3] {
        // p' = q p q*, expanded: p + 2w (v × p) + 2 v × (v × p).
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let t = cross(self.v, p).map(|c| 2.0 * c);
        let u = cross(self.v, t);
        [
            p[0] + self.w * t[0] + u[0],
            p[1] + self.w * t[1] + u[1],
            p[2] + self.w * t[2] + u[2],
        ]
    }
}
