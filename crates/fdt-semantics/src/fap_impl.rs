//! The FAP implementation table: for each low-level FAP (3–68), how the modelers implement it.
//!
//! An entry says which feature point the FAP drives, the kind of movement (slide on the skin,
//! rotation of a vertex group, translation of a vertex group, or a transform of a scene object),
//! the direction in the face frame, the objects (by role) it acts on, the region (bounded by FP
//! ids, with the face's openings as seams), the weight function, the amplitude range the table is
//! built for and the tolerance of the piecewise-linear approximation.
//!
//! The model-independent defaults live in `semantics/mpeg4/fap_impl.toml` (embedded at compile
//! time); a model's `semantics.toml` overrides any field of any entry with a `[faps.N]` table, which
//! [`apply_override`] merges field by field into the default entry.
//!
//! The table also names the lip contours ([`FapImplTable::lip_contours`]): the slide FAPs whose
//! FPs lie on one contour and move them alike share it (the modelers' contour groups). A model
//! replaces or removes a contour with its own `[lip_contours]` entry ([`apply_lip_contour`]).
//! Its lip bands ([`FapImplTable::lip_bands`]) pair an inner and an outer contour whose FAPs
//! share the lip across it; their ranges are fitted to each model ([`crate::lip_band`]).
//!
//! ```
//! use fdt_semantics::fap_impl::{FapImplTable, MoveKind};
//! let table = FapImplTable::standard();
//! let e = table.get(5).unwrap();
//! assert_eq!(e.kind, MoveKind::Slide);
//! assert_eq!(e.fp.unwrap().to_string(), "2.3");
//! ```

use crate::lip_band::LipBand;
use crate::model::{FapuKind, FpId};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;

/// The default table as shipped in `semantics/mpeg4/fap_impl.toml`.
pub const DEFAULT_TOML: &str = include_str!("../../../semantics/mpeg4/fap_impl.toml");

impl Serialize for FpId {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

impl<'de> Deserialize<'de> for FpId {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<FpId, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// The implementation table for all FAPs (defaults plus model overrides).
///
/// `Default` is the empty table (no FAP implemented); [`FapImplTable::standard`] is the shipped one.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FapImplTable {
    /// Entries by FAP number.
    pub faps: BTreeMap<u8, FapImpl>,
    /// The lip contours by name, each its FPs in order from one mouth corner to the other.
    #[serde(default)]
    pub lip_contours: BTreeMap<String, Vec<FpId>>,
    /// The lip bands by name: pairs of lip contours whose FAPs share the lip across it
    /// ([`crate::lip_band`]).
    #[serde(default)]
    pub lip_bands: BTreeMap<String, LipBand>,
}

/// How a FAP moves the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MoveKind {
    /// The FP moves along the axis and stays on the skin; other vertices follow by weight.
    Slide,
    /// A vertex group rotates about an axis (eyelids, jaw).
    Rotate,
    /// A vertex group translates by weight × the FP's displacement.
    Translate,
    /// A scene object's Transform changes (eyeballs, pupils, head).
    Transform,
}

impl MoveKind {
    /// The name used in the table file.
    pub fn name(self) -> &'static str {
        match self {
            MoveKind::Slide => "slide",
            MoveKind::Rotate => "rotate",
            MoveKind::Translate => "translate",
            MoveKind::Transform => "transform",
        }
    }
}

/// An axis of the face frame (+x the face's left, +y up, +z out of the face).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// The face's left–right axis.
    X,
    /// Up.
    Y,
    /// Out of the face.
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The unit vector in face coordinates.
    pub fn unit(self) -> [f64; 3] {
        let mut v = [0.0; 3];
        v[self.index()] = 1.0;
        v
    }
}

