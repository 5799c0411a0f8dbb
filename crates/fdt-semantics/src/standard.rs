//! The MPEG-4 standard tables as data: FAPs, feature points, FAPU, visemes, expressions.
//!
//! The tables live in `semantics/mpeg4/*.toml` (with their sources in that folder's README) and
//! are compiled into the binary with `include_str!`, so `fdt-build` is self-contained. They are
//! parsed once, on first use of [`standard()`].
//!
//! ```
//! use fdt_semantics::standard::{standard, Axis};
//! let std = standard();
//! let open_jaw = std.fap(3).unwrap();
//! assert_eq!(open_jaw.name, "open_jaw");
//! assert_eq!(open_jaw.direction.axis(), Some((Axis::Y, -1)));
//! assert_eq!(std.feature_points.len(), 84);
//! ```

use crate::model::{FapuKind, FpId};
use glam::DVec3;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::sync::OnceLock;

const FAPS_TOML: &str = include_str!("../../../semantics/mpeg4/faps.toml");
const FPS_TOML: &str = include_str!("../../../semantics/mpeg4/feature_points.toml");
const FAPU_TOML: &str = include_str!("../../../semantics/mpeg4/fapu.toml");
const VISEMES_TOML: &str = include_str!("../../../semantics/mpeg4/visemes.toml");
const EXPRESSIONS_TOML: &str = include_str!("../../../semantics/mpeg4/expressions.toml");

/// An axis of the face frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum Axis {
    /// The face's own left (the viewer's right).
    X,
    /// Up.
    Y,
    /// Forward, out of the face.
    Z,
}

impl Axis {
    /// The unit vector of this axis in face coordinates.
    pub fn unit(self) -> DVec3 {
        match self {
            Axis::X => DVec3::X,
            Axis::Y => DVec3::Y,
            Axis::Z => DVec3::Z,
        }
    }
}

/// The positive direction of a FAP, in the face frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Direction {
    /// A translation or rotation sense along an axis: `sign` is +1 or -1
    /// ("up" = +y, "down" = -y, "left" = +x, "right" = -x, "forward" = +z).
    ///
    /// For the rotations (eyeball and head) the word names where the front of the eyeball or
    /// head goes: head_pitch "down", head_yaw "left", head_roll "right".
    Along {
        /// The axis.
        axis: Axis,
        /// +1 or -1.
        sign: i8,
    },
    /// Pupil dilation: the pupil grows.
    Growing,
    /// Tongue roll: the tongue curls into a U shape, concave upward.
    ConcaveUpward,
    /// High-level FAPs (1 viseme, 2 expression) have no direction.
    None,
}

impl Direction {
    /// Parses the word of the standard's table.
    pub fn from_word(word: &str) -> Option<Direction> {
        let along = |axis, sign| Some(Direction::Along { axis, sign });
        match word {
            "up" => along(Axis::Y, 1),
            "down" => along(Axis::Y, -1),
            "left" => along(Axis::X, 1),
            "right" => along(Axis::X, -1),
            "forward" => along(Axis::Z, 1),
            "backward" => along(Axis::Z, -1),
            "growing" => Some(Direction::Growing),
            "concave upward" => Some(Direction::ConcaveUpward),
            "na" => Some(Direction::None),
            _ => None,
        }
    }

    /// The word of the standard's table ("down", "left", "growing", …; "na" for none).
    pub fn word(&self) -> &'static str {
        match *self {
            Direction::Along {
                axis: Axis::Y,
                sign,
            } if sign > 0 => "up",
            Direction::Along { axis: Axis::Y, .. } => "down",
            Direction::Along {
                axis: Axis::X,
                sign,
            } if sign > 0 => "left",
            Direction::Along { axis: Axis::X, .. } => "right",
            Direction::Along {
                axis: Axis::Z,
                sign,
            } if sign > 0 => "forward",
            Direction::Along { axis: Axis::Z, .. } => "backward",
            Direction::Growing => "growing",
            Direction::ConcaveUpward => "concave upward",
            Direction::None => "na",
        }
    }

    /// The axis and sign, for the directions along an axis.
    pub fn axis(&self) -> Option<(Axis, i8)> {
        match *self {
            Direction::Along { axis, sign } => Some((axis, sign)),
            _ => None,
        }
    }

    /// The positive direction as a unit vector in face coordinates, for directions along an axis.
    pub fn vector(&self) -> Option<DVec3> {
        self.axis().map(|(a, s)| a.unit() * f64::from(s))
    }
}

