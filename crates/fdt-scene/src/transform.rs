//! VRML97 Transform fields and their matrix `T·C·R·SR·S·SR⁻¹·C⁻¹`.

use glam::{DMat4, DQuat, DVec3};

/// An axis-angle rotation as VRML writes it (`axis`, `angle` in radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisAngle {
    /// Rotation axis (need not be normalised in the file; zero means no rotation).
    pub axis: DVec3,
    /// Angle in radians.
    pub angle: f64,
}

impl Default for AxisAngle {
    fn default() -> AxisAngle {
        AxisAngle {
            axis: DVec3::Z,
            angle: 0.0,
        }
    }
}

impl AxisAngle {
    /// As a unit quaternion; a zero axis gives the identity.
    pub fn quat(&self) -> DQuat {
        let len = self.axis.length();
        if len <= f64::EPSILON || !len.is_finite() || !self.angle.is_finite() {
            return DQuat::IDENTITY;
        }
        DQuat::from_axis_angle(self.axis / len, self.angle)
    }
}

/// The fields of a VRML97 Transform node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransformFields {
    /// `translation`.
    pub translation: DVec3,
    /// `rotation`.
    pub rotation: AxisAngle,
    /// `scale`.
    pub scale: DVec3,
    /// `scaleOrientation`.
    pub scale_orientation: AxisAngle,
    /// `center`: the pivot of rotation and scale.
    pub center: DVec3,
}

impl Default for TransformFields {
    fn default() -> TransformFields {
        TransformFields {
            translation: DVec3::ZERO,
            rotation: AxisAngle::default(),
            scale: DVec3::ONE,
            scale_orientation: AxisAngle::default(),
            center: DVec3::ZERO,
        }
    }
}

impl TransformFields {
    /// The local-to-parent matrix `T·C·R·SR·S·SR⁻¹·C⁻¹` (VRML97 §6.52).
    pub fn matrix(&self) -> DMat4 {
        let t = DMat4::from_translation(self.translation);
        let c = DMat4::from_translation(self.center);
        let r = DMat4::from_quat(self.rotation.quat());
        let sr = DMat4::from_quat(self.scale_orientation.quat());
        let s = DMat4::from_scale(self.scale);
        let sr_inv = DMat4::from_quat(self.scale_orientation.quat().inverse());
        let c_inv = DMat4::from_translation(-self.center);
        t * c * r * sr * s * sr_inv * c_inv
    }

    /// True when the matrix is the identity by construction.
    pub fn is_identity(&self) -> bool {
        *self == TransformFields::default()
    }
}
