//! `fdt-build report` and `--report`: the test model with known defects is caught (each defect
//! named, exit codes follow the gate), the JSON is versioned and snapshotted, the HTML page is
//! self-contained and opens in headless Chromium without console errors.

mod common;
use common::{bin, build};

use fdt_testkit::chromium;
use fdt_testkit::tool::{self, CHROMIUM};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn small_head() -> (PathBuf, PathBuf) {
    let r = root();
    (
        r.join("tests/heads/small-head.wrl"),
        r.join("tests/heads/small-head.toml"),
    )
}

/// The MediaPipe face with the defects of `tests/report/mediapipe-defects.toml`.
fn defects() -> (PathBuf, PathBuf) {
    let r = root();
    (
        r.join("models/mediapipe-face/mediapipe-face.obj"),
        r.join("tests/report/mediapipe-defects.toml"),
    )
}

fn report(model: &Path, sem: &Path, extra: &[&str]) -> std::process::Output {
    bin()
        .arg("report")
        .arg(model)
        .arg(sem)
        .args(extra)
        .output()
        .expect("runs")
}

fn json_of(o: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "the report is not JSON ({e}); stderr:\n{}",
            String::from_utf8_lossy(&o.stderr)
        )
    })
}

/// The JSON of a run that passed (exit code 0).
fn json_passing(o: &std::process::Output) -> serde_json::Value {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    json_of(o)
}

fn strs(a: &[String]) -> Vec<&str> {
    a.iter().map(String::as_str).collect()
}

fn findings<'a>(doc: &'a serde_json::Value, check: &str) -> Vec<&'a serde_json::Value> {
    doc["findings"]
        .as_array()
        .expect("findings")
        .iter()
        .filter(|f| f["check"] == check)
        .collect()
}

#[test]
fn the_defective_model_names_each_defect_and_fails() {
    let (m, s) = defects();
    let o = report(&m, &s, &["-o", "-", "-q"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "a leak is an error: {stderr}");
    let doc = json_of(&o);
    assert_eq!(doc["schema"], "fdt-build-report/1");

    // 1. The missing feature point.
    let missing = findings(&doc, "missing-fp");
    assert!(
        missing.iter().any(|f| f["message"]
            .as_str()
            .unwrap()
            .contains("feature point 11.1")),
        "{missing:?}"
    );
    assert_eq!(doc["model"]["feature_points"]["missing"][0], "11.1");

    // 2. The lower-lip FAP that drags the upper inner lip.
    let leaks = findings(&doc, "leakage");
    let leak = leaks
        .iter()
        .find(|f| f["fap"] == 5)
        .unwrap_or_else(|| panic!("FAP 5's leak is not reported: {leaks:?}"));
    assert_eq!(leak["severity"], "error");
    assert!(
        leak["message"]
            .as_str()
            .unwrap()
            .contains("upper inner lip"),
        "{leak}"
    );
    let fap5 = &doc["faps"][2];
    assert_eq!(fap5["fap"], 5);
    assert!(
        fap5["checks"]["leakage"]["vertices"]["count"]
            .as_u64()
            .unwrap()
            > 0
    );

    // 3. The cheek lifted far beyond its range folds triangles over.
    let flips = findings(&doc, "flips");
    assert!(flips.iter().any(|f| f["fap"] == 41), "{flips:?}");
    let fap41 = doc["faps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["fap"] == 41)
        .unwrap();
    assert!(fap41["checks"]["flips"]["high"].as_u64().unwrap() > 0);

    // The failed error-level checks are printed even under -q.
    assert!(stderr.contains("error[report::leakage]: FAP 5"), "{stderr}");

    // The findings, for review (numbers change when the modelers do: re-accept then).
    let summary: Vec<String> = doc["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            format!(
                "{} {} {}",
                f["severity"].as_str().unwrap(),
                f["check"].as_str().unwrap(),
                f["message"].as_str().unwrap()
            )
        })
        .collect();
    insta::assert_snapshot!("defects_findings", summary.join("\n"));
}

