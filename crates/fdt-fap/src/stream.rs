//! The parsed form of a `.fap` file: header and frames as sent.

use fdt_table::FapValues;

use crate::MASK_LEN;
use crate::decode::Decoder;

/// The header line `version name fps nframes`.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// Format version as written, normally `2.0` or `2.1`.
    pub version: String,
    /// The stream name (XFACE writes a file name or `Xface::FapFile`); may hold spaces.
    pub name: String,
    /// Frames per second (XFACE reads it as a float).
    pub fps: f64,
    /// Number of frames the header announces.
    pub frame_count: usize,
}

/// The four fields of FAP 1: two visemes and the blend between them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VisemeFields {
    /// `viseme_select1`, 0..=14 (0 = none).
    pub select1: u8,
    /// `viseme_select2`, 0..=14 (0 = none).
    pub select2: u8,
    /// `viseme_blend`, 0..=63: 63 is viseme 1 fully, 0 is viseme 2 fully.
    pub blend: f64,
    /// `viseme_def`: 1 asks the decoder to store the viseme as a definition (informative).
    pub def: u8,
}

/// The six fields of FAP 2: two expressions with their intensities.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExpressionFields {
    /// `expression_select1`, 0..=6 (0 = neutral).
    pub select1: u8,
    /// `expression_intensity1`, 0..=63.
    pub intensity1: f64,
    /// `expression_select2`, 0..=6 (0 = neutral).
    pub select2: u8,
    /// `expression_intensity2`, 0..=63.
    pub intensity2: f64,
    /// `init_face` (informative).
    pub init_face: u8,
    /// `expression_def` (informative).
    pub def: u8,
}

/// One frame as the file sent it.
#[derive(Debug, Clone, PartialEq)]
pub struct FapFrame {
    /// The frame index written at the start of the data line (XFACE uses it to synchronise).
    pub index: u64,
    /// `mask[n - 1]`: whether FAP `n` is sent in this frame.
    pub mask: [bool; MASK_LEN],
    /// `values[n - 1]`: the value of low-level FAP `n` (3..=68) in FAP units, meaningful only
    /// where the mask is set; 0 elsewhere. Slots 0 and 1 (FAPs 1 and 2) are unused.
    pub values: [f64; MASK_LEN],
    /// FAP 1, present exactly when `mask[0]` is set.
    pub viseme: Option<VisemeFields>,
    /// FAP 2, present exactly when `mask[1]` is set.
    pub expression: Option<ExpressionFields>,
}

impl FapFrame {
    /// A frame with index `index` that sends nothing.
    pub fn empty(index: u64) -> FapFrame {
        FapFrame {
            index,
            mask: [false; MASK_LEN],
            values: [0.0; MASK_LEN],
            viseme: None,
            expression: None,
        }
    }

    /// Sends low-level FAP `fap` (3..=68; other numbers are ignored) with `value` FAP units.
    pub fn set(&mut self, fap: u8, value: f64) -> &mut FapFrame {
        if (3..=68).contains(&fap) {
            let i = usize::from(fap) - 1;
            self.mask[i] = true;
            self.values[i] = value;
        }
        self
    }

    /// Sends FAP 1.
    pub fn set_viseme(&mut self, v: VisemeFields) -> &mut FapFrame {
        self.mask[0] = true;
        self.viseme = Some(v);
        self
    }

    /// Sends FAP 2.
    pub fn set_expression(&mut self, e: ExpressionFields) -> &mut FapFrame {
        self.mask[1] = true;
        self.expression = Some(e);
        self
    }

    /// The value this frame sends for low-level FAP `fap`, if it sends one.
    pub fn get(&self, fap: u8) -> Option<f64> {
        let i = usize::from(fap).checked_sub(1)?;
        (fap >= 3 && *self.mask.get(i)?).then(|| self.values[i])
    }

    /// Number of FAPs sent in this frame.
    pub fn sent_count(&self) -> usize {
        self.mask.iter().filter(|&&m| m).count()
    }
}

/// A whole `.fap` stream.
#[derive(Debug, Clone, PartialEq)]
pub struct FapStream {
    /// The header line.
    pub header: Header,
    /// The frames in file order.
    pub frames: Vec<FapFrame>,
}

impl FapStream {
    /// An empty stream with a `2.1` header at `fps` frames per second.
    pub fn new(name: impl Into<String>, fps: f64) -> FapStream {
        FapStream {
            header: Header {
                version: "2.1".into(),
                name: name.into(),
                fps,
                frame_count: 0,
            },
            frames: Vec::new(),
        }
    }

    /// Appends a frame and keeps the header's frame count in step.
    pub fn push(&mut self, frame: FapFrame) {
        self.frames.push(frame);
        self.header.frame_count = self.frames.len();
    }

    /// The FAP values of every frame, with FAPs not sent in a frame holding their last value.
    pub fn fap_values(&self) -> Vec<FapValues> {
        let mut d = Decoder::new();
        self.frames.iter().map(|f| d.to_fap_values(f)).collect()
    }

    /// The FAP values of frame `i` (hold-last-value over frames `0..=i`), or `None` past the end.
    pub fn frame_values(&self, i: usize) -> Option<FapValues> {
        let mut d = Decoder::new();
        let mut out = None;
        for f in self.frames.get(..=i)? {
            out = Some(d.to_fap_values(f));
        }
        out
    }

    /// Duration of the stream in seconds (`frames / fps`); 0 for a non-positive frame rate.
    pub fn duration(&self) -> f64 {
        if self.header.fps > 0.0 {
            self.frames.len() as f64 / self.header.fps
        } else {
            0.0
        }
    }
}
