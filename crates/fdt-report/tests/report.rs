//! The report on the small test head: the JSON reads back, the report does not depend on the
//! thread count, the gate follows the levels, every rule of the gate fires at its threshold
//! and not below it, and the pictures show the regions.

use fdt_diag::SourceMap;
use fdt_model::{CompileOptions, Compiled};
use fdt_report::gate::{Gate, findings};
use fdt_report::*;
use fdt_semantics::FaceModel;
use proptest::prelude::*;
use std::path::PathBuf;
use std::sync::OnceLock;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn small_head() -> &'static (FaceModel, Compiled) {
    static M: OnceLock<(FaceModel, Compiled)> = OnceLock::new();
    M.get_or_init(|| {
        let mut sources = SourceMap::new();
        let (scene, _) =
            fdt_scene::load::load(&repo().join("tests/heads/small-head.wrl"), &mut sources)
                .expect("the small head loads");
        let (sem, _) = fdt_semantics::load_semantics(
            &repo().join("tests/heads/small-head.toml"),
            &mut sources,
        )
        .expect("its semantics load");
        let (model, _) = fdt_semantics::resolve(scene, &sem, &sources).expect("resolves");
        let compiled = fdt_model::compile(&model, &CompileOptions::default());
        (model, compiled)
    })
}

fn small_report() -> &'static Report {
    static R: OnceLock<Report> = OnceLock::new();
    R.get_or_init(|| {
        let (m, c) = small_head();
        collect(m, c, &Gate::default())
    })
}

#[test]
fn every_low_level_fap_and_every_viseme_and_expression_is_listed() {
    let r = small_report();
    assert_eq!(r.schema, SCHEMA);
    let faps: Vec<u8> = r.faps.iter().map(|f| f.fap).collect();
    assert_eq!(faps, (3..=68).collect::<Vec<u8>>());
    assert_eq!(r.high_level.len(), 14 + 6);
    for f in &r.faps {
        if f.implemented {
            assert!(!f.objects.is_empty(), "FAP {} acts on nothing", f.fap);
            assert!(f.peak_displacement > 0.0, "FAP {} moves nothing", f.fap);
        } else {
            assert!(!f.reason.is_empty(), "FAP {} has no reason", f.fap);
        }
        let skin_kind = matches!(f.kind.as_deref(), Some("slide" | "translate" | "rotate"));
        if f.implemented && skin_kind {
            assert!(f.region_vertices > 0);
            assert!(f.intervals >= 1);
            assert!(f.checks.flips.is_some() && f.checks.fp_accuracy.is_some());
            assert_eq!(
                f.checks.surface_departure.is_some(),
                f.kind.as_deref() == Some("slide")
            );
        }
    }
    // Lip FAPs are checked against the other lip.
    let leak = |n: u8| {
        r.faps[usize::from(n) - 3]
            .checks
            .leakage
            .as_ref()
            .map(|l| l.opening.clone())
    };
    // (Which of them the modelers implement on this head may change; each implemented one is
    // checked against the right side, and both sides occur.)
    let mut sides = std::collections::BTreeSet::new();
    for (faps, other) in [
        (&[3u8, 5, 10, 11, 52, 57, 58][..], "mouth: upper inner lip"),
        (&[4u8, 8, 9, 17, 51, 55, 56][..], "mouth: lower inner lip"),
    ] {
        for &n in faps
            .iter()
            .filter(|&&n| r.faps[usize::from(n) - 3].implemented)
        {
            assert_eq!(leak(n).as_deref(), Some(other), "FAP {n}");
            sides.insert(other);
        }
    }
    assert_eq!(sides.len(), 2);
    // Mirror partners are found by name.
    assert_eq!(
        r.faps[6 - 3].checks.mirror.map(|m| m.partner),
        Some(7),
        "stretch_l_cornerlip mirrors stretch_r_cornerlip"
    );
    assert_eq!(
        r.model
            .fapu
            .iter()
            .map(|f| f.name.as_str())
            .collect::<Vec<_>>(),
        ["IRISD0", "ES0", "ENS0", "MNS0", "MW0", "AU"]
    );
    assert!(r.model.feature_points.missing.is_empty());
    assert!(r.model.unmoved.count < r.model.unmoved.skin_vertices);
}

