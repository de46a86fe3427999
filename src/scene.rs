//! The scene handed to the writer: nodes, meshes with morph targets, materials, images and
//! animation clips as plain data. [`compose`] assembles it from the plant's geometry, textures
//! and clips; nothing here knows glTF's encoding, only its concepts (which every engine shares).

use crate::animation::{Clip, Track};
use crate::geometry::organs::{FlowerOrgans, PartNode};
use crate::geometry::plant::{
    FlowerGeometry, OrganSet, Placement, PlantGeometry, LEAF_KEYS, PETAL_KEYS,
};
use crate::geometry::Surface;
use crate::relief::NORMAL_MAP_SIZE;
use crate::species::{Optics, SpeciesTable};
use crate::texture::{self, Texture};
use glam::{Quat, Vec3};

/// A whole plant, ready to be written.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub nodes: Vec<Node>,
    /// Indices of the nodes at the top of the hierarchy.
    pub roots: Vec<usize>,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub clips: Vec<Clip>,
    /// Skeletons of skinned meshes.
    pub skins: Vec<Skin>,
    /// Facts about the plant for scripts (species, sources), stored as scene extras.
    pub extras: serde_json::Value,
}

#[derive(Clone, Debug)]
pub struct Node {
    /// Unique within the scene; tracks name their target node by it.
    pub name: String,
    pub mesh: Option<usize>,
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
    pub children: Vec<usize>,
    /// Default morph weights (one per target of the mesh), empty if unmorphed.
    pub weights: Vec<f32>,
    pub extras: Option<serde_json::Value>,
    /// The skin that deforms this node's mesh (then the node must be a root without a
    /// transform of its own: a skinned mesh ignores its node's transform).
    pub skin: Option<usize>,
}

/// A skeleton: joint nodes and each joint's inverse bind matrix (world → joint at rest).
#[derive(Clone, Debug)]
pub struct Skin {
    pub name: String,
    pub joints: Vec<usize>,
    pub inverse_bind: Vec<glam::Mat4>,
}

/// Up to four joints (indices into the skin's joint list) and their weights (summing to 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexSkin {
    pub joints: [u16; 4],
    pub weights: [f32; 4],
}

/// A mesh: the base shape and morph targets stored as differences from it.
#[derive(Clone, Debug)]
pub struct Mesh {
    pub name: String,
    pub surface: Surface,
    pub targets: Vec<MorphTarget>,
    pub material: usize,
    /// MikkTSpace tangents of the base shape (xyz, bitangent sign in w) where the material has
    /// a normal map, else empty. Targets do not morph them: the veins' relief is small, and the
    /// normal deltas already turn the frame's main axis.
    pub tangents: Vec<glam::Vec4>,
    /// Per vertex, its joints and weights if the mesh is skinned, else empty.
    pub skinning: Vec<VertexSkin>,
}

#[derive(Clone, Debug)]
pub struct MorphTarget {
    pub name: String,
    pub position_deltas: Vec<Vec3>,
    /// Normals are not linear in the control points: their deltas are exact at the key shapes
    /// and an approximation between them (renderers renormalise).
    pub normal_deltas: Vec<Vec3>,
}

#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    /// Linear RGBA factor, multiplied with the texture.
    pub base_colour: [f32; 4],
    /// Index into `Scene::textures`.
    pub texture: Option<usize>,
    pub roughness: f32,
    pub double_sided: bool,
    /// Index into `Scene::textures` of a tangent-space normal map (core glTF), if the organ's
    /// veins stand in relief.
    pub normal_texture: Option<usize>,
    /// Light through and over the tissue beyond core PBR; none = core material only.
    pub optics: Option<SurfaceOptics>,
}

/// What a material adds to core metallic-roughness (plain data; the writer picks the glTF
/// extensions). Core clients ignore it and still show the base colour and roughness.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceOptics {
    /// Thin-walled transmission, 0–1.
    pub transmission: f32,
    pub ior: f32,
    /// Dielectric specular strength, 0–1 (1 = core glTF).
    pub specular: f32,
    /// Sheen colour (linear RGB) and roughness, if velvety.
    pub sheen: Option<([f32; 3], f32)>,
    /// Clear-coat strength and roughness, if coated.
    pub clearcoat: Option<(f32, f32)>,
}

/// Which materials a build writes: `Extended` adds the optics of the table as glTF extensions
/// (used, never required); `Core` writes core metallic-roughness only. Normal maps are core glTF
/// and kept in both.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MaterialMode {
    #[default]
    Extended,
    Core,
}

impl MaterialMode {
    pub fn from_name(name: &str) -> Option<MaterialMode> {
        match name {
            "extended" => Some(MaterialMode::Extended),
            "core" => Some(MaterialMode::Core),
            _ => None,
        }
    }
}

impl Scene {
    /// The node of that name, if any.
    pub fn node_index(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }
}

