//! `fdt-build play` on compiled models: a `.fdt` with the scene it was compiled for, and the
//! scenes fdt-build writes (`.wrl`, `.bt`, `.glb`) alone. Each plays exactly the frames that
//! compiling the model and playing it gives; what cannot be played is refused with exit code 1
//! and a message that says which file to give.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn bin() -> Command {
    let mut c = Command::cargo_bin("fdt-build").unwrap();
    c.current_dir(repo());
    c
}

const HEAD: &str = "tests/heads/small-head.wrl";
const HEAD_TOML: &str = "tests/heads/small-head.toml";
const JOY: &str = "tests/fap/xface/joy.fap";

/// Compiles the small head to `out` (any output format).
fn compile_to(out: &Path) {
    bin()
        .args([HEAD, HEAD_TOML, "-q", "-o"])
        .arg(out)
        .assert()
        .success();
}

/// Plays joy with `model_args` into the directory `out` (OBJ frames); returns stderr.
fn play_obj(model_args: &[&Path], out: &Path) -> String {
    let o = bin()
        .arg("play")
        .args(model_args)
        .args(["--fap", JOY, "-o"])
        .arg(out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    err
}

fn frames(dir: &Path) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    v.sort();
    v
}

/// Per frame, per OBJ object, the sorted vertex positions (glTF writes its own vertex order).
fn vertex_sets(dir: &Path) -> Vec<Vec<(String, Vec<[f64; 3]>)>> {
    frames(dir)
        .iter()
        .map(|(_, text)| {
            let mut objs: Vec<(String, Vec<[f64; 3]>)> = Vec::new();
            for line in text.lines() {
                if let Some(name) = line.strip_prefix("o ") {
                    objs.push((name.to_string(), Vec::new()));
                } else if let Some(v) = line.strip_prefix("v ") {
                    let p: Vec<f64> = v.split(' ').map(|x| x.parse().unwrap()).collect();
                    objs.last_mut().unwrap().1.push([p[0], p[1], p[2]]);
                }
            }
            for o in &mut objs {
                o.1.sort_by(|a, b| a.partial_cmp(b).unwrap());
                o.1.dedup();
            }
            objs
        })
        .collect()
}

fn flips(stderr: &str) -> usize {
    let (head, _) = stderr.split_once(" triangle flips").expect("a flip count");
    head.rsplit(' ').next().unwrap().parse().unwrap()
}

#[test]
fn a_fdt_and_the_compiled_scenes_play_the_frames_of_the_source() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for ext in ["fdt", "wrl", "bt", "glb"] {
        compile_to(&d.join(format!("head.{ext}")));
    }
    let (head, toml) = (repo().join(HEAD), repo().join(HEAD_TOML));
    let source = play_obj(&[&head, &toml], &d.join("source"));
    let want = frames(&d.join("source"));
    assert_eq!(want.len(), 108);

    // The same tables on the same scene: the same bytes, frame by frame.
    for (label, args) in [
        ("fdt + input scene", vec![d.join("head.fdt"), head.clone()]),
        (
            "fdt + compiled scene",
            vec![d.join("head.fdt"), d.join("head.wrl")],
        ),
        ("compiled .wrl", vec![d.join("head.wrl")]),
        ("compiled .bt", vec![d.join("head.bt")]),
    ] {
        let out = d.join(label.replace([' ', '+', '.'], "_"));
        let refs: Vec<&Path> = args.iter().map(PathBuf::as_path).collect();
        let err = play_obj(&refs, &out);
        assert_eq!(flips(&err), flips(&source), "{label}");
        assert!(err.contains("on small-head"), "{label}: {err}");
        assert!(
            frames(&out) == want,
            "{label}: frames differ from the source's"
        );
    }

    // glTF stores f32 positions and its own vertex order: the same point sets within f32.
    let out = d.join("glb");
    let err = play_obj(&[&d.join("head.glb")], &out);
    assert_eq!(flips(&err), flips(&source));
    let (got, want) = (vertex_sets(&out), vertex_sets(&d.join("source")));
    assert_eq!(got.len(), want.len());
    for (f, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g.len(), w.len(), "frame {f}: objects");
        for ((gn, gv), (wn, wv)) in g.iter().zip(w) {
            assert_eq!(gn, wn);
            // Copies of a vertex at texture seams sit at one point; the sets match after dedup
            // up to f32 rounding.
            let near = |a: &[f64; 3], b: &[f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-4);
            assert!(
                gv.iter().all(|p| wv.iter().any(|q| near(p, q))),
                "frame {f} object {gn}: a glTF vertex is at no source position"
            );
            assert!(
                wv.iter().all(|q| gv.iter().any(|p| near(p, q))),
                "frame {f} object {gn}: a source vertex is missing in the glTF's frame"
            );
        }
    }
}

