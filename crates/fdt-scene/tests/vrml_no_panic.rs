//! No input makes the VRML front end panic: truncated and mutated corpus files, and token soup,
//! go through `parse` and `to_scene` (and the file reader for gzip damage).

mod common;

use fdt_diag::FileId;
use proptest::prelude::*;

fn corpus_texts() -> Vec<String> {
    let mut v: Vec<String> = common::files("valid")
        .into_iter()
        .chain(common::files("invalid"))
        .chain(common::files("mpeg4"))
        .filter_map(|p| {
            let bytes = std::fs::read(p).ok()?;
            fdt_scene::vrml::input::decode(&bytes).ok().map(|(t, _)| t)
        })
        .collect();
    v.sort();
    v
}

fn run(text: &str) {
    let (doc, diags) = fdt_scene::vrml::parse(text, FileId(0));
    let (scene, _) = fdt_scene::vrml::to_scene(&doc, text);
    // Spans stay inside the text.
    for d in diags.iter() {
        for l in &d.labels {
            assert!(l.span.end as usize <= text.len() && l.span.start <= l.span.end);
        }
    }
    for m in &scene.meshes {
        for t in &m.triangles {
            assert!(t.iter().all(|&i| (i as usize) < m.positions.len()));
        }
    }
    let _ = doc.reachable();
}

/// Pieces that make interesting VRML when glued together at random.
const TOKENS: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    "DEF",
    "USE",
    "A",
    "B",
    "PROTO",
    "EXTERNPROTO",
    "IS",
    "ROUTE",
    "TO",
    ".",
    "NULL",
    "TRUE",
    "FALSE",
    "field",
    "exposedField",
    "eventIn",
    "SFVec3f",
    "MFNode",
    "MFInt32",
    "Group",
    "Transform",
    "Shape",
    "IndexedFaceSet",
    "Coordinate",
    "point",
    "coordIndex",
    "children",
    "translation",
    "geometry",
    "coord",
    "Inline",
    "url",
    "Face",
    "fdp",
    "FDP",
    "faceSceneGraph",
    "Switch",
    "choice",
    "whichChoice",
    "Script",
    "0",
    "-1",
    "1.5e3",
    "0x1F",
    "\"s\"",
    "\"",
    "#c\n",
    ",",
    "1e999",
    "-",
    ".5",
    "Foo",
    "x",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn truncated_files(idx in 0usize..64, frac in 0.0f64..1.0) {
        let texts = corpus_texts();
        let t = &texts[idx % texts.len()];
        let mut cut = (t.len() as f64 * frac) as usize;
        while !t.is_char_boundary(cut) { cut -= 1; }
        run(&t[..cut]);
    }

    #[test]
    fn mutated_files(idx in 0usize..64, edits in proptest::collection::vec((0.0f64..1.0, any::<u8>(), 0u8..3), 1..12)) {
        let texts = corpus_texts();
        let mut bytes = texts[idx % texts.len()].clone().into_bytes();
        for (pos, b, op) in edits {
            if bytes.is_empty() { break; }
            let i = ((bytes.len() - 1) as f64 * pos) as usize;
            match op {
                0 => bytes[i] = b,
                1 => { bytes.remove(i); }
                _ => bytes.insert(i, b),
            }
        }
        run(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn token_soup(toks in proptest::collection::vec(0usize..TOKENS.len(), 0..200)) {
        let mut s = String::from("#VRML V2.0 utf8\n");
        for t in toks { s.push_str(TOKENS[t]); s.push(' '); }
        run(&s);
    }

    #[test]
    fn damaged_gzip_is_an_error(cut in 0usize..400, flip in any::<u8>()) {
        let mut bytes = std::fs::read(common::corpus("valid").join("compressed.wrl.gz")).unwrap();
        let c = cut.min(bytes.len());
        bytes.truncate(c.max(2));
        if let Some(b) = bytes.get_mut(c / 2 + 2) { *b ^= flip; }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.wrl.gz");
        std::fs::write(&p, &bytes).unwrap();
        let mut src = fdt_diag::SourceMap::new();
        let _ = fdt_scene::vrml::read(&p, &mut src);
    }
}