/// One facial animation parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct FapDef {
    /// 1..=68.
    pub number: u8,
    /// The 14496-2 name (`open_jaw`).
    pub name: String,
    /// What it does, as the standard's description column says.
    pub description: String,
    /// Its unit; `None` for the high-level FAPs 1 and 2.
    pub fapu: Option<FapuKind>,
    /// True when negative values are meaningful (B); false for unidirectional (U) FAPs.
    pub bidirectional: bool,
    /// The positive direction in the face frame.
    pub direction: Direction,
    /// The FAP group, 1..=10.
    pub group: u8,
    /// The feature point it moves (the first of [`FapDef::fps`]), if any.
    pub fp: Option<FpId>,
    /// Every feature point it moves (tongue_roll moves 6.3 and 6.4).
    pub fps: Vec<FpId>,
    /// True for the eyeball (23–28) and head (48–50) FAPs: the FP is only a reference (pivot),
    /// the standard's FDP-subgroup column is believed to be "na".
    pub fp_reference_only: bool,
    /// Quantiser step (VIS-DEC).
    pub quant_step: u32,
    /// The default amplitude range a table is modelled over: the Visage I-frame range, from 0
    /// for unidirectional FAPs. For FAPs 1 and 2 the range of the select value.
    pub range: (i32, i32),
    /// The Visage decoder's I-frame default range, as given.
    pub visage_i_range: (i32, i32),
    /// The Visage decoder's P-frame default range, as given.
    pub visage_p_range: (i32, i32),
    /// The field name in the BIFS FAP node (differs from `name` for FAPs 6, 7, 10, 11, 53, 54).
    pub bifs_field: String,
    /// Remarks on sources that disagree.
    pub notes: Option<String>,
}

impl FapDef {
    /// True for the high-level FAPs 1 (viseme) and 2 (expression).
    pub fn is_high_level(&self) -> bool {
        self.number <= 2
    }
}

/// One feature point of the standard.
#[derive(Debug, Clone, PartialEq)]
pub struct FpDef {
    /// Its label.
    pub id: FpId,
    /// Its group, 2..=11.
    pub group: u8,
    /// The standard's wording.
    pub description: String,
    /// "C" when the wording agrees with CANDIDE-3, "M" when recalled.
    pub wording_source: String,
    /// The FAPs that move this point.
    pub affected_by: Vec<u8>,
    /// The FAPU measured from it.
    pub used_for_fapu: Vec<FapuKind>,
    /// True when it is only the alternative measurement (right eye for IRISD0).
    pub fapu_alternative: bool,
    /// Remarks (other implementations' names, doubts).
    pub notes: Option<String>,
}

/// The definition of one FAPU.
#[derive(Debug, Clone, PartialEq)]
pub struct FapuDef {
    /// Which unit.
    pub kind: FapuKind,
    /// The neutral-face distance's name (`IRISD0`).
    pub name: String,
    /// What it measures.
    pub description: String,
    /// The definition as the standard writes it (`3.5.x - 3.6.x`).
    pub definition: String,
    /// The face-frame axis it is measured along.
    pub axis: Axis,
    /// The feature points it is measured between.
    pub fps: Vec<FpId>,
    /// X0 / ES0 on a typical adult neutral face.
    pub typical_ratio_to_es0: f64,
    /// X0 / ES0 outside this window draws a plausibility warning.
    pub plausible_ratio: (f64, f64),
}

