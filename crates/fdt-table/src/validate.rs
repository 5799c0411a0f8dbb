//! Checks that a [`FaceDefTables`] obeys the rules of the standard and of this crate.
//!
//! The writer refuses tables that fail these checks and the reader applies the same checks to
//! what it decodes, so a table that crosses a `.fdt` file is always well formed.

use crate::ir::{FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable};

/// Largest FAP number (FAPs are `1..=68`).
pub const MAX_FAP_ID: u8 = 68;
/// Largest `highLevelSelect` BIFS allows (`[1, 64]`).
pub const MAX_HIGH_LEVEL_SELECT: u8 = 64;

/// A rule of the table IR that some table breaks.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{location}: {message}")]
pub struct TableError {
    /// Where: e.g. `table 3 (FAP 19, highLevelSelect 1), mesh 0 (target "face")`.
    pub location: String,
    /// What is wrong, in words.
    pub message: String,
}

impl TableError {
    pub(crate) fn new(location: impl Into<String>, message: impl Into<String>) -> TableError {
        TableError {
            location: location.into(),
            message: message.into(),
        }
    }
}

/// Describes table `t` for error messages.
pub(crate) fn table_location(t: usize, table: &FapTable) -> String {
    format!(
        "table {t} (FAP {}, highLevelSelect {})",
        table.fap_id, table.high_level_select
    )
}

impl FaceDefTables {
    /// Checks every table; see [`FapTable::validate`].
    pub fn validate(&self) -> Result<(), TableError> {
        for (t, table) in self.tables.iter().enumerate() {
            table.validate_at(&table_location(t, table))?;
        }
        Ok(())
    }
}

impl FapTable {
    /// Checks the FAP number (`1..=68`), `highLevelSelect` (`1..=64`) and every mesh and transform.
    pub fn validate(&self) -> Result<(), TableError> {
        self.validate_at(&format!(
            "FAP {}, highLevelSelect {}",
            self.fap_id, self.high_level_select
        ))
    }

    /// Checks only `fapID` and `highLevelSelect`, not the meshes and transforms.
    pub(crate) fn validate_ids(&self, loc: &str) -> Result<(), TableError> {
        if !(1..=MAX_FAP_ID).contains(&self.fap_id) {
            return Err(TableError::new(
                loc,
                format!("fapID {} is outside 1..=68", self.fap_id),
            ));
        }
        if !(1..=MAX_HIGH_LEVEL_SELECT).contains(&self.high_level_select) {
            return Err(TableError::new(
                loc,
                format!(
                    "highLevelSelect {} is outside 1..=64",
                    self.high_level_select
                ),
            ));
        }
        Ok(())
    }

    fn validate_at(&self, loc: &str) -> Result<(), TableError> {
        self.validate_ids(loc)?;
        for (m, mesh) in self.meshes.iter().enumerate() {
            mesh.validate().map_err(|e| {
                TableError::new(format!("{loc}, mesh {m} ({})", e.location), e.message)
            })?;
        }
        for (x, tr) in self.transforms.iter().enumerate() {
            tr.validate().map_err(|e| {
                TableError::new(format!("{loc}, transform {x} ({})", e.location), e.message)
            })?;
        }
        Ok(())
    }
}

impl FaceDefMesh {
    /// Number of intervals: `borders.len() - 1` (0 for an empty border list).
    pub fn interval_count(&self) -> usize {
        self.borders.len().saturating_sub(1)
    }

    /// Index `z` of the border that is 0, if there is one.
    pub fn zero_index(&self) -> Option<usize> {
        self.borders.iter().position(|&b| b == 0)
    }

    /// The displacements of the `m`-th listed vertex, one per interval, if it exists.
    pub fn vertex_displacements(&self, m: usize) -> Option<&[[f32; 3]]> {
        let n = self.interval_count();
        self.displacements
            .get(m.checked_mul(n)?..m.checked_add(1)?.checked_mul(n)?)
    }

    /// Checks: borders strictly increasing with exactly one 0; `displacements.len() ==
    /// interval_count() * indices.len()`; every displacement finite.
    pub fn validate(&self) -> Result<(), TableError> {
        let loc = format!("target {:?}", self.target);
        if self.borders.is_empty() {
            return Err(TableError::new(
                loc,
                "intervalBorders is empty; it must contain 0",
            ));
        }
        if let Some(w) = self.borders.windows(2).position(|w| w[0] >= w[1]) {
            return Err(TableError::new(
                loc,
                format!(
                    "intervalBorders are not strictly increasing: border {} is {} and border {} is {}",
                    w,
                    self.borders[w],
                    w + 1,
                    self.borders[w + 1]
                ),
            ));
        }
        if self.zero_index().is_none() {
            return Err(TableError::new(
                loc,
                format!(
                    "intervalBorders {:?} do not contain 0; exactly one border must be 0",
                    self.borders
                ),
            ));
        }
        let expected = self.interval_count().checked_mul(self.indices.len());
        if expected != Some(self.displacements.len()) {
            return Err(TableError::new(
                loc,
                format!(
                    "{} displacements for {} intervals × {} vertices (expected {})",
                    self.displacements.len(),
                    self.interval_count(),
                    self.indices.len(),
                    self.interval_count() * self.indices.len()
                ),
            ));
        }
        if let Some(i) = first_non_finite(&self.displacements) {
            return Err(TableError::new(
                loc,
                format!("displacement {i} {:?} is not finite", self.displacements[i]),
            ));
        }
        Ok(())
    }
}

/// The index of the first displacement with a NaN or infinite component.
///
/// Tables are checked on every evaluation by [`crate::eval_mesh_table`], so the common case
/// (all finite) is a branch-free scan of blocks that the compiler vectorises; only a block
/// with a bad value is searched element by element.
fn first_non_finite(displacements: &[[f32; 3]]) -> Option<usize> {
    const BLOCK: usize = 256;
    for (b, block) in displacements.chunks(BLOCK).enumerate() {
        // An f32 is not finite exactly when its exponent bits are all ones.
        let bad = block.as_flattened().iter().fold(false, |acc, c| {
            acc | (c.to_bits() & 0x7f80_0000 == 0x7f80_0000)
        });
        if bad {
            let i = block
                .iter()
                .position(|d| d.iter().any(|c| !c.is_finite()))?;
            return Some(b * BLOCK + i);
        }
    }
    None
}

impl FaceDefTransform {
    /// Checks that every number of the transform is finite.
    pub fn validate(&self) -> Result<(), TableError> {
        let all = self
            .rotation
            .iter()
            .chain(&self.scale)
            .chain(&self.translation);
        if all.into_iter().any(|c| !c.is_finite()) {
            return Err(TableError::new(
                format!("target {:?}", self.target),
                "rotationDef, scaleDef or translationDef has a non-finite number",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_non_finite_finds_the_first_bad_value_in_any_block() {
        for len in [1usize, 255, 256, 257, 1000] {
            assert_eq!(first_non_finite(&vec![[1.0, -2.0, 3.5]; len]), None);
            for bad in [0, len / 2, len - 1] {
                for c in 0..3 {
                    for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
                        let mut d = vec![[0.5f32; 3]; len];
                        d[bad][c] = v;
                        if bad + 1 < len {
                            d[len - 1][2] = f32::NAN;
                        }
                        assert_eq!(first_non_finite(&d), Some(bad), "len {len}, at {bad}");
                    }
                }
            }
        }
        assert_eq!(first_non_finite(&[[f32::MAX, f32::MIN, 0.0]]), None);
    }
}
