//! A scene as a node hierarchy with animation (what the glTF loader keeps): evaluated at a
//! time, it gives a [`Scene`] in world space whose objects, ids and names are the same at
//! every time, so that edits naming objects apply to any frame.

use crate::animation::{Channel, Trs, animate};
use crate::limits::MAX_COORDINATE;
use crate::mesh::TriangleMesh;
use crate::{LightKind, Scene, Shape};
use pathspace_math::glam::Quat;
use pathspace_math::{Mat4, Transform, Vec3};
use std::sync::Arc;

/// A node's rest transform relative to its parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NodeTransform {
    /// A matrix (glTF nodes with `matrix` cannot be animated).
    Matrix(Mat4),
    /// Translation, rotation and scale, which channels may animate.
    Trs(Trs),
}

/// One node of the hierarchy.
#[derive(Clone, Debug)]
pub struct RigNode {
    /// The file's name for the node (or a generated one).
    pub name: String,
    /// Parent node, if any.
    pub parent: Option<usize>,
    /// Transform relative to the parent when no channel moves it.
    pub rest: NodeTransform,
}

/// What a node carries into the scene.
#[derive(Clone, Debug)]
pub enum Attachment {
    /// Shape `shape` of the scene, whose mesh is given in the node's space.
    Shape {
        /// Index into [`Scene::shapes`].
        shape: usize,
        /// The mesh in node space.
        mesh: Arc<TriangleMesh>,
    },
    /// Light `light` of the scene, given in the node's space.
    Light {
        /// Index into [`Scene::lights`].
        light: usize,
        /// The light in node space.
        local: LightKind,
    },
    /// The scene's camera; `local` maps pathspace's camera space into the node's.
    Camera {
        /// Camera → node.
        local: Transform,
    },
}

/// A scene graph with keyframed node transforms.
#[derive(Clone, Debug)]
pub struct Rig {
    /// Nodes; parents come before their children in `order`.
    pub nodes: Vec<RigNode>,
    /// Node indices, every parent before its children.
    pub order: Vec<usize>,
    /// Animation channels of all the file's animations, played together.
    pub channels: Vec<Channel>,
    /// What each node carries: (node, attachment).
    pub attachments: Vec<(usize, Attachment)>,
    /// The scene with objects, materials, lights' parameters and settings; geometry, light
    /// placement and the camera pose are filled in by [`Rig::scene_at`].
    pub template: Scene,
}

impl Rig {
    /// Whether anything moves over time.
    pub fn is_animated(&self) -> bool {
        !self.channels.is_empty()
    }

    /// Time of the last keyframe of any channel, in seconds (0 when nothing is animated).
    pub fn duration(&self) -> f32 {
        self.channels
            .iter()
            .map(|c| c.sampler.end())
            .fold(0.0, f32::max)
    }

    /// Node `node`'s transform relative to its parent at time `t`.
    pub fn local_at(&self, node: usize, t: f32) -> NodeTransform {
        match self.nodes[node].rest {
            NodeTransform::Trs(rest) => NodeTransform::Trs(animate(rest, node, &self.channels, t)),
            m => m,
        }
    }

    /// Every node's node → world matrix at time `t`.
    pub fn world_matrices(&self, t: f32) -> Vec<Mat4> {
        let mut world = vec![Mat4::IDENTITY; self.nodes.len()];
        for &n in &self.order {
            let local = match self.local_at(n, t) {
                NodeTransform::Matrix(m) => m,
                NodeTransform::Trs(trs) => trs.matrix(),
            };
            world[n] = match self.nodes[n].parent {
                Some(p) => world[p] * local,
                None => local,
            };
        }
        world
    }

    /// The scene at time `t` (seconds). Fails, naming the node, when a transform is singular
    /// or exceeds the input limits at that time.
    pub fn scene_at(&self, t: f32) -> Result<Scene, String> {
        let world = self.world_matrices(t);
        let mut scene = self.template.clone();
        for (node, attachment) in &self.attachments {
            let to_world = self.transform(&world, *node, t)?;
            match attachment {
                Attachment::Shape { shape, mesh } => {
                    let mesh = if to_world.is_identity() {
                        mesh.clone()
                    } else {
                        let mut m = (**mesh).clone();
                        m.transform(&to_world);
                        Arc::new(m)
                    };
                    scene.shapes[*shape].shape = Shape::Mesh(mesh);
                }
                Attachment::Light { light, local } => {
                    scene.lights[*light].kind = place_light(local, &to_world);
                }
                Attachment::Camera { local } => {
                    // Scale in the node would change the field of view: keep the pose only.
                    scene.camera.to_world = rigid(&to_world).compose(local).into();
                }
            }
        }
        Ok(scene)
    }

    /// Node → world transform of `node`, checked.
    fn transform(&self, world: &[Mat4], node: usize, t: f32) -> Result<Transform, String> {
        let m = world[node];
        let name = &self.nodes[node].name;
        let within = |m: &Mat4| {
            m.to_cols_array()
                .iter()
                .all(|v| v.is_finite() && v.abs() <= MAX_COORDINATE)
        };
        let tr = Transform::from_matrix(m)
            .filter(|tr| within(&tr.m) && within(&tr.inv))
            .ok_or_else(|| {
                format!(
                    "node '{name}' has a singular, non-finite or too large transform at t = {t} s (entries and inverse entries up to {MAX_COORDINATE:e})"
                )
            })?;
        Ok(tr)
    }
}

/// A light given in node space, moved to world space by `to_world`.
fn place_light(local: &LightKind, to_world: &Transform) -> LightKind {
    match local {
        LightKind::Point {
            position,
            intensity,
        } => LightKind::Point {
            position: to_world.point(*position),
            intensity: *intensity,
        },
        LightKind::Spot {
            to_world: l,
            intensity,
            cutoff_angle,
            beam_width,
        } => LightKind::Spot {
            // Scale in the node changes the cone's placement but not its shape: keep only
            // rotation and translation (glTF: light properties are unaffected by scale).
            to_world: rigid(to_world).compose(l),
            intensity: *intensity,
            cutoff_angle: *cutoff_angle,
            beam_width: *beam_width,
        },
        LightKind::Directional {
            direction,
            irradiance,
        } => LightKind::Directional {
            direction: to_world.vector(*direction).normalize_or(*direction),
            irradiance: *irradiance,
        },
        other => other.clone(),
    }
}

/// The rotation and translation of a transform (scale and shear removed).
fn rigid(t: &Transform) -> Transform {
    let (_, rotation, translation) = t.m.to_scale_rotation_translation();
    let rotation: Quat = rotation.normalize();
    Transform::from_matrix(Mat4::from_rotation_translation(rotation, translation))
        .unwrap_or(Transform::translate(translation))
}

impl From<Vec3> for NodeTransform {
    fn from(translation: Vec3) -> Self {
        NodeTransform::Trs(Trs {
            translation,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
        })
    }
}