#[test]
fn the_json_reads_back_and_other_schemas_are_refused() {
    let r = small_report();
    let text = to_json(r);
    let back = from_json(&text).expect("reads back");
    assert_eq!(back.findings, r.findings);
    assert_eq!(back.summary, r.summary);
    assert_eq!(back.faps.len(), r.faps.len());
    assert_eq!(back.model.feature_points, r.model.feature_points);
    let other = text.replacen(SCHEMA, "fdt-build-report/999", 1);
    assert!(
        from_json(&other)
            .unwrap_err()
            .contains("fdt-build-report/999")
    );
    assert!(from_json("{}").is_err());
}

#[test]
fn the_report_does_not_depend_on_the_thread_count() {
    let (m, c) = small_head();
    let run = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| to_json(&collect(m, c, &Gate::default())))
    };
    assert_eq!(run(1), run(3));
}

#[test]
fn regrading_follows_the_levels() {
    let mut r = small_report().clone();
    let mut g = Gate::default();
    for (name, _, _) in fdt_report::gate::CHECKS {
        g.set_level(name, Severity::Note).unwrap();
    }
    regrade(&mut r, &g);
    assert_eq!(r.summary.errors + r.summary.warnings, 0);
    assert!(!g.fails(&r));
    let mut g = Gate::default();
    g.set_level("not-implemented", Severity::Warning).unwrap();
    regrade(&mut r, &g);
    let unimplemented = r.faps.iter().filter(|f| !f.implemented).count();
    assert!(unimplemented > 0, "the small head has no ears");
    assert!(r.summary.warnings >= unimplemented);
    g.set_level("warnings", Severity::Error).unwrap();
    assert!(g.fails(&r));
}

/// A one-FAP report with the given checks, for the rules.
fn synthetic(checks: Checks) -> Report {
    let mut r = small_report().clone();
    r.faps.truncate(1);
    r.high_level.clear();
    r.model.feature_points.missing.clear();
    r.faps[0].implemented = true;
    r.faps[0].range = Some([-100, 200]);
    r.faps[0].checks = checks;
    r
}

fn fired(checks: Checks) -> Vec<(String, Severity)> {
    findings(&synthetic(checks), &Gate::default())
        .into_iter()
        .map(|f| (f.check, f.severity))
        .collect()
}

#[test]
fn each_rule_fires_above_its_threshold_and_not_at_it() {
    let t = Thresholds::default();
    let acc = |d, a, s| FpAccuracy {
        driven_error: d,
        off_axis: a,
        off_surface: s,
    };
    let at = Checks {
        fp_accuracy: Some(acc(t.fp_error, t.fp_error, t.fp_surface)),
        locality: Some(VertexCheck {
            count: 0,
            examples: vec![],
        }),
        flips: Some(Flips {
            low: 0,
            high: 0,
            least_orientation: Some(0.5),
        }),
        surface_departure: Some(t.surface_departure),
        leakage: Some(Leakage {
            opening: "mouth: upper inner lip".into(),
            vertices: VertexCheck {
                count: 0,
                examples: vec![],
            },
        }),
        mirror: Some(Mirror {
            partner: 4,
            error: Some(t.mirror_error),
        }),
        reach: None,
        departed: None,
    };
    assert!(fired(at.clone()).is_empty(), "{:?}", fired(at));
    let e = Severity::Error;
    let w = Severity::Warning;
    let cases: Vec<(Checks, &str, Severity)> = vec![
        (
            Checks {
                fp_accuracy: Some(acc(0.02, 0.0, 0.0)),
                ..Checks::default()
            },
            "fp-accuracy",
            e,
        ),
        (
            Checks {
                fp_accuracy: Some(acc(0.0, 0.02, 0.0)),
                ..Checks::default()
            },
            "fp-accuracy",
            e,
        ),
        (
            Checks {
                fp_accuracy: Some(acc(0.0, 0.0, 0.02)),
                ..Checks::default()
            },
            "fp-surface",
            w,
        ),
        (
            Checks {
                locality: Some(VertexCheck {
                    count: 1,
                    examples: vec!["Skin:1".into()],
                }),
                ..Checks::default()
            },
            "locality",
            e,
        ),
        (
            Checks {
                flips: Some(Flips {
                    low: 0,
                    high: 1,
                    least_orientation: Some(-0.2),
                }),
                ..Checks::default()
            },
            "flips",
            w,
        ),
        (
            Checks {
                surface_departure: Some(0.5),
                ..Checks::default()
            },
            "surface-departure",
            w,
        ),
        (
            Checks {
                leakage: Some(Leakage {
                    opening: "mouth: upper inner lip".into(),
                    vertices: VertexCheck {
                        count: 2,
                        examples: vec!["Skin:1".into(), "Skin:2".into()],
                    },
                }),
                ..Checks::default()
            },
            "leakage",
            e,
        ),
        (
            Checks {
                mirror: Some(Mirror {
                    partner: 4,
                    error: Some(0.3),
                }),
                ..Checks::default()
            },
            "mirror",
            w,
        ),
        (
            Checks {
                reach: Some([-400, 1080]),
                ..Checks::default()
            },
            "fp-reach",
            w,
        ),
    ];
    for (c, name, sev) in cases {
        assert_eq!(fired(c), vec![(name.to_string(), sev)], "{name}");
    }
    // A mirror pair is reported once, by its lower FAP; no symmetric mesh is no finding.
    let mut r = synthetic(Checks {
        mirror: Some(Mirror {
            partner: 2,
            error: Some(0.3),
        }),
        ..Checks::default()
    });
    assert!(findings(&r, &Gate::default()).is_empty());
    r.faps[0].checks.mirror = Some(Mirror {
        partner: 9,
        error: None,
    });
    assert!(findings(&r, &Gate::default()).is_empty());
    // Missing FPs and high-level flips.
    r.model.feature_points.missing = vec!["11.1".into()];
    r.high_level = small_report().high_level.clone();
    for h in &mut r.high_level {
        h.flips = 0;
    }
    r.high_level[0].flips = 3;
    let f: Vec<String> = findings(&r, &Gate::default())
        .into_iter()
        .map(|f| f.check)
        .collect();
    assert_eq!(f, ["missing-fp", "high-level-flips"]);
}