#[test]
fn gating_follows_the_levels_and_deny_warnings() {
    let (m, s) = defects();
    // With the error-level checks allowed, only warnings remain: the run passes ...
    let allow = [
        "--allow",
        "leakage",
        "--allow",
        "locality",
        "--allow",
        "fp-accuracy",
    ];
    let mut args = vec!["-o", "-", "-q"];
    args.extend(allow);
    let o = report(&m, &s, &args);
    let doc = json_passing(&o);
    let leak = findings(&doc, "leakage");
    assert!(leak.iter().all(|f| f["severity"] == "note"), "{leak:?}");
    // ... until warnings are denied: the missing FP fails it.
    args.extend(["--deny", "warnings"]);
    let o = report(&m, &s, &args);
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("error[report::missing-fp]: feature point 11.1"),
        "{stderr}"
    );
}

#[test]
fn unknown_checks_and_formats_are_usage_errors() {
    let (m, s) = small_head();
    let o = report(&m, &s, &["-o", "-", "--deny", "leakge"]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("did you mean `leakage`"), "{stderr}");
    let o = report(&m, &s, &["-o", "-", "--format", "pdf"]);
    assert_eq!(o.status.code(), Some(2));
    let o = report(&m, &s, &["-o", "-", "--max-fp-error", "-1"]);
    assert_eq!(o.status.code(), Some(2));
}

/// Every `src="…"`, `href="…"` and `url(…)` of a page.
fn references(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for key in ["src=\"", "href=\"", "src='", "href='", "url("] {
        let mut rest = html;
        while let Some(i) = rest.find(key) {
            rest = &rest[i + key.len()..];
            let end = rest.find(['"', '\'', ')']).unwrap_or(rest.len());
            out.push(rest[..end].to_string());
        }
    }
    out
}

