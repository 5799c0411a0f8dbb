//! Which FAPs a model can support, given its objects and feature points.
//!
//! The rules come from the standard's data: a FAP needs the feature points it moves (not the
//! reference-only points of the eyeball and head FAPs), and the objects its movement acts on
//! (eyeballs for 23–28, pupils or eyeballs for 29–30, the tongue for 43–47, the skin for the
//! rest); the head rotations need the top of the spine 7.1 as their pivot; a FAP needs an entry
//! in the FAP implementation table, and the feature points that entry's region and pivot are
//! built on (the jaw rotates about the axis 2.13–2.14). Visemes and expressions are supported when some of the
//! low-level FAPs they combine are.

use crate::fap_impl::{FapImpl, PivotSource};
use crate::model::{FaceModel, FpId, Role};
use crate::standard::{FapDef, standard};

/// Whether one FAP can be modelled, and why.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct FapSupport {
    /// 1..=68.
    pub number: u8,
    /// The FAP's name.
    pub name: String,
    /// True when the model has what the FAP needs.
    pub supported: bool,
    /// What it acts on, or what is missing.
    pub reason: String,
}

/// The objects (roles) a FAP's movement acts on, by the standard's grouping.
fn needed_roles(n: u8) -> Vec<Vec<Role>> {
    // Each inner list is a set of alternatives; every list must be satisfied.
    match n {
        23 | 25 | 27 => vec![vec![Role::LeftEye]],
        24 | 26 | 28 => vec![vec![Role::RightEye]],
        29 => vec![vec![Role::LeftPupil, Role::LeftEye]],
        30 => vec![vec![Role::RightPupil, Role::RightEye]],
        43..=47 => vec![vec![Role::Tongue]],
        // The head rotates the whole face; the skin is its visible part.
        _ => vec![vec![Role::Skin]],
    }
}

/// The feature points a FAP cannot do without.
fn needed_fps(f: &FapDef) -> Vec<FpId> {
    match f.number {
        // Head rotations pivot about the top of the spine.
        48..=50 => vec![FpId::new(7, 1)],
        _ if f.fp_reference_only => Vec::new(),
        _ => f.fps.clone(),
    }
}

fn describe_fp(model: &FaceModel, id: FpId) -> String {
    let what = standard().fp(id).map_or(String::new(), |d| {
        format!(" ({})", d.description.to_lowercase())
    });
    match model.absent_feature_points.get(&id) {
        Some(reason) => format!("FP {id}{what}: absent ({reason})"),
        None => format!("FP {id}{what}: not given"),
    }
}

/// The feature points an implementation-table entry builds on: the region's bounds, seam and
/// excluded contours, and the pivot of a rotation or transform (an eye-centre pivot needs its
/// FPs only when the model has no eyeball object to fit).
fn implementation_fps(model: &FaceModel, e: &FapImpl) -> Vec<FpId> {
    let mut out = Vec::new();
    if let Some(r) = &e.region {
        out.extend(r.bounds.iter().copied());
        if let Some(seam) = &r.seam {
            out.extend(seam.contour.iter().copied());
        }
        out.extend(r.exclude.iter().flatten().copied());
    }
    let pivots = e
        .rotate
        .as_ref()
        .map(|r| &r.pivot)
        .into_iter()
        .chain(e.transform.as_ref().map(|t| &t.pivot));
    for p in pivots {
        match p {
            PivotSource::FpAxis { fps } => out.extend(fps.iter().copied()),
            PivotSource::Fp { fp } => out.push(*fp),
            PivotSource::EyeCentre { object, fps, .. }
                if !model.roles.contains_key(&Role::from_key(object)) =>
            {
                out.extend(fps.iter().copied());
            }
            PivotSource::EyeCentre { .. } | PivotSource::SphereFit { .. } => {}
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The support of one low-level FAP (3..=68).
fn low_level(model: &FaceModel, f: &FapDef) -> FapSupport {
    let mut missing = Vec::new();
    let mut acts_on = Vec::new();
    for alternatives in needed_roles(f.number) {
        match alternatives.iter().find(|r| model.roles.contains_key(r)) {
            Some(r) => acts_on.push(format!("`{}`", r.key())),
            None => {
                let keys: Vec<&str> = alternatives.iter().map(Role::key).collect();
                missing.push(format!("needs a `{}` object", keys.join("` or `")));
            }
        }
    }
    let fps = needed_fps(f);
    for id in &fps {
        if !model.feature_points.contains_key(id) {
            missing.push(format!("needs {}", describe_fp(model, *id)));
        }
    }
    match model.fap_table.get(f.number) {
        None => missing.push("no entry in the FAP implementation table".to_string()),
        Some(e) => {
            let lacking: Vec<FpId> = implementation_fps(model, e)
                .into_iter()
                .filter(|id| !fps.contains(id) && !model.feature_points.contains_key(id))
                .collect();
            if !lacking.is_empty() {
                let ids: Vec<String> = lacking.iter().map(FpId::to_string).collect();
                let absent: Vec<String> = lacking
                    .iter()
                    .filter_map(|id| {
                        model
                            .absent_feature_points
                            .get(id)
                            .map(|r| format!("{id} absent: {r}"))
                    })
                    .collect();
                let mut m = format!("its region or pivot needs FP {}", ids.join(", "));
                if !absent.is_empty() {
                    m.push_str(&format!(" ({})", absent.join("; ")));
                }
                missing.push(m);
            }
            for role in &e.objects {
                let role = Role::from_key(role);
                if !model.roles.contains_key(&role)
                    && !needed_roles(f.number).iter().flatten().any(|r| *r == role)
                {
                    missing.push(format!(
                        "the implementation table acts on a `{}` object",
                        role.key()
                    ));
                }
            }
        }
    }
    let supported = missing.is_empty();
    let reason = if supported {
        let ids: Vec<String> = fps.iter().map(FpId::to_string).collect();
        match (ids.is_empty(), f.number) {
            (_, 48..=50) => format!("rotates the head about FP {}", ids.join(", ")),
            (true, _) => format!("moves {}", acts_on.join(", ")),
            (false, _) => format!("moves FP {} on {}", ids.join(", "), acts_on.join(", ")),
        }
    } else {
        missing.join("; ")
    };
    FapSupport {
        number: f.number,
        name: f.name.clone(),
        supported,
        reason,
    }
}

/// The support of every FAP, 1..=68, in order.
pub fn fap_support(model: &FaceModel) -> Vec<FapSupport> {
    let std = standard();
    let low: Vec<FapSupport> = std
        .faps
        .iter()
        .filter(|f| !f.is_high_level())
        .map(|f| low_level(model, f))
        .collect();
    let is_supported = |n: u8| low.iter().any(|s| s.number == n && s.supported);
    let mut out = Vec::new();
    for (fap, what, defs) in [
        (1u8, "visemes", &std.visemes),
        (2, "expressions", &std.expressions),
    ] {
        let mut used: Vec<u8> = defs
            .iter()
            .flat_map(|h| h.faps.iter().map(|&(n, _)| n))
            .collect();
        used.sort_unstable();
        used.dedup();
        let ok = used.iter().filter(|&&n| is_supported(n)).count();
        let name = std.fap(fap).map_or(String::new(), |f| f.name.clone());
        out.push(FapSupport {
            number: fap,
            name,
            supported: ok > 0,
            reason: format!(
                "{ok} of the {} low-level FAPs the {what} combine are supported",
                used.len()
            ),
        });
    }
    out.extend(low);
    out
}
