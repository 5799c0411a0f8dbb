//! Property tests: no input makes the parser or resolver panic, and labels round-trip.

mod common;

use fdt_diag::SourceMap;
use fdt_semantics::{FpId, parse_feature_point_list, parse_semantics, resolve};
use proptest::prelude::*;

const PIECES: &[&str] = &[
    "[model]\n",
    "name = \"m\"\n",
    "[objects]\n",
    "skin = \"face\"\n",
    "left_eye = \"LeftEye\"\n",
    "[feature_points]\n",
    "\"2.1\" = { object = \"face\", vertex = 0 }\n",
    "\"3.5\" = { object = \"face\", vertex = 4294967295 }\n",
    "\"3.6\" = { point = [1, 2, 3] }\n",
    "\"9.15\" = { object = \"LeftEye\", centroid = [0, 1, 2] }\n",
    "[absent]\n",
    "\"2.1\" = \"x\"\n",
    "[frame]\n",
    "x = [1, 0, 0]\n",
    "y = [0, 0, 0]\n",
    "[fapu]\n",
    "ES0 = 1e308\n",
    "MW0 = nan\n",
    "[faps.3]\n",
    "range = [0, 9]\n",
    "[objects.extra]\n",
    "hair = \"x\"\n",
    "= =\n",
    "\"\n",
    "[[model]]\n",
    "feature_points = 3\n",
    "\"11.6\" = { object = \"Teeth\", vertex = -3 }\n",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        let mut sources = SourceMap::new();
        let _ = parse_semantics("x.toml", &text, &mut sources);
        let _ = parse_feature_point_list("x.tsv", &text, &mut sources);
    }

    #[test]
    fn plausible_documents_never_panic(parts in proptest::collection::vec(0..PIECES.len(), 0..24)) {
        let text: String = parts.iter().map(|&i| PIECES[i]).collect();
        let mut sources = SourceMap::new();
        match parse_semantics("x.toml", &text, &mut sources) {
            Ok((sem, _)) => {
                let r = resolve(common::head(), &sem, &sources);
                if let Err(d) = &r {
                    prop_assert!(d.has_errors());
                    let _ = sources.render_all(d);
                }
            }
            Err(d) => {
                prop_assert!(d.has_errors());
                let _ = sources.render_all(&d);
            }
        }
    }

    #[test]
    fn fp_labels_round_trip(g in 0u8..=255, i in 0u8..=255) {
        let id = FpId::new(g, i);
        prop_assert_eq!(id.to_string().parse::<FpId>(), Ok(id));
    }
}