/// The small head's HTML report, built beside a normal build with `--report`.
fn small_head_html(dir: &Path) -> PathBuf {
    let (m, s) = small_head();
    let fdt = dir.join("head.fdt");
    let html = dir.join("head.report.html");
    let o = bin()
        .arg(&m)
        .arg(&s)
        .arg("-o")
        .arg(&fdt)
        .arg("--report")
        .arg(&html)
        .args(["-q", "--allow", "fp-accuracy", "--allow", "locality"])
        .args(["--allow", "leakage"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(fdt.is_file(), "the build's own output is written too");
    html
}

#[test]
fn the_html_report_is_self_contained() {
    let dir = tempfile::tempdir().unwrap();
    let page = std::fs::read_to_string(small_head_html(dir.path())).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>"));
    let refs = references(&page);
    assert!(
        refs.iter()
            .filter(|r| r.starts_with("data:image/png"))
            .count()
            > 40,
        "the heat maps are embedded"
    );
    for r in &refs {
        // Base64 may hold `//`; anything that is not a data: URI must be a fragment.
        if r.starts_with("data:") {
            continue;
        }
        assert!(r.starts_with('#'), "external reference `{r}`");
        assert!(!r.contains("//"), "URL `{r}`");
    }
    for bad in ["http:", "https:", "<script", "<link", "@import"] {
        assert!(!page.contains(bad), "the page contains `{bad}`");
    }
    assert!(page.len() < 5_000_000, "{} bytes", page.len());
}

#[test]
fn a_json_report_beside_a_build_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let (m, s) = small_head();
    let out = dir.path().join("head.json");
    let rep = dir.path().join("head.report.json");
    let args = [
        "--report",
        rep.to_str().unwrap(),
        "-q",
        "--allow",
        "fp-accuracy",
        "--allow",
        "locality",
        "--allow",
        "leakage",
    ]
    .map(std::ffi::OsStr::new);
    let o = build(&m, &s, &out, &args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&rep).unwrap();
    let r = fdt_report::from_json(&text).expect("a versioned report");
    assert_eq!(r.faps.len(), 66);
    assert_eq!(r.faps[0].fap, 3);
    assert_eq!(r.high_level.len(), 20);
    assert!(r.summary.implemented > 0);
}

/// Opens the small head's report in headless Chromium: no console error, and a screenshot
/// whose pixels vary (not a blank page).
#[test]
fn the_html_report_opens_in_headless_chromium() {
    if !tool::require(&CHROMIUM, "opening the HTML report") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let page = small_head_html(dir.path());
    let run = chromium::open_page(&page, dir.path(), 1200, 1600);
    let console = run.console_messages();
    assert!(
        console.is_empty(),
        "console messages from the report: {console:#?}"
    );
    let bytes = run
        .screenshot
        .unwrap_or_else(|e| panic!("{e}; chromium said:\n{}", run.log));
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("a PNG screenshot");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("decodes");
    let px = info.color_type.samples();
    let colours: std::collections::BTreeSet<&[u8]> = buf[..info.buffer_size()].chunks(px).collect();
    assert!(
        colours.len() > 200,
        "the screenshot has only {} colours: blank?",
        colours.len()
    );
}

/// The reports of the shipped models in `docs/reports/` are what `fdt-build report` gives
/// today, and they fail no check: a change to the tables of a shipped model shows here, both
/// as a broken check and as a stale report. `UPDATE_GOLDEN=1` rewrites the committed JSON and
/// HTML after an intended change.
#[test]
fn the_shipped_models_reports_are_current_and_fail_no_check() {
    let r = root();
    for (name, file) in [
        ("reference-head", "reference-head.wrl"),
        ("mediapipe-face", "mediapipe-face.obj"),
    ] {
        let dir = r.join("models").join(name);
        let (model, sem) = (dir.join(file), dir.join("semantics.toml"));
        let json = r.join("docs/reports").join(format!("{name}.json"));
        // The XFACE streams are played too: the committed reports show that they fold nothing.
        let mut streams: Vec<String> = Vec::new();
        for st in ["joy", "anger", "fear"] {
            streams.push("--fap".into());
            streams.push(format!("tests/fap/xface/{st}.fap"));
        }
        let with = |out: &str| -> Vec<String> {
            let mut a: Vec<String> = vec!["-q".into(), "-o".into(), out.into()];
            a.extend(streams.iter().cloned());
            a
        };
        // Relative stream paths, as the documented command gives them (the names are kept).
        let report = |args: &[String]| {
            bin()
                .current_dir(&r)
                .arg("report")
                .arg(&model)
                .arg(&sem)
                .args(args)
                .output()
                .expect("runs")
        };
        if std::env::var_os("UPDATE_GOLDEN").is_some() {
            for out in [&json, &json.with_extension("html")] {
                let o = report(&with(out.to_str().unwrap()));
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            }
        }
        let o = report(&with("-"));
        assert_eq!(
            o.status.code(),
            Some(0),
            "the report of {name} fails a check:\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let doc = json_of(&o);
        assert_eq!(doc["summary"]["errors"], 0, "{name}: {}", doc["summary"]);
        assert_eq!(doc["streams"].as_array().map(Vec::len), Some(3), "{name}");
        assert!(
            findings(&doc, "stream-flips").is_empty(),
            "{name}: a stream folds"
        );
        let committed = std::fs::read(&json).expect("the committed report");
        assert!(
            o.stdout == committed,
            "docs/reports/{name}.json is not what `fdt-build report` gives today \
             (run with UPDATE_GOLDEN=1 after an intended change)"
        );
    }
}

/// `--fap` plays streams on the tables: the skin triangle-frames, the FAPs the folding frames
/// need, and the `stream-flips` check (a warning, an error under `--deny stream-flips`); a
/// stream that folds nothing fails nothing, and a report without `--fap` has no `streams`.
#[test]
fn streams_given_with_fap_are_played_and_gated() {
    let r = root();
    let (m, s) = (
        r.join("models/mediapipe-face/mediapipe-face.obj"),
        r.join("models/mediapipe-face/semantics.toml"),
    );
    let folds = r.join("tests/fap/explain-folds.fap");
    let joy = r.join("tests/fap/xface/joy.fap");
    let args = |deny: bool| -> Vec<String> {
        let mut a: Vec<String> = ["-o", "-", "-q", "-j", "1", "--fap"]
            .map(String::from)
            .to_vec();
        a.push(joy.display().to_string());
        a.push("--fap".into());
        a.push(folds.display().to_string());
        if deny {
            a.extend(["--deny".to_string(), "stream-flips".to_string()]);
        }
        a
    };
    let plain = args(false);
    let doc = json_passing(&report(&m, &s, &strs(&plain)));
    let st = doc["streams"].as_array().expect("streams");
    assert_eq!(st.len(), 2);
    assert_eq!(st[0]["name"], "joy.fap");
    assert_eq!(st[0]["turned"], 0);
    assert_eq!(st[1]["name"], "explain-folds.fap");
    assert_eq!(
        (st[1]["frames"].as_u64(), st[1]["folding_frames"].as_u64()),
        (Some(4), Some(3))
    );
    assert_eq!(st[1]["turned"], 30);
    // Frame 1 needs the corner pair, each of which folds nothing alone.
    let f1 = st[1]["worst"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["frame"] == 1)
        .expect("frame 1");
    assert_eq!(f1["needed"], serde_json::json!([[12, 0], [59, 0]]));
    assert_eq!(f1["alone"], serde_json::json!([]));
    let f3 = st[1]["worst"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["frame"] == 3)
        .unwrap();
    assert_eq!(f3["countering"], serde_json::json!([[52, 18]]));
    let w = findings(&doc, "stream-flips");
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0]["severity"], "warning");
    assert!(
        w[0]["message"]
            .as_str()
            .unwrap()
            .starts_with("stream explain-folds.fap: 30 triangle-frames fold over (3 of 4 frames)"),
        "{w:?}"
    );
    // Denied, it fails the run.
    let denied = args(true);
    let o = report(&m, &s, &strs(&denied));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("error[report::stream-flips]"));
    // Without streams the document has none (the committed reports stay as they are).
    let o = report(&m, &s, &["-o", "-", "-q"]);
    assert!(json_of(&o).get("streams").is_none());
}