#[test]
fn the_pictures_show_each_region_in_colour() {
    let (m, c) = small_head();
    let p = pictures::draw(m, c, &pictures::PictureOptions::default());
    let r = small_report();
    for f in r.faps.iter().filter(|f| f.implemented) {
        let (front, side) = p
            .faps
            .get(&f.fap)
            .unwrap_or_else(|| panic!("FAP {} has no picture", f.fap));
        assert!(front.bytes.starts_with(b"\x89PNG") && side.bytes.starts_with(b"\x89PNG"));
    }
    // The jaw's tile has strongly coloured pixels (the weight ramp), the neutral face none.
    let decode = |png: &pictures::Png| -> Vec<u8> {
        let mut r = png::Decoder::new(std::io::Cursor::new(&png.bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        buf
    };
    let saturated = |px: &[u8]| {
        px.chunks(3)
            .filter(|c| {
                let (lo, hi) = (c.iter().min().unwrap(), c.iter().max().unwrap());
                hi - lo > 90
            })
            .count()
    };
    let jaw = decode(&p.faps[&3].0);
    let neutral = decode(&p.neutral.as_ref().unwrap().0);
    assert!(saturated(&jaw) > 50, "the jaw region is coloured");
    assert_eq!(saturated(&neutral), 0, "the neutral face is grey");
    assert_eq!(p.high_level.len(), 20);
    assert_eq!(p.markers.len(), m.feature_points.len());
    let page = html::render(r, &p);
    assert!(page.contains("id=\"fap-3\"") && page.contains("id=\"hl-2-1\""));
}

proptest! {
    #[test]
    fn escaped_text_has_no_markup(s in ".*") {
        let e = html::escape(&s);
        prop_assert!(!e.contains(['<', '>', '"', '\'']));
    }
}

/// The small head's upper lids sit near the top of their eyeballs: opening them (FAP 19/20 < 0)
/// reaches the top of the arc at F = −488, where the lid stops. The report says so and judges
/// the FP where the lid can follow, so the small head's report passes.
#[test]
fn a_lid_that_reaches_the_top_of_its_eyeball_is_judged_where_it_can_follow() {
    let r = small_report();
    for n in [19u8, 20] {
        let f = &r.faps[usize::from(n) - 3];
        let reach = f
            .checks
            .reach
            .unwrap_or_else(|| panic!("FAP {n}: no reach"));
        let range = f.range.unwrap();
        assert_eq!(
            reach[1], range[1],
            "FAP {n}: closing is reachable to the end"
        );
        assert!(
            reach[0] > range[0] && reach[0] < -300,
            "FAP {n}: opening stops part way: {reach:?}"
        );
        let acc = f.checks.fp_accuracy.unwrap();
        assert!(acc.driven_error < 0.01, "FAP {n}: {acc:?}");
    }
    // The lower lids and the jaw follow over their whole range.
    for n in [3u8, 21, 22] {
        assert_eq!(r.faps[usize::from(n) - 3].checks.reach, None, "FAP {n}");
    }
    let found: Vec<(String, Option<u8>, Severity)> = r
        .findings
        .iter()
        .filter(|f| f.check.starts_with("fp-"))
        .map(|f| (f.check.clone(), f.fap, f.severity))
        .collect();
    assert_eq!(
        found,
        [
            ("fp-reach".to_string(), Some(19), Severity::Warning),
            ("fp-reach".to_string(), Some(20), Severity::Warning)
        ]
    );
    assert!(
        r.findings.iter().all(|f| f.severity != Severity::Error),
        "the small head's report passes: {:?}",
        r.findings
    );
}

/// The departure check names the vertices that leave the surface: how many are over the limit
/// and the worst, first, with its value; a vertex on the mesh's open border is said to be.
#[test]
fn the_departure_check_counts_and_names_the_vertices_over_its_limit() {
    let r = small_report();
    let mut slides = 0;
    for f in r
        .faps
        .iter()
        .filter(|f| f.implemented && f.kind.as_deref() == Some("slide"))
    {
        let (Some(worst), Some(d)) = (f.checks.surface_departure, &f.checks.departed) else {
            panic!("FAP {}: a slide has both departure fields", f.fap);
        };
        slides += 1;
        assert_eq!(d.limit, r.thresholds.surface_departure);
        assert_eq!(d.over == 0, worst <= d.limit, "FAP {}: {d:?}", f.fap);
        assert!(d.worst.len() == d.over.min(10), "FAP {}: {d:?}", f.fap);
        if let Some(first) = d.worst.first() {
            assert_eq!(first.departure, worst, "FAP {}", f.fap);
        }
        assert!(
            d.worst.windows(2).all(|w| w[0].departure >= w[1].departure),
            "FAP {}: worst first: {d:?}",
            f.fap
        );
    }
    assert!(slides > 10);
    let c = Checks {
        surface_departure: Some(0.5),
        departed: Some(Departed {
            limit: 0.01,
            over: 3,
            worst: vec![DepartedVertex {
                vertex: "Skin:5".into(),
                departure: 0.5,
                on_border: true,
                off_skin: None,
                feature_point: false,
            }],
        }),
        ..Checks::default()
    };
    let f = findings(&synthetic(c), &Gate::default());
    assert_eq!(f.len(), 1);
    assert!(
        f[0].message.ends_with(
            "; 3 vertices by more than 1.0 %, the worst Skin:5 (on the mesh's open border)"
        ),
        "{}",
        f[0].message
    );
    // What the guards made the worst vertex do, from the provenance, and the FP named as such.
    for (off_skin, feature_point, words) in [
        (
            Some(fdt_model::OffSkin::FollowsDepth),
            false,
            " (on the mesh's open border; it follows the FP's depth by its weight)",
        ),
        (None, true, " (the FAP's FP; on the mesh's open border)"),
    ] {
        let c = Checks {
            surface_departure: Some(0.5),
            departed: Some(Departed {
                limit: 0.01,
                over: 1,
                worst: vec![DepartedVertex {
                    vertex: "Skin:5".into(),
                    departure: 0.5,
                    on_border: true,
                    off_skin,
                    feature_point,
                }],
            }),
            ..Checks::default()
        };
        let f = findings(&synthetic(c), &Gate::default());
        assert!(
            f[0].message.ends_with(&format!(
                "1 vertex by more than 1.0 %, the worst Skin:5{words}"
            )),
            "{}",
            f[0].message
        );
    }
}

/// The flips check also says how close a FAP comes to folding: the least orientation of a moved
/// skin triangle is below 0 exactly where a triangle turns over, and every FAP that moves skin
/// has one.
#[test]
fn the_least_orientation_is_below_zero_exactly_where_a_triangle_turns_over() {
    let r = small_report();
    let mut seen = 0;
    for f in r.faps.iter().filter(|f| f.implemented) {
        let Some(fl) = f.checks.flips else { continue };
        if matches!(f.kind.as_deref(), Some("slide" | "translate" | "rotate")) {
            let o = fl
                .least_orientation
                .unwrap_or_else(|| panic!("FAP {}: no least orientation", f.fap));
            assert_eq!(o < 0.0, fl.low + fl.high > 0, "FAP {}: {fl:?}", f.fap);
            assert!(o.is_finite() && o < 1.5, "FAP {}: {o}", f.fap);
            seen += 1;
        }
    }
    assert!(seen > 30, "{seen}");
    // The small head's lip corners squash a triangle to about a third of its orientation.
    let corner = r.faps[6 - 3]
        .checks
        .flips
        .unwrap()
        .least_orientation
        .unwrap();
    assert!(corner > 0.2 && corner < 0.5, "{corner}");
}
