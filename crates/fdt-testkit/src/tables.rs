//! Table pieces that several test suites build: the worked example of the decode rule and a
//! one-transform rotation table.

use fdt_table::{FaceDefMesh, FaceDefTransform, FapTable, TransformField};

/// The worked example of the piecewise-linear decode rule (docs/fdt-format.md): borders
/// `-1000, 0, 500, 1000` (three intervals, zero at border 1) over the two vertices `indices`
/// of `target`, displacements vertex-major: the first vertex `(1,0,0) (0.9,0,0) (1.5,0,4)`,
/// the second `(0.8,0,0) (0.7,0,0) (2,0,0)`.
///
/// ```
/// let m = fdt_testkit::tables::worked_example("face", [50, 51]);
/// assert_eq!(m.borders.len() - 1, 3);
/// assert_eq!(m.displacements.len(), 3 * m.indices.len());
/// ```
pub fn worked_example(target: &str, indices: [u32; 2]) -> FaceDefMesh {
    FaceDefMesh {
        target: target.into(),
        borders: vec![-1000, 0, 500, 1000],
        indices: indices.to_vec(),
        displacements: vec![
            [1.0, 0.0, 0.0],
            [0.9, 0.0, 0.0],
            [1.5, 0.0, 4.0],
            [0.8, 0.0, 0.0],
            [0.7, 0.0, 0.0],
            [2.0, 0.0, 0.0],
        ],
    }
}

/// A table of FAP `fap_id` that only moves vertices: `meshes`, no transforms.
/// `high_level_select` is the viseme or expression number of a high-level FAP (1 otherwise).
///
/// ```
/// let m = fdt_testkit::tables::worked_example("face", [50, 51]);
/// let t = fdt_testkit::tables::mesh_table(4, 1, vec![m]);
/// assert!(t.transforms.is_empty());
/// ```
pub fn mesh_table(fap_id: u8, high_level_select: u8, meshes: Vec<FaceDefMesh>) -> FapTable {
    FapTable {
        fap_id,
        high_level_select,
        meshes,
        transforms: vec![],
    }
}

/// A table of FAP `fap_id` (highLevelSelect 1) that only rotates the Transform `target` about
/// +y by 1e-5 radians per FAP unit, as an eyeball-yaw FAP (23, 24) does.
///
/// ```
/// let t = fdt_testkit::tables::rotation_table(23, "LeftEye");
/// assert_eq!(t.transforms[0].rotation, [0.0, 1.0, 0.0, 1e-5]);
/// ```
pub fn rotation_table(fap_id: u8, target: &str) -> FapTable {
    FapTable {
        fap_id,
        high_level_select: 1,
        meshes: vec![],
        transforms: vec![FaceDefTransform {
            target: target.into(),
            field: TransformField::Rotation,
            rotation: [0.0, 1.0, 0.0, 1e-5],
            scale: [1.0, 1.0, 1.0],
            translation: [0.0, 0.0, 0.0],
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fdt_table::{FaceDefTables, eval_mesh_table};

    #[test]
    fn the_worked_example_decodes_as_the_standard_says() {
        // At FAP 600 vertex 50 gets 500 units of interval 1 and 100 of interval 2:
        // 500·(0.9,0,0) + 100·(1.5,0,4) = (600, 0, 400).
        let m = worked_example("face", [50, 51]);
        let t = FaceDefTables {
            tables: vec![mesh_table(4, 1, vec![m.clone()])],
        };
        assert_eq!(t.validate(), Ok(()));
        let mut out = vec![[0.0; 3]; 52];
        assert_eq!(eval_mesh_table(&m, 600.0, &mut out), Ok(0));
        assert!((out[50][0] - 600.0).abs() < 1e-3, "{:?}", out[50]);
        assert!((out[50][2] - 400.0).abs() < 1e-3, "{:?}", out[50]);
    }

    #[test]
    fn the_rotation_table_is_valid() {
        let t = FaceDefTables {
            tables: vec![rotation_table(23, "LeftEye")],
        };
        assert_eq!(t.validate(), Ok(()));
    }
}
