//! The shipped MPEG-4 tables parse, are complete and agree with each other.

use fdt_semantics::standard::{Axis, Direction, parse_standard, standard};
use fdt_semantics::{FapuKind, FpId};

#[test]
fn tables_parse_and_have_every_entry() {
    let s = parse_standard().expect("the shipped tables parse");
    assert_eq!(s.faps.len(), 68);
    assert_eq!(s.feature_points.len(), 84);
    assert_eq!(s.visemes.len(), 15, "visemes 0..=14");
    assert_eq!(s.expressions.len(), 7, "expressions 0..=6");
    assert_eq!(s.fapu.len(), 5);
    assert_eq!(s.au, 1e-5);
    for (i, f) in s.faps.iter().enumerate() {
        assert_eq!(usize::from(f.number), i + 1);
    }
}

#[test]
fn feature_point_groups_have_the_standard_counts() {
    let s = standard();
    let counts: Vec<usize> = (2..=11u8)
        .map(|g| s.feature_points.keys().filter(|k| k.group == g).count())
        .collect();
    assert_eq!(counts, [14, 14, 6, 4, 4, 1, 10, 15, 10, 6]);
    for (id, fp) in &s.feature_points {
        assert_eq!(id.group, fp.group, "{id}");
        assert_eq!(*id, fp.id);
    }
}

#[test]
fn fap_and_feature_point_cross_references_agree() {
    let s = standard();
    for f in &s.faps {
        for fp in &f.fps {
            let def = s
                .fp(*fp)
                .unwrap_or_else(|| panic!("FAP {} names unknown {fp}", f.number));
            assert!(
                def.affected_by.contains(&f.number),
                "{fp} does not list FAP {}",
                f.number
            );
        }
    }
    for (id, fp) in &s.feature_points {
        for n in &fp.affected_by {
            let f = s.fap(*n).unwrap();
            assert!(f.fps.contains(id), "FAP {n} does not name {id}");
        }
    }
    for d in &s.fapu {
        for fp in &d.fps {
            let def = s.fp(*fp).unwrap();
            assert!(
                def.used_for_fapu.contains(&d.kind),
                "{fp} not marked for {}",
                d.name
            );
        }
    }
}

#[test]
fn fap_columns_match_notes() {
    let s = standard();
    // Unidirectional: 3, 14, 41, 42, 47.
    let uni: Vec<u8> = s
        .faps
        .iter()
        .filter(|f| !f.is_high_level() && !f.bidirectional)
        .map(|f| f.number)
        .collect();
    assert_eq!(uni, [3, 14, 41, 42, 47]);
    for f in &s.faps {
        if !f.bidirectional && !f.is_high_level() {
            assert_eq!(f.range.0, 0, "FAP {} is unidirectional", f.number);
        }
        assert!(f.range.0 < f.range.1);
    }
    // The six BIFS field names that differ.
    let differ: Vec<u8> = s
        .faps
        .iter()
        .filter(|f| f.bifs_field != f.name)
        .map(|f| f.number)
        .collect();
    assert_eq!(differ, [6, 7, 10, 11, 53, 54]);
    assert_eq!(s.fap(6).unwrap().bifs_field, "stretch_l_corner");
    assert_eq!(s.fap(53).unwrap().bifs_field, "stretch_l_cornerlip");
    // Directions.
    let dir = |n| s.fap(n).unwrap().direction;
    assert_eq!(
        dir(3),
        Direction::Along {
            axis: Axis::Y,
            sign: -1
        }
    );
    assert_eq!(
        dir(6),
        Direction::Along {
            axis: Axis::X,
            sign: 1
        }
    );
    assert_eq!(
        dir(7),
        Direction::Along {
            axis: Axis::X,
            sign: -1
        }
    );
    assert_eq!(
        dir(14),
        Direction::Along {
            axis: Axis::Z,
            sign: 1
        }
    );
    assert_eq!(dir(29), Direction::Growing);
    assert_eq!(dir(47), Direction::ConcaveUpward);
    assert_eq!(dir(1), Direction::None);
    // FAPU and quantiser steps.
    assert_eq!(s.fap(19).unwrap().fapu, Some(FapuKind::Irisd));
    assert_eq!(s.fap(48).unwrap().fapu, Some(FapuKind::Au));
    assert_eq!(s.fap(1).unwrap().fapu, None);
    assert_eq!(s.fap(47).unwrap().quant_step, 512);
    assert_eq!(s.fap(23).unwrap().quant_step, 128);
    assert_eq!(s.fap(48).unwrap().quant_step, 170);
    assert_eq!(s.fap(47).unwrap().fps, [FpId::new(6, 3), FpId::new(6, 4)]);
    assert!(s.fap(23).unwrap().fp_reference_only);
    assert!(!s.fap(19).unwrap().fp_reference_only);
    // Every direction word round-trips.
    for f in &s.faps {
        assert_eq!(Direction::from_word(f.direction.word()), Some(f.direction));
    }
}

