//! Software previews of faces: pictures of a posed face without a GPU.
//!
//! fdt-build draws its previews (the frames of `play --png`, the expression and viseme
//! pictures of `render`) itself, so that they come out the same on every machine:
//!
//! * [`pose`] poses a scene for a vector of FAP values: each table-driven mesh is deformed by
//!   the [`fdt_table::Evaluator`] and each table-driven Transform set, giving a copy of the
//!   scene whose world positions are the animated face. It also counts triangle flips.
//! * [`raster`] draws a scene with an orthographic [`raster::View`] (the front view by
//!   default): a z-buffer so the nearest surface wins, Lambert shading with interpolated
//!   vertex normals, the materials' diffuse colours, both sides of a triangle lit so that the
//!   inside of the mouth, the teeth and the tongue show where the lips part, and 2×2
//!   supersampling against jagged edges.
//! * [`image`] holds the RGB [`image::Image`], its PNG encoding and
//!   [`image::contact_sheet`], which lays pictures out in a grid with a label under each,
//!   written with the built-in 5×7 [`font`].
//!
//! ```
//! use fdt_render::{image::contact_sheet, raster::{DrawMesh, View, render}};
//! use glam::DVec3;
//! let p = [DVec3::new(0., 0., 0.), DVec3::new(1., 0., 0.), DVec3::new(0., 1., 0.)];
//! let view = View::fit_front(&p, 64);
//! let img = render(&view, &[DrawMesh { positions: &p, triangles: &[[0, 1, 2]], color: [1., 0., 0.] }]);
//! let sheet = contact_sheet(&[(img, "TRIANGLE".into())], 1, None);
//! assert!(sheet.to_png().unwrap().starts_with(b"\x89PNG"));
//! ```

pub mod font;
pub mod image;
pub mod pose;
pub mod raster;
