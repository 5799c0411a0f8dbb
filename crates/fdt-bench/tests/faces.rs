//! The benchmark faces are the shipped MediaPipe face, refined: same surface, same feature
//! points, and files that the project's own front ends read back as the same mesh.

use fdt_bench::face::{BaseFace, SKIN};
use fdt_bench::subdivide;

#[test]
fn subdivision_keeps_the_feature_points_and_frame() {
    let base = BaseFace::load().unwrap();
    let coarse = base.subdivided("1", 1).unwrap();
    let fine = base.subdivided("3", 3).unwrap();
    assert_eq!(coarse.vertex_count(), 468);
    assert_eq!(coarse.triangle_count(), 898);
    let m = base.skin().unwrap();
    let e = subdivide::edges(&m.triangles).len() as u64;
    assert_eq!(
        fine.vertex_count() as u64,
        subdivide::vertex_count(468, e, 898, 3)
    );
    assert_eq!(fine.triangle_count(), 898 * 9);
    assert_eq!(
        coarse.model.feature_points.keys().collect::<Vec<_>>(),
        fine.model.feature_points.keys().collect::<Vec<_>>()
    );
    for (id, fp) in &coarse.model.feature_points {
        let other = &fine.model.feature_points[id];
        assert!(
            (fp.position - other.position).length() < 1e-12,
            "FP {id} moved: {:?} vs {:?}",
            fp.position,
            other.position
        );
    }
    assert_eq!(coarse.model.fapu, fine.model.fapu);
}

#[test]
fn sizes_land_near_their_targets() {
    let base = BaseFace::load().unwrap();
    for (label, target) in fdt_bench::face::SIZES {
        let k = base.segments_for(target).unwrap();
        let m = base.skin().unwrap();
        let e = subdivide::edges(&m.triangles).len() as u64;
        let v = subdivide::vertex_count(468, e, 898, k) as f64;
        let ratio = v / target as f64;
        assert!((0.75..1.35).contains(&ratio), "{label}: {v} vertices");
    }
}

#[test]
fn written_files_read_back_as_the_same_mesh() {
    let base = BaseFace::load().unwrap();
    let face = base.subdivided("2", 2).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let files = face.write_files(dir.path()).unwrap();
    let want = face.skin().unwrap();
    for path in [&files.obj, &files.wrl] {
        let model = fdt_bench::stages::load(path, &files.semantics).unwrap();
        let scene = &model.scene;
        let node = scene.find_node(SKIN).unwrap();
        let meshes = scene.meshes_under(node);
        assert_eq!(meshes.len(), 1, "{}", path.display());
        let got = scene.mesh(meshes[0]);
        assert_eq!(got.positions.len(), want.positions.len());
        assert_eq!(got.polygons, want.polygons, "{}", path.display());
        for (a, b) in got.positions.iter().zip(&want.positions) {
            assert!((*a - *b).abs().max_element() <= 1e-6, "{a:?} vs {b:?}");
        }
        assert_eq!(
            model.feature_points.len(),
            face.model.feature_points.len(),
            "{}",
            path.display()
        );
    }
}
