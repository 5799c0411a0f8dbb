//! MPEG-4 face animation semantics: the standard's tables, the `semantics.toml` schema, and the
//! resolution of a semantics file against a scene into a [`FaceModel`].
//!
//! # Concepts
//!
//! **Feature points (FP).** MPEG-4 (ISO/IEC 14496-2 Annex C) names 84 points of a face, labelled
//! `group.index` from `2.1` (bottom of the chin) to `11.6` (back of the skull), in groups 2–11
//! (chin and inner lips, eyes, eyebrows, cheeks, tongue, head pivot, outer lips, nose, ears, hair
//! line). A model's feature point is a vertex of one of its meshes, the centroid of some vertices,
//! or an explicit point where no vertex sits (7.1, the top of the spine, is inside the neck). The
//! table of all 84 is [`standard::Standard::feature_points`].
//!
//! **Facial animation parameters (FAP).** 68 parameters: 1 (viseme) and 2 (expression) are
//! high level, 3–68 each move one feature point (or rotate an eyeball or the head) along a fixed
//! direction of the face frame. Each has a unit (FAPU), a uni- or bidirectional range, a group,
//! a quantiser step and a field name in the BIFS FAP node ([`standard::FapDef`]). The 14 visemes
//! and 6 expressions are defined as combinations of low-level FAPs ([`standard::HighLevelDef`]).
//!
//! **Face frame.** +x is the face's own left (the viewer's right), +y up, +z forward, out of the
//! face. It is derived from the feature points (x from the right pupil 3.6 to the left pupil 3.5,
//! y from the chin 2.1 up to the eyes, z = x × y), so a model in any orientation and any units
//! needs no configuration; `[frame]` overrides it ([`FaceFrame`], [`frame`]).
//!
//! **FAPU.** FAP values are in units measured on the neutral face: IRISD (iris diameter), ES (eye
//! separation), ENS (eye–nose), MNS (mouth–nose), MW (mouth width), each the distance / 1024, and
//! AU = 1e-5 rad. They are measured along the face frame's axes and checked against each other,
//! because scanned faces are not always neutral (closed eyes give IRISD0 ≈ 0, a smile a wide MW0);
//! `[fapu]` sets any of them ([`Fapu`], [`fapu`]).
//!
//! **Roles.** Which scene object is the `skin`, `left_eye`, `right_eye`, `left_pupil`,
//! `right_pupil`, `upper_teeth`, `lower_teeth`, `tongue`, `mouth_cavity`, `hair`, `shoulders`, or
//! any extra role ([`Role`]). A role's object is a named node and every mesh below it.
//!
//! # From file to model
//!
//! 1. [`load_semantics`] (or [`parse_semantics`] for text in memory) reads `semantics.toml` and
//!    the feature point list it may name, checks it against the schema and the standard (unknown
//!    keys with the nearest suggestion, wrong types, labels the standard does not have, duplicates)
//!    and returns a [`SemanticsFile`] whose every value keeps its source span.
//! 2. [`resolve()`] checks it against a [`fdt_scene::Scene`] (objects exist, vertices are in range),
//!    computes the feature points' world positions, the face frame, the FAPU with plausibility
//!    warnings, and the FAP implementation table with the file's `[faps.N]` overrides; the ranges
//!    of the lower lip band's FAPs are fitted to the band's height on the model
//!    ([`lip_band::fit_ranges`]).
//! 3. [`summary()`] condenses the model for `fdt-build check`: objects, feature points, frame,
//!    FAPU, and which FAPs the model can support and why not.
//!
//! Problems are [`fdt_diag::Diagnostic`]s with file:line:col and a hint; this crate never prints.
//!
//! ```
//! use fdt_diag::SourceMap;
//! let text = r#"
//! [model]
//! name = "demo"
//! [objects]
//! skin = "face"
//! [feature_points]
//! "2.1" = { object = "face", vertex = 152 }
//! "7.1" = { point = [0.0, -6.5, -2.0] }
//! [absent]
//! "6.1" = "the mesh has no tongue"
//! "#;
//! let mut sources = SourceMap::new();
//! let (sem, warnings) = fdt_semantics::parse_semantics("demo.toml", text, &mut sources).unwrap();
//! assert!(warnings.is_empty());
//! assert_eq!(sem.feature_points.len(), 2);
//! assert_eq!(sem.absent[0].reason, "the mesh has no tongue");
//!
//! let bad = "[model]\nname = \"demo\"\n[objects]\nskin = \"face\"\nleft_eey = \"LeftEye\"\n";
//! let errors = fdt_semantics::parse_semantics("bad.toml", bad, &mut sources).unwrap_err();
//! let text = sources.render_all(&errors);
//! assert!(text.contains("bad.toml:5:1"));
//! assert!(text.contains("did you mean `left_eye`?"));
//! ```

#![warn(missing_docs)]

pub mod error;
pub mod fap_impl;
pub mod fapu;
pub mod frame;
pub mod lip_band;
pub mod model;
pub mod parse;
pub mod placement;
pub mod resolve;
pub mod schema;
pub mod standard;
pub mod suggest;
pub mod summary;
pub mod support;

pub use error::SemanticsError;
pub use model::*;
pub use parse::{load_semantics, parse_feature_point_list, parse_semantics};
pub use resolve::resolve;
pub use schema::*;
pub use summary::{CheckSummary, summary};
pub use support::{FapSupport, fap_support};