impl MorphTarget {
    /// The difference `key − base`, vertex for vertex (same tessellation grid).
    pub fn between(name: &str, base: &Surface, key: &Surface) -> MorphTarget {
        assert_eq!(
            base.positions.len(),
            key.positions.len(),
            "key shapes share one grid"
        );
        MorphTarget {
            name: name.to_string(),
            position_deltas: key
                .positions
                .iter()
                .zip(&base.positions)
                .map(|(k, b)| *k - *b)
                .collect(),
            normal_deltas: key
                .normals
                .iter()
                .zip(&base.normals)
                .map(|(k, b)| *k - *b)
                .collect(),
        }
    }
}

fn node(placement: &Placement) -> Node {
    Node {
        name: placement.name.clone(),
        mesh: None,
        translation: placement.translation.as_vec3(),
        rotation: placement.rotation.as_quat().normalize(),
        scale: Vec3::splat(placement.scale as f32),
        children: Vec::new(),
        weights: Vec::new(),
        extras: None,
        skin: None,
    }
}

/// Builds the scene: `plant` at the root with `stem`, `leaf.<i>` and `flower`; under the flower
/// the `receptacle` (unless the table hides it), every `petal.<whorl>.<i>` and the organs
/// (`stamen.<i>`, `pistil`, `calyx`, `seed_head`, `column`, each with its parts as children). Petals of one whorl share one mesh whose
/// base is the bud and whose targets reach the later key shapes; leaves likewise share one.
/// `texture_size` is the largest edge the writer stores (`texture::Encoding::max_size`): the
/// leaf laminas are synthesised at the size they will be stored at.
pub fn compose(
    name: &str,
    table: &SpeciesTable,
    plant: &PlantGeometry,
    clips: Vec<Clip>,
    materials: MaterialMode,
    texture_size: u32,
) -> Scene {
    let mut scene = Scene::empty(name, table, clips);
    let (mut stem, stem_material) = scene.add_stem(table, plant);
    let leaf_nodes = scene.add_leaves(table, &plant.leaves, materials, texture_size);
    let parts = scene.add_flower_meshes(table, plant, materials);
    // Petals that fall one by one (or as a corolla) hang under a still node at their flower's
    // rest frame, not under the swaying flower (README, node table): at rest on the ground they
    // then hold one key, where under the flower every sway step of the flower had to be undone.
    let held_apart = crate::animation::fall::petals_held_apart(table);
    let (flowers, petal_holders): (Vec<Node>, Vec<Option<usize>>) = plant
        .flowers
        .iter()
        .map(|flower| scene.flower_node(flower, plant, &parts, held_apart))
        .unzip();
    let axis_nodes = scene.add_axes(table, plant, stem_material, table.seed);
    let flower_indices: Vec<usize> = flowers.into_iter().map(|f| scene.push_node(f)).collect();
    let anchors = crate::animation::sway::anchors(table, plant);
    // A bending side axis's mesh is skinned to joints of its own, which ride where it did.
    let bent: Vec<usize> = anchors.sides.iter().map(|s| axis_nodes[s.axis]).collect();
    let mounted = scene.mount_parts(
        plant,
        &anchors,
        [axis_nodes, leaf_nodes, flower_indices],
        &bent,
    );
    let (joints, base) = scene.skin_stem(&mut stem, &plant.stem_axis.centres, &mounted.riders);
    let stem_index = scene.push_node(stem);
    let bent_roots = scene.skin_side_axes(plant, &anchors, (&mounted.side_joints, &joints), &bent);
    let mut root = node(&Placement {
        name: name.to_string(),
        translation: glam::DVec3::ZERO,
        rotation: glam::DQuat::IDENTITY,
        scale: 1.0,
    });
    root.children = [
        vec![base],
        mounted.grounded,
        petal_holders.into_iter().flatten().collect(),
    ]
    .concat();
    let root_index = scene.push_node(root);
    // A skinned mesh ignores its node's transform: its node is a root of its own, beside the
    // plant's (as the validator wants), and its joints are in the plant's tree.
    scene.roots = [vec![root_index, stem_index], bent_roots].concat();
    scene
}

/// Where [`Scene::mount_parts`] put the plant's parts.
struct Mounted {
    /// (node, link) of every part riding on a stem link, for the stem's joints to take.
    riders: Vec<(usize, usize)>,
    /// Each bending side axis's joints, base first.
    side_joints: Vec<Vec<usize>>,
    /// The parts growing from the crown, which stand on the ground beside the stem.
    grounded: Vec<usize>,
}

impl Scene {
    /// A scene with nothing in it yet but its clips and the species' extras.
    fn empty(name: &str, table: &SpeciesTable, clips: Vec<Clip>) -> Scene {
        let mut scene = Scene {
            name: name.to_string(),
            nodes: Vec::new(),
            roots: Vec::new(),
            meshes: Vec::new(),
            materials: Vec::new(),
            textures: Vec::new(),
            clips,
            skins: Vec::new(),
            extras: serde_json::json!({
                "species": name,
                "common_name": table.common_name,
                "latin_name": table.latin_name,
                "sources": table.sources,
                "generator": concat!("florigen ", env!("CARGO_PKG_VERSION")),
            }),
        };
        if table.ground == crate::species::Ground::Water {
            // So that a client (our previews) draws the plane y = 0 as water; soil says nothing.
            scene.extras["ground"] = serde_json::json!("water");
        }
        scene
    }