/// A viseme (FAP 1 select value) or expression (FAP 2 select value) as low-level FAPs.
#[derive(Debug, Clone, PartialEq)]
pub struct HighLevelDef {
    /// The select value (0 = neutral).
    pub number: u8,
    /// The expression name (`joy`) or the phonemes joined (`p b m`).
    pub name: String,
    /// What the face does.
    pub description: String,
    /// Viseme phonemes (empty for expressions).
    pub phonemes: Vec<String>,
    /// Example words (empty for expressions).
    pub examples: Vec<String>,
    /// Low-level FAP number and amplitude (in the FAP's FAPU), ascending by FAP.
    pub faps: Vec<(u8, i32)>,
}

/// All the tables of the standard.
#[derive(Debug, Clone, PartialEq)]
pub struct Standard {
    /// The 68 FAPs; `faps[n - 1]` is FAP n (use [`Standard::fap`]).
    pub faps: Vec<FapDef>,
    /// The 84 feature points.
    pub feature_points: BTreeMap<FpId, FpDef>,
    /// The five measured FAPU (IRISD0, ES0, ENS0, MNS0, MW0) in that order.
    pub fapu: Vec<FapuDef>,
    /// The angle unit in radians (1e-5).
    pub au: f64,
    /// Visemes 0..=14.
    pub visemes: Vec<HighLevelDef>,
    /// Expressions 0..=6.
    pub expressions: Vec<HighLevelDef>,
}

impl Standard {
    /// FAP `n` (1..=68).
    pub fn fap(&self, n: u8) -> Option<&FapDef> {
        self.faps.get(usize::from(n).checked_sub(1)?)
    }

    /// The FAP with this 14496-2 name or BIFS field name.
    pub fn fap_by_name(&self, name: &str) -> Option<&FapDef> {
        self.faps
            .iter()
            .find(|f| f.name == name)
            .or_else(|| self.faps.iter().find(|f| f.bifs_field == name))
    }

    /// The feature point with this label, if the standard has it.
    pub fn fp(&self, id: FpId) -> Option<&FpDef> {
        self.feature_points.get(&id)
    }

    /// The definition of a measured FAPU (`None` for AU).
    pub fn fapu_def(&self, kind: FapuKind) -> Option<&FapuDef> {
        self.fapu.iter().find(|d| d.kind == kind)
    }

    /// Viseme `n` (0..=14).
    pub fn viseme(&self, n: u8) -> Option<&HighLevelDef> {
        self.visemes.get(usize::from(n))
    }

    /// Expression `n` (0..=6).
    pub fn expression(&self, n: u8) -> Option<&HighLevelDef> {
        self.expressions.get(usize::from(n))
    }
}

/// The standard tables, parsed on first use.
pub fn standard() -> &'static Standard {
    static STANDARD: OnceLock<Standard> = OnceLock::new();
    // The data is compiled in and checked by this crate's tests, so a failure here is a bug in
    // the shipped tables, not in user input.
    STANDARD.get_or_init(|| match parse_standard() {
        Ok(s) => s,
        Err(e) => panic!("the built-in MPEG-4 tables are invalid: {e}"),
    })
}