/// Per-direction attenuation coefficients `a` of the weight function (face frame directions,
/// measured from the FP: `left` is +x, `up` is +y).
///
/// With `t` the vertex's normalised position between the region bound (`t = 0`) and the FP
/// (`t = 1`) along an axis, that direction's term is `t^(2a)`: `a = 1` is the paper's quadratic
/// `(x_i − x_b)²/(x_f − x_b)²`, `a = 0.5` a linear falloff, smaller values keep the group rigid
/// longer. (The paper multiplies by `a`; as an exponent it attenuates the falloff while the FP
/// keeps weight 1, so the FP moves exactly by the FAP and the weight stays 0 at the bound.)
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Attenuation {
    /// Towards +x (the face's left).
    #[serde(default = "one")]
    pub left: f64,
    /// Towards −x.
    #[serde(default = "one")]
    pub right: f64,
    /// Towards +y.
    #[serde(default = "one")]
    pub up: f64,
    /// Towards −y.
    #[serde(default = "one")]
    pub down: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for Attenuation {
    fn default() -> Attenuation {
        Attenuation {
            left: 1.0,
            right: 1.0,
            up: 1.0,
            down: 1.0,
        }
    }
}

/// The weight of a region vertex as a function of its position relative to the FP and the
/// region's bounds (design.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "function", rename_all = "lowercase", deny_unknown_fields)]
pub enum WeightFn {
    /// The paper's quadratic `(x_i − x_b)²/(x_f − x_b)²` per axis, the product of the x and y
    /// terms, `x_b` the region bound on the vertex's side, attenuated per direction by `a`.
    Quadratic {
        /// Attenuation per direction.
        #[serde(default)]
        a: Attenuation,
    },
    /// A smoother exponential falloff per axis: `f(t) = (e^{−k(1−t)²} − e^{−k})/(1 − e^{−k})`,
    /// 1 at the FP and 0 at the bound, attenuated per direction by `a`.
    Exponential {
        /// Steepness (about 2–4).
        #[serde(default = "default_k")]
        k: f64,
        /// Attenuation per direction.
        #[serde(default)]
        a: Attenuation,
    },
    /// The eyebrow rule: the brow lies between two parabolas through its FPs; every point of
    /// the brow band with the same x gets the same weight (the quadratic x term), so the brow
    /// keeps its thickness; outside the band the y term falls off towards the region's bounds.
    Eyebrow {
        /// Attenuation per direction.
        #[serde(default)]
        a: Attenuation,
        /// Half thickness of the band around the brow FPs' parabola, in ENS units.
        #[serde(default = "default_brow_half")]
        half_thickness: f64,
    },
    /// `W = (1 − (d/r)²)²` of the 3-D distance `d` from the FP, for objects without a frontal
    /// extent (the tongue); `radius` in the FAP's units.
    Radial {
        /// The radius, in FAP units (FAPU).
        radius: f64,
    },
    /// Every region vertex moves fully (rigid groups).
    Constant,
}

fn default_k() -> f64 {
    3.0
}

fn default_brow_half() -> f64 {
    60.0
}

impl WeightFn {
    /// The function's name as written in the table.
    pub fn name(&self) -> &'static str {
        match self {
            WeightFn::Quadratic { .. } => "quadratic",
            WeightFn::Exponential { .. } => "exponential",
            WeightFn::Eyebrow { .. } => "eyebrow",
            WeightFn::Radial { .. } => "radial",
            WeightFn::Constant => "constant",
        }
    }
}

impl Default for WeightFn {
    fn default() -> WeightFn {
        WeightFn::Quadratic {
            a: Attenuation::default(),
        }
    }
}

/// Which side of a seam contour a region keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Vertices at or above the contour (face y).
    Above,
    /// Vertices at or below the contour.
    Below,
}

impl Side {
    /// The other side.
    pub fn opposite(self) -> Side {
        match self {
            Side::Above => Side::Below,
            Side::Below => Side::Above,
        }
    }
}

/// A region of the skin bounded by FP ids.
///
/// A vertex belongs to the region when (1) its frontal projection (face x, y) lies inside the
/// polygon of `bounds` (grown by `margin`), (2) it lies on `side` of the `seam` contour (the mesh
/// edge chain through those FPs), (3) it is not on any `exclude` contour, and (4) it is reachable
/// from the FP over mesh edges through such vertices. The last two make openings hold even when a
/// mouth or eye is closed by triangles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// The polygon, in order around the region.
    pub bounds: Vec<FpId>,
    /// Growth of the polygon about its centroid, as a fraction (0.1 = 10 % larger).
    #[serde(default)]
    pub margin: f64,
    /// The seam contour a region must stay on one side of.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seam: Option<Seam>,
    /// Contours (FP chains) whose mesh vertices the region never contains nor crosses.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exclude: Vec<Vec<FpId>>,
}

/// A seam: a contour of FPs and the side the region keeps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seam {
    /// The FPs of the contour, left to right or right to left.
    pub contour: Vec<FpId>,
    /// The side kept.
    pub side: Side,
    /// Whether the weights reach the seam fully (towards it the falloff term is 1, so a lip or
    /// lid moves up to its opening). False for a FAP whose FP is not on the opening, such as
    /// the outer lip contour: the opening's own FAPs move the inner contour, and this FAP's
    /// weight falls towards it like towards any bound, so the two contours' FAPs given
    /// together do not move the lip twice.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub reach: bool,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