    /// The stem's texture, material and skinned mesh, and its node (not yet pushed: its skin
    /// comes once its joints are); returns the node and the material the side axes share.
    fn add_stem(&mut self, table: &SpeciesTable, plant: &PlantGeometry) -> (Node, usize) {
        let stem_texture = self.add_texture(
            "stem",
            texture::stem(table.stem.color.rgb().unwrap_or_default(), table.seed),
        );
        let stem_material = self.add_material("stem", Some(stem_texture), [1.0; 4], 0.7);
        let stem_mesh = self.add_mesh("stem", plant.stem.clone(), Vec::new(), stem_material);
        self.meshes[stem_mesh].skinning = stem_skinning(&plant.stem, &plant.stem_axis.centres);
        let mut stem = node(&Placement {
            name: crate::names::STEM.into(),
            translation: glam::DVec3::ZERO,
            rotation: glam::DQuat::IDENTITY,
            scale: 1.0,
        });
        stem.mesh = Some(stem_mesh);
        (stem, stem_material)
    }

    /// Hangs each part (`nodes`: the side axes', the leaves' and the flowers', in that order)
    /// on the link `anchors` puts it on: the bending side axes (`bent`) get joints of their
    /// own, which take their riders and ride the stem link the axis grows from.
    fn mount_parts(
        &mut self,
        plant: &PlantGeometry,
        anchors: &crate::animation::sway::Anchors,
        [axis_nodes, leaf_nodes, flower_indices]: [Vec<usize>; 3],
        bent: &[usize],
    ) -> Mounted {
        let flower_links = anchors.flowers.iter().copied().map(Some).collect();
        let parts: Vec<(usize, Option<usize>)> = [
            (axis_nodes, anchors.axes.clone()),
            (leaf_nodes, anchors.leaves.clone()),
            (flower_indices, flower_links),
        ]
        .into_iter()
        .flat_map(|(nodes, links)| nodes.into_iter().zip(links))
        .filter(|(n, _)| !bent.contains(n))
        .collect();
        let mut riders: Vec<(usize, usize)> = parts
            .iter()
            .filter_map(|&(n, link)| link.map(|l| (n, l)))
            .collect();
        let side_joints = self.add_side_joints(plant, anchors, &mut riders);
        let side_roots: Vec<(usize, Option<usize>)> = anchors
            .sides
            .iter()
            .zip(&side_joints)
            .map(|(s, joints)| (joints[0], s.parent))
            .collect();
        riders.extend(side_roots.iter().filter_map(|&(n, l)| l.map(|l| (n, l))));
        // What grows from the crown stands on the ground, beside the stem.
        let grounded = parts
            .into_iter()
            .chain(side_roots)
            .filter(|(_, link)| link.is_none())
            .map(|(n, _)| n)
            .collect();
        Mounted {
            riders,
            side_joints,
            grounded,
        }
    }

    /// The stem's joints (holding `riders`) and its skin: the links' joints (index = link),
    /// then the fixed base's. Returns the joints and `stem.base`.
    fn skin_stem(
        &mut self,
        stem: &mut Node,
        centres: &[glam::DVec3],
        riders: &[(usize, usize)],
    ) -> (Vec<usize>, usize) {
        let (joints, base) = self.add_stem_joints(centres, riders);
        stem.skin = Some(self.skins.len());
        self.skins.push(Skin {
            name: self.resource_name("stem"),
            joints: [joints.clone(), vec![base]].concat(),
            inverse_bind: centres[..joints.len()]
                .iter()
                .chain([&centres[0]])
                .map(|c| glam::Mat4::from_translation(-c.as_vec3()))
                .collect(),
        });
        (joints, base)
    }
}

/// Each stem vertex rides on the joint of its frustum; a ring where two frustums meet (within
/// its radius of the joint along the axis) half on each, so the joint bends smoothly; caps and
/// the apex on their frustum's joint; the ring at the ground (and the bottom cap) on the fixed
/// base (skin joint `links`): the stem is clamped in the soil, where the chain's first hinge
/// would otherwise swing the ring's downwind side below the ground by r·θ. Unused slots are
/// joint 0 with weight 0.
fn stem_skinning(stem: &Surface, centres: &[glam::DVec3]) -> Vec<VertexSkin> {
    let links = centres.len() - 1;
    stem.positions
        .iter()
        .map(|p| {
            let p = p.as_dvec3();
            let k = crate::animation::sway::link_of(centres, p);
            let ring = |j: usize| {
                let d = (centres[j + 1] - centres[j]).normalize();
                let radius = (p - centres[j]).reject_from(d).length();
                ((p - centres[j]).dot(d)).abs() <= 0.5 * radius.max(1e-6)
            };
            let joint = |j: usize| VertexSkin {
                joints: [j as u16, 0, 0, 0],
                weights: [1.0, 0.0, 0.0, 0.0],
            };
            if k == 0 && ring(0) {
                return joint(links);
            }
            let junction = if k > 0 && ring(k) {
                Some(k)
            } else if k + 1 < links && ring(k + 1) {
                Some(k + 1)
            } else {
                None
            };
            match junction {
                Some(j) => VertexSkin {
                    joints: [j as u16 - 1, j as u16, 0, 0],
                    weights: [0.5, 0.5, 0.0, 0.0],
                },
                None => joint(k),
            }
        })
        .collect()
}