/// The page shows the streams section only when streams were played.
#[test]
fn the_html_report_shows_the_streams_it_played() {
    let r = root();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r.html");
    let o = report(
        &r.join("models/mediapipe-face/mediapipe-face.obj"),
        &r.join("models/mediapipe-face/semantics.toml"),
        &[
            "-o",
            out.to_str().unwrap(),
            "-q",
            "--fap",
            r.join("tests/fap/explain-folds.fap").to_str().unwrap(),
        ],
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(html.contains("<section id=\"streams\">"));
    assert!(html.contains("<a href=\"#streams\">Streams</a>"));
    assert!(html.contains("explain-folds.fap: the most folded frames"));
}

/// A stream that does not parse is an input error with its location; no report is written.
#[test]
fn a_broken_stream_is_an_input_error() {
    let r = root();
    let tmp = tempfile::tempdir().unwrap();
    let fap = tmp.path().join("broken.fap");
    std::fs::write(&fap, "2.1 broken 25 1\n0 0 1\n0 5\n").unwrap();
    let out = tmp.path().join("r.json");
    let o = report(
        &r.join("models/mediapipe-face/mediapipe-face.obj"),
        &r.join("models/mediapipe-face/semantics.toml"),
        &["-o", out.to_str().unwrap(), "--fap", fap.to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("broken.fap:2:6"), "{err}");
    assert!(!out.exists());
}

/// A build's `--report` plays the streams of `--report-fap` too, and its depfile lists them;
/// `--report-fap` without `--report` is a usage error, and a broken stream stops the build
/// before it writes anything.
#[test]
fn a_build_s_report_plays_its_report_fap_streams() {
    let r = root();
    let dir = tempfile::tempdir().unwrap();
    let (m, s) = (
        r.join("models/mediapipe-face/mediapipe-face.obj"),
        r.join("models/mediapipe-face/semantics.toml"),
    );
    let folds = r.join("tests/fap/explain-folds.fap");
    let (out, rep, dep) = (
        dir.path().join("face.fdt"),
        dir.path().join("face.report.json"),
        dir.path().join("face.d"),
    );
    let os = std::ffi::OsStr::new;
    let o = build(
        &m,
        &s,
        &out,
        &[
            os("--report"),
            rep.as_os_str(),
            os("--report-fap"),
            folds.as_os_str(),
            os("--depfile"),
            dep.as_os_str(),
            os("-q"),
        ],
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let report = fdt_report::from_json(&std::fs::read_to_string(&rep).unwrap()).unwrap();
    assert_eq!(report.streams.len(), 1);
    assert_eq!(report.streams[0].turned, 30);
    assert!(
        std::fs::read_to_string(&dep)
            .unwrap()
            .contains("explain-folds.fap")
    );

    let o = build(
        &m,
        &s,
        &dir.path().join("x.fdt"),
        &[os("--report-fap"), folds.as_os_str()],
    );
    assert_eq!(o.status.code(), Some(2));

    let broken = dir.path().join("broken.fap");
    std::fs::write(&broken, "2.1 broken 25 1\n0 0 1\n0 5\n").unwrap();
    let y = dir.path().join("y.fdt");
    let yj = dir.path().join("y.json");
    let o = build(
        &m,
        &s,
        &y,
        &[
            os("--report"),
            yj.as_os_str(),
            os("--report-fap"),
            broken.as_os_str(),
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("broken.fap:2:6"));
    assert!(!y.exists());
}