#[test]
fn visemes_and_expressions_use_low_level_faps_within_range() {
    let s = standard();
    for h in s.visemes.iter().chain(&s.expressions) {
        let mut last = 0;
        for &(n, amp) in &h.faps {
            assert!(n > last, "{}: FAPs sorted and unique", h.name);
            last = n;
            let f = s.fap(n).unwrap();
            assert!(!f.is_high_level(), "{} uses high-level FAP {n}", h.name);
            assert!(
                amp >= f.range.0 && amp <= f.range.1 && amp != 0,
                "{}: {} = {amp} outside {:?}",
                h.name,
                f.name,
                f.range
            );
        }
        assert_eq!(h.faps.is_empty(), h.number == 0, "{}", h.name);
    }
    assert_eq!(s.viseme(1).unwrap().phonemes, ["p", "b", "m"]);
    assert_eq!(s.viseme(10).unwrap().name, "A:");
    assert_eq!(s.expression(1).unwrap().name, "joy");
    assert_eq!(s.expression(6).unwrap().name, "surprise");
    // Joy pulls both corners back and up; sadness raises the inner brows.
    let amp = |h: &fdt_semantics::standard::HighLevelDef, n: u8| {
        h.faps.iter().find(|(m, _)| *m == n).map(|(_, a)| *a)
    };
    let joy = s.expression(1).unwrap();
    assert!(amp(joy, 6).unwrap() > 0 && amp(joy, 7).unwrap() > 0);
    assert!(amp(joy, 12).unwrap() > 0 && amp(joy, 13).unwrap() > 0);
    let sad = s.expression(2).unwrap();
    assert!(amp(sad, 31).unwrap() > 0 && amp(sad, 32).unwrap() > 0);
    // The open vowel opens the jaw the most.
    let jaw_max = s
        .visemes
        .iter()
        .max_by_key(|v| amp(v, 3).unwrap_or(0))
        .unwrap();
    assert_eq!(jaw_max.number, 10);
    // Bilabials close the lips: the lower lip goes up, the upper down.
    let pbm = s.viseme(1).unwrap();
    assert!(amp(pbm, 4).unwrap() > 0 && amp(pbm, 5).unwrap() > 0);
}

#[test]
fn fapu_definitions_are_consistent() {
    let s = standard();
    for d in &s.fapu {
        let (lo, hi) = d.plausible_ratio;
        assert!(
            lo <= d.typical_ratio_to_es0 && d.typical_ratio_to_es0 <= hi,
            "{}",
            d.name
        );
    }
    assert_eq!(s.fapu_def(FapuKind::Es).unwrap().axis, Axis::X);
    assert_eq!(
        s.fapu_def(FapuKind::Mns).unwrap().fps,
        [FpId::new(9, 15), FpId::new(2, 2)]
    );
}