/// Parses the built-in tables; `Err` names the first inconsistency.
pub fn parse_standard() -> Result<Standard, String> {
    parse_tables(
        FAPS_TOML,
        FPS_TOML,
        FAPU_TOML,
        VISEMES_TOML,
        EXPRESSIONS_TOML,
    )
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFaps {
    fap: Vec<RawFap>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFap {
    number: u8,
    name: String,
    description: String,
    group: u8,
    fapu: String,
    bidirectional: bool,
    direction: String,
    #[serde(default)]
    fp: Vec<String>,
    #[serde(default)]
    fp_reference_only: bool,
    quant_step: u32,
    range: (i32, i32),
    visage_i_range: (i32, i32),
    visage_p_range: (i32, i32),
    bifs_field: String,
    notes: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFps {
    fp: Vec<RawFp>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFp {
    id: String,
    group: u8,
    description: String,
    source: String,
    affected_by: Vec<u8>,
    used_for_fapu: Vec<String>,
    #[serde(default)]
    fapu_alternative: bool,
    notes: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFapus {
    fapu: Vec<RawFapu>,
    au: RawAu,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFapu {
    name: String,
    unit: String,
    description: String,
    definition: String,
    axis: String,
    fps: Vec<String>,
    typical_ratio_to_es0: f64,
    plausible_ratio: (f64, f64),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAu {
    #[allow(dead_code)]
    name: String,
    #[allow(dead_code)]
    description: String,
    value: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVisemes {
    viseme: Vec<RawHigh>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExpressions {
    expression: Vec<RawHigh>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHigh {
    number: u8,
    name: Option<String>,
    description: String,
    #[serde(default)]
    phonemes: Vec<String>,
    #[serde(default)]
    examples: Vec<String>,
    faps: BTreeMap<String, i32>,
}

/// The FAPU kind for a unit name (`MNS`) or a neutral distance name (`MNS0`).
pub fn fapu_kind(name: &str) -> Option<FapuKind> {
    match name.trim_end_matches('0') {
        "IRISD" => Some(FapuKind::Irisd),
        "ES" => Some(FapuKind::Es),
        "ENS" => Some(FapuKind::Ens),
        "MNS" => Some(FapuKind::Mns),
        "MW" => Some(FapuKind::Mw),
        "AU" => Some(FapuKind::Au),
        _ => None,
    }
}

/// The unit's name as the standard writes it (`IRISD`, `ES`, …, `AU`).
pub fn fapu_name(kind: FapuKind) -> &'static str {
    match kind {
        FapuKind::Irisd => "IRISD",
        FapuKind::Es => "ES",
        FapuKind::Ens => "ENS",
        FapuKind::Mns => "MNS",
        FapuKind::Mw => "MW",
        FapuKind::Au => "AU",
    }
}

fn fp_id(s: &str, ctx: &str) -> Result<FpId, String> {
    s.parse::<FpId>().map_err(|e| format!("{ctx}: {e}"))
}

fn parse_tables(
    faps: &str,
    fps: &str,
    fapu: &str,
    visemes: &str,
    expressions: &str,
) -> Result<Standard, String> {
    let raw: RawFaps = toml::from_str(faps).map_err(|e| format!("faps.toml: {e}"))?;
    let mut fap_defs = Vec::new();
    for (i, f) in raw.fap.into_iter().enumerate() {
        if usize::from(f.number) != i + 1 {
            return Err(format!(
                "faps.toml: entry {} has number {}",
                i + 1,
                f.number
            ));
        }
        let ctx = format!("faps.toml FAP {}", f.number);
        let fapu = if f.fapu == "na" {
            None
        } else {
            Some(fapu_kind(&f.fapu).ok_or_else(|| format!("{ctx}: unknown FAPU `{}`", f.fapu))?)
        };
        let direction = Direction::from_word(&f.direction)
            .ok_or_else(|| format!("{ctx}: unknown direction `{}`", f.direction))?;
        let fps =
            f.fp.iter()
                .map(|s| fp_id(s, &ctx))
                .collect::<Result<Vec<_>, _>>()?;
        fap_defs.push(FapDef {
            number: f.number,
            name: f.name,
            description: f.description,
            fapu,
            bidirectional: f.bidirectional,
            direction,
            group: f.group,
            fp: fps.first().copied(),
            fps,
            fp_reference_only: f.fp_reference_only,
            quant_step: f.quant_step,
            range: f.range,
            visage_i_range: f.visage_i_range,
            visage_p_range: f.visage_p_range,
            bifs_field: f.bifs_field,
            notes: f.notes,
        });
    }

    let raw: RawFps = toml::from_str(fps).map_err(|e| format!("feature_points.toml: {e}"))?;
    let mut fp_defs = BTreeMap::new();
    for p in raw.fp {
        let id = fp_id(&p.id, "feature_points.toml")?;
        let used_for_fapu = p
            .used_for_fapu
            .iter()
            .map(|u| fapu_kind(u).ok_or_else(|| format!("feature_points.toml {id}: FAPU `{u}`")))
            .collect::<Result<Vec<_>, _>>()?;
        let def = FpDef {
            id,
            group: p.group,
            description: p.description,
            wording_source: p.source,
            affected_by: p.affected_by,
            used_for_fapu,
            fapu_alternative: p.fapu_alternative,
            notes: p.notes,
        };
        if fp_defs.insert(id, def).is_some() {
            return Err(format!("feature_points.toml: {id} twice"));
        }
    }

    let raw: RawFapus = toml::from_str(fapu).map_err(|e| format!("fapu.toml: {e}"))?;
    let au = raw.au.value;
    let mut fapu_defs = Vec::new();
    for u in raw.fapu {
        let ctx = format!("fapu.toml {}", u.name);
        let kind = fapu_kind(&u.unit).ok_or_else(|| format!("{ctx}: unit `{}`", u.unit))?;
        let axis = match u.axis.as_str() {
            "x" => Axis::X,
            "y" => Axis::Y,
            "z" => Axis::Z,
            other => return Err(format!("{ctx}: axis `{other}`")),
        };
        fapu_defs.push(FapuDef {
            kind,
            name: u.name,
            description: u.description,
            definition: u.definition,
            axis,
            fps: u
                .fps
                .iter()
                .map(|s| fp_id(s, &ctx))
                .collect::<Result<Vec<_>, _>>()?,
            typical_ratio_to_es0: u.typical_ratio_to_es0,
            plausible_ratio: u.plausible_ratio,
        });
    }

    let by_name = |name: &str, ctx: &str| -> Result<u8, String> {
        fap_defs
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.number)
            .ok_or_else(|| format!("{ctx}: unknown FAP `{name}`"))
    };
    let high = |list: Vec<RawHigh>, what: &str| -> Result<Vec<HighLevelDef>, String> {
        let mut out = Vec::new();
        for (i, h) in list.into_iter().enumerate() {
            if usize::from(h.number) != i {
                return Err(format!("{what}: entry {i} has number {}", h.number));
            }
            let ctx = format!("{what} {}", h.number);
            let mut faps = Vec::new();
            for (name, amp) in &h.faps {
                faps.push((by_name(name, &ctx)?, *amp));
            }
            faps.sort_unstable();
            let name = h.name.unwrap_or_else(|| {
                if h.phonemes.is_empty() {
                    "none".to_string()
                } else {
                    h.phonemes.join(" ")
                }
            });
            out.push(HighLevelDef {
                number: h.number,
                name,
                description: h.description,
                phonemes: h.phonemes,
                examples: h.examples,
                faps,
            });
        }
        Ok(out)
    };
    let raw: RawVisemes = toml::from_str(visemes).map_err(|e| format!("visemes.toml: {e}"))?;
    let visemes = high(raw.viseme, "visemes.toml viseme")?;
    let raw: RawExpressions =
        toml::from_str(expressions).map_err(|e| format!("expressions.toml: {e}"))?;
    let expressions = high(raw.expression, "expressions.toml expression")?;

    Ok(Standard {
        faps: fap_defs,
        feature_points: fp_defs,
        fapu: fapu_defs,
        au,
        visemes,
        expressions,
    })
}

/// The embedded standard data as `(file name, text)` pairs, in a fixed order.
///
/// Build caches hash these so that a change of the compiled-in tables rebuilds every output.
pub fn embedded_sources() -> [(&'static str, &'static str); 6] {
    [
        ("faps.toml", FAPS_TOML),
        ("feature_points.toml", FPS_TOML),
        ("fapu.toml", FAPU_TOML),
        ("visemes.toml", VISEMES_TOML),
        ("expressions.toml", EXPRESSIONS_TOML),
        ("fap_impl.toml", crate::fap_impl::DEFAULT_TOML),
    ]
}
