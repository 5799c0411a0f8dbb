//! The bad-input corpus: every malformed or hostile input in `tests/bad-inputs/` (plus a few that
//! are too big to commit and are generated here) must make `fdt-build` stop with exit code 1
//! (input error) or 2 (usage or I/O error) and a clear message: never a panic (101), never a
//! signal, never an output file (whole or partial), and never more memory than the child's
//! `ulimit -v` allows. The message of each case is pinned by an insta snapshot
//! (`snapshots/bad_inputs__<case>.snap`).
//!
//! A committed case is a folder; its files say what is run:
//! - `inspect.*`: `fdt-build inspect inspect.*`;
//! - `stream.fap`: `fdt-build play MODEL SEMANTICS --fap stream.fap -o OUT.glb`;
//! - otherwise a build: `fdt-build model.* semantics.toml -o OUT.fdt`.
//!
//! A missing model or semantics file is the small test head's (`tests/heads/`), so that a
//! semantics case needs only its `semantics.toml` and a model case that fails before the
//! semantics are read needs only its model. The child runs in the case's folder with relative
//! paths, so the snapshots do not depend on where the repository is.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The child's address-space limit in KiB (`ulimit -v`): a decompression bomb or an enormous
/// count must fail inside it, not grow until the machine swaps.
const MEMORY_LIMIT_KIB: u64 = 4_000_000;
/// Seconds before the child is killed (coreutils `timeout`; its exit 124 fails the test).
const TIME_LIMIT_S: u32 = 120;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the repository root exists")
}

fn corpus() -> PathBuf {
    root().join("tests/bad-inputs")
}

fn default_model() -> PathBuf {
    root().join("tests/heads/small-head.wrl")
}

fn default_semantics() -> PathBuf {
    root().join("tests/heads/small-head.toml")
}

/// One invocation of the binary.
struct Case {
    name: String,
    /// Working directory of the child.
    dir: PathBuf,
    args: Vec<String>,
    /// Where an output would appear: must be empty (or absent) afterwards.
    out_dir: PathBuf,
    /// Whether stderr must point into the input with `file:line:col`.
    located: bool,
}

/// Cases whose input has no line and column to point at: binary data, missing or unreadable
/// files, limits on the whole file.
const UNLOCATED: &[&str] = &[
    "fdt-bad-crc",
    "fdt-count-huge",
    "fdt-empty",
    "fdt-future-version",
    "fdt-garbage",
    "fdt-header-only",
    "fdt-truncated",
    "gen-model-is-directory",
    "gen-model-missing",
    "gen-output-folder-missing",
    "gen-semantics-is-directory",
    "gen-vrml-gzip-bomb",
    "gltf-buffer-missing",
    "inspect-unknown-format",
    "sem-fp-list-missing",
    "vrml-gz-corrupt",
    "vrml-gz-truncated",
    "vrml-inline-missing",
];

fn rel(dir: &Path, p: &Path) -> String {
    p.strip_prefix(dir)
        .unwrap_or(p)
        .to_string_lossy()
        .into_owned()
}

/// The command a committed case folder stands for.
fn committed_case(dir: &Path, out_dir: &Path) -> Case {
    let name = dir.file_name().unwrap().to_string_lossy().into_owned();
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let named = |prefix: &str| {
        files
            .iter()
            .find(|p| p.file_name().unwrap().to_string_lossy().starts_with(prefix))
            .cloned()
    };
    let model = named("model.").unwrap_or_else(default_model);
    let semantics = named("semantics.toml").unwrap_or_else(default_semantics);
    let args = if let Some(f) = named("inspect.") {
        vec!["inspect".into(), rel(dir, &f)]
    } else if let Some(f) = named("stream.fap") {
        vec![
            "play".into(),
            rel(dir, &model),
            rel(dir, &semantics),
            "--fap".into(),
            rel(dir, &f),
            "-q".into(),
            "-o".into(),
            out_dir.join("out.glb").to_string_lossy().into_owned(),
        ]
    } else {
        build_args(
            &rel(dir, &model),
            &rel(dir, &semantics),
            &out_dir.join("out.fdt"),
        )
    };
    Case {
        located: !UNLOCATED.contains(&name.as_str()),
        name,
        dir: dir.to_path_buf(),
        args,
        out_dir: out_dir.to_path_buf(),
    }
}

fn build_args(model: &str, semantics: &str, out: &Path) -> Vec<String> {
    vec![
        model.into(),
        semantics.into(),
        "-j".into(),
        "1".into(),
        "-o".into(),
        out.to_string_lossy().into_owned(),
    ]
}