/// Runs `play` with `args`, expecting exit code 1; returns stderr with the temp dir named `T`.
fn refused(args: &[&Path], tmp: &Path) -> String {
    let o = bin()
        .arg("play")
        .args(args)
        .args(["--fap", JOY, "-o"])
        .arg(tmp.join("never.glb"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(!tmp.join("never.glb").exists(), "no output on failure");
    String::from_utf8_lossy(&o.stderr).replace(&tmp.display().to_string(), "T")
}

#[test]
fn what_cannot_be_played_is_refused_with_the_file_to_give() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    compile_to(&d.join("head.fdt"));
    compile_to(&d.join("head.glb"));
    compile_to(&d.join("head.json"));
    let bytes = std::fs::read(d.join("head.fdt")).unwrap();
    std::fs::write(d.join("cut.fdt"), &bytes[..40]).unwrap();
    // A scene whose skin mesh has 3 vertices, not the 288 the tables were compiled for.
    std::fs::write(
        d.join("tiny.wrl"),
        "#VRML V2.0 utf8\nShape { geometry DEF SkinMesh IndexedFaceSet {\n  \
         coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } }\n",
    )
    .unwrap();
    let head = repo().join(HEAD);
    let other = repo().join("models/mediapipe-face/mediapipe-face.obj");
    let cases: Vec<(&str, Vec<PathBuf>)> = vec![
        ("a .fdt alone", vec![d.join("head.fdt")]),
        ("an input model alone", vec![head.clone()]),
        ("fdt-build's JSON", vec![d.join("head.json")]),
        (
            "a .fdt on another model",
            vec![d.join("head.fdt"), other.clone()],
        ),
        (
            "a .fdt on fdt-build's glTF",
            vec![d.join("head.fdt"), d.join("head.glb")],
        ),
        (
            "a .fdt on a mesh of another size",
            vec![d.join("head.fdt"), d.join("tiny.wrl")],
        ),
        ("a truncated .fdt", vec![d.join("cut.fdt"), head.clone()]),
    ];
    let mut text = String::new();
    for (label, args) in cases {
        let refs: Vec<&Path> = args.iter().map(PathBuf::as_path).collect();
        let err = refused(&refs, d).replace(&repo().display().to_string(), "R");
        text.push_str(&format!("== {label}\n{err}\n"));
    }
    insta::assert_snapshot!(text);
}

#[test]
fn render_draws_a_fdt_on_its_scene_as_it_draws_the_source() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    compile_to(&d.join("head.fdt"));
    let (head, toml) = (repo().join(HEAD), repo().join(HEAD_TOML));
    for (out, second) in [("a", &toml), ("b", &head)] {
        let model = if out == "a" {
            head.clone()
        } else {
            d.join("head.fdt")
        };
        bin()
            .args(["render", "-q", "--size", "48", "-o"])
            .arg(d.join(out))
            .arg(&model)
            .arg(second)
            .assert()
            .success();
    }
    let a = frames_bytes(&d.join("a"));
    assert_eq!(
        a.len(),
        22,
        "neutral, 6 expressions, 14 visemes and the montage"
    );
    assert!(a == frames_bytes(&d.join("b")), "the pictures differ");
}

fn frames_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// `play` on a model compiled from its semantics says how many of the flips it counts are in
/// the triangles that close the mouth and the eyes (visible, but no skin): on the MediaPipe
/// face, lips pressed past each other (lower_t_midlip and raise_b_midlip at +300, a stream
/// written here) turn only triangles of the strip that closes the mouth. A `.fdt` with its
/// scene knows no feature points, so its summary gives the total alone.
#[test]
fn the_summary_says_how_many_flips_close_an_opening() {
    let dir = tempfile::tempdir().unwrap();
    // Three frames: FAPs 4 and 5 at 0, 150 and 300.
    let mut mask = vec!["0"; 68];
    mask[3] = "1";
    mask[4] = "1";
    let mask = mask.join(" ");
    let frames: String = [0, 150, 300]
        .iter()
        .enumerate()
        .map(|(i, v)| format!("{mask}\n{i} {v} {v}\n"))
        .collect();
    let stream = dir.path().join("press.fap");
    std::fs::write(&stream, format!("2.1 press 25 3\n{frames}")).unwrap();
    let (obj, toml) = (
        "models/mediapipe-face/mediapipe-face.obj",
        "models/mediapipe-face/semantics.toml",
    );
    let play = |args: &[&str]| {
        let o = bin()
            .arg("play")
            .args(args)
            .arg("--fap")
            .arg(&stream)
            .arg("-o")
            .arg(dir.path().join("press.glb"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{err}");
        err
    };
    let err = play(&[obj, toml]);
    let n = flips(&err);
    let closing: usize = err
        .split_once(" triangle flips (")
        .and_then(|(_, rest)| rest.split(' ').next())
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("no split in: {err}"));
    assert!(n > 0 && closing == n, "{err}");
    assert!(
        err.contains("in triangles that close the mouth or the eyes)"),
        "{err}"
    );

    let fdt = dir.path().join("face.fdt");
    bin()
        .args([obj, toml, "-q", "-o"])
        .arg(&fdt)
        .assert()
        .success();
    let err = play(&[fdt.to_str().unwrap(), obj]);
    assert_eq!(flips(&err), n, "{err}");
    assert!(!err.contains("close the mouth"), "{err}");
}