/// Where a rotation axis or a transform pivot comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "source", rename_all = "snake_case", deny_unknown_fields)]
pub enum PivotSource {
    /// The line through two FPs (the jaw axis 2.13–2.14).
    FpAxis {
        /// The two FPs.
        fps: [FpId; 2],
    },
    /// A feature point (7.1 for the head).
    Fp {
        /// The FP.
        fp: FpId,
    },
    /// The centre of a sphere fitted to an object (an eyeball), by role.
    SphereFit {
        /// The role of the object (`left_eye`).
        object: String,
    },
    /// The sphere-fit centre of an eye object when the model has one, else the given point
    /// derived from FPs (centroid of the listed FPs pushed back by `depth` IRISD units).
    EyeCentre {
        /// The eye object's role.
        object: String,
        /// FPs whose centroid approximates the eye's front (3.1, 3.3, 3.7, 3.11).
        fps: Vec<FpId>,
        /// How far behind that centroid the centre lies, in IRISD units.
        depth: f64,
    },
}

/// Parameters of a rotation FAP (eyelids, jaw).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotateSpec {
    /// Where the axis passes.
    pub pivot: PivotSource,
    /// The axis direction in the face frame (the axis through two FPs takes its direction from
    /// them; this gives its orientation: the positive FAP rotates by +angle about it).
    #[serde(default = "default_rot_axis")]
    pub axis: Axis,
    /// Objects (roles) rotated rigidly with the FP (the lower teeth and tongue with the jaw).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rigid: Vec<String>,
    /// Objects (roles) of which only the part below the jaw axis moves (the lower mouth cavity).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lower_part: Vec<String>,
}

/// Parameters of a translation FAP that carries other objects along (jaw thrust and shift).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TranslateSpec {
    /// Objects (roles) translated rigidly with the FP (the lower teeth and tongue with the jaw).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rigid: Vec<String>,
    /// Objects (roles) of which only the part below the mouth line moves (the lower mouth cavity).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lower_part: Vec<String>,
}

fn default_rot_axis() -> Axis {
    Axis::X
}

/// Which Transform field a transform FAP drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TransformKind {
    /// Rotation about an axis through the pivot.
    Rotation,
    /// Scale about the pivot.
    Scale,
    /// Translation.
    Translation,
}

/// Parameters of an object-transform FAP (eyeballs, pupils, head).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformSpec {
    /// The field driven.
    pub field: TransformKind,
    /// The pivot (rotation centre, scale centre).
    pub pivot: PivotSource,
    /// For rotations, the axis; for translations, the direction (with the entry's `sign`).
    #[serde(default = "default_rot_axis")]
    pub axis: Axis,
    /// For scale: which axes scale (pupil dilation scales x and y).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub scale_axes: Vec<Axis>,
}

/// How one FAP is implemented.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FapImpl {
    /// The FAP's name (informative; the standard table is authoritative).
    pub name: String,
    /// The kind of movement.
    pub kind: MoveKind,
    /// The FAP's unit.
    pub fapu: FapuKind,
    /// The FP the FAP moves (none for head rotation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fp: Option<FpId>,
    /// The axis of the FP's movement (slide/translate) or of the rotation.
    pub axis: Axis,
    /// +1 or −1: the positive FAP direction along `axis`.
    pub sign: i8,
    /// Roles of the objects deformed (the skin for most; `tongue` for the tongue FAPs).
    #[serde(default = "default_objects")]
    pub objects: Vec<String>,
    /// The region on those objects.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<RegionSpec>,
    /// The weight function.
    #[serde(default)]
    pub weight: WeightFn,
    /// The amplitude range (FAP units) the table is built for: the FAP alone meets the bar
    /// (FP accuracy, locality, no fold) over it.
    pub range: [i32; 2],
    /// Where the table's intervals reach beyond `range`: a lip band's FAP has its range fitted
    /// to the band's height on the model ([`crate::lip_band::fit_ranges`]) and its table still
    /// follows the skin out to the default range, for the FAPs streams send with it. Computed,
    /// never read from a table file.
    #[serde(skip)]
    pub extent: Option<[i32; 2]>,
    /// Tolerance of the piecewise-linear table, as a fraction of the FP displacement.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Translation parameters (`kind = "translate"`, optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translate: Option<TranslateSpec>,
    /// Rotation parameters (`kind = "rotate"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotate: Option<RotateSpec>,
    /// Transform parameters (`kind = "transform"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform: Option<TransformSpec>,
}