/// Writes a gzip bomb: `members` copies of the committed gzip member
/// `tests/bad-inputs/gzip-bomb-member.gz` (a VRML header and 64 MiB of spaces in 65 KiB),
/// which a multi-member gzip reader inflates one after another.
fn gzip_bomb(path: &Path, members: usize) {
    let member = std::fs::read(corpus().join("gzip-bomb-member.gz")).unwrap();
    let mut bytes = Vec::with_capacity(member.len() * members);
    for _ in 0..members {
        bytes.extend_from_slice(&member);
    }
    std::fs::write(path, bytes).unwrap();
}

/// Cases too big (or too machine-specific) to commit: written into `work` at test time.
fn generated_cases(work: &Path, out_dir: &Path) -> Vec<Case> {
    let mut cases = Vec::new();
    let sem = default_semantics().to_string_lossy().into_owned();
    let mut add = |name: &str, dir: PathBuf, args: Vec<String>| {
        cases.push(Case {
            located: !UNLOCATED.contains(&name),
            name: name.to_string(),
            dir,
            args,
            out_dir: out_dir.to_path_buf(),
        });
    };
    let out = out_dir.join("out.fdt");

    // A 4 MiB file that inflates to 4 GiB.
    let d = work.join("gen-vrml-gzip-bomb");
    std::fs::create_dir_all(&d).unwrap();
    gzip_bomb(&d.join("model.wrl.gz"), 64);
    add(
        "gen-vrml-gzip-bomb",
        d,
        build_args("model.wrl.gz", &sem, &out),
    );

    // 10^5 nested Groups.
    let d = work.join("gen-vrml-deep-nesting");
    std::fs::create_dir_all(&d).unwrap();
    let n = 100_000;
    let text = format!(
        "#VRML V2.0 utf8\nDEF Skin {}{}\n",
        "Group { children [ ".repeat(n),
        "] } ".repeat(n)
    );
    std::fs::write(d.join("model.wrl"), text).unwrap();
    add(
        "gen-vrml-deep-nesting",
        d,
        build_args("model.wrl", &sem, &out),
    );

    // 10^5 nested arrays in the semantics file.
    let d = work.join("gen-sem-deep-nesting");
    std::fs::create_dir_all(&d).unwrap();
    let text = format!(
        "[model]\nname = \"deep\"\nx = {}{}\n",
        "[".repeat(n),
        "]".repeat(n)
    );
    std::fs::write(d.join("semantics.toml"), text).unwrap();
    let model = default_model().to_string_lossy().into_owned();
    add(
        "gen-sem-deep-nesting",
        d,
        build_args(&model, "semantics.toml", &out),
    );

    // 10^5 nested JSON arrays in a glTF.
    let d = work.join("gen-gltf-deep-nesting");
    std::fs::create_dir_all(&d).unwrap();
    let text = format!(
        "{{\"asset\":{{\"version\":\"2.0\"}},\"extras\":{}{}}}",
        "[".repeat(n),
        "]".repeat(n)
    );
    std::fs::write(d.join("model.gltf"), text).unwrap();
    add(
        "gen-gltf-deep-nesting",
        d,
        build_args("model.gltf", &sem, &out),
    );

    // A directory where a model file belongs.
    let d = work.join("gen-model-is-directory");
    std::fs::create_dir_all(d.join("model.wrl")).unwrap();
    add(
        "gen-model-is-directory",
        d,
        build_args("model.wrl", &sem, &out),
    );

    // A directory where the semantics file belongs.
    let d = work.join("gen-semantics-is-directory");
    std::fs::create_dir_all(d.join("semantics.toml")).unwrap();
    add(
        "gen-semantics-is-directory",
        d,
        build_args(&model, "semantics.toml", &out),
    );

    // A model that does not exist.
    let d = work.join("gen-model-missing");
    std::fs::create_dir_all(&d).unwrap();
    add(
        "gen-model-missing",
        d,
        build_args("no-such-model.wrl", &sem, &out),
    );

    // A valid build whose output folder does not exist.
    let d = work.join("gen-output-folder-missing");
    std::fs::create_dir_all(&d).unwrap();
    add(
        "gen-output-folder-missing",
        d,
        build_args(&model, &sem, &out_dir.join("no-such-folder/out.fdt")),
    );
    cases
}

fn run(case: &Case) -> Output {
    let bin = env!("CARGO_BIN_EXE_fdt-build");
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {MEMORY_LIMIT_KIB}; exec timeout {TIME_LIMIT_S} \"$0\" \"$@\""
        ))
        .arg(bin)
        .args(&case.args)
        .current_dir(&case.dir)
        .env("RUST_BACKTRACE", "0")
        .env("NO_COLOR", "1")
        .output()
        .expect("sh runs")
}

