//! The glTF writer's FAP names are a copy of the standard's table (`fdt-formats` does not depend
//! on the semantics crate at run time); this keeps the copy true to `semantics/mpeg4/faps.toml`.

use fdt_formats::gltf_out::FAP_NAMES;

#[test]
fn fap_names_are_the_standards() {
    let std = fdt_semantics::standard::standard();
    for (i, name) in FAP_NAMES.iter().enumerate() {
        let n = u8::try_from(i + 1).unwrap();
        let def = std
            .fap(n)
            .unwrap_or_else(|| panic!("FAP {n} is in the standard table"));
        assert_eq!(*name, def.name, "FAP {n}");
    }
    assert!(std.fap(69).is_none(), "the standard has 68 FAPs");
}