impl Scene {
    /// The stem's joints `stem.joint.<j>`, a chain from the ground (joint j at the base of
    /// frustum j, a child of joint j − 1, unturned at rest; joint 0 a child of the fixed
    /// `stem.base`), each holding the parts that ride on its frustum (`riders`: node, link),
    /// moved into its frame. Returns the joints (base first) and `stem.base`.
    fn add_stem_joints(
        &mut self,
        centres: &[glam::DVec3],
        riders: &[(usize, usize)],
    ) -> (Vec<usize>, usize) {
        let links = centres.len() - 1;
        let mut joints = vec![0; links];
        let mut above: Option<usize> = None;
        for j in (0..links).rev() {
            let mut children: Vec<usize> = riders
                .iter()
                .filter(|(_, link)| *link == j)
                .map(|&(n, _)| n)
                .collect();
            for &n in &children {
                self.nodes[n].translation -= centres[j].as_vec3();
            }
            children.extend(above);
            let parent = if j > 0 { centres[j - 1] } else { centres[0] };
            let mut joint = node(&Placement {
                name: crate::names::stem_joint(j),
                translation: centres[j] - parent,
                rotation: glam::DQuat::IDENTITY,
                scale: 1.0,
            });
            joint.children = children;
            joints[j] = self.push_node(joint);
            above = Some(joints[j]);
        }
        let mut base = node(&Placement {
            name: crate::names::STEM_BASE.into(),
            translation: centres[0],
            rotation: glam::DQuat::IDENTITY,
            scale: 1.0,
        });
        base.children = vec![joints[0]];
        let base = self.push_node(base);
        (joints, base)
    }
}

impl Scene {
    /// Each bending side axis's joints `<axis>.joint.<j>` (as the stem's: joint j at the base
    /// of its frustum j, a child of joint j − 1, unturned at rest; joint 0 placed relative to
    /// the stem joint it grows from, or to the plant's root for one from the ground), each
    /// holding the parts riding on its frustum (taken out of `riders`, moved into its frame).
    /// Joint 0 of each becomes a rider of the stem link the axis grows from (the caller's).
    /// Returns each axis's joints, base first.
    fn add_side_joints(
        &mut self,
        plant: &PlantGeometry,
        anchors: &crate::animation::sway::Anchors,
        riders: &mut Vec<(usize, usize)>,
    ) -> Vec<Vec<usize>> {
        anchors
            .sides
            .iter()
            .map(|side| {
                let links = side.links();
                let mut joints = vec![0; links];
                let mut above: Option<usize> = None;
                for j in (0..links).rev() {
                    let own = side.first + j;
                    let mut children: Vec<usize> = riders
                        .iter()
                        .filter(|(_, link)| *link == own)
                        .map(|&(n, _)| n)
                        .collect();
                    riders.retain(|(_, link)| *link != own);
                    for &n in &children {
                        self.nodes[n].translation -= side.centres[j].as_vec3();
                    }
                    children.extend(above);
                    let mut joint = node(&Placement {
                        name: crate::names::axis_joint(&plant.axes[side.axis].placement.name, j),
                        // Joint 0 in the plant's frame, as a rider (moved into its stem
                        // joint's frame with the other riders).
                        translation: match j {
                            0 => side.centres[0],
                            _ => side.centres[j] - side.centres[j - 1],
                        },
                        rotation: glam::DQuat::IDENTITY,
                        scale: 1.0,
                    });
                    joint.children = children;
                    joints[j] = self.push_node(joint);
                    above = Some(joints[j]);
                }
                joints
            })
            .collect()
    }
}

