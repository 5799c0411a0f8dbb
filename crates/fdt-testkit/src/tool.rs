//! Finding an external program, and the skip-or-fail rule for tests that need one.
//!
//! The rule (README, "Running the tests"): a test whose external tool is absent prints
//! `SKIPPED: <why>` and passes, so that `cargo test` works on any machine; under `CI=true` the
//! same absence fails the test, so that CI can never pass by skipping.

use std::process::Command;

/// An external program a test may need.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tool {
    /// The program name, looked up in `PATH`.
    pub program: &'static str,
    /// Arguments of a cheap run that shows the program is there (`--version`).
    pub probe: &'static [&'static str],
    /// How to install it, for the skip message.
    pub install: &'static str,
}

/// `tovrmlx3d`, the VRML97/X3D converter of the Castle Game Engine.
pub const TOVRMLX3D: Tool = Tool {
    program: "tovrmlx3d",
    probe: &["--version"],
    install: "apt-get install view3dscene",
};

/// Node.js, which runs the glTF validator script.
pub const NODE: Tool = Tool {
    program: "node",
    probe: &["--version"],
    install: "apt-get install nodejs",
};

/// Debian's Chromium, run headless.
pub const CHROMIUM: Tool = Tool {
    program: "chromium",
    probe: &["--version"],
    install: "apt-get install chromium",
};

impl Tool {
    /// True when the program can be started (the probe runs; its exit status does not matter).
    pub fn is_present(&self) -> bool {
        Command::new(self.program).args(self.probe).output().is_ok()
    }
}

/// What a test does about one missing or present requirement.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Decision {
    /// The requirement is met: run the check.
    Run,
    /// Not met on a user's machine: print this line and pass.
    Skip(String),
    /// Not met under `CI=true`: fail with this message.
    Fail(String),
}

/// The rule itself, apart from the environment: `present` is whether the requirement is met,
/// `ci` whether `CI=true`, `why` what is skipped and why (the text after `SKIPPED: `).
///
/// ```
/// use fdt_testkit::tool::{Decision, decide};
/// assert_eq!(decide(true, true, "x"), Decision::Run);
/// assert_eq!(decide(false, false, "x (y missing)"), Decision::Skip("SKIPPED: x (y missing)".into()));
/// assert!(matches!(decide(false, true, "x"), Decision::Fail(_)));
/// ```
pub fn decide(present: bool, ci: bool, why: &str) -> Decision {
    let line = format!("SKIPPED: {why}");
    match (present, ci) {
        (true, _) => Decision::Run,
        (false, false) => Decision::Skip(line),
        (false, true) => Decision::Fail(format!("{line} (CI=true: CI must run every check)")),
    }
}

/// Whether the environment variable `CI` is exactly `true` (as CI services set it).
pub fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
}

/// Applies the rule to a requirement that is not a program (an installed npm package, a
/// data file): returns `present`; when it is false, prints `SKIPPED: {why}` to stderr, or
/// panics under `CI=true`.
#[track_caller]
pub fn require_that(present: bool, why: &str) -> bool {
    match decide(present, ci(), why) {
        Decision::Run => true,
        Decision::Skip(line) => {
            eprintln!("{line}");
            false
        }
        Decision::Fail(msg) => panic!("{msg}"),
    }
}

/// True when `tool` is installed. Otherwise prints
/// `SKIPPED: {program} not installed (needed for {purpose}; {install})` and returns false, or
/// panics under `CI=true`. Call at the start of the check and return early on false.
#[track_caller]
pub fn require(tool: &Tool, purpose: &str) -> bool {
    let present = tool.is_present();
    require_that(present, &missing(tool.program, purpose, tool.install))
}

/// The text after `SKIPPED: ` for a missing `what`, uniform across the suites so that a log
/// can be searched for `SKIPPED: tovrmlx3d not installed`.
pub(crate) fn missing(what: &str, purpose: &str, install: &str) -> String {
    format!("{what} not installed (needed for {purpose}; {install})")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_present_tool_runs_in_and_out_of_ci() {
        assert_eq!(decide(true, false, "w"), Decision::Run);
        assert_eq!(decide(true, true, "w"), Decision::Run);
    }

    #[test]
    fn a_missing_tool_skips_visibly_on_a_users_machine() {
        assert_eq!(
            decide(false, false, "VRML97 check (tovrmlx3d not installed)"),
            Decision::Skip("SKIPPED: VRML97 check (tovrmlx3d not installed)".into())
        );
    }

    #[test]
    fn a_missing_tool_fails_under_ci_and_says_what_was_missing() {
        match decide(false, true, "glTF validation (node not installed)") {
            Decision::Fail(m) => {
                assert!(m.starts_with("SKIPPED: glTF validation (node not installed)"));
                assert!(m.contains("CI=true"));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_program_that_does_not_exist_is_absent() {
        let t = Tool {
            program: "fdt-testkit-no-such-program",
            probe: &["--version"],
            install: "nowhere",
        };
        assert!(!t.is_present());
    }

    #[test]
    fn the_skip_line_names_the_program_first() {
        let why = missing(
            "tovrmlx3d",
            "the VRML97 cross-check",
            "apt-get install view3dscene",
        );
        match decide(false, false, &why) {
            Decision::Skip(line) => assert_eq!(
                line,
                "SKIPPED: tovrmlx3d not installed (needed for the VRML97 cross-check; \
                 apt-get install view3dscene)"
            ),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn require_that_passes_a_met_requirement_through() {
        assert!(require_that(true, "never printed"));
    }
}
