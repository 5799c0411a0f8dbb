//! Writers and readers of fdt-build's text and interchange outputs: the MPEG-4 face scene
//! (BIFS-text / VRML), JSON and glTF; and `inspect`, a summary of any output file.
//!
//! # Concepts
//!
//! * **[`OutputModel`]** is what every writer takes: the [`Scene`](fdt_scene::Scene) as read
//!   (local coordinates, DEF names, materials, textures), the compiled
//!   [`FaceDefTables`](fdt_table::FaceDefTables), the feature points (label and world
//!   position) and the [`AddedPivot`]s: Transforms the modelers want inserted because the input
//!   has none where a FaceDefTransform needs one (an eyeball's centre, the neck).
//! * **Targets.** A FaceDefMesh names its mesh by the mesh's label
//!   ([`Scene::mesh_label`](fdt_scene::Scene::mesh_label)); a FaceDefTransform names a
//!   Transform node or an added pivot. Writers resolve these names against the scene and refuse
//!   (with [`mpeg4_vrml::WriteError`]) a target that names nothing.
//! * **[`Format`]** is chosen by the output extension ([`Format::from_path`]) or `--format`
//!   (its [`FromStr`](std::str::FromStr)); text formats may go to standard output.
//! * **[`mpeg4_vrml`]** writes `Face { fdp FDP { featurePointsCoord … faceSceneGraph [ … ]
//!   faceDefTables [ … ] } }` in three [`Flavour`](mpeg4_vrml::Flavour)s — `.wrl` (MPEG-4
//!   nodes used directly), `.bt` (GPAC BIFS-text: no header, no PROTO) and `vrml97` (the MPEG-4
//!   nodes declared as PROTOs so that any VRML97 parser reads the file without warnings) — and
//!   reads any of them back through the project's VRML front end.
//! * **[`json`]** writes and reads a documented, versioned schema
//!   ([`json::SCHEMA_NAME`], [`json::SCHEMA_VERSION`]) with a stable key order.
//! * **[`gltf_out`]** writes glTF 2.0 (one morph target per table interval) and
//!   **[`gltf_tables`]** reads the tables back from it.
//! * **[`inspect`]** summarises a `.fdt`, `.wrl`/`.bt`, `.json`, `.glb` or `.gltf` file: model,
//!   objects and their sizes, table counts and bytes, which FAPs, visemes and expressions are
//!   covered.
//!
//! # Guarantees
//!
//! * **Round trip:** compile → write → read gives the same table IR in every format (for glTF,
//!   the normal form [`gltf_tables`] describes); numbers
//!   are printed shortest-round-trip (`f32` for tables, `f64` for geometry), see [`number`].
//! * **Determinism:** the same model gives the same bytes, on every run and thread count (no
//!   hash-map order anywhere; names are assigned in arena order, see [`names`]).
//! * **No panics** on any input file; errors carry file:line:col and a hint.
//!
//! ```
//! use fdt_formats::{Format, OutputModel, json, mpeg4_vrml::{self, Flavour}};
//! let scene = fdt_scene::Scene::default();
//! let tables = fdt_table::FaceDefTables::default();
//! let model = OutputModel::new("head", &scene, &tables);
//! assert_eq!("vrml97".parse::<Format>(), Ok(Format::Vrml97));
//! let bt = mpeg4_vrml::write(&model, Flavour::Bt).unwrap();
//! assert!(!bt.contains("PROTO"));
//! assert_eq!(json::read(&json::write(&model)).unwrap().tables, tables);
//! ```

pub mod format;
pub mod gltf_out;
pub mod gltf_tables;
pub mod inspect;
pub mod json;
pub mod model;
pub mod mpeg4_vrml;
pub mod names;
pub mod number;

pub use format::{Format, UnknownFormat};
pub use model::{AddedPivot, OutputModel};