impl Scene {
    /// Each bending side axis's node (`bent`, per `anchors.sides`) made a skinned mesh: a
    /// scene root without a transform of its own (as the stem's), its mesh skinned as the
    /// stem's in the axis's own frame (every axis of one shape shares mesh and weights), its
    /// skin its joints (`side_joints`) and, for its bottom ring, the stem joint it grows from
    /// (`stem_joints`; joint 0 for an axis from the ground). The inverse binds take the
    /// placement into account: `B_j⁻¹ = T(−c_j)·P`. Returns the nodes, for the roots.
    fn skin_side_axes(
        &mut self,
        plant: &PlantGeometry,
        anchors: &crate::animation::sway::Anchors,
        (side_joints, stem_joints): (&[Vec<usize>], &[usize]),
        bent: &[usize],
    ) -> Vec<usize> {
        let stem_centres = &plant.stem_axis.centres;
        for ((side, joints), &n) in anchors.sides.iter().zip(side_joints).zip(bent) {
            let axis = &plant.axes[side.axis];
            let shape = &plant.axis_shapes[axis.shape];
            let mesh = self.nodes[n].mesh.expect("an axis has a mesh");
            if self.meshes[mesh].skinning.is_empty() {
                self.meshes[mesh].skinning =
                    stem_skinning(&shape.surface, &shape.shape.path.centres);
            }
            let place = glam::DMat4::from_scale_rotation_translation(
                glam::DVec3::splat(axis.placement.scale),
                axis.placement.rotation,
                axis.placement.translation,
            );
            let (base, base_rest) = match side.parent {
                Some(p) => (stem_joints[p], stem_centres[p]),
                None => (joints[0], side.centres[0]),
            };
            let inverse_bind = side.centres[..joints.len()]
                .iter()
                .chain([&base_rest])
                .map(|c| (glam::DMat4::from_translation(-*c) * place).as_mat4())
                .collect();
            let node = &mut self.nodes[n];
            node.translation = Vec3::ZERO;
            node.rotation = Quat::IDENTITY;
            node.scale = Vec3::ONE;
            node.skin = Some(self.skins.len());
            self.skins.push(Skin {
                name: self.resource_name(&axis.placement.name),
                joints: [joints.clone(), vec![base]].concat(),
                inverse_bind,
            });
        }
        bent.to_vec()
    }
}

/// The meshes every flower of a plant shares: receptacle, one per whorl, one per organ part.
struct FlowerMeshes {
    receptacle: Option<usize>,
    /// Per whorl: its mesh, target count and organ name.
    whorls: Vec<(usize, usize, String)>,
    organs: Vec<usize>,
}

impl Scene {
    /// The meshes (materials, textures) of the flower's parts, made once for every flower.
    fn add_flower_meshes(
        &mut self,
        table: &SpeciesTable,
        plant: &PlantGeometry,
        materials: MaterialMode,
    ) -> FlowerMeshes {
        let seed = table.seed;
        // A hidden receptacle has no node at all: an empty node would be noise to every client
        // (the validator reports NODE_EMPTY) and nothing animates it.
        let receptacle = table.flower.receptacle_visible.then(|| {
            let [r, g, b] = table.flower.receptacle_color.linear();
            let material = self.add_material("receptacle", None, [r, g, b, 1.0], 0.6);
            self.add_mesh("receptacle", plant.receptacle.clone(), Vec::new(), material)
        });
        let mut whorls = Vec::new();
        for whorl in &plant.whorls {
            let colour = &table.flower.whorls[whorl.index].color;
            let part = format!("petal.{}", whorl.index);
            let tex = self.add_texture(&part, texture::petal(colour, seed + whorl.index as u64));
            let material = self.add_material(&part, Some(tex), [1.0; 4], 0.45);
            let optics = table.flower.whorls[whorl.index].optics.as_ref();
            let relief = optics.and_then(|o| {
                self.add_relief(&format!("{part}.relief"), o, || {
                    texture::petal_vein_height(NORMAL_MAP_SIZE)
                })
            });
            self.dress(material, optics, relief, materials);
            let targets = key_targets(&whorl.set, &PETAL_KEYS);
            let count = targets.len();
            let mesh = self.add_mesh(&part, whorl.set.surfaces[0].clone(), targets, material);
            whorls.push((mesh, count, whorl.organ.clone()));
        }
        let organs = self.add_organ_meshes(&plant.organs);
        FlowerMeshes {
            receptacle,
            whorls,
            organs,
        }
    }

    /// One flower's node (not yet pushed) with its receptacle, petals and organs pushed as its
    /// children, named for that flower; with `held_apart` the petals instead under a node of
    /// their own at the flower's rest frame, `petals` (`flower.<k>.petals`), pushed and
    /// returned beside it for the plant's root.
    fn flower_node(
        &mut self,
        flower: &FlowerGeometry,
        plant: &PlantGeometry,
        parts: &FlowerMeshes,
        held_apart: bool,
    ) -> (Node, Option<usize>) {
        let mut children = Vec::new();
        let mut petals = Vec::new();
        if let Some(mesh) = parts.receptacle {
            let mut receptacle = node(&Placement {
                name: flower.part_name("receptacle"),
                translation: glam::DVec3::ZERO,
                rotation: glam::DQuat::IDENTITY,
                scale: 1.0,
            });
            receptacle.mesh = Some(mesh);
            children.push(self.push_node(receptacle));
        }
        for (whorl, (mesh, count, organ)) in plant.whorls.iter().zip(&parts.whorls) {
            for placement in &whorl.set.placements {
                let mut n = node(placement);
                n.name = flower.part_name(&placement.name);
                n.mesh = Some(*mesh);
                n.weights = vec![0.0; *count];
                n.extras = Some(serde_json::json!({ "organ": organ }));
                let n = self.push_node(n);
                if held_apart {
                    petals.push(n);
                } else {
                    children.push(n);
                }
            }
        }
        for part in &plant.organs.nodes {
            children.push(self.add_part_node(part, &parts.organs, flower.prefix));
        }
        let holder = held_apart.then(|| {
            let mut holder = node(&flower.frame);
            holder.name = flower.part_name(crate::names::PETALS);
            holder.children = petals;
            self.push_node(holder)
        });
        let mut head = node(&flower.frame);
        head.children = children;
        (head, holder)
    }

