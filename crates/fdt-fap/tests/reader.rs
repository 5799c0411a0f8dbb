//! Reader, writer and decoder tests: the real XFACE streams, both mask dialects, comments,
//! the FAP 1 and FAP 2 fields, every error kind (snapshots of the rendered diagnostics) and a
//! write/read round trip.

use fdt_diag::SourceMap;
use fdt_fap::{ExpressionFields, FapFrame, FapStream, VisemeFields, read, write};
use proptest::prelude::*;

fn repo_file(rel: &str) -> String {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Parses `text` as `name`; returns the stream and the rendered warnings, or the rendered errors.
fn parse(name: &str, text: &str) -> Result<(FapStream, String), String> {
    let mut sources = SourceMap::new();
    let file = sources.add(name, text);
    match read(sources.text(file), file) {
        Ok((s, w)) => Ok((s, sources.render_all(&w))),
        Err(e) => Err(sources.render_all(&e)),
    }
}

fn mask_line(faps: &[usize], len: usize) -> String {
    (1..=len)
        .map(|i| if faps.contains(&i) { "1" } else { "0" })
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn xface_streams_read_completely() {
    for (name, frames) in [("joy", 108), ("anger", 108), ("fear", 107)] {
        let text = repo_file(&format!("tests/fap/xface/{name}.fap"));
        let (s, warnings) = parse(name, &text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(warnings, "", "{name}");
        assert_eq!(s.header.version, "2.1");
        assert_eq!(s.header.fps, 25.0);
        assert_eq!(s.frames.len(), frames, "{name}");
        assert_eq!(s.header.frame_count, frames);
        for (i, f) in s.frames.iter().enumerate() {
            assert_eq!(f.index, i as u64);
        }
    }
}

#[test]
fn xface_joy_values_match_the_file() {
    let text = repo_file("tests/fap/xface/joy.fap");
    let (s, _) = parse("joy", &text).unwrap();
    // Frame 1 of joy.fap: FAPs 3..=26, 39..=42, 48..=60, 63; data `1 0 8 10 1 1 8 8 …`.
    let f = &s.frames[1];
    assert_eq!(f.get(3), Some(0.0));
    assert_eq!(f.get(4), Some(8.0));
    assert_eq!(f.get(5), Some(10.0));
    assert_eq!(f.get(27), None);
    assert_eq!(f.sent_count(), 42);
    // The writer reproduces the reader's view of the file.
    let (again, _) = parse("joy2", &write(&s)).unwrap();
    assert_eq!(again, s);
}

#[test]
fn comments_and_blank_lines_are_skipped() {
    let text = format!(
        "# made by hand\n\n2.1 comments 25 1\n  # a comment between header and frame\n{}\n\n# before the data\n0 7\n# trailing\n",
        mask_line(&[3], 68)
    );
    let (s, w) = parse("c.fap", &text).unwrap();
    assert_eq!(w, "");
    assert_eq!(s.frames[0].get(3), Some(7.0));
}

#[test]
fn crlf_line_ends_are_accepted() {
    let text = format!("2.0 crlf 30 1\r\n{}\r\n0 -12.5\r\n", mask_line(&[19], 68));
    let (s, _) = parse("crlf.fap", &text).unwrap();
    assert_eq!(s.frames[0].get(19), Some(-12.5));
    assert_eq!(s.header.fps, 30.0);
}

#[test]
fn greta_69_value_masks_read_with_a_warning() {
    let text = format!(
        "2.1 greta 25 2\n{m} 0\n0 100 200\n{m} 1\n1 110 210\n",
        m = mask_line(&[19, 20], 68)
    );
    let (s, w) = parse("greta.fap", &text).unwrap();
    assert_eq!(s.frames[1].get(19), Some(110.0));
    assert_eq!(s.frames[1].get(20), Some(210.0));
    assert!(w.contains("GRETA"), "{w}");
    insta::assert_snapshot!("greta_warning", w);
}

#[test]
fn fap1_and_fap2_take_4_and_6_values() {
    let text = format!(
        "2.1 high 25 1\n{}\n0 3 7 40 0 1 50 4 13 0 0 -80\n",
        mask_line(&[1, 2, 3], 68)
    );
    let (s, _) = parse("high.fap", &text).unwrap();
    let f = &s.frames[0];
    assert_eq!(
        f.viseme,
        Some(VisemeFields {
            select1: 3,
            select2: 7,
            blend: 40.0,
            def: 0
        })
    );
    assert_eq!(
        f.expression,
        Some(ExpressionFields {
            select1: 1,
            intensity1: 50.0,
            select2: 4,
            intensity2: 13.0,
            init_face: 0,
            def: 0
        })
    );
    assert_eq!(f.get(3), Some(-80.0));
    let v = s.fap_values();
    assert_eq!(
        v[0].viseme.map(|b| (b.select1, b.select2, b.blend)),
        Some((3, 7, 40.0))
    );
    assert_eq!(v[0].amplitude(2, 1), Some(50.0));
    assert_eq!(v[0].amplitude(2, 4), Some(13.0));
    assert_eq!(v[0].amplitude(1, 7), Some(23.0));
}

#[test]
fn missing_faps_hold_their_last_value() {
    let text = format!(
        "2.1 hold 25 3\n{}\n0 1 10 0 0 0 0 100\n{}\n1 200\n{}\n2\n",
        mask_line(&[2, 3], 68),
        mask_line(&[19], 68),
        mask_line(&[], 68),
    );
    let (s, _) = parse("hold.fap", &text).unwrap();
    let v = s.fap_values();
    assert_eq!(v[0].get(19), None, "not sent yet");
    assert_eq!((v[1].get(3), v[1].get(19)), (Some(100.0), Some(200.0)));
    assert_eq!((v[2].get(3), v[2].get(19)), (Some(100.0), Some(200.0)));
    assert_eq!(v[2].amplitude(2, 1), Some(10.0), "expression held");
    assert_eq!(s.frame_values(2), Some(v[2].clone()));
    assert_eq!(s.frame_values(3), None);
}

/// Every error kind, rendered as a person sees it.
#[test]
fn broken_streams_give_clear_errors() {
    let m3 = mask_line(&[3], 68);
    let cases: Vec<(&str, String)> = vec![
        ("empty", "# only a comment\n".into()),
        ("short_header", format!("2.1 25 1\n{m3}\n0 1\n")),
        ("bad_fps", format!("2.1 x fast 1\n{m3}\n0 1\n")),
        ("zero_fps", format!("2.1 x 0 1\n{m3}\n0 1\n")),
        ("bad_frame_count", format!("2.1 x 25 one\n{m3}\n0 1\n")),
        ("short_mask", "2.1 x 25 1\n0 0 1 0\n0 1\n".into()),
        ("long_mask", format!("2.1 x 25 1\n{m3} 0 1\n0 1\n")),
        (
            "bad_mask_value",
            format!("2.1 x 25 1\n{}\n0 1\n", m3.replacen("1", "2", 1)),
        ),
        (
            "short_data",
            format!("2.1 x 25 1\n{}\n0 1\n", mask_line(&[3, 4, 5], 68)),
        ),
        ("long_data", format!("2.1 x 25 1\n{m3}\n0 1 2 3\n")),
        (
            "fap1_short",
            format!("2.1 x 25 1\n{}\n0 3 7 40\n", mask_line(&[1], 68)),
        ),
        ("bad_number", format!("2.1 x 25 1\n{m3}\n0 1,5\n")),
        ("nan_value", format!("2.1 x 25 1\n{m3}\n0 NaN\n")),
        ("bad_frame_index", format!("2.1 x 25 1\n{m3}\n-1 5\n")),
        (
            "bad_viseme",
            format!("2.1 x 25 1\n{}\n0 15 0 63 0\n", mask_line(&[1], 68)),
        ),
        (
            "bad_expression",
            format!("2.1 x 25 1\n{}\n0 9 63 0 0 0 0\n", mask_line(&[2], 68)),
        ),
        ("missing_data", format!("2.1 x 25 1\n{m3}\n")),
        ("frame_count", format!("2.1 x 25 3\n{m3}\n0 1\n{m3}\n1 2\n")),
    ];
    for (name, text) in cases {
        let err = parse(&format!("{name}.fap"), &text).expect_err(name);
        assert!(err.contains("error"), "{name}: {err}");
        assert!(
            err.contains(&format!("{name}.fap:")),
            "{name} has a location: {err}"
        );
        insta::assert_snapshot!(name, err);
    }
}

#[test]
fn warnings_for_unknown_version_out_of_order_index_and_intensity() {
    let text = format!(
        "3.0 w 25 2\n{m}\n5 0 70 0 0 0 0\n{m}\n6 0 10 0 0 0 0\n",
        m = mask_line(&[2], 68)
    );
    let (s, w) = parse("warn.fap", &text).unwrap();
    assert_eq!(s.frames.len(), 2);
    insta::assert_snapshot!("warnings", w);
}

#[test]
fn errors_stop_after_twenty() {
    let mut text = String::from("2.1 many 25 40\n");
    for i in 0..40 {
        text.push_str(&format!("{}\n{i} x\n", mask_line(&[3], 68)));
    }
    let mut sources = SourceMap::new();
    let file = sources.add("many.fap", text);
    let errs = read(sources.text(file), file).unwrap_err();
    assert_eq!(errs.error_count(), 20);
}

fn arb_frame() -> impl Strategy<Value = FapFrame> {
    (
        proptest::collection::vec(proptest::option::of(-2000i32..2000), 66),
        proptest::option::of((0u8..=14, 0u8..=14, 0u8..=63)),
        proptest::option::of((0u8..=6, 0u8..=63, 0u8..=6, 0u8..=63)),
        -1000.0f64..1000.0,
    )
        .prop_map(|(low, vis, expr, frac)| {
            let mut f = FapFrame::empty(0);
            for (i, v) in low.iter().enumerate() {
                if let Some(v) = v {
                    // Mix whole and fractional values: both must round-trip exactly.
                    let v = if i % 7 == 0 {
                        f64::from(*v) + frac.fract()
                    } else {
                        f64::from(*v)
                    };
                    f.set(i as u8 + 3, v);
                }
            }
            if let Some((a, b, c)) = vis {
                f.set_viseme(VisemeFields {
                    select1: a,
                    select2: b,
                    blend: f64::from(c),
                    def: 0,
                });
            }
            if let Some((a, b, c, d)) = expr {
                f.set_expression(ExpressionFields {
                    select1: a,
                    intensity1: f64::from(b),
                    select2: c,
                    intensity2: f64::from(d),
                    init_face: 0,
                    def: 1,
                });
            }
            f
        })
}

proptest! {
    #[test]
    fn write_then_read_is_the_identity(frames in proptest::collection::vec(arb_frame(), 0..6), fps in 1u32..120) {
        let mut s = FapStream::new("prop stream", f64::from(fps));
        for (i, mut f) in frames.into_iter().enumerate() {
            f.index = i as u64;
            s.push(f);
        }
        let text = write(&s);
        let (back, w) = parse("prop.fap", &text).map_err(TestCaseError::fail)?;
        prop_assert_eq!(w, "");
        prop_assert_eq!(back, s);
    }

    #[test]
    fn reader_never_panics(text in "[0-9 .#a-z\\-\n]{0,400}") {
        let _ = parse("fuzz.fap", &text);
    }
}
