//! A frame of FAP values: what drives the evaluator.

/// Number of FAPs (`1..=68`).
pub const FAP_COUNT: usize = 68;

/// Full amplitude of a high-level FAP: `viseme_blend` and the expression intensities run
/// `0..=63`, and the FaceDefTables of FAPs 1 and 2 are built so that amplitude 63 is the full
/// viseme or expression.
pub const HIGH_LEVEL_FULL: f64 = 63.0;

/// FAP 1: two visemes and the blend between them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VisemeBlend {
    /// `viseme_select1` (0 = none, 1..=14).
    pub select1: u8,
    /// `viseme_select2` (0 = none, 1..=14).
    pub select2: u8,
    /// `viseme_blend`, 0..=63: 63 is viseme 1 fully, 0 is viseme 2 fully.
    pub blend: f64,
}

/// FAP 2: two expressions with independent intensities.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExpressionBlend {
    /// `expression_select1` (0 = neutral, 1..=6).
    pub select1: u8,
    /// `expression_intensity1`, 0..=63.
    pub intensity1: f64,
    /// `expression_select2` (0 = neutral, 1..=6).
    pub select2: u8,
    /// `expression_intensity2`, 0..=63.
    pub intensity2: f64,
}

/// The FAP values of one frame.
///
/// Low-level FAPs 3..=68 are in FAP units (a value of `None` means "not sent": the FAP
/// contributes nothing). FAPs 1 and 2 are the high-level [`VisemeBlend`] and
/// [`ExpressionBlend`]; the slots `values[0]` and `values[1]` are ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct FapValues {
    /// `values[n - 1]` is FAP `n`.
    pub values: [Option<f64>; FAP_COUNT],
    /// FAP 1, if sent.
    pub viseme: Option<VisemeBlend>,
    /// FAP 2, if sent.
    pub expression: Option<ExpressionBlend>,
}

impl Default for FapValues {
    fn default() -> FapValues {
        FapValues::new()
    }
}

impl FapValues {
    /// No FAP set: the neutral face.
    pub fn new() -> FapValues {
        FapValues {
            values: [None; FAP_COUNT],
            viseme: None,
            expression: None,
        }
    }

    /// Low-level values from an array in FAP order (`values[0]` is FAP 1), with NaN (or any
    /// non-finite number) meaning "not set"; entries for FAPs 1 and 2 and beyond 68 are ignored.
    ///
    /// ```
    /// let mut v = [f64::NAN; 68];
    /// v[18] = 120.0; // FAP 19
    /// let faps = fdt_table::FapValues::from_slice(&v);
    /// assert_eq!(faps.get(19), Some(120.0));
    /// assert_eq!(faps.get(20), None);
    /// ```
    pub fn from_slice(values: &[f64]) -> FapValues {
        let mut faps = FapValues::new();
        for (i, &v) in values.iter().enumerate().take(FAP_COUNT).skip(2) {
            faps.set(i as u8 + 1, v);
        }
        faps
    }

    /// Sets low-level FAP `fap_id` (3..=68; other numbers are ignored) to `value` FAP units.
    /// A non-finite value clears the FAP.
    pub fn set(&mut self, fap_id: u8, value: f64) -> &mut FapValues {
        if let Some(slot) = self.slot_mut(fap_id) {
            *slot = value.is_finite().then_some(value);
        }
        self
    }

    /// The value of low-level FAP `fap_id`, if set (always `None` for 1, 2 and numbers > 68).
    pub fn get(&self, fap_id: u8) -> Option<f64> {
        match fap_id {
            3..=68 => self.values[usize::from(fap_id) - 1].filter(|v| v.is_finite()),
            _ => None,
        }
    }

    fn slot_mut(&mut self, fap_id: u8) -> Option<&mut Option<f64>> {
        match fap_id {
            3..=68 => self.values.get_mut(usize::from(fap_id) - 1),
            _ => None,
        }
    }

    /// The amplitude that drives the table `(fap_id, high_level_select)`, or `None` when that
    /// table does not act in this frame.
    ///
    /// * FAPs 3..=68: the FAP value; `high_level_select` is ignored.
    /// * FAP 1 (visemes): the table of viseme `k` is driven by `blend` if `select1 == k`, plus
    ///   `63 − blend` if `select2 == k`. That is `viseme1·(blend/63) + viseme2·(1 − blend/63)`
    ///   on tables built for amplitudes 0..=63; selecting the same viseme twice gives it fully.
    /// * FAP 2 (expressions): the table of expression `k` is driven by `intensity1` if
    ///   `select1 == k`, plus `intensity2` if `select2 == k` (`expr1·(i1/63) + expr2·(i2/63)`).
    /// * Select 0 (neutral / none) drives no table. A zero amplitude acts as "not set".
    pub fn amplitude(&self, fap_id: u8, high_level_select: u8) -> Option<f64> {
        let a = match fap_id {
            1 => {
                let v = self.viseme?;
                let mut a = 0.0;
                let mut hit = false;
                if v.select1 != 0 && v.select1 == high_level_select {
                    a += v.blend;
                    hit = true;
                }
                if v.select2 != 0 && v.select2 == high_level_select {
                    a += HIGH_LEVEL_FULL - v.blend;
                    hit = true;
                }
                hit.then_some(a)?
            }
            2 => {
                let e = self.expression?;
                let mut a = 0.0;
                let mut hit = false;
                if e.select1 != 0 && e.select1 == high_level_select {
                    a += e.intensity1;
                    hit = true;
                }
                if e.select2 != 0 && e.select2 == high_level_select {
                    a += e.intensity2;
                    hit = true;
                }
                hit.then_some(a)?
            }
            _ => self.get(fap_id)?,
        };
        (a.is_finite() && a != 0.0).then_some(a)
    }
}
