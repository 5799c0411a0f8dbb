//! The FAP modelers of fdt-build: from a resolved face model to FaceDefTables.
//!
//! # Concepts
//!
//! * **Implementation table.** Every low-level FAP (3–68) has an entry
//!   ([`fdt_semantics::fap_impl::FapImpl`], defaults in `semantics/mpeg4/fap_impl.toml`): the FP
//!   it moves, the kind of movement, the axis, the objects, the region (by FP ids), the weight
//!   function, the amplitude range and the tolerance.
//! * **Context.** [`Context`] holds what every FAP shares: each mesh's world and face-frame
//!   positions, its topology and a BVH of its surface, the face frame and the FAPU.
//! * **Regions** ([`region`]) are polygons of FPs in the face's frontal projection, cut by the
//!   face's openings (the inner lip and eyelid contours, found as chains of mesh edges), and
//!   grown over mesh edges from the FP; membership is exact, so nothing outside moves.
//! * **Weights** ([`weights`]) say how much of the FP's displacement each region vertex follows:
//!   the paper's quadratic, an exponential falloff, the eyebrow rule, radial, constant. The
//!   FAPs of one lip contour share it along x ([`contour_group`]), and across the lower lip the
//!   inner and outer FAPs share the band between the contours ([`lip_band`]), so that a stream's
//!   lip FAPs at one value move the lip by that value.
//! * **Fold guard** ([`fold`]): a group moving by weight × D keeps a triangle's orientation
//!   exactly while `1 + D·∇w > 0`; slide and translate weights are projected until every skin
//!   triangle's compression at the range ends is below [`fold::MAX_COMPRESSION`], and slide
//!   vertices whose depth on the skin would still turn a triangle over follow the FP's depth
//!   by their weight instead.
//! * **Modelers**, one per kind: [`slide`] (the FP and its region stay on the skin, with interval
//!   borders where the FP's path crosses facet edges), [`translate`], [`rotate`] (eyelids, jaw)
//!   and [`object_transform`] (eyeballs, pupils, head), plus [`high_level`] (visemes and
//!   expressions from the low-level tables).
//! * **Tables.** Displacements are written in each mesh's local frame, per FAP unit
//!   ([`table`]); [`provenance`] records why each vertex moves; [`metrics`] measures the result
//!   against the bar (FP accuracy, locality, fold-overs, surface departure, leakage, mirror).
//!
//! # Example
//!
//! ```no_run
//! # fn model() -> fdt_semantics::FaceModel { unimplemented!() }
//! use fdt_model::{compile, CompileOptions};
//! let model = model(); // resolved by fdt-semantics from a scene and its semantics.toml
//! let out = compile(&model, &CompileOptions::default());
//! for c in out.coverage.iter().filter(|c| !c.implemented) {
//!     println!("FAP {} not implemented: {}", c.fap, c.reason);
//! }
//! ```
//!
//! Compilation is deterministic: FAPs run in parallel (rayon) but are collected in FAP order,
//! and no hash-map order reaches the output.

pub mod compile;
pub mod context;
pub mod contour_group;
pub mod fold;
pub mod high_level;
pub mod lip_band;
pub mod metrics;
pub mod object_transform;
pub mod opening;
pub mod pivot;
pub mod projection;
pub mod provenance;
pub mod region;
pub mod rotate;
pub mod slide;
pub mod surface;
pub mod table;
pub mod topology;
pub mod translate;
pub mod weights;

pub use compile::{
    CompileOptions, Compiled, FapCoverage, FapOutput, NotImplemented, Note, compile, in_pool,
};
pub use context::{Context, MeshGeom};
pub use provenance::{FapProvenance, OffSkin, Provenance, Target, VertexWhy, Why};
pub use region::{Region, RegionVertex};
