//! The small hand-made test head (tests/heads/small-head.wrl): seven objects, a few hundred
//! vertices, lips that can part and eyes whose pupils look forward.

use fdt_headgen::semantics::object_meshes;
use fdt_headgen::vrml_read::read_vrml;
use std::path::Path;

fn head() -> fdt_headgen::vrml_read::VrmlScene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/heads/small-head.wrl");
    read_vrml(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn seven_objects_and_a_few_hundred_vertices() {
    let s = head();
    let objects = [
        "Skin",
        "LeftEye",
        "RightEye",
        "UpperTeeth",
        "LowerTeeth",
        "Tongue",
        "MouthCavity",
    ];
    let mut total = 0;
    for o in objects {
        let m = object_meshes(&s.scene, o);
        assert!(!m.is_empty(), "{o} is missing");
        total += m
            .iter()
            .map(|&id| s.scene.mesh(id).positions.len())
            .sum::<usize>();
    }
    assert!((200..1000).contains(&total), "{total} vertices");
    assert_eq!(s.scene.roots.len(), 7);
}

#[test]
fn the_lips_are_separate_along_the_seam() {
    let s = head();
    let skin = object_meshes(&s.scene, "Skin")[0];
    let m = s.scene.mesh(skin);
    let (upper, lower) = ([201u32, 202, 203], [285u32, 286, 287]);
    for (u, l) in upper.iter().zip(&lower) {
        assert_eq!(m.positions[*u as usize], m.positions[*l as usize]);
    }
    for poly in m.polygons.iter() {
        let a = poly.iter().any(|v| upper.contains(v));
        let b = poly.iter().any(|v| lower.contains(v));
        assert!(!(a && b), "polygon {poly:?} bridges the lips");
    }
    // Every vertex is used: nothing dangles inside the openings.
    let mut used = vec![false; m.positions.len()];
    for &v in &m.polygons.indices {
        used[v as usize] = true;
    }
    assert!(used.iter().all(|&u| u));
}

#[test]
fn pupils_are_the_front_of_the_eyes() {
    let s = head();
    for side in ["Left", "Right"] {
        let eye: Vec<_> = object_meshes(&s.scene, &format!("{side}Eye"))
            .into_iter()
            .flat_map(|m| s.scene.world_positions(m))
            .collect();
        let pupil = s
            .scene
            .world_positions(object_meshes(&s.scene, &format!("{side}Pupil"))[0]);
        assert!(
            eye.iter().all(|p| p.z <= pupil[0].z + 1e-9),
            "{side} pupil is not in front"
        );
    }
}
