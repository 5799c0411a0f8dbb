//! Measuring the FAPU on the neutral face, and judging whether a measurement is plausible.
//!
//! Each neutral distance is measured along one axis of the face frame, as its definition in
//! `semantics/mpeg4/fapu.toml` says (`ES0 = 3.5.x − 3.6.x`, `MNS0 = 9.15.y − 2.2.y`, …), so a
//! slightly turned or tilted head does not inflate it. Real meshes are not always neutral, so each
//! distance is compared with the eye separation ES0 against a typical adult ratio.

use crate::frame::Pupil;
use crate::model::{FaceFrame, FapuKind, FpId};
use crate::standard::standard;
use glam::DVec3;
use std::collections::BTreeMap;

/// The five measured units, in the order the standard lists them.
pub const MEASURED: [FapuKind; 5] = [
    FapuKind::Irisd,
    FapuKind::Es,
    FapuKind::Ens,
    FapuKind::Mns,
    FapuKind::Mw,
];

/// The neutral distance's name (`IRISD0`, …, `AU` for the angle unit).
pub fn neutral_name(kind: FapuKind) -> &'static str {
    match kind {
        FapuKind::Irisd => "IRISD0",
        FapuKind::Es => "ES0",
        FapuKind::Ens => "ENS0",
        FapuKind::Mns => "MNS0",
        FapuKind::Mw => "MW0",
        FapuKind::Au => "AU",
    }
}

/// What a measurement needs that the model lacks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Missing(pub Vec<FpId>);

/// Measures one neutral distance (model units, before /1024) along the face frame.
///
/// `left`/`right` are the pupils as [`crate::frame::pupil`] found them. `Err` lists the feature
/// points that would be needed. AU is not measured (`Err` with no points).
pub fn measure(
    kind: FapuKind,
    fps: &BTreeMap<FpId, DVec3>,
    left: Option<Pupil>,
    right: Option<Pupil>,
    frame: &FaceFrame,
) -> Result<f64, Missing> {
    let get = |g, i| fps.get(&FpId::new(g, i)).copied();
    let need = |ids: &[(u8, u8)]| {
        Missing(
            ids.iter()
                .filter(|&&(g, i)| get(g, i).is_none())
                .map(|&(g, i)| FpId::new(g, i))
                .collect(),
        )
    };
    let pupils_mid = || match (left, right) {
        (Some(l), Some(r)) => Some((l.position + r.position) * 0.5),
        _ => None,
    };
    match kind {
        FapuKind::Irisd => {
            let eyes: Vec<f64> = [((3, 1), (3, 3)), ((3, 2), (3, 4))]
                .iter()
                .filter_map(|&((g1, i1), (g2, i2))| {
                    Some((get(g1, i1)? - get(g2, i2)?).dot(frame.y))
                })
                .collect();
            // The wider eye: a scan with one eye shut (a wink) still gives the neutral opening.
            eyes.into_iter()
                .reduce(f64::max)
                .ok_or_else(|| need(&[(3, 1), (3, 3), (3, 2), (3, 4)]))
        }
        FapuKind::Es => match (left, right) {
            (Some(l), Some(r)) => Ok((l.position - r.position).dot(frame.x)),
            _ => Err(need(&[(3, 5), (3, 6)])),
        },
        FapuKind::Ens => match (pupils_mid(), get(9, 15)) {
            (Some(m), Some(n)) => Ok((m - n).dot(frame.y)),
            _ => {
                let mut m = need(&[(3, 5), (3, 6), (9, 15)]);
                if pupils_mid().is_some() {
                    m.0.retain(|id| id.group != 3);
                }
                Err(m)
            }
        },
        FapuKind::Mns => match (get(9, 15), get(2, 2)) {
            (Some(n), Some(m)) => Ok((n - m).dot(frame.y)),
            _ => Err(need(&[(9, 15), (2, 2)])),
        },
        FapuKind::Mw => match (get(8, 3), get(8, 4)) {
            (Some(l), Some(r)) => Ok((l - r).dot(frame.x)),
            _ => Err(need(&[(8, 3), (8, 4)])),
        },
        FapuKind::Au => Err(Missing(Vec::new())),
    }
}

