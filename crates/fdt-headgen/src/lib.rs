//! The generator of fdt-build's reference head, and the pictures of the shipped models.
//!
//! The project ships two face models under `models/`:
//!
//! * `mediapipe-face`: the MediaPipe canonical face mesh, unchanged (468 vertices, a single
//!   sheet of skin whose mouth and eyes are closed by triangles);
//! * `reference-head`: a multi-object VRML97 head *made from* that face by this crate, with
//!   every object MPEG-4 facial animation needs: skin with an open mouth and eye openings,
//!   eyeballs (with iris and pupil) under Transforms centred on the eyeball, teeth, tongue,
//!   mouth cavity and shoulders.
//!
//! # How the head is made
//!
//! [`obj::read_obj`] reads the face; [`head::build_head`] turns it into a [`scene::HeadScene`]
//! (a small tree of named Groups, Transforms and Shapes with triangle meshes):
//!
//! * the skin keeps the 468 face vertices in their order, so feature-point vertex numbers of
//!   the face carry over; every new vertex is appended after them;
//! * the triangles that close the mouth (between the upper and lower inner-lip contours,
//!   [`topology::INNER_LIP_UPPER`], [`topology::INNER_LIP_LOWER`]) are removed and the two
//!   contours are brought together on one seam: the lips touch (the MPEG-4 neutral face) but
//!   share only the two corner vertices, so they can part; each lip gets a short inner roll;
//! * the triangles inside the eyelid contours are removed; a strip from each lid margin into the
//!   eyeball closes the socket;
//! * the other objects are generated shapes ([`shapes`]) placed from the face's own landmarks.
//!
//! [`vrml::write_vrml`] writes the scene. Everything is deterministic: no hashing, no threads,
//! every coordinate rounded to a fixed grid ([`vrml::fmt_num`]), so the same input gives the same
//! bytes on every run and machine.
//!
//! # Pictures
//!
//! [`raster`] is a small orthographic software rasteriser with a built-in bitmap font;
//! [`semantics`] resolves the feature points of a model's `semantics.toml` (the subset of the
//! schema the shipped models use) so the pictures can mark and label them. [`vrml_read`] reads
//! back the VRML subset that [`vrml`] writes (and the hand-written test head uses) into an
//! [`fdt_scene::Scene`].
//!
//! ```
//! use fdt_headgen::vrml::fmt_num;
//! assert_eq!(fmt_num(1.0 / 3.0), "0.333333");
//! assert_eq!(fmt_num(-0.0000001), "0");
//! ```

pub mod atomic;
pub mod head;
pub mod obj;
pub mod pictures;
pub mod raster;
pub mod scene;
pub mod semantics;
pub mod shapes;
pub mod topology;
pub mod vrml;
pub mod vrml_read;

/// Reads the MediaPipe face (OBJ text) and returns the reference head as VRML97 text.
///
/// Deterministic: the same input gives the same bytes.
pub fn generate(face_obj: &str) -> Result<String, String> {
    let face = obj::read_obj(face_obj).map_err(|e| e.to_string())?;
    let head = head::build_head(&face)?;
    Ok(vrml::write_vrml(&head.scene))
}