    /// Branches, pedicels and petioles: a mesh per shape (uncoloured ones in the stem's
    /// material, coloured ones in a stem texture of their colour), a node per axis.
    fn add_axes(
        &mut self,
        table: &SpeciesTable,
        plant: &PlantGeometry,
        stem_material: usize,
        seed: u64,
    ) -> Vec<usize> {
        let mut coloured: Vec<(String, usize)> = Vec::new();
        let meshes: Vec<usize> = plant
            .axis_shapes
            .iter()
            .map(|shape| {
                let material = match &shape.colour {
                    None => stem_material,
                    Some(colour) if Some(colour) == Some(&table.stem.color) => stem_material,
                    Some(colour) => match coloured.iter().find(|(c, _)| *c == colour.0) {
                        Some(&(_, m)) => m,
                        None => {
                            let part = format!("axis.{}", coloured.len());
                            let image = texture::stem(colour.rgb().unwrap_or_default(), seed);
                            let tex = self.add_texture(&part, image);
                            let m = self.add_material(&part, Some(tex), [1.0; 4], 0.7);
                            coloured.push((colour.0.clone(), m));
                            m
                        }
                    },
                };
                self.add_mesh(&shape.name, shape.surface.clone(), Vec::new(), material)
            })
            .collect();
        plant
            .axes
            .iter()
            .map(|axis| {
                let mut n = node(&axis.placement);
                n.mesh = Some(meshes[axis.shape]);
                self.push_node(n)
            })
            .collect()
    }
}

impl Scene {
    /// Leaves: per leaf a node `leaf.<i>` at its place on the stem holding one child per season
    /// stage, `leaf.<i>.<stage>`, with that stage's mesh (same morphing geometry, the stage's
    /// synthesised texture), shown by its `shown` weight ([`stage_mesh`]); only the spring child
    /// is shown in the default pose.
    fn add_leaves(
        &mut self,
        table: &SpeciesTable,
        set: &OrganSet,
        materials: MaterialMode,
        texture_size: u32,
    ) -> Vec<usize> {
        if set.placements.is_empty() {
            // A leafless plant: no leaf meshes, textures or materials nothing would use.
            return Vec::new();
        }
        // Synthesised at the size stored (at most the full one): nothing made only to be
        // downsampled by the writer.
        let size = crate::leaves::synthesis_size(texture_size);
        let structure = crate::leaves::structure(table.seed, size);
        let young = &set.surfaces[0];
        let shapes = key_targets(set, &LEAF_KEYS);
        let optics = table.leaves.optics.as_ref();
        // One relief for every stage: the veins do not move as the leaf turns.
        let relief = optics.and_then(|o| {
            self.add_relief("leaf.relief", o, || {
                let height = crate::leaves::relief_height(&structure);
                crate::relief::downsample(&height, size, size / NORMAL_MAP_SIZE)
            })
        });
        let meshes: Vec<usize> = crate::leaves::STAGES
            .iter()
            .map(|stage| {
                let name = format!("leaf.{}", stage.name);
                let image = crate::leaves::stage_texture(&structure, *stage, &table.leaves);
                let tex = self.add_texture(&name, image);
                let material = self.add_material(&name, Some(tex), [1.0; 4], 0.55);
                self.dress(material, optics, relief, materials);
                let mut mesh = stage_mesh(young, &shapes);
                mesh.name = self.resource_name(&name);
                mesh.material = material;
                if self.materials[material].normal_texture.is_some() {
                    // Of the drawn (young) shape: the collapsed base has no tangent frame.
                    mesh.tangents = young.tangents();
                }
                self.meshes.push(mesh);
                self.meshes.len() - 1
            })
            .collect();
        set.placements
            .iter()
            .enumerate()
            .map(|(i, placement)| {
                let mut leaf = node(placement);
                leaf.children = meshes
                    .iter()
                    .enumerate()
                    .map(|(k, &mesh)| {
                        let mut variant = node(&Placement {
                            name: crate::animation::seasons::variant_name(i, k),
                            translation: glam::DVec3::ZERO,
                            rotation: glam::DQuat::IDENTITY,
                            scale: 1.0,
                        });
                        variant.mesh = Some(mesh);
                        // No extras: the stage is the last part of the name already.
                        variant.weights = crate::animation::seasons::stage_weights(k, 0, [0.0; 2]);
                        self.push_node(variant)
                    })
                    .collect();
                self.push_node(leaf)
            })
            .collect()
    }