/// The eyelid openings (3.1.y − 3.3.y, 3.2.y − 3.4.y) of the left and right eye, where known.
pub fn eyelid_openings(
    fps: &BTreeMap<FpId, DVec3>,
    frame: &FaceFrame,
) -> (Option<f64>, Option<f64>) {
    let open = |a: (u8, u8), b: (u8, u8)| {
        Some((*fps.get(&FpId::new(a.0, a.1))? - *fps.get(&FpId::new(b.0, b.1))?).dot(frame.y))
    };
    (open((3, 1), (3, 3)), open((3, 2), (3, 4)))
}

/// How a neutral distance compares with a typical face, given the eye separation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Plausibility {
    /// Within the typical window.
    Plausible,
    /// Outside it: `ratio` = X0 / ES0, `typical` the usual ratio, `window` the accepted one.
    Implausible {
        /// X0 / ES0 as measured.
        ratio: f64,
        /// The typical ratio.
        typical: f64,
        /// The accepted window.
        window: (f64, f64),
    },
}

/// Judges `value` (a neutral distance of `kind`) against the eye separation `es0`.
pub fn plausibility(kind: FapuKind, value: f64, es0: f64) -> Plausibility {
    let Some(def) = standard().fapu_def(kind) else {
        return Plausibility::Plausible;
    };
    if kind == FapuKind::Es || es0 <= 0.0 {
        return Plausibility::Plausible;
    }
    let ratio = value / es0;
    let (lo, hi) = def.plausible_ratio;
    if ratio >= lo && ratio <= hi {
        Plausibility::Plausible
    } else {
        Plausibility::Implausible {
            ratio,
            typical: def.typical_ratio_to_es0,
            window: (lo, hi),
        }
    }
}

/// The iris diameter a typical adult face has for this eye separation.
pub fn estimate_irisd0(es0: f64) -> f64 {
    let typical = standard()
        .fapu_def(FapuKind::Irisd)
        .map_or(0.186, |d| d.typical_ratio_to_es0);
    es0 * typical
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::PupilSource;

    fn pupil(x: f64) -> Option<Pupil> {
        Some(Pupil {
            position: DVec3::new(x, 0.0, 0.0),
            source: PupilSource::FeaturePoint,
        })
    }

    fn face() -> BTreeMap<FpId, DVec3> {
        [
            ((3, 1), [3.1, 0.6, 0.0]),
            ((3, 3), [3.1, -0.6, 0.0]),
            ((9, 15), [0.0, -4.2, 1.0]),
            ((2, 2), [0.0, -6.3, 1.0]),
            ((8, 3), [2.5, -6.5, 0.5]),
            ((8, 4), [-2.5, -6.5, 0.5]),
        ]
        .iter()
        .map(|&((g, i), p)| (FpId::new(g, i), DVec3::from_array(p)))
        .collect()
    }

    #[test]
    fn measures_along_the_frame_axes() {
        let f = face();
        let fr = FaceFrame::WORLD;
        let m = |k| measure(k, &f, pupil(3.15), pupil(-3.15), &fr).unwrap();
        assert!((m(FapuKind::Es) - 6.3).abs() < 1e-12);
        assert!((m(FapuKind::Irisd) - 1.2).abs() < 1e-12);
        assert!((m(FapuKind::Ens) - 4.2).abs() < 1e-12);
        assert!((m(FapuKind::Mns) - 2.1).abs() < 1e-12);
        assert!((m(FapuKind::Mw) - 5.0).abs() < 1e-12);
        for k in MEASURED {
            assert_eq!(plausibility(k, m(k), 6.3), Plausibility::Plausible, "{k:?}");
        }
    }

    #[test]
    fn missing_points_are_named() {
        let f = BTreeMap::new();
        let fr = FaceFrame::WORLD;
        assert_eq!(
            measure(FapuKind::Mw, &f, None, None, &fr),
            Err(Missing(vec![FpId::new(8, 3), FpId::new(8, 4)]))
        );
        assert_eq!(
            measure(FapuKind::Ens, &f, pupil(1.0), pupil(-1.0), &fr),
            Err(Missing(vec![FpId::new(9, 15)]))
        );
    }

    #[test]
    fn closed_eyes_and_smiles_are_implausible() {
        assert!(matches!(
            plausibility(FapuKind::Irisd, 0.01, 6.3),
            Plausibility::Implausible { .. }
        ));
        assert!(matches!(
            plausibility(FapuKind::Mw, 8.0, 6.3),
            Plausibility::Implausible { .. }
        ));
        assert!((estimate_irisd0(6.3) - 1.1718).abs() < 1e-3);
    }
}
