//! Materials: the tables' optics reach the file as glTF extensions (used, never required) over a
//! core fallback, vein relief as normal maps with tangents, and `--materials core` writes a
//! clean file without any extension. What the real clients apply is checked in tests/clients.rs.

mod common;
use common::*;
use florigen::species::{self, Optics};

/// The optics a material was made from: the whorl's for `…petal.<w>`, the leaves' for
/// `…leaf.<stage>`, none for the rest.
fn optics_of<'a>(table: &'a species::SpeciesTable, material: &str) -> Option<&'a Optics> {
    let organ = material.rsplit_once("petal.").map(|(_, w)| w);
    if let Some(whorl) = organ.and_then(|w| w.parse::<usize>().ok()) {
        return table.flower.whorls[whorl].optics.as_ref();
    }
    if material.contains("leaf.") {
        return table.leaves.optics.as_ref();
    }
    None
}

#[test]
fn every_bundled_table_gives_its_organs_optics_and_the_file_carries_exactly_them() {
    let mut checked = 0;
    for name in SPECIES {
        let table = species::load(&table_path(name)).unwrap();
        let materials = file_materials(&glb(name));
        for m in &materials {
            let Some(o) = optics_of(&table, &m.name) else {
                assert!(
                    m.extensions.is_empty(),
                    "{name} {}: no optics, no extension",
                    m.name
                );
                continue;
            };
            let close = |ext: &str, field: &str, want: f64| {
                let got = factor(&m.extensions, ext, field);
                assert!(
                    got.is_some_and(|g| (g - want).abs() < 1e-6),
                    "{name} {}: {ext}.{field} = {got:?}, table says {want}",
                    m.name
                );
            };
            if o.transmission > 0.0 {
                close(
                    "KHR_materials_transmission",
                    "transmissionFactor",
                    o.transmission,
                );
            }
            if o.ior != 1.5 {
                close("KHR_materials_ior", "ior", o.ior);
            }
            if o.specular != 1.0 {
                close("KHR_materials_specular", "specularFactor", o.specular);
            }
            if o.sheen_color.is_some() {
                close(
                    "KHR_materials_sheen",
                    "sheenRoughnessFactor",
                    o.sheen_roughness,
                );
            }
            if o.clearcoat > 0.0 {
                close("KHR_materials_clearcoat", "clearcoatFactor", o.clearcoat);
            }
            assert_eq!(
                m.normal_map,
                o.vein_relief > 0.0,
                "{name} {}: normal map",
                m.name
            );
            checked += 1;
        }
        let gltf = gltf::Gltf::open(glb(name)).unwrap();
        let json = gltf.document.as_json();
        assert!(
            json.extensions_required.is_empty(),
            "{name}: nothing required"
        );
        let mut declared: Vec<&String> =
            materials.iter().flat_map(|m| m.extensions.keys()).collect();
        declared.sort();
        declared.dedup();
        let used: Vec<&String> = json.extensions_used.iter().collect();
        assert_eq!(
            used, declared,
            "{name}: extensionsUsed lists exactly what materials use"
        );
    }
    // Every bundled species gives optics to its leaves and at least one whorl.
    assert!(
        checked >= 2 * SPECIES.len(),
        "only {checked} materials with optics checked"
    );
}

#[test]
fn meshes_with_a_normal_map_carry_unit_tangents_with_a_handedness_sign() {
    let mut checked = 0;
    for name in SPECIES {
        let (doc, buffers, _) = gltf::import(glb(name)).unwrap();
        for mesh in doc.meshes() {
            for prim in mesh.primitives() {
                let has_map = prim.material().normal_texture().is_some();
                let reader = prim.reader(|b| Some(&buffers[b.index()]));
                let tangents: Option<Vec<[f32; 4]>> = reader.read_tangents().map(|t| t.collect());
                assert_eq!(tangents.is_some(), has_map, "{name} {:?}", mesh.name());
                for t in tangents.into_iter().flatten() {
                    let length = glam::Vec3::new(t[0], t[1], t[2]).length();
                    assert!(
                        (length - 1.0).abs() < 1e-4 && t[3].abs() == 1.0,
                        "{name}: {t:?}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 0, "no tangent checked");
}

#[test]
fn core_materials_write_no_extension_and_keep_colours_and_normal_maps_validator_clean() {
    let dir = tempfile::tempdir().unwrap();
    run_ok(
        florigen()
            .args(["build", "gardenia", "lotus", "--materials", "core", "-o"])
            .arg(dir.path()),
    );
    let files: Vec<_> = ["gardenia", "lotus"]
        .iter()
        .map(|n| dir.path().join(format!("{n}.glb")))
        .collect();
    for (file, name) in files.iter().zip(["gardenia", "lotus"]) {
        let core = file_materials(file);
        let extended = file_materials(&glb(name));
        assert_eq!(core.len(), extended.len(), "{name}: same materials");
        for (c, e) in core.iter().zip(&extended) {
            assert!(
                c.extensions.is_empty(),
                "{name} {}: core has extensions",
                c.name
            );
            assert_eq!((&c.name, c.normal_map), (&e.name, e.normal_map), "{name}");
        }
        let gltf = gltf::Gltf::open(file).unwrap();
        assert!(gltf.document.as_json().extensions_used.is_empty(), "{name}");
    }
    assert_validator_clean(&files);
}

#[test]
fn impossible_optics_are_refused_naming_the_field_and_the_range() {
    let text = std::fs::read_to_string(table_path("tulip")).unwrap();
    let mut table: serde_json::Value = serde_json::from_str(&text).unwrap();
    let optics = &mut table["flower"]["whorls"][1]["optics"];
    optics["transmission"] = serde_json::json!(1.5);
    optics["ior"] = serde_json::json!(0.5);
    table["leaves"]["optics"]["sheen_color"] = serde_json::json!("green");
    let problems = species::parse(&table.to_string()).unwrap_err();
    let says = |path: &str, words: &str| {
        assert!(
            problems
                .iter()
                .any(|p| p.path == path && p.message.contains(words)),
            "{path}: {problems:?}"
        );
    };
    says("flower.whorls[1].optics.transmission", "[0, 1]");
    says("flower.whorls[1].optics.ior", "[1, 2.5]");
    says("leaves.optics.sheen_color", "#rrggbb");
}
