//! Provenance: why each vertex moves under each FAP, so a report can explain a table.

use fdt_semantics::FpId;
use fdt_semantics::fap_impl::MoveKind;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Serialises a shared list as the list itself (as a `Vec` would be).
fn shared_list<S: serde::Serializer>(list: &Arc<[(u8, f64)]>, s: S) -> Result<S::Ok, S::Error> {
    list.as_ref().serialize(s)
}

/// Why one vertex is in a FAP's table.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "why", rename_all = "snake_case")]
pub enum Why {
    /// It is the FAP's feature point: it moves by exactly the FAP.
    FeaturePoint {
        /// The FP.
        fp: FpId,
    },
    /// It lies in the FAP's region and follows the FP with this weight.
    Weighted {
        /// The weight, in (0, 1].
        weight: f64,
        /// Where a slide's vertex leaves the skin, what the fold guards made it do instead
        /// (`None`: the slide's own placement, on the skin wherever frontal localisation can
        /// put it; or the FAP does not slide).
        #[serde(skip_serializing_if = "Option::is_none")]
        off_skin: Option<OffSkin>,
    },
    /// Its object moves rigidly with the FP (the lower teeth with the jaw).
    Rigid {
        /// The object's role.
        role: String,
    },
    /// It turns with a rotated group by this fraction of the angle.
    Rotated {
        /// Fraction of the FP's angle.
        weight: f64,
    },
    /// It lies inside an opening, on the sheet that closes it, and follows the contours around
    /// it ([`crate::opening`]).
    Opening,
    /// It moves because a high-level FAP (viseme, expression) combines low-level FAPs.
    Combined {
        /// The low-level FAPs and their amplitudes, in FAP order: one list shared by every
        /// vertex of the table (a dense scan has millions of entries per viseme).
        #[serde(serialize_with = "shared_list")]
        faps: Arc<[(u8, f64)]>,
    },
}

/// Why a sliding vertex's path leaves the neutral skin: what the fold guards
/// ([`crate::fold`]) made it do where its path on the skin would turn a triangle over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OffSkin {
    /// It follows the FP's depth change by its weight, where the skin's depth would turn a
    /// triangle over ([`crate::fold::blend_on_surface`]).
    FollowsDepth,
    /// Its path is scaled down, a chord off the skin, where a triangle still turned over
    /// ([`crate::fold::unfold_paths`]).
    Scaled,
    /// The whole region follows the FP by weight, depth included: the FP sits in a recess of
    /// the frontal view, or the region's paths on the skin still turned triangles over.
    FollowsFp,
}

impl OffSkin {
    /// In a few words, for the report's findings.
    pub fn short(self) -> &'static str {
        match self {
            OffSkin::FollowsDepth => "it follows the FP's depth by its weight",
            OffSkin::Scaled => "its path is scaled down, off the skin",
            OffSkin::FollowsFp => "its region follows the FP by weight",
        }
    }

    /// In words, for `explain`.
    pub fn describe(self) -> &'static str {
        match self {
            OffSkin::FollowsDepth => {
                "follows the FP's depth by its weight, where the skin's depth would fold a triangle"
            }
            OffSkin::Scaled => {
                "its path is scaled down, off the skin, where a triangle still folded"
            }
            OffSkin::FollowsFp => {
                "its region follows the FP by weight, depth included, not the skin"
            }
        }
    }
}

/// A table target's name, shared by all the entries of one table (a dense scan has millions).
///
/// It reads, compares, prints and serialises as the string itself:
///
/// ```
/// use fdt_model::provenance::Target;
/// let t = Target::from("face");
/// let u = t.clone();
/// assert_eq!(u.as_str(), "face");
/// assert_eq!(format!("{u:?} {u}"), "\"face\" face");
/// assert!(t == *"face");
/// ```
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Target(Arc<str>);

impl Target {
    /// The name.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl std::ops::Deref for Target {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

impl From<&str> for Target {
    fn from(s: &str) -> Target {
        Target(s.into())
    }
}

impl From<String> for Target {
    fn from(s: String) -> Target {
        Target(s.into())
    }
}

impl PartialEq<str> for Target {
    fn eq(&self, other: &str) -> bool {
        &*self.0 == other
    }
}

impl std::fmt::Debug for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(&*self.0, f)
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl Serialize for Target {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.0)
    }
}

