//! Transform composition against brute-force 4×4 matrices written out element by element.
//!
//! The reference here uses no glam composition: rotation matrices come from Rodrigues'
//! formula and products from a triple loop, so a mistake in `TransformFields::matrix()`,
//! `Scene::world_matrix` or the glTF matrix decomposition cannot hide behind the same code.

use fdt_scene::{AxisAngle, GroupKind, Node, NodeId, NodeKind, Scene, TransformFields, gltf_in};
use glam::{DMat4, DVec3};
use proptest::prelude::*;

type M4 = [[f64; 4]; 4]; // m[row][col]

fn identity() -> M4 {
    let mut m = [[0.0; 4]; 4];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    m
}

fn mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; 4]; 4];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            for k in 0..4 {
                *cell += a[i][k] * b[k][j];
            }
        }
    }
    c
}

fn translation(t: DVec3) -> M4 {
    let mut m = identity();
    m[0][3] = t.x;
    m[1][3] = t.y;
    m[2][3] = t.z;
    m
}

fn scale(s: DVec3) -> M4 {
    let mut m = identity();
    m[0][0] = s.x;
    m[1][1] = s.y;
    m[2][2] = s.z;
    m
}

/// Rodrigues: R = cos θ I + sin θ [k]× + (1 − cos θ) k kᵀ, for a unit axis k.
fn rotation(r: AxisAngle) -> M4 {
    let len = (r.axis.x * r.axis.x + r.axis.y * r.axis.y + r.axis.z * r.axis.z).sqrt();
    if len == 0.0 {
        return identity();
    }
    let (x, y, z) = (r.axis.x / len, r.axis.y / len, r.axis.z / len);
    let (s, c) = r.angle.sin_cos();
    let t = 1.0 - c;
    [
        [c + x * x * t, x * y * t - z * s, x * z * t + y * s, 0.0],
        [y * x * t + z * s, c + y * y * t, y * z * t - x * s, 0.0],
        [z * x * t - y * s, z * y * t + x * s, c + z * z * t, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

fn inverse_rotation(r: AxisAngle) -> M4 {
    rotation(AxisAngle {
        axis: r.axis,
        angle: -r.angle,
    })
}

/// T·C·R·SR·S·SR⁻¹·C⁻¹, the seven matrices of VRML97 §6.52.
fn brute(f: &TransformFields) -> M4 {
    let seven = [
        translation(f.translation),
        translation(f.center),
        rotation(f.rotation),
        rotation(f.scale_orientation),
        scale(f.scale),
        inverse_rotation(f.scale_orientation),
        translation(-f.center),
    ];
    seven.iter().fold(identity(), |acc, m| mul(&acc, m))
}

fn assert_close(got: DMat4, want: &M4, tol: f64) -> Result<(), TestCaseError> {
    for (i, row) in want.iter().enumerate() {
        for (j, &w) in row.iter().enumerate() {
            let g = got.col(j)[i];
            prop_assert!(
                (g - w).abs() <= tol * (1.0 + w.abs()),
                "element [{i}][{j}]: {g} vs {w}\n{got:?}\n{want:?}"
            );
        }
    }
    Ok(())
}

fn vec3(r: f64) -> impl Strategy<Value = DVec3> {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn axis_angle() -> impl Strategy<Value = AxisAngle> {
    (vec3(1.0), -7.0..7.0f64).prop_map(|(axis, angle)| AxisAngle { axis, angle })
}

fn fields() -> impl Strategy<Value = TransformFields> {
    (
        vec3(10.0),
        axis_angle(),
        (vec3(3.0), prop::bool::ANY).prop_map(|(s, same)| {
            // Nonzero scales, sometimes uniform.
            let s = s.signum() * (s.abs() + DVec3::splat(0.1));
            if same { DVec3::splat(s.x) } else { s }
        }),
        axis_angle(),
        vec3(5.0),
    )
        .prop_map(
            |(translation, rotation, scale, scale_orientation, center)| TransformFields {
                translation,
                rotation,
                scale,
                scale_orientation,
                center,
            },
        )
}

/// A chain of nodes: each level a Transform or a Group (Groups must not contribute).
fn chain(levels: &[(TransformFields, bool)]) -> (Scene, NodeId) {
    let mut scene = Scene::default();
    let mut parent = None;
    for (f, is_group) in levels {
        let id = NodeId(scene.nodes.len() as u32);
        scene.nodes.push(Node {
            name: None,
            parent,
            children: Vec::new(),
            kind: if *is_group {
                NodeKind::Group(GroupKind::Group)
            } else {
                NodeKind::Transform(*f)
            },
            use_of: None,
            span: None,
        });
        match parent {
            Some(p) => scene.nodes[p.0 as usize].children.push(id),
            None => scene.roots.push(id),
        }
        parent = Some(id);
    }
    (scene, parent.unwrap())
}

proptest! {
    #[test]
    fn matrix_equals_the_product_of_the_seven_matrices(f in fields()) {
        assert_close(f.matrix(), &brute(&f), 1e-9)?;
    }

    #[test]
    fn world_matrix_is_the_product_along_the_path(
        levels in proptest::collection::vec((fields(), prop::bool::weighted(0.25)), 1..6)
    ) {
        let (scene, leaf) = chain(&levels);
        let want = levels
            .iter()
            .filter(|(_, g)| !g)
            .fold(identity(), |acc, (f, _)| mul(&acc, &brute(f)));
        // Products of several scaled levels grow; compare relative to their size.
        assert_close(scene.world_matrix(leaf), &want, 1e-8)?;
    }

    /// Any non-singular affine matrix (including shear and reflection) decomposes into
    /// Transform fields that give it back.
    #[test]
    fn gltf_matrix_decomposition_round_trips(
        cols in proptest::collection::vec(-3.0..3.0f64, 9),
        t in vec3(10.0),
    ) {
        let mut m: M4 = identity();
        for c in 0..3 {
            for r in 0..3 {
                m[r][c] = cols[c * 3 + r];
            }
        }
        m[0][3] = t.x;
        m[1][3] = t.y;
        m[2][3] = t.z;
        let g = DMat4::from_cols_array_2d(&[
            [m[0][0], m[1][0], m[2][0], 0.0],
            [m[0][1], m[1][1], m[2][1], 0.0],
            [m[0][2], m[1][2], m[2][2], 0.0],
            [t.x, t.y, t.z, 1.0],
        ]);
        let det = glam::DMat3::from_mat4(g).determinant();
        prop_assume!(det.abs() > 1e-3);
        let (f, exact) = gltf_in::decompose(&g);
        prop_assert!(exact);
        prop_assert_eq!(f.center, DVec3::ZERO);
        assert_close(f.matrix(), &m, 1e-7)?;
        assert_close(f.matrix(), &brute(&f), 1e-9)?;
    }
}

#[test]
fn singular_matrix_is_flagged_approximate() {
    let m = DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0));
    let (_, exact) = gltf_in::decompose(&m);
    assert!(!exact);
    let mut p = DMat4::IDENTITY;
    p.x_axis.w = 0.5;
    assert!(!gltf_in::decompose(&p).1, "projective");
}