    /// Stamens, pistil, calyx, seed head and column: a mesh per organ part (base = bud, a target
    /// per later key shape, named like the petals'), shared by every flower.
    fn add_organ_meshes(&mut self, organs: &FlowerOrgans) -> Vec<usize> {
        organs
            .meshes
            .iter()
            .map(|part| {
                let [r, g, b] = part.colour.linear();
                let material = self.add_material(&part.name, None, [r, g, b, 1.0], part.roughness);
                let base = &part.keys[0];
                let targets = part.keys[1..]
                    .iter()
                    .zip(&PETAL_KEYS[1..])
                    .map(|(key, name)| MorphTarget::between(name, base, key))
                    .collect();
                self.add_mesh(&part.name, base.clone(), targets, material)
            })
            .collect()
    }

    /// An organ's node (and its parts' below it), named for its flower.
    fn add_part_node(&mut self, part: &PartNode, meshes: &[usize], flower: Option<usize>) -> usize {
        let mut n = node(&part.placement);
        n.name = crate::names::in_flower(flower, &part.name);
        let mesh = meshes[part.mesh];
        n.mesh = Some(mesh);
        n.weights = vec![0.0; self.meshes[mesh].targets.len()];
        n.extras = Some(serde_json::json!({ "organ": part.organ }));
        n.children = part
            .children
            .iter()
            .map(|c| self.add_part_node(c, meshes, flower))
            .collect();
        self.push_node(n)
    }

    fn push_node(&mut self, node: Node) -> usize {
        self.nodes.push(node);
        self.nodes.len() - 1
    }

    /// The name a material, texture (and its image) or mesh of this plant's `part` carries:
    /// `<species>.<part>`, e.g. `tulip.petal.0`. Engines such as Godot write each resource to a
    /// file named after it and reuse one that exists, so names shared by two species' files
    /// would make the second plant import the first one's colours.
    fn resource_name(&self, part: &str) -> String {
        format!("{}.{part}", self.name)
    }

    fn add_texture(&mut self, part: &str, image: image::RgbImage) -> usize {
        self.textures.push(Texture {
            name: self.resource_name(part),
            image,
        });
        self.textures.len() - 1
    }

    /// A normal map from the height field `height` gives (`NORMAL_MAP_SIZE`²), if the optics
    /// ask for vein relief.
    fn add_relief(
        &mut self,
        name: &str,
        optics: &Optics,
        height: impl FnOnce() -> Vec<f32>,
    ) -> Option<usize> {
        (optics.vein_relief > 0.0).then(|| {
            let map =
                crate::relief::normal_map(&height(), NORMAL_MAP_SIZE, optics.vein_relief as f32);
            self.add_texture(name, map)
        })
    }

    /// Gives a material the table's optics: its roughness and normal map always (core glTF),
    /// and in `Extended` mode the light through and over the tissue.
    fn dress(
        &mut self,
        material: usize,
        optics: Option<&Optics>,
        normal_texture: Option<usize>,
        mode: MaterialMode,
    ) {
        let Some(o) = optics else { return };
        let m = &mut self.materials[material];
        if let Some(roughness) = o.roughness {
            m.roughness = roughness as f32;
        }
        m.normal_texture = normal_texture;
        if mode == MaterialMode::Extended {
            m.optics = Some(SurfaceOptics {
                transmission: o.transmission as f32,
                ior: o.ior as f32,
                specular: o.specular as f32,
                sheen: o
                    .sheen_color
                    .as_ref()
                    .map(|c| (c.linear(), o.sheen_roughness as f32)),
                clearcoat: (o.clearcoat > 0.0)
                    .then_some((o.clearcoat as f32, o.clearcoat_roughness as f32)),
            });
        }
    }

    fn add_material(
        &mut self,
        part: &str,
        texture: Option<usize>,
        base_colour: [f32; 4],
        roughness: f32,
    ) -> usize {
        self.materials.push(Material {
            name: self.resource_name(part),
            base_colour,
            texture,
            roughness,
            double_sided: true,
            normal_texture: None,
            optics: None,
        });
        self.materials.len() - 1
    }

    fn add_mesh(
        &mut self,
        part: &str,
        surface: Surface,
        targets: Vec<MorphTarget>,
        material: usize,
    ) -> usize {
        let tangents = if self.materials[material].normal_texture.is_some() {
            surface.tangents()
        } else {
            Vec::new()
        };
        self.meshes.push(Mesh {
            name: self.resource_name(part),
            surface,
            targets,
            material,
            tangents,
            skinning: Vec::new(),
        });
        self.meshes.len() - 1
    }
}

/// A season stage's mesh (material 0, no tangents, unnamed until the caller sets them). Its
/// base collapses every vertex onto the leaf's origin (degenerate triangles: nothing drawn);
/// its targets are the mature and senescent deltas from the young shape (`mature`,
/// `senescent`, as for every morphing part) and the young shape itself (`shown`). Morphing is
/// linear, so with `shown` at 1 the stage is drawn exactly as the young shape plus its weighted
/// deltas, and with every weight 0 not at all: one weights channel per stage node and clip
/// then both ages the leaf and shows or hides the stage.
fn stage_mesh(young: &Surface, shapes: &[MorphTarget]) -> Mesh {
    let n = young.positions.len();
    let mut targets = shapes.to_vec();
    targets.push(MorphTarget {
        name: crate::animation::seasons::SHOWN_TARGET.into(),
        position_deltas: young.positions.clone(),
        normal_deltas: vec![Vec3::ZERO; n],
    });
    Mesh {
        name: String::new(),
        surface: Surface {
            positions: vec![Vec3::ZERO; n],
            ..young.clone()
        },
        targets,
        material: 0,
        tangents: Vec::new(),
        skinning: Vec::new(),
    }
}