/// One vertex's entry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VertexWhy {
    /// The mesh's table target name (one shared copy per table: build it once with
    /// `Target::from` and clone it for each entry).
    pub target: Target,
    /// The vertex index in that mesh.
    pub vertex: u32,
    /// Why it moves.
    pub why: Why,
}

/// What one FAP's table is made of and why.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FapProvenance {
    /// The FAP.
    pub fap: u8,
    /// The viseme/expression number for FAPs 1 and 2, 1 otherwise.
    pub high_level_select: u8,
    /// The kind of movement (none for high-level FAPs).
    pub kind: Option<MoveKind>,
    /// The driving FP.
    pub fp: Option<FpId>,
    /// The region, in words (its bounds, seam and excluded contours).
    pub region: String,
    /// Every vertex in the table, in (target, vertex) order.
    pub vertices: Vec<VertexWhy>,
    /// Interval borders chosen, and why (crossings, merges, refinements).
    pub notes: Vec<String>,
    /// The whole amplitudes between which the table moves the FP by F·FAPU, where that is less
    /// than the FAP's range: a rotated FP that reaches the end of its arc (an upper lid at the
    /// top of its eyeball) stays there beyond. `None`: the whole range.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reach: Option<[i32; 2]>,
}

impl FapProvenance {
    /// An empty record for one FAP.
    pub fn new(fap: u8, kind: Option<MoveKind>, fp: Option<FpId>) -> FapProvenance {
        FapProvenance {
            fap,
            high_level_select: 1,
            kind,
            fp,
            ..FapProvenance::default()
        }
    }

    /// Why `vertex` of `target` is in this table, if it is (the vertices sorted, as
    /// [`FapProvenance::sort`] leaves them).
    pub fn why(&self, target: &str, vertex: u32) -> Option<&Why> {
        self.vertices
            .binary_search_by(|v| v.target.as_str().cmp(target).then(v.vertex.cmp(&vertex)))
            .ok()
            .map(|i| &self.vertices[i].why)
    }

    /// Sorts the vertices by (target, vertex) so output does not depend on how they were found.
    pub fn sort(&mut self) {
        self.vertices
            .sort_by(|a, b| a.target.cmp(&b.target).then(a.vertex.cmp(&b.vertex)));
    }
}

/// The provenance of every compiled table, in table order.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Provenance {
    /// One record per table.
    pub faps: Vec<FapProvenance>,
}

impl Provenance {
    /// Why `vertex` of `target` moves under FAP `fap` (and `high_level_select`), if it does.
    pub fn why(&self, fap: u8, high_level_select: u8, target: &str, vertex: u32) -> Option<&Why> {
        self.faps
            .iter()
            .find(|r| r.fap == fap && r.high_level_select == high_level_select)?
            .why(target, vertex)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shared_target_serialises_and_sorts_as_its_name() {
        let face = Target::from("face");
        let mut p = FapProvenance::new(3, None, None);
        for (target, vertex) in [(Target::from("lid"), 1), (face.clone(), 9), (face, 2)] {
            p.vertices.push(VertexWhy {
                target,
                vertex,
                why: Why::Weighted {
                    weight: 0.5,
                    off_skin: None,
                },
            });
        }
        p.sort();
        let order: Vec<(&str, u32)> = p
            .vertices
            .iter()
            .map(|v| (v.target.as_str(), v.vertex))
            .collect();
        assert_eq!(order, [("face", 2), ("face", 9), ("lid", 1)]);
        assert_eq!(
            serde_json::to_string(&p.vertices[0]).unwrap(),
            r#"{"target":"face","vertex":2,"why":{"why":"weighted","weight":0.5}}"#
        );
    }

    #[test]
    fn a_shared_list_serialises_as_a_plain_list() {
        let why = Why::Combined {
            faps: vec![(4u8, 0.5), (52, 1.0)].into(),
        };
        assert_eq!(
            serde_json::to_string(&why).unwrap(),
            r#"{"why":"combined","faps":[[4,0.5],[52,1.0]]}"#
        );
    }
}
