//! Every generated file: clean in the Khronos validator, importable by the `gltf` crate with the
//! nodes, meshes and textures the contract names, finite, above ground, and reproducible.

mod common;
use common::*;
use florigen::geometry::bezier::Resolution;
use florigen::geometry::plant;
use florigen::gltf_reader;

#[test]
fn every_species_passes_the_khronos_validator_with_no_errors_or_warnings() {
    let files: Vec<_> = SPECIES.iter().map(|s| glb(s)).collect();
    assert_validator_clean(&files);
}

#[test]
fn validator_catches_broken_files_so_a_clean_report_means_something() {
    let broken = repo().join("tests/data/broken_accessor_oob.glb");
    assert!(validate(&[broken])[0].errors > 0);
}

#[test]
fn gltf_importer_finds_the_contract_nodes_meshes_and_textures() {
    for name in SPECIES {
        let table = florigen::species::load(&table_path(name)).unwrap();
        let (doc, buffers, images) =
            gltf::import(glb(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let names: Vec<&str> = doc.nodes().filter_map(|n| n.name()).collect();
        // The plant as the library resolves its table: leaves listed and arranged, every flower.
        let plant = plant::grow(&table, Resolution::default());
        assert!(!plant.flowers.is_empty(), "{name}: no flower");
        for required in ["stem", name] {
            assert!(names.contains(&required), "{name}: node {required} missing");
        }
        let leaf = |n: &&&str| {
            n.strip_prefix("leaf.")
                .is_some_and(|i| i.parse::<usize>().is_ok())
        };
        let leaves = plant.leaves.placements.len();
        assert!(leaves > 0, "{name}: no leaf resolved");
        assert_eq!(names.iter().filter(leaf).count(), leaves, "{name}: leaves");
        let mut checked = 0;
        for i in 0..leaves {
            for stage in ["spring", "summer", "autumn", "senescent"] {
                let stage = florigen::names::leaf_stage(i, stage);
                assert!(names.contains(&stage.as_str()), "{name}: {stage}");
                checked += 1;
            }
        }
        assert_eq!(checked, 4 * leaves);
        for flower in &plant.flowers {
            let head = flower.frame.name.as_str();
            assert!(names.contains(&head), "{name}: node {head} missing");
            if table.flower.receptacle_visible {
                let receptacle = flower.part_name("receptacle");
                assert!(names.contains(&receptacle.as_str()), "{name}: {receptacle}");
            }
        }
        for (w, whorl) in table.flower.whorls.iter().enumerate() {
            // Every flower's petals of this whorl, all sharing one mesh.
            let prefixes: Vec<String> = plant
                .flowers
                .iter()
                .map(|f| f.part_name(&format!("petal.{w}.")))
                .collect();
            let petals: Vec<_> = doc
                .nodes()
                .filter(|n| {
                    n.name()
                        .is_some_and(|s| prefixes.iter().any(|p| s.starts_with(p.as_str())))
                })
                .collect();
            assert_eq!(
                petals.len(),
                whorl.count as usize * plant.flowers.len(),
                "{name}: whorl {w}"
            );
            let meshes: std::collections::BTreeSet<_> =
                petals.iter().map(|p| p.mesh().unwrap().index()).collect();
            assert_eq!(
                meshes.len(),
                1,
                "{name}: petals of whorl {w} share one mesh"
            );
            let mesh = petals[0].mesh().unwrap();
            let prim = mesh.primitives().next().unwrap();
            assert_eq!(
                prim.morph_targets().len(),
                2,
                "{name}: opening and bloom targets"
            );
            assert!(
                prim.material().double_sided(),
                "{name}: petals are double-sided"
            );
            assert!(prim
                .material()
                .pbr_metallic_roughness()
                .base_color_texture()
                .is_some());
        }
        // Textures: stem, four leaf seasons, one per whorl, a normal map for the leaves and each
        // whorl whose optics give vein relief, one per side-axis colour; all embedded.
        let relief = |o: &Option<florigen::species::Optics>| {
            o.as_ref().is_some_and(|o| o.vein_relief > 0.0) as usize
        };
        let normal_maps = relief(&table.leaves.optics)
            + table
                .flower
                .whorls
                .iter()
                .map(|w| relief(&w.optics))
                .sum::<usize>();
        // Side axes of a colour other than the stem's have a bark texture per colour.
        let axis_colours: std::collections::BTreeSet<&str> = plant
            .axis_shapes
            .iter()
            .filter_map(|s| s.colour.as_ref())
            .filter(|c| **c != table.stem.color)
            .map(|c| c.0.as_str())
            .collect();
        assert_eq!(
            doc.textures().count(),
            5 + table.flower.whorls.len() + normal_maps + axis_colours.len(),
            "{name}: textures"
        );
        // Identical images are stored once and shared by their textures: no two images of the
        // file hold the same pixels, and every texture has one.
        let pixels: std::collections::BTreeSet<&[u8]> =
            images.iter().map(|i| i.pixels.as_slice()).collect();
        assert_eq!(pixels.len(), images.len(), "{name}: an image stored twice");
        assert!(
            images.len() <= doc.textures().count() && images.len() >= 5,
            "{name}: {} images for {} textures",
            images.len(),
            doc.textures().count()
        );
        assert!(
            buffers.len() == 1
                && matches!(
                    doc.buffers().next().unwrap().source(),
                    gltf::buffer::Source::Bin
                ),
            "{name}: self-contained"
        );
        assert!(
            doc.animations().any(|a| a.name() == Some("bloom")),
            "{name}: bloom clip"
        );
    }
}

#[test]
fn every_resource_name_carries_the_species_so_plants_never_share_one() {
    // Engines that write each material, mesh or texture to a file named after it (Godot) reuse
    // one that exists: a name shared by two species would give the second its colours.
    let mut seen = std::collections::BTreeMap::new();
    for name in SPECIES {
        let (doc, _, _) = gltf::import(glb(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let owned = |n: Option<&str>| n.map(str::to_string);
        let resources: Vec<(&str, Option<String>)> = doc
            .materials()
            .map(|m| ("material", owned(m.name())))
            .chain(doc.meshes().map(|m| ("mesh", owned(m.name()))))
            .chain(doc.textures().map(|t| ("texture", owned(t.name()))))
            .chain(doc.images().map(|i| ("image", owned(i.name()))))
            .collect();
        assert!(
            resources.len() > 10,
            "{name}: {} resources",
            resources.len()
        );
        for (kind, resource) in resources {
            let resource = resource.unwrap_or_else(|| panic!("{name}: unnamed {kind}"));
            assert!(
                resource.starts_with(&format!("{name}.")),
                "{name}: {kind} {resource} does not carry the species"
            );
            if let Some(other) = seen.insert((kind, resource.clone()), name) {
                assert_eq!(other, name, "{kind} {resource} in {other} and {name}");
            }
        }
    }
    assert!(seen.len() > 10 * SPECIES.len(), "{} names", seen.len());
}

#[test]
fn every_accessor_value_is_finite_and_normals_are_unit() {
    for name in SPECIES {
        let asset = gltf_reader::load(&glb(name)).unwrap();
        for mesh in &asset.meshes {
            for prim in &mesh.primitives {
                assert!(
                    prim.positions.iter().all(|p| p.is_finite()),
                    "{name}/{}",
                    mesh.name
                );
                for n in &prim.normals {
                    assert!(
                        (n.length() - 1.0).abs() < 1e-4,
                        "{name}/{}: normal {n:?}",
                        mesh.name
                    );
                }
                for (dp, dn) in &prim.targets {
                    assert!(dp.iter().chain(dn).all(|v| v.is_finite()));
                }
            }
        }
    }
}

#[test]
fn nothing_is_below_the_ground_in_the_bud_or_in_full_bloom() {
    for name in SPECIES {
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let bloom = asset.clip("bloom").unwrap();
        for t in [0.0, bloom.duration() * 0.5, bloom.duration()] {
            // (The fall, seasons and lifecycle clips are checked over their whole length in
            // tests/fall.rs and tests/seasons.rs.)
            for (node, low) in lowest_vertices(&asset, Some(bloom), t, |_| true) {
                assert!(low >= -1e-4, "{name}: {node} reaches y = {low} at t = {t}");
            }
        }
    }
}

#[test]
fn same_tables_give_byte_identical_files() {
    let again = tempfile::tempdir().unwrap();
    let out = florigen()
        .args(["build", "-o"])
        .arg(again.path())
        .output()
        .unwrap();
    assert!(out.status.success());
    for name in SPECIES {
        let a = std::fs::read(glb(name)).unwrap();
        let b = std::fs::read(again.path().join(format!("{name}.glb"))).unwrap();
        assert!(a == b, "{name}: rebuilt file differs");
    }
}

#[test]
fn plant_proportions_match_the_tables() {
    // Stem height, each flower's position and each open flower's size, read back from the file.
    let mut checked = 0;
    for name in SPECIES {
        let table = florigen::species::load(&table_path(name)).unwrap();
        let plant = plant::grow(&table, Resolution::default());
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let stem_height: f64 = table.stem.segments.iter().map(|s| s.height_m).sum();
        let longest = table
            .flower
            .whorls
            .iter()
            .map(|w| w.shapes.bloom.length_m)
            .fold(0.0, f64::max);
        let bloom = asset.clip("bloom").unwrap();
        // Where each node stands at rest in the plant's frame (a flower hangs under the stem
        // joint it rides on: its own translation is from that joint).
        let rest = gltf_reader::Pose::rest(&asset).world(&asset);
        for flower in &plant.flowers {
            let node = asset.node(&flower.frame.name).unwrap();
            let at = rest[node].transform_point3(glam::Vec3::ZERO).as_dvec3();
            assert!(
                (at - flower.frame.translation).length() < 1e-5,
                "{name}: {} at {at} in the file, {} in the table",
                flower.frame.name,
                flower.frame.translation
            );
            let on_stem_top = flower.plan.site == florigen::species::FlowerSite::StemTip
                && flower.pedicel.is_none();
            if on_stem_top {
                assert!((at.y - stem_height).abs() < 1e-5, "{name}: on the stem top");
            }
            // An unopened bud stays small; an open flower is about its petals' size.
            let (min, max) = florigen::preview::clip_bounds(&asset, Some(bloom), 2, Some(node));
            let size = (max - min).max_element() as f64;
            let low = if flower.plan.opens { 0.8 } else { 0.1 };
            assert!(
                size > low * longest && size < 2.6 * longest,
                "{name} {}: flower size {size} vs petal {longest}",
                flower.frame.name
            );
            checked += 1;
        }
    }
    assert!(checked > SPECIES.len(), "{checked} flowers");
}