fn default_objects() -> Vec<String> {
    vec!["skin".to_string()]
}

fn default_tolerance() -> f64 {
    0.005
}

impl FapImpl {
    /// The amplitudes the table's intervals cover: [`FapImpl::extent`] where set, else the range.
    pub fn table_range(&self) -> [i32; 2] {
        self.extent.unwrap_or(self.range)
    }

    /// The unit direction of the positive FAP in face coordinates.
    pub fn direction(&self) -> [f64; 3] {
        let mut v = self.axis.unit();
        let s = if self.sign < 0 { -1.0 } else { 1.0 };
        for c in &mut v {
            *c *= s;
        }
        v
    }

    /// Checks the entry's own consistency (not against a model).
    pub fn validate(&self, fap: u8) -> Result<(), String> {
        if !(3..=68).contains(&fap) {
            return Err(format!(
                "FAP {fap} is not a low-level FAP (3..=68); visemes and expressions are FAPs 1 and 2"
            ));
        }
        if self.sign != 1 && self.sign != -1 {
            return Err(format!(
                "FAP {fap}: `sign` must be 1 or -1, not {}",
                self.sign
            ));
        }
        if self.range[0] > 0 || self.range[1] < 0 || self.range[0] == self.range[1] {
            return Err(format!(
                "FAP {fap}: `range` [{}, {}] must contain 0 and not be empty",
                self.range[0], self.range[1]
            ));
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(format!(
                "FAP {fap}: `tolerance` {} must be a fraction between 0 and 1 (e.g. 0.005)",
                self.tolerance
            ));
        }
        match self.kind {
            MoveKind::Slide | MoveKind::Translate => {
                if self.fp.is_none() {
                    return Err(format!("FAP {fap}: a {} FAP needs `fp`", self.kind.name()));
                }
                let whole_object =
                    matches!(self.weight, WeightFn::Constant | WeightFn::Radial { .. });
                if self.region.is_none() && (self.kind == MoveKind::Slide || !whole_object) {
                    return Err(format!(
                        "FAP {fap}: a {} FAP with {} weights needs a `region`",
                        self.kind.name(),
                        self.weight.name()
                    ));
                }
            }
            MoveKind::Rotate if self.rotate.is_none() => {
                return Err(format!("FAP {fap}: a rotate FAP needs a `rotate` table"));
            }
            MoveKind::Transform if self.transform.is_none() => {
                return Err(format!(
                    "FAP {fap}: a transform FAP needs a `transform` table"
                ));
            }
            _ => {}
        }
        if let Some(r) = &self.region
            && r.bounds.len() < 3
        {
            return Err(format!(
                "FAP {fap}: a region needs at least 3 bounding FPs, found {}",
                r.bounds.len()
            ));
        }
        Ok(())
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TableFile {
    faps: BTreeMap<String, FapImpl>,
    #[serde(default)]
    lip_contours: BTreeMap<String, Vec<FpId>>,
    #[serde(default)]
    lip_bands: BTreeMap<String, LipBand>,
}

/// Checks one lip contour: at least two FPs (the corners), none twice.
fn validate_contour(name: &str, fps: &[FpId]) -> Result<(), String> {
    if fps.len() < 2 {
        return Err(format!(
            "lip contour `{name}` needs at least two feature points (its corners), found {}",
            fps.len()
        ));
    }
    for (i, f) in fps.iter().enumerate() {
        if fps[..i].contains(f) {
            return Err(format!(
                "lip contour `{name}` lists feature point {f} twice"
            ));
        }
    }
    Ok(())
}

impl FapImplTable {
    /// Parses a table in the `fap_impl.toml` format (`[faps.N]` tables).
    pub fn parse(text: &str) -> Result<FapImplTable, String> {
        let file: TableFile = toml::from_str(text).map_err(|e| e.to_string())?;
        let mut faps = BTreeMap::new();
        for (k, v) in file.faps {
            let n: u8 = k
                .parse()
                .map_err(|_| format!("`faps.{k}`: the key must be a FAP number 3..=68"))?;
            v.validate(n)?;
            faps.insert(n, v);
        }
        for (name, fps) in &file.lip_contours {
            validate_contour(name, fps)?;
        }
        for (name, b) in &file.lip_bands {
            for c in [&b.inner, &b.outer] {
                if !file.lip_contours.contains_key(c) {
                    return Err(format!(
                        "lip band `{name}` names the lip contour `{c}`, which [lip_contours] does not define"
                    ));
                }
            }
        }
        Ok(FapImplTable {
            faps,
            lip_contours: file.lip_contours,
            lip_bands: file.lip_bands,
        })
    }

    /// The shipped default table (`semantics/mpeg4/fap_impl.toml`).
    pub fn try_standard() -> Result<FapImplTable, String> {
        FapImplTable::parse(DEFAULT_TOML)
    }

    /// The shipped default table. The embedded file is checked by this crate's tests, so this
    /// cannot fail in a released build.
    pub fn standard() -> FapImplTable {
        match FapImplTable::try_standard() {
            Ok(t) => t,
            Err(e) => panic!("the embedded semantics/mpeg4/fap_impl.toml is invalid: {e}"),
        }
    }

    /// The entry of one FAP.
    pub fn get(&self, fap: u8) -> Option<&FapImpl> {
        self.faps.get(&fap)
    }
}

/// Merges a `[faps.N]` table of `semantics.toml` into the entry of FAP `fap`, field by field
/// (nested tables such as `region` or `weight.a` merge too; arrays replace). A FAP without a
/// default entry must be given completely. The result is validated.
pub fn apply_override(
    table: &mut FapImplTable,
    fap: u8,
    value: &toml::Value,
) -> Result<(), String> {
    let Some(over) = value.as_table() else {
        return Err(format!("`faps.{fap}` must be a table of fields"));
    };
    let mut base = match table.faps.get(&fap) {
        Some(e) => toml::Value::try_from(e).map_err(|e| e.to_string())?,
        None => toml::Value::Table(toml::Table::new()),
    };
    merge(&mut base, &toml::Value::Table(over.clone()));
    let entry: FapImpl = base
        .try_into()
        .map_err(|e: toml::de::Error| format!("`faps.{fap}`: {}", e.message()))?;
    entry.validate(fap)?;
    table.faps.insert(fap, entry);
    Ok(())
}

/// Sets lip contour `name` from a `[lip_contours]` entry of `semantics.toml`: an array of FP
/// ids replaces the contour (or adds one), an empty array removes it (its FAPs then share
/// nothing). The table is unchanged when the value is refused.
pub fn apply_lip_contour(
    table: &mut FapImplTable,
    name: &str,
    value: &toml::Value,
) -> Result<(), String> {
    let fps: Vec<FpId> = value.clone().try_into().map_err(|e: toml::de::Error| {
        format!(
            "lip contour `{name}` must be a list of feature point ids like [\"2.5\", \"2.3\", \"2.4\"]: {}",
            e.message()
        )
    })?;
    if fps.is_empty() {
        table.lip_contours.remove(name);
        return Ok(());
    }
    validate_contour(name, &fps)?;
    table.lip_contours.insert(name.to_string(), fps);
    Ok(())
}

fn merge(base: &mut toml::Value, over: &toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                // A different weight function replaces the whole weight table.
                let replace = k == "function" && b.get(k).and_then(|x| x.as_str()) != v.as_str();
                if replace {
                    b.clear();
                    b.insert(k.clone(), v.clone());
                    continue;
                }
                match b.get_mut(k) {
                    Some(bv) if bv.is_table() && v.is_table() => merge(bv, v),
                    _ => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (b, o) => *b = o.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_table_covers_every_low_level_fap() {
        let t = FapImplTable::try_standard().unwrap();
        for n in 3..=68u8 {
            assert!(t.get(n).is_some(), "FAP {n} missing");
        }
        assert_eq!(t.faps.len(), 66);
    }

    #[test]
    fn override_merges_fields() {
        let mut t = FapImplTable::standard();
        let before = t.get(5).unwrap().clone();
        let v: toml::Value =
            toml::from_str("tolerance = 0.01\nweight = { a = { up = 0.5 } }").unwrap();
        apply_override(&mut t, 5, &v).unwrap();
        let after = t.get(5).unwrap();
        assert_eq!(after.tolerance, 0.01);
        assert_eq!(after.region, before.region);
        match (&after.weight, &before.weight) {
            (WeightFn::Quadratic { a }, WeightFn::Quadratic { a: b }) => {
                assert_eq!(a.up, 0.5);
                assert_eq!(a.down, b.down);
            }
            other => panic!("unexpected weights {other:?}"),
        }
    }

    #[test]
    fn override_can_change_weight_function() {
        let mut t = FapImplTable::standard();
        let v: toml::Value =
            toml::from_str("weight = { function = \"exponential\", k = 2.0 }").unwrap();
        apply_override(&mut t, 5, &v).unwrap();
        assert!(matches!(t.get(5).unwrap().weight, WeightFn::Exponential { k, .. } if k == 2.0));
    }

    #[test]
    fn override_errors_are_readable() {
        let mut t = FapImplTable::standard();
        let v: toml::Value = toml::from_str("tolerence = 0.01").unwrap();
        let e = apply_override(&mut t, 5, &v).unwrap_err();
        assert!(e.contains("tolerence"), "{e}");
        let v: toml::Value = toml::from_str("sign = 2").unwrap();
        assert!(apply_override(&mut t, 5, &v).unwrap_err().contains("sign"));
        let v: toml::Value = toml::from_str("fp = \"two\"").unwrap();
        assert!(apply_override(&mut t, 5, &v).is_err());
        // The table is unchanged after a failed override.
        assert_eq!(t.get(5).unwrap().sign, 1);
    }

    #[test]
    fn the_standard_table_names_the_four_lip_contours() {
        let t = FapImplTable::standard();
        let names: Vec<&str> = t.lip_contours.keys().map(String::as_str).collect();
        assert_eq!(
            names,
            ["lower_inner", "lower_outer", "upper_inner", "upper_outer"]
        );
        let ids =
            |n: &str| -> Vec<String> { t.lip_contours[n].iter().map(|f| f.to_string()).collect() };
        assert_eq!(ids("lower_inner"), ["2.5", "2.9", "2.3", "2.8", "2.4"]);
        assert_eq!(ids("upper_outer"), ["8.4", "8.6", "8.1", "8.5", "8.3"]);
    }

    #[test]
    fn a_lip_contour_is_replaced_removed_or_refused() {
        let mut t = FapImplTable::standard();
        let v: toml::Value = toml::from_str("c = [\"2.5\", \"2.3\", \"2.4\"]").unwrap();
        apply_lip_contour(&mut t, "lower_inner", &v["c"]).unwrap();
        assert_eq!(t.lip_contours["lower_inner"].len(), 3);
        let empty: toml::Value = toml::from_str("c = []").unwrap();
        apply_lip_contour(&mut t, "upper_outer", &empty["c"]).unwrap();
        assert!(!t.lip_contours.contains_key("upper_outer"));
        let before = t.clone();
        for (text, says) in [
            ("c = [\"2.5\"]", "at least two"),
            ("c = [\"2.5\", \"2.5\"]", "twice"),
            ("c = [\"2.5\", \"lip\"]", "feature point ids"),
            ("c = \"2.5\"", "feature point ids"),
        ] {
            let v: toml::Value = toml::from_str(text).unwrap();
            let e = apply_lip_contour(&mut t, "lower_outer", &v["c"]).unwrap_err();
            assert!(e.contains(says), "{text}: {e}");
        }
        assert_eq!(t, before);
    }

    #[test]
    fn round_trips_through_toml() {
        let t = FapImplTable::standard();
        for (n, e) in &t.faps {
            let v = toml::Value::try_from(e).unwrap();
            let back: FapImpl = v.try_into().unwrap();
            assert_eq!(&back, e, "FAP {n}");
        }
    }

    #[test]
    fn seams_reach_their_opening_unless_told_not_to() {
        let t = FapImplTable::standard();
        let seam = |n: u8| t.get(n).unwrap().region.clone().unwrap().seam.unwrap();
        // The inner lip and the jaw move up to the opening; the outer lip falls towards it.
        assert!(seam(5).reach && seam(3).reach);
        for n in [51, 52, 55, 56, 57, 58] {
            assert!(!seam(n).reach, "FAP {n}");
        }
        let mut t = FapImplTable::standard();
        let v: toml::Value = toml::from_str(
            "region = { bounds = [\"2.2\", \"2.4\", \"8.3\", \"2.10\", \"8.4\", \"2.5\"], seam = { contour = [\"2.5\", \"2.3\", \"2.4\"], side = \"below\", reach = false } }",
        )
        .unwrap();
        apply_override(&mut t, 5, &v).unwrap();
        assert!(
            !t.get(5)
                .unwrap()
                .region
                .clone()
                .unwrap()
                .seam
                .unwrap()
                .reach
        );
    }
}
