//! FaceDefTables: the MPEG-4 facial animation tables of one model, how a player evaluates
//! them, and the binary `.fdt` file that carries them.
//!
//! This is the crate a player embeds: it depends only on `thiserror`, `crc32fast` and `serde`,
//! never prints, never panics on input, and evaluates a 500 k-vertex face in milliseconds.
//!
//! # FaceDefTables
//!
//! MPEG-4 animates a face by FAPs (facial animation parameters): 68 numbers per frame, each in
//! its FAP unit (a fraction of a facial distance, or 1e-5 rad). A *FaceDefTables* ([`ir`])
//! tells a decoder what each FAP does to one particular model:
//!
//! * [`FapTable`]: one per FAP number (`fap_id`), and for the high-level FAPs 1 (visemes) and
//!   2 (expressions) one per viseme or expression (`high_level_select`);
//! * [`FaceDefMesh`]: the displacement of some vertices of one mesh, piecewise linear in the
//!   FAP value: interval borders, vertex indices, one displacement per vertex per interval;
//! * [`FaceDefTransform`]: the change of one Transform node's rotation, scale or translation.
//!
//! [`FaceDefTables::validate`] checks the rules ([`validate`]); the writer and reader enforce them.
//!
//! # The decode rule
//!
//! With borders `I_0 < … < I_{N−1}`, exactly one `I_z = 0`, and `D_k` a vertex's displacement
//! per FAP unit on interval `[I_k, I_{k+1}]`, the vertex moves at FAP value `F` by the integral
//! of that piecewise-constant velocity from 0 to `F` ([`decode`]):
//!
//! * `F ≥ 0`, `F ∈ [I_k, I_{k+1}]`: `(F − I_k)·D_k + Σ_{i=z}^{k−1} (I_{i+1} − I_i)·D_i`;
//! * `F < 0`: the mirror image; outside the borders the end intervals extrapolate linearly;
//! * the offsets of all FAPs add up.
//!
//! Transforms follow [`transform`]: rotation `(axis, angle·F)` after the neutral rotation,
//! `scale = neutral + scaleDef·F`, `translation = neutral + translationDef·F` (assumptions
//! where the standard's text was not at hand; they live in that one module). High-level FAPs
//! drive the table of viseme/expression `k` with the blend or intensity value, tables being
//! built for amplitudes 0..=63 ([`FapValues::amplitude`]).
//!
//! [`Evaluator`] precomputes the cumulative sums per interval, interval-major, so evaluating
//! a table costs one multiply-add per listed vertex. The standard's worked example:
//!
//! ```
//! use fdt_table::{Evaluator, FaceDefMesh, FaceDefTables, FapTable, FapValues};
//! let tables = FaceDefTables { tables: vec![FapTable {
//!     fap_id: 4, high_level_select: 1, transforms: vec![],
//!     meshes: vec![FaceDefMesh {
//!         target: "face".into(),
//!         borders: vec![-1000, 0, 500, 1000],
//!         indices: vec![50, 51],
//!         displacements: vec![[1., 0., 0.], [0.9, 0., 0.], [1.5, 0., 4.],
//!                             [0.8, 0., 0.], [0.7, 0., 0.], [2., 0., 0.]],
//!     }],
//! }]};
//! let evaluator = Evaluator::new(&tables);
//! let mut faps = FapValues::new();
//! faps.set(4, 600.0);
//! let offsets = evaluator.mesh_offsets("face", 52, &faps);
//! // P'50 = P50 + 500·(0.9, 0, 0) + 100·(1.5, 0, 4) = P50 + (600, 0, 400).
//! let [x, y, z] = offsets[50];
//! assert!((x - 600.0).abs() < 1e-3 && y == 0.0 && (z - 400.0).abs() < 1e-3);
//! ```
//!
//! # The `.fdt` format
//!
//! [`write_fdt`] and [`read_fdt`] ([`format`](mod@format)): a little-endian file with a 96-byte header
//! (magic, version, size, a 32-byte input hash for build caches, checksums), a section table
//! (kind, flags, offset, length, CRC-32 each; unknown optional sections skipped), a string
//! table, directory sections for tables, meshes and transforms, and 16-byte aligned arrays of
//! borders, indices and `f32` displacements that a player can use in place. The reader checks
//! every byte and bound and fails with a clear [`FdtError`]. The specification is
//! `docs/fdt-format.md` in the repository.
//!
//! ```
//! use fdt_table::{FaceDefTables, FdtMeta, FdtPivot, read_fdt, read_fdt_header, write_fdt};
//! // The Transform the compiler inserted around the eye, for players of the input scene.
//! let pivots = [FdtPivot { name: "LeftEye_yaw".into(), center: [3.0, 2.5, 3.4],
//!                          wraps: vec!["LeftEye".into()] }];
//! let meta = FdtMeta { input_hash: [1; 32], tool_version: "fdt-build 0.1.0",
//!                      model_name: "head", vertex_counts: &[("face", 468)], pivots: &pivots };
//! let bytes = write_fdt(&FaceDefTables::default(), &meta)?;
//! assert_eq!(read_fdt_header(&bytes)?.input_hash, [1; 32]);
//! let file = read_fdt(&bytes)?;
//! assert_eq!(file.vertex_counts, vec![("face".to_string(), 468)]);
//! assert_eq!(file.pivots, pivots);
//! assert_eq!(file.write_back()?, bytes);
//! # Ok::<(), fdt_table::FdtError>(())
//! ```

#![warn(missing_docs)]

pub mod decode;
pub mod evaluator;
pub mod faps;
pub mod format;
pub mod ir;
pub mod transform;
pub mod validate;

pub use decode::{eval_checked_mesh_table, eval_mesh_table, interval_of, vertex_offset};
pub use evaluator::Evaluator;
pub use faps::{ExpressionBlend, FAP_COUNT, FapValues, HIGH_LEVEL_FULL, VisemeBlend};
pub use format::{
    FdtError, FdtFile, FdtHeader, FdtMeta, FdtPivot, SectionInfo, read_fdt, read_fdt_header,
    write_fdt, write_fdt_to,
};
pub use ir::*;
pub use transform::{TransformState, apply_transform, compose_rotations};
pub use validate::TableError;
