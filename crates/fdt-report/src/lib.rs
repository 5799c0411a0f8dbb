//! Region coverage and validation reports of compiled FaceDefTables.
//!
//! QA reads a report to see which FAPs a model implements, where each acts and what is wrong;
//! a build script reads its JSON, or its exit code, to fail when the tables miss the bar.
//!
//! # Concepts
//!
//! * **Measurement** ([`collect()`]). Every low-level FAP's table is evaluated as a player would
//!   (the MPEG-4 decode rule of [`fdt_table::Evaluator`]) at the ends of its range and at the
//!   amplitudes of [`fdt_model::metrics::test_amplitudes`], and compared with the neutral face:
//!   the FP's accuracy, locality (nothing outside the region moves), triangle flips at the
//!   range ends, surface departure of sliding vertices, leakage across the face's openings (a
//!   lower-lip FAP must not move the upper inner lip, a lid FAP the other lid), and the
//!   left/right mirror error against the partner FAP. Visemes and expressions are posed at
//!   full intensity and checked for flips. Model-wide: FAPU, face frame, feature points found,
//!   declared absent and missing, skin vertices no FAP moves, overlapping regions.
//! * **Findings and gating** ([`gate`]). Each failed check becomes a [`Finding`] whose
//!   [`Severity`] comes from the check's level: errors fail, warnings fail under
//!   `deny_warnings`, notes never do. Thresholds default to the bar of the design.
//! * **Output.** The [`Report`] is plain data with serde; [`to_json`] writes it with the
//!   versioned schema [`SCHEMA`] (documented in `docs/report.md`); [`html::render`] writes one
//!   self-contained page with the pictures of [`pictures::draw`] (weight heat maps of every
//!   FAP from the front and the side, the feature points, the posed expressions and visemes)
//!   embedded as `data:` URIs, so it needs no network.
//! * **Explain** ([`explain`]). Which FAPs move one vertex, with what weight and why (the
//!   compiler's provenance, the region, the weight function), and how far.
//!
//! Reports are deterministic: FAPs are measured in parallel and collected in FAP order.
//!
//! # Example
//!
//! ```no_run
//! # fn model() -> fdt_semantics::FaceModel { unimplemented!() }
//! use fdt_report::{Gate, collect, to_json};
//! let model = model(); // resolved by fdt-semantics
//! let compiled = fdt_model::compile(&model, &Default::default());
//! let gate = Gate::default();
//! let report = collect(&model, &compiled, &gate);
//! let json = to_json(&report);
//! let page = fdt_report::html::render(&report, &fdt_report::pictures::draw(&model, &compiled, &Default::default()));
//! if gate.fails(&report) {
//!     eprintln!("{} errors", report.summary.errors);
//! }
//! # let _ = (json, page);
//! ```

pub mod collect;
pub mod explain;
pub mod gate;
pub mod html;
pub mod model;
pub mod pictures;
pub mod streams;

pub use collect::{collect, regrade};
pub use gate::{Gate, Thresholds};
pub use model::*;

/// The report as pretty-printed JSON (schema [`SCHEMA`]), ending in a newline.
///
/// Numbers are written shortest-round-trip, so the same report gives the same bytes.
pub fn to_json(report: &Report) -> String {
    let mut s = serde_json::to_string_pretty(report).unwrap_or_default();
    s.push('\n');
    s
}

/// Reads a JSON report back; `Err` when it is not one or its schema is another version.
pub fn from_json(text: &str) -> Result<Report, String> {
    let r: Report = serde_json::from_str(text).map_err(|e| e.to_string())?;
    if r.schema != SCHEMA {
        return Err(format!(
            "the report has schema `{}`; this reader knows `{SCHEMA}`",
            r.schema
        ));
    }
    Ok(r)
}
