//! Which objects a feature point may sit on.
//!
//! The standard puts each feature point on one part of the head: the pupils 3.5 and 3.6 on the
//! eyes, 6.1–6.4 on the tongue, 9.8–9.11 on the teeth, the rest on the skin (and the hair line
//! 11.x on the skin or the hair). A point given on the object of a role for another part (the
//! left pupil on the tongue, a chin point on an eyeball) is a slip in the semantics file: the
//! FAPs of that point would move the wrong object, and the frame and FAPU measured from it
//! would be wrong. The skin may carry any point, since single-mesh heads have the eyes and the
//! mouth inside their skin mesh; extra roles are not judged.

use crate::model::{FpId, Role};

/// Whether a feature point may sit on an object that plays `role`.
///
/// ```
/// use fdt_semantics::{FpId, Role, placement::allowed_on};
/// assert!(allowed_on(FpId::new(3, 5), &Role::LeftPupil));
/// assert!(allowed_on(FpId::new(3, 5), &Role::Skin));
/// assert!(!allowed_on(FpId::new(3, 5), &Role::Tongue));
/// assert!(!allowed_on(FpId::new(3, 5), &Role::RightEye));
/// assert!(allowed_on(FpId::new(2, 1), &Role::Extra("jaw".into())));
/// ```
pub fn allowed_on(fp: FpId, role: &Role) -> bool {
    let FpId { group, index } = fp;
    match role {
        Role::Skin | Role::Extra(_) => true,
        Role::LeftEye | Role::LeftPupil => fp == FpId::new(3, 5),
        Role::RightEye | Role::RightPupil => fp == FpId::new(3, 6),
        Role::Tongue => group == 6,
        Role::UpperTeeth => group == 9 && matches!(index, 8 | 10),
        Role::LowerTeeth => group == 9 && matches!(index, 9 | 11),
        // The inner lip contour borders the cavity; the tongue and teeth sit inside it.
        Role::MouthCavity => {
            (group == 2 && (2..=9).contains(&index))
                || group == 6
                || (group == 9 && (8..=11).contains(&index))
        }
        Role::Hair => group == 11,
        // 7.1, the top of the spine, is inside the neck.
        Role::Shoulders => fp == FpId::new(7, 1),
    }
}

/// The roles of the part a feature point belongs on, most specific first, without the skin
/// (which may carry any point). Empty for the points of the skin itself.
///
/// ```
/// use fdt_semantics::{FpId, Role, placement::home_roles};
/// assert_eq!(home_roles(FpId::new(3, 5)), [Role::LeftPupil, Role::LeftEye]);
/// assert!(home_roles(FpId::new(2, 1)).is_empty());
/// ```
pub fn home_roles(fp: FpId) -> Vec<Role> {
    let FpId { group, index } = fp;
    match (group, index) {
        (3, 5) => vec![Role::LeftPupil, Role::LeftEye],
        (3, 6) => vec![Role::RightPupil, Role::RightEye],
        (6, _) => vec![Role::Tongue, Role::MouthCavity],
        (9, 8 | 10) => vec![Role::UpperTeeth, Role::MouthCavity],
        (9, 9 | 11) => vec![Role::LowerTeeth, Role::MouthCavity],
        (11, _) => vec![Role::Hair],
        (7, 1) => vec![Role::Shoulders],
        _ => Vec::new(),
    }
}

/// Words for where a feature point belongs, for messages: "the left eye (`left_pupil` or
/// `left_eye`) or the skin".
pub fn home_words(fp: FpId) -> String {
    let roles = home_roles(fp);
    if roles.is_empty() {
        if fp.group == 2 && (2..=9).contains(&fp.index) {
            return "the skin (or `mouth_cavity`)".to_string();
        }
        return "the skin".to_string();
    }
    let part = match (fp.group, fp.index) {
        (3, 5) => "the left eye",
        (3, 6) => "the right eye",
        (6, _) => "the tongue",
        (9, 8 | 10) => "the upper teeth",
        (9, 9 | 11) => "the lower teeth",
        (11, _) => "the hair line",
        _ => "the neck",
    };
    let keys: Vec<String> = roles.iter().map(|r| format!("`{}`", r.key())).collect();
    format!("{part} ({}) or the skin", keys.join(" or "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::standard::standard;

    #[test]
    fn every_point_may_sit_on_the_skin_and_its_home() {
        for id in standard().feature_points.keys() {
            assert!(allowed_on(*id, &Role::Skin), "{id}");
            for r in home_roles(*id) {
                assert!(allowed_on(*id, &r), "{id} on {}", r.key());
            }
        }
    }

    #[test]
    fn organs_carry_only_their_points() {
        let on = |g, i, r: Role| allowed_on(FpId::new(g, i), &r);
        assert!(on(6, 1, Role::Tongue));
        assert!(!on(3, 5, Role::Tongue));
        assert!(!on(2, 1, Role::Tongue));
        assert!(!on(3, 6, Role::LeftEye));
        assert!(!on(3, 5, Role::RightPupil));
        assert!(on(3, 6, Role::RightPupil));
        assert!(!on(3, 1, Role::LeftEye), "eyelids are skin");
        assert!(on(9, 8, Role::UpperTeeth));
        assert!(!on(9, 8, Role::LowerTeeth));
        assert!(on(9, 11, Role::LowerTeeth));
        assert!(!on(9, 3, Role::UpperTeeth));
        assert!(on(2, 3, Role::MouthCavity));
        assert!(!on(2, 1, Role::MouthCavity));
        assert!(on(11, 5, Role::Hair));
        assert!(!on(10, 1, Role::Hair));
        assert!(on(7, 1, Role::Shoulders));
        assert!(!on(8, 1, Role::Shoulders));
    }

    #[test]
    fn every_built_in_role_rejects_some_point() {
        for key in Role::BUILT_IN.iter().filter(|k| **k != "skin") {
            let role = Role::from_key(key);
            assert!(
                standard()
                    .feature_points
                    .keys()
                    .any(|id| !allowed_on(*id, &role)),
                "{key}"
            );
        }
    }

    #[test]
    fn words_name_the_roles() {
        assert_eq!(
            home_words(FpId::new(3, 5)),
            "the left eye (`left_pupil` or `left_eye`) or the skin"
        );
        assert_eq!(home_words(FpId::new(2, 1)), "the skin");
        assert!(home_words(FpId::new(6, 1)).contains("`tongue`"));
    }
}
