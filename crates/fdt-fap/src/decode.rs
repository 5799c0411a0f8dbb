//! Hold-last-value decoding: from frames as sent to complete FAP vectors.

use fdt_table::{ExpressionBlend, FapValues, VisemeBlend};

use crate::stream::FapFrame;

/// Carries the FAP state of a stream from frame to frame.
///
/// A FAP that a frame does not send keeps the value it last had (decoders do this; a stream
/// sends only what changes). Before a FAP is first sent it is not set: it contributes nothing,
/// which is the neutral face.
///
/// ```
/// use fdt_fap::{Decoder, FapFrame};
/// let mut d = Decoder::new();
/// let mut f0 = FapFrame::empty(0);
/// f0.set(19, 300.0);
/// let mut f1 = FapFrame::empty(1);
/// f1.set(3, 100.0);
/// assert_eq!(d.to_fap_values(&f0).get(3), None);
/// let v = d.to_fap_values(&f1);
/// assert_eq!((v.get(3), v.get(19)), (Some(100.0), Some(300.0)));
/// ```
#[derive(Debug, Clone, Default)]
pub struct Decoder {
    state: FapValues,
}

impl Decoder {
    /// A decoder at the neutral face (nothing sent yet).
    pub fn new() -> Decoder {
        Decoder::default()
    }

    /// Applies `frame` to the state and returns the complete FAP values of that frame.
    pub fn to_fap_values(&mut self, frame: &FapFrame) -> FapValues {
        for fap in 3..=68u8 {
            if let Some(v) = frame.get(fap) {
                self.state.set(fap, v);
            }
        }
        if let Some(v) = frame.viseme.filter(|_| frame.mask[0]) {
            self.state.viseme = Some(VisemeBlend {
                select1: v.select1,
                select2: v.select2,
                blend: v.blend,
            });
        }
        if let Some(e) = frame.expression.filter(|_| frame.mask[1]) {
            self.state.expression = Some(ExpressionBlend {
                select1: e.select1,
                intensity1: e.intensity1,
                select2: e.select2,
                intensity2: e.intensity2,
            });
        }
        self.state.clone()
    }

    /// The current state (the values of the last decoded frame).
    pub fn state(&self) -> &FapValues {
        &self.state
    }
}
