//! MPEG-4 facial animation parameter streams in the ASCII `.fap` format.
//!
//! A `.fap` file is the text form of a FAP stream that MPEG-4 face players (XFACE, GRETA,
//! VRENG) read and write. It holds a sequence of frames; each frame sends some of the 68
//! facial animation parameters (FAPs):
//!
//! ```text
//! # comment lines start with '#'
//! 2.1 joy.fap 25 2                      <- header: version, name, frames per second, frame count
//! 0 0 1 1 0 … (68 values, 0 or 1)       <- mask line: which FAPs this frame sends
//! 0 120 -40                             <- data line: frame index, then one value per masked FAP
//! …
//! ```
//!
//! * Low-level FAPs 3..=68 carry one number each, in FAP units (FAPU).
//! * FAP 1 (viseme) carries four: `viseme_select1 viseme_select2 viseme_blend viseme_def`.
//! * FAP 2 (expression) carries six: `expression_select1 expression_intensity1
//!   expression_select2 expression_intensity2 init_face expression_def`.
//! * GRETA writes 69 mask values (the 68 FAPs in their standard positions and one extra trailing
//!   value); the reader accepts that dialect with a warning and ignores the extra value.
//!
//! # Concepts
//!
//! * [`FapStream`] is one parsed file: its [`Header`] and its [`FapFrame`]s, each frame with
//!   exactly what the file sent (a mask and the values of the masked FAPs).
//! * [`read`] parses text into a stream, reporting every problem as a
//!   [`fdt_diag::Diagnostic`] with the line, the column, a caret and a hint.
//!   [`load`] reads a file from disk first (a file that is not UTF-8 is an input error at its
//!   first bad byte). [`write()`] prints a stream back in the same format (`read(write(s)) == s`).
//! * A FAP that a frame does not send keeps its last sent value, as decoders do.
//!   [`Decoder`] carries that state from frame to frame and turns each frame into the
//!   [`fdt_table::FapValues`] the evaluator takes; [`FapStream::fap_values`] decodes a whole
//!   stream.
//!
//! ```
//! use fdt_diag::SourceMap;
//! let text = "2.1 demo 25 2\n\
//!             0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n\
//!             0 512\n\
//!             0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n\
//!             1\n";
//! let mut sources = SourceMap::new();
//! let file = sources.add("demo.fap", text);
//! let (stream, warnings) = fdt_fap::read(sources.text(file), file).unwrap();
//! assert!(warnings.is_empty());
//! assert_eq!(stream.header.fps, 25.0);
//! let frames = stream.fap_values();
//! // FAP 3 (open_jaw) is sent in frame 0 and held in frame 1.
//! assert_eq!(frames[0].get(3), Some(512.0));
//! assert_eq!(frames[1].get(3), Some(512.0));
//! assert_eq!(fdt_fap::write(&stream), fdt_fap::write(&fdt_fap::read(&fdt_fap::write(&stream), file).unwrap().0));
//! ```

mod decode;
mod load;
mod read;
mod stream;
mod write;

pub use decode::Decoder;
pub use load::{LoadError, load};
pub use read::read;
pub use stream::{ExpressionFields, FapFrame, FapStream, Header, VisemeFields};
pub use write::write;

/// Number of FAPs in a mask line of the standard dialect.
pub const MASK_LEN: usize = 68;

/// Number of mask values GRETA writes (one extra trailing value).
pub const GRETA_MASK_LEN: usize = 69;

/// Values FAP 1 (viseme) takes in a data line.
pub const VISEME_FIELDS: usize = 4;

/// Values FAP 2 (expression) takes in a data line.
pub const EXPRESSION_FIELDS: usize = 6;
