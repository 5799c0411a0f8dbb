//! Gating: the thresholds of the bar (design.md §5), how serious each failed check is, and
//! whether a report passes.
//!
//! Every check has a name (see [`CHECKS`]) and a default severity: the properties a player
//! relies on (the FP's movement, locality, no leakage across openings) are errors; the ones
//! that depend on the mesh's shape (fold-overs, surface departure, mirroring, missing feature
//! points) are warnings. A build script can move any check to another level, like rustc's
//! lint levels (`allow`, `warn`, `deny`), and deny all warnings at once.

use crate::model::{Finding, Report, Severity};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Every check the report makes, with its default severity and what it measures.
pub const CHECKS: &[(&str, Severity, &str)] = &[
    (
        "fp-accuracy",
        Severity::Error,
        "the FP moves by amplitude × FAPU along the FAP's axis (worst relative error, and movement across the axis)",
    ),
    (
        "fp-reach",
        Severity::Warning,
        "a rotated FP can follow amplitude × FAPU over the whole range (an upper lid that reaches the top of its eyeball stays there)",
    ),
    (
        "fp-surface",
        Severity::Warning,
        "a sliding FAP's FP stays on the neutral surface (distance / displacement)",
    ),
    (
        "locality",
        Severity::Error,
        "no vertex outside the FAP's region moves",
    ),
    (
        "leakage",
        Severity::Error,
        "no vertex across an opening moves (a lower-lip FAP never moves the upper inner lip; lids likewise)",
    ),
    (
        "flips",
        Severity::Warning,
        "no triangle normal turns over at the ends of the FAP's range",
    ),
    (
        "surface-departure",
        Severity::Warning,
        "sliding vertices stay on the neutral surface (worst distance / displacement)",
    ),
    (
        "mirror",
        Severity::Warning,
        "left and right FAPs mirror each other on a symmetric skin",
    ),
    (
        "high-level-flips",
        Severity::Warning,
        "no triangle turns over in a viseme or expression at full intensity",
    ),
    (
        "stream-flips",
        Severity::Warning,
        "no triangle turns over in a FAP stream the report plays (`--fap`), summed over its frames",
    ),
    (
        "missing-fp",
        Severity::Warning,
        "every feature point of the standard is given or declared absent with a reason",
    ),
    (
        "not-implemented",
        Severity::Note,
        "a FAP has no table on this model (the reason says why)",
    ),
];

/// The limits a measured value is judged by. The defaults are the bar of design.md §5.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Thresholds {
    /// Largest FP error and across-axis movement, as a fraction of |F·FAPU| (0.01).
    pub fp_error: f64,
    /// Largest distance of a sliding FAP's FP from the surface, fraction of |F·FAPU| (0.01).
    pub fp_surface: f64,
    /// Largest surface departure of a moved vertex, fraction of |F·FAPU| (0.01).
    pub surface_departure: f64,
    /// Largest mirror error, fraction of |F·FAPU| (0.01).
    pub mirror_error: f64,
    /// Most triangle flips allowed at a range end, in a viseme/expression, or summed over a
    /// stream's frames (0).
    pub flips: usize,
    /// Most vertices allowed to move outside a region (0).
    pub outside_vertices: usize,
    /// Most vertices allowed to move across an opening (0).
    pub leaked_vertices: usize,
}

impl Default for Thresholds {
    fn default() -> Thresholds {
        Thresholds {
            fp_error: 0.01,
            fp_surface: 0.01,
            surface_departure: 0.01,
            mirror_error: 0.01,
            flips: 0,
            outside_vertices: 0,
            leaked_vertices: 0,
        }
    }
}

/// The thresholds and the level of each check.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Gate {
    /// The limits.
    pub thresholds: Thresholds,
    /// Checks moved away from their default severity (`allow` is [`Severity::Note`]).
    pub levels: BTreeMap<String, Severity>,
    /// Warnings fail the report too (`--deny warnings`).
    pub deny_warnings: bool,
}

/// A check name that [`CHECKS`] does not have.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownCheck {
    /// What was asked for.
    pub name: String,
    /// The nearest known name, if any is close.
    pub suggestion: Option<&'static str>,
}