/// Morph targets of an organ set: each later key shape minus the first, named after its key.
fn key_targets(set: &OrganSet, key_names: &[&str]) -> Vec<MorphTarget> {
    let base = &set.surfaces[0];
    set.surfaces[1..]
        .iter()
        .zip(&key_names[1..])
        .map(|(key, name)| MorphTarget::between(name, base, key))
        .collect()
}

/// Checks that every track names a node of the scene and that weight tracks match their mesh's
/// target count: the writer relies on both.
pub fn check_tracks(scene: &Scene) -> Result<(), String> {
    for clip in &scene.clips {
        for Track { target, values, .. } in &clip.tracks {
            let Some(index) = scene.node_index(target) else {
                return Err(format!("clip {}: no node named {target}", clip.name));
            };
            if let crate::animation::TrackValues::Weights { per_key, .. } = values {
                let mesh = scene.nodes[index]
                    .mesh
                    .map(|m| scene.meshes[m].targets.len());
                if mesh != Some(*per_key) {
                    return Err(format!(
                        "clip {}: {target} has {mesh:?} targets, track {per_key}",
                        clip.name
                    ));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bezier::Resolution;

    fn tulip() -> SpeciesTable {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("species/tulip.json");
        crate::species::load(&path).unwrap()
    }

    fn composed(table: &SpeciesTable) -> Scene {
        let geometry = crate::geometry::plant::grow(table, Resolution { nu: 4, nv: 2 });
        let clips = vec![
            crate::animation::bloom::clip(table),
            crate::animation::seasons::clip(table),
        ];
        compose(
            "tulip",
            table,
            &geometry,
            clips,
            MaterialMode::default(),
            crate::texture::DEFAULT_MAX_SIZE,
        )
    }

    /// Each node's parent count, from the root down.
    fn reached(scene: &Scene) -> Vec<usize> {
        let mut seen = vec![0; scene.nodes.len()];
        let mut stack = scene.roots.clone();
        while let Some(i) = stack.pop() {
            seen[i] += 1;
            stack.extend(&scene.nodes[i].children);
        }
        seen
    }

    #[test]
    fn every_node_is_named_uniquely_and_sits_once_in_one_tree() {
        let table = tulip();
        let scene = composed(&table);
        let mut names: Vec<&str> = scene.nodes.iter().map(|n| n.name.as_str()).collect();
        names.sort();
        let before = names.len();
        names.dedup();
        assert_eq!(names.len(), before, "node names are unique");
        // The plant's tree and, beside it, the skinned stem's node (a skinned mesh ignores its
        // node's transform), which holds nothing.
        assert_eq!(scene.roots.len(), 2);
        let stem = &scene.nodes[scene.roots[1]];
        assert_eq!(stem.name, crate::names::STEM);
        assert!(stem.skin.is_some() && stem.children.is_empty());
        assert!(reached(&scene).iter().all(|&k| k == 1), "a tree");
        for name in [crate::names::STEM, crate::names::FLOWER] {
            assert!(scene.node_index(name).is_some(), "{name}");
        }
        let petals = table
            .flower
            .whorls
            .iter()
            .map(|w| w.count as usize)
            .sum::<usize>();
        let petal_nodes = scene
            .nodes
            .iter()
            .filter(|n| n.name.starts_with("petal."))
            .count();
        assert_eq!(petal_nodes, petals);
        check_tracks(&scene).unwrap();
    }

    #[test]
    fn morph_targets_match_the_weights_of_their_nodes() {
        let scene = composed(&tulip());
        let mut morphed = 0;
        for n in &scene.nodes {
            if let Some(m) = n.mesh {
                let mesh = &scene.meshes[m];
                assert_eq!(n.weights.len(), mesh.targets.len(), "{}", n.name);
                for t in &mesh.targets {
                    assert_eq!(t.position_deltas.len(), mesh.surface.positions.len());
                }
                morphed += usize::from(!mesh.targets.is_empty());
            }
        }
        assert!(morphed > 0);
    }

    #[test]
    fn a_leafless_plant_has_no_leaf_meshes_materials_or_textures() {
        let mut table = tulip();
        table.leaves.items.clear();
        let scene = composed(&table);
        assert!(scene.meshes.iter().all(|m| !m.name.starts_with("leaf")));
        assert!(scene.materials.iter().all(|m| !m.name.starts_with("leaf")));
        assert!(scene.textures.iter().all(|t| !t.name.starts_with("leaf")));
        check_tracks(&scene).unwrap();
    }
}