/// Replaces machine-specific paths in `text` with placeholders.
fn normalise(text: &str, case: &Case) -> String {
    let mut s = text.replace(&*case.out_dir.to_string_lossy(), "[OUT]");
    s = s.replace(&*case.dir.to_string_lossy(), "[CASE]");
    s = s.replace(&*root().to_string_lossy(), "[ROOT]");
    // The random part of a temporary file's name (`write_atomic`'s `.fdt-build-XXXXXX.tmp`).
    let mut out = String::with_capacity(s.len());
    let mut rest = s.as_str();
    while let Some(i) = rest.find(".fdt-build-") {
        let after = &rest[i + ".fdt-build-".len()..];
        match after.find(".tmp") {
            Some(j) if j <= 16 && after[..j].bytes().all(|b| b.is_ascii_alphanumeric()) => {
                out.push_str(&rest[..i]);
                out.push_str(".fdt-build-[RANDOM].tmp");
                rest = &after[j + ".tmp".len()..];
            }
            _ => {
                out.push_str(&rest[..i + 1]);
                rest = &rest[i + 1..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// True when `text` has `name:line:col` with numbers for line and column.
fn has_location(text: &str) -> bool {
    text.lines().any(|l| {
        l.split(':').collect::<Vec<_>>().windows(3).any(|w| {
            !w[0].trim().is_empty()
                && !w[1].is_empty()
                && w[1].bytes().all(|b| b.is_ascii_digit())
                && w[2]
                    .split(|c: char| !c.is_ascii_digit())
                    .next()
                    .is_some_and(|d| !d.is_empty())
        })
    })
}

#[test]
fn every_bad_input_fails_cleanly() {
    let out_root = tempfile::tempdir().unwrap();
    let work = tempfile::tempdir().unwrap();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(corpus())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    let mut cases = Vec::new();
    for d in &dirs {
        let out = out_root
            .path()
            .join(d.file_name().unwrap())
            .canonicalize_or_create();
        cases.push(committed_case(d, &out));
    }
    let gen_out = out_root.path().join("generated").canonicalize_or_create();
    cases.extend(generated_cases(work.path(), &gen_out));
    assert!(cases.len() >= 60, "the corpus has {} cases", cases.len());

    let mut failures = Vec::new();
    for case in &cases {
        let o = run(case);
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        let code = o.status.code();
        if !matches!(code, Some(1) | Some(2)) {
            failures.push(format!(
                "{}: exit {:?} (want 1 or 2)\n{}",
                case.name,
                code,
                stderr.chars().take(2000).collect::<String>()
            ));
            continue;
        }
        if stderr.contains("panicked") || !stderr.contains("error") {
            failures.push(format!("{}: unclear message:\n{stderr}", case.name));
        }
        if case.located && !has_location(&stderr) {
            failures.push(format!("{}: no file:line:col in:\n{stderr}", case.name));
        }
        let left: Vec<_> = std::fs::read_dir(&case.out_dir)
            .map(|r| r.map(|e| e.unwrap().file_name()).collect())
            .unwrap_or_default();
        if !left.is_empty() {
            failures.push(format!("{}: output left behind: {left:?}", case.name));
        }
        let snapshot = format!(
            "exit code: {}\n{}",
            code.unwrap_or(-1),
            normalise(&stderr, case)
        );
        insta::with_settings!({ prepend_module_to_snapshot => true, description => normalise(&case.args.join(" "), case) }, {
            insta::assert_snapshot!(case.name.clone(), snapshot);
        });
    }
    assert!(
        failures.is_empty(),
        "{} of {} bad inputs misbehaved:\n\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n\n")
    );
}

/// Creates a folder and returns its canonical path (the child sees canonical paths).
trait CanonicalizeOrCreate {
    fn canonicalize_or_create(&self) -> PathBuf;
}

impl CanonicalizeOrCreate for PathBuf {
    fn canonicalize_or_create(&self) -> PathBuf {
        std::fs::create_dir_all(self).unwrap();
        self.canonicalize().unwrap()
    }
}

#[test]
fn temporary_names_are_normalised() {
    let case = Case {
        name: String::new(),
        dir: PathBuf::from("/nowhere/case"),
        args: Vec::new(),
        out_dir: PathBuf::from("/nowhere/out"),
        located: false,
    };
    assert_eq!(
        normalise("at path \"/nowhere/out/x/.fdt-build-gxqHnv.tmp\"", &case),
        "at path \"[OUT]/x/.fdt-build-[RANDOM].tmp\""
    );
}

#[test]
fn location_pattern() {
    assert!(has_location("  ┌─ model.wrl:3:14"));
    assert!(has_location("error at semantics.toml:12:1: bad"));
    assert!(!has_location("error: cannot read model.wrl: No such file"));
    assert!(!has_location("exit code: 1"));
}