impl std::fmt::Display for UnknownCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "unknown check `{}`", self.name)?;
        if let Some(s) = self.suggestion {
            write!(f, "; did you mean `{s}`?")?;
        }
        let names: Vec<&str> = CHECKS.iter().map(|c| c.0).collect();
        write!(
            f,
            " (checks: {}, or `warnings` for --deny)",
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownCheck {}

impl Gate {
    /// Sets the level of a check by name (`allow`/`warn`/`deny` on the command line).
    /// `deny` of `warnings` denies every warning.
    ///
    /// ```
    /// use fdt_report::gate::Gate;
    /// use fdt_report::Severity;
    /// let mut g = Gate::default();
    /// g.set_level("flips", Severity::Error).unwrap();
    /// g.set_level("warnings", Severity::Error).unwrap();
    /// assert!(g.deny_warnings);
    /// assert!(g.set_level("flip", Severity::Note).is_err());
    /// ```
    pub fn set_level(&mut self, check: &str, level: Severity) -> Result<(), UnknownCheck> {
        if check == "warnings" && level == Severity::Error {
            self.deny_warnings = true;
            return Ok(());
        }
        if CHECKS.iter().any(|c| c.0 == check) {
            self.levels.insert(check.to_string(), level);
            return Ok(());
        }
        let suggestion = CHECKS
            .iter()
            .map(|c| c.0)
            .min_by_key(|c| edit_distance(c, check))
            .filter(|c| edit_distance(c, check) <= 3);
        Err(UnknownCheck {
            name: check.to_string(),
            suggestion,
        })
    }

    /// The severity a failed `check` gets.
    pub fn severity(&self, check: &str) -> Severity {
        self.levels.get(check).copied().unwrap_or_else(|| {
            CHECKS
                .iter()
                .find(|c| c.0 == check)
                .map_or(Severity::Warning, |c| c.1)
        })
    }

    /// True when the report fails the gate: any error, or any warning under `--deny warnings`.
    pub fn fails(&self, report: &Report) -> bool {
        report.findings.iter().any(|f| {
            f.severity == Severity::Error || (self.deny_warnings && f.severity == Severity::Warning)
        })
    }
}

/// Levenshtein distance, for suggestions.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The findings of a report's measurements against the gate, in FAP order, then the
/// model-wide ones.
pub fn findings(report: &Report, gate: &Gate) -> Vec<Finding> {
    let t = &gate.thresholds;
    let mut out = Vec::new();
    let mut push = |check: &str, fap: Option<u8>, select: Option<u8>, message: String| {
        out.push(Finding {
            severity: gate.severity(check),
            check: check.to_string(),
            fap,
            select,
            message,
        });
    };
    for r in &report.model.feature_points.missing {
        push(
            "missing-fp",
            None,
            None,
            format!(
                "feature point {r} is neither given nor declared absent; give it in [feature_points] or say why in [absent]"
            ),
        );
    }
    for f in &report.faps {
        let n = Some(f.fap);
        if !f.implemented {
            push(
                "not-implemented",
                n,
                None,
                format!("FAP {} {} is not implemented: {}", f.fap, f.name, f.reason),
            );
            continue;
        }
        let c = &f.checks;
        if let (Some(reach), Some(range)) = (c.reach, f.range) {
            push(
                "fp-reach",
                n,
                None,
                format!(
                    "FAP {} {}: the FP reaches the end of its arc and follows F × FAPU only for F in [{}, {}] of its range [{}, {}]; beyond, it stays (FP accuracy is measured over [{}, {}])",
                    f.fap, f.name, reach[0], reach[1], range[0], range[1], reach[0], reach[1]
                ),
            );
        }
        if let Some(a) = &c.fp_accuracy {
            if a.driven_error > t.fp_error {
                push(
                    "fp-accuracy",
                    n,
                    None,
                    format!(
                        "FAP {} {}: the FP moves {} off amplitude × FAPU (limit {})",
                        f.fap,
                        f.name,
                        percent(a.driven_error),
                        percent(t.fp_error)
                    ),
                );
            }
            if a.off_axis > t.fp_error {
                push(
                    "fp-accuracy",
                    n,
                    None,
                    format!(
                        "FAP {} {}: the FP moves {} of its displacement across the FAP's axis (limit {})",
                        f.fap,
                        f.name,
                        percent(a.off_axis),
                        percent(t.fp_error)
                    ),
                );
            }
            if a.off_surface > t.fp_surface {
                push(
                    "fp-surface",
                    n,
                    None,
                    format!(
                        "FAP {} {}: the FP leaves the surface by {} of its displacement (limit {})",
                        f.fap,
                        f.name,
                        percent(a.off_surface),
                        percent(t.fp_surface)
                    ),
                );
            }
        }
        if let Some(l) = &c.locality
            && l.count > t.outside_vertices
        {
            push(
                "locality",
                n,
                None,
                format!(
                    "FAP {} {}: {} vertices outside its region move ({}); the region is {}",
                    f.fap,
                    f.name,
                    l.count,
                    l.examples.join(", "),
                    f.region
                ),
            );
        }
        if let Some(l) = &c.leakage
            && l.vertices.count > t.leaked_vertices
        {
            push(
                "leakage",
                n,
                None,
                format!(
                    "FAP {} {} leaks across the {}: {} of its vertices move ({}); give the region a seam or exclude that contour",
                    f.fap,
                    f.name,
                    l.opening,
                    l.vertices.count,
                    l.vertices.examples.join(", ")
                ),
            );
        }
        if let (Some(fl), Some(range)) = (&c.flips, f.range)
            && (fl.low > t.flips || fl.high > t.flips)
        {
            let mut ends = Vec::new();
            if fl.low > t.flips {
                ends.push(format!("{} at {}", fl.low, range[0]));
            }
            if fl.high > t.flips {
                ends.push(format!("{} at {}", fl.high, range[1]));
            }
            push(
                "flips",
                n,
                None,
                format!(
                    "FAP {} {}: triangles fold over at the range ends ({})",
                    f.fap,
                    f.name,
                    ends.join(", ")
                ),
            );
        }
        if let Some(d) = c.surface_departure
            && d > t.surface_departure
        {
            push(
                "surface-departure",
                n,
                None,
                format!(
                    "FAP {} {}: a moved vertex leaves the neutral surface by {} of the displacement (limit {}){}",
                    f.fap,
                    f.name,
                    percent(d),
                    percent(t.surface_departure),
                    c.departed.as_ref().map_or_else(String::new, departed_words)
                ),
            );
        }
        if let Some(m) = &c.mirror
            && m.partner > f.fap
        {
            match m.error {
                Some(e) if e > t.mirror_error => push(
                    "mirror",
                    n,
                    None,
                    format!(
                        "FAPs {} and {} do not mirror each other: error {} (limit {})",
                        f.fap,
                        m.partner,
                        percent(e),
                        percent(t.mirror_error)
                    ),
                ),
                _ => {}
            }
        }
    }
    for h in &report.high_level {
        if h.implemented && h.flips > t.flips {
            push(
                "high-level-flips",
                Some(h.fap),
                Some(h.select),
                format!(
                    "{} {} ({}): {} triangles fold over at full intensity",
                    if h.fap == 1 { "viseme" } else { "expression" },
                    h.select,
                    h.name,
                    h.flips
                ),
            );
        }
    }
    for st in &report.streams {
        if st.turned > t.flips {
            let needed: Vec<String> = st
                .needed
                .iter()
                .take(4)
                .map(|p| format!("{} {} ({})", p.fap, p.name, p.frames))
                .collect();
            push(
                "stream-flips",
                None,
                None,
                format!(
                    "stream {}: {} triangle-frames fold over ({} of {} frames); needed most often (frames): {}",
                    st.name,
                    st.turned,
                    st.folding_frames,
                    st.frames,
                    needed.join(", ")
                ),
            );
        }
    }
    out
}

/// A fraction as a percentage with two significant decimals.
pub fn percent(x: f64) -> String {
    if !x.is_finite() {
        return "∞ %".to_string();
    }
    let p = x * 100.0;
    if p >= 10.0 {
        format!("{p:.0} %")
    } else if p >= 1.0 {
        format!("{p:.1} %")
    } else {
        format!("{p:.2} %")
    }
}

/// Which vertices leave the surface, in words: `; 3 vertices by more than 1.0 %, the worst
/// mediapipe-face:332 (on the mesh's open border)`.
fn departed_words(d: &crate::model::Departed) -> String {
    let Some(w) = d.worst.first() else {
        return String::new();
    };
    let why: Vec<&str> = [
        w.feature_point.then_some("the FAP's FP"),
        w.on_border.then_some("on the mesh's open border"),
        w.off_skin.map(|o| o.short()),
    ]
    .into_iter()
    .flatten()
    .collect();
    format!(
        "; {} {} by more than {}, the worst {}{}",
        d.over,
        if d.over == 1 { "vertex" } else { "vertices" },
        percent(d.limit),
        w.vertex,
        if why.is_empty() {
            String::new()
        } else {
            format!(" ({})", why.join("; "))
        }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_levels_follow_the_table() {
        let g = Gate::default();
        assert_eq!(g.severity("locality"), Severity::Error);
        assert_eq!(g.severity("flips"), Severity::Warning);
        assert_eq!(g.severity("not-implemented"), Severity::Note);
    }

    #[test]
    fn levels_can_be_moved_and_unknown_names_get_a_suggestion() {
        let mut g = Gate::default();
        g.set_level("locality", Severity::Note).unwrap();
        assert_eq!(g.severity("locality"), Severity::Note);
        let e = g.set_level("leakge", Severity::Error).unwrap_err();
        assert_eq!(e.suggestion, Some("leakage"));
        assert!(e.to_string().contains("did you mean `leakage`"));
    }

    #[test]
    fn percentages_read_well() {
        assert_eq!(percent(0.5), "50 %");
        assert_eq!(percent(0.012), "1.2 %");
        assert_eq!(percent(0.0004), "0.04 %");
        assert_eq!(percent(f64::INFINITY), "∞ %");
    }
}
