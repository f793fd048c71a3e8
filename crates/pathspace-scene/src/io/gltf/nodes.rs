//! The node hierarchy of the file's scene: objects named after nodes, with their meshes,
//! lights and the camera, and the animation channels that move them.

use super::Loader;
use super::data::{check_accessor, check_finite, unreadable};
use super::{material, mesh, punctual};
use crate::animation::{Channel, Interpolation, Property, Sampler, Trs};
use crate::error::SceneError;
use crate::rig::{Attachment, NodeTransform, Rig, RigNode};
use crate::{Light, LightKind, MaterialId, ObjectKind, Scene, Shape, ShapeInstance};
use gltf::animation::util::ReadOutputs;
use pathspace_math::glam::{Quat, Vec4};
use pathspace_math::{Mat4, Transform, Vec3};
use std::collections::HashSet;
use std::sync::Arc;

/// Build the rig of the file's default scene (else its first).
pub fn build(loader: &mut Loader) -> Result<Rig, SceneError> {
    let materials = material::build_all(loader)?;
    let doc = loader.doc.clone();
    let gscene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or_else(|| loader.invalid("the file has no scene"))?;
    let node_count = doc.nodes().len();
    let mut nodes: Vec<RigNode> = doc
        .nodes()
        .map(|n| RigNode {
            name: n
                .name()
                .map_or(format!("node_{}", n.index()), str::to_string),
            parent: None,
            rest: rest_transform(&n),
        })
        .collect();

    // Depth-first from the scene's roots, parents first; a node met twice is in a cycle or
    // has two parents, which glTF forbids.
    let mut order = Vec::with_capacity(node_count);
    let mut seen = vec![false; node_count];
    let mut stack: Vec<(gltf::Node, Option<usize>)> =
        gscene.nodes().map(|n| (n, None)).collect::<Vec<_>>();
    stack.reverse();
    while let Some((n, parent)) = stack.pop() {
        let i = n.index();
        if std::mem::replace(&mut seen[i], true) {
            return Err(loader.invalid(format!(
                "node {i} ('{}') is reached twice from scene {}: a cycle, or a node with two parents",
                nodes[i].name,
                gscene.index()
            )));
        }
        nodes[i].parent = parent;
        order.push(i);
        let children: Vec<_> = n.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, Some(i))));
    }

    let mut scene = Scene {
        materials: materials.materials.clone(),
        material_names: materials.names.clone(),
        ..Scene::default()
    };
    let mut names = HashSet::new();
    let mut unique = |base: String| -> String {
        let mut name = base.clone();
        let mut k = 2;
        while !names.insert(name.clone()) {
            name = format!("{base}.{k}");
            k += 1;
        }
        name
    };
    let mut attachments = vec![];
    let mut cameras = vec![];
    let all: Vec<gltf::Node> = doc.nodes().collect();
    for &i in &order {
        let n = all[i].clone();
        let node_name = nodes[i].name.clone();
        if n.skin().is_some() {
            tracing::warn!(
                "{}: node '{node_name}': skinning is not supported; the mesh is drawn unskinned",
                loader.file.display()
            );
        }
        if let Some(m) = n.mesh() {
            if m.primitives().any(|p| p.morph_targets().next().is_some()) {
                tracing::warn!(
                    "{}: mesh of node '{node_name}': morph targets are not supported; the base shape is drawn",
                    loader.file.display()
                );
            }
            for (k, prim) in m.primitives().enumerate() {
                let Some(tm) = mesh::primitive_mesh(loader, &m, &prim)? else {
                    continue;
                };
                if tm.triangle_count() == 0 {
                    tracing::warn!(
                        "{}: node '{node_name}' primitive {k} has no triangles with area: skipped",
                        loader.file.display()
                    );
                    continue;
                }
                let (material, emission) = match prim.material().index() {
                    Some(mi) => (MaterialId(mi as u32), materials.emission[mi]),
                    None => (materials.default_id(), None),
                };
                let name = unique(if k == 0 {
                    node_name.clone()
                } else {
                    format!("{node_name}.{k}")
                });
                let shape = scene.shapes.len();
                let object = scene.push_object(Some(name), ObjectKind::Shape(shape));
                let mesh = Arc::new(tm);
                if let Some(radiance) = emission {
                    scene.lights.push(Light {
                        object,
                        kind: LightKind::Area { shape, radiance },
                    });
                }
                scene.shapes.push(ShapeInstance {
                    object,
                    type_name: "gltf".into(),
                    shape: Shape::Mesh(mesh.clone()),
                    material,
                    emission,
                });
                attachments.push((i, Attachment::Shape { shape, mesh }));
            }
        }
        if let Some(l) = n.light() {
            let local = punctual::light(loader, &l)?;
            let light = scene.lights.len();
            let name = unique(node_name.clone());
            let object = scene.push_object(Some(name), ObjectKind::Light(light));
            scene.lights.push(Light {
                object,
                kind: local.clone(),
            });
            attachments.push((i, Attachment::Light { light, local }));
        }
        if let Some(c) = n.camera() {
            cameras.push((i, c));
        }
    }
    scene.materials.push(materials.default.clone());
    scene.material_names.push("default".into());

    let chosen = choose_camera(loader, &nodes, &cameras)?;
    let mut has_camera = false;
    if let Some((i, c)) = chosen {
        let (camera, aspect) = punctual::camera(loader, c)?.ok_or_else(|| {
            loader.invalid(format!(
                "camera of node '{}' is orthographic; only perspective cameras are supported",
                nodes[*i].name
            ))
        })?;
        let local = camera.to_world.at(0.0);
        scene.camera = camera;
        if let Some(a) = aspect {
            let film = &mut scene.settings.film;
            film.width = ((film.height as f32 * a).round() as u32).clamp(1, 65536);
        }
        attachments.push((*i, Attachment::Camera { local }));
        has_camera = true;
    }
    let channels = channels(loader, &doc, &nodes, &seen)?;
    let mut rig = Rig {
        nodes,
        order,
        channels,
        attachments,
        template: scene,
    };
    if !has_camera {
        rig.template.camera = framing_camera(loader, &rig)?;
    }
    Ok(rig)
}

/// The camera `--camera` names (a node or camera name), else the first in the hierarchy.
fn choose_camera<'a>(
    loader: &Loader,
    nodes: &[RigNode],
    cameras: &'a [(usize, gltf::Camera)],
) -> Result<Option<&'a (usize, gltf::Camera<'a>)>, SceneError> {
    let Some(want) = &loader.options.camera else {
        let first = cameras
            .iter()
            .find(|(_, c)| matches!(c.projection(), gltf::camera::Projection::Perspective(_)));
        if first.is_none() && !cameras.is_empty() {
            tracing::warn!(
                "{}: only orthographic cameras, which are not supported: using a camera that frames the scene",
                loader.file.display()
            );
        }
        return Ok(first);
    };
    cameras
        .iter()
        .find(|(i, c)| nodes[*i].name == *want || c.name() == Some(want.as_str()))
        .map(Some)
        .ok_or_else(|| {
            let known: Vec<&str> = cameras
                .iter()
                .map(|(i, _)| nodes[*i].name.as_str())
                .collect();
            loader.invalid(format!(
                "--camera {want}: no camera node or camera of that name (cameras: {})",
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ))
        })
}

/// A camera looking down −z at the scene's bounds at rest, for files without one.
fn framing_camera(loader: &Loader, rig: &Rig) -> Result<crate::Camera, SceneError> {
    let rest = rig.scene_at(0.0).map_err(|m| loader.invalid(m))?;
    let (center, radius) = rest.bounds().bounding_sphere();
    let mut camera = crate::Camera {
        fov_axis: crate::FovAxis::Smaller,
        ..crate::Camera::default()
    };
    let distance = radius.max(1e-3) / (camera.fov.to_radians() * 0.5).sin();
    let eye = center + Vec3::Z * distance;
    camera.to_world = Transform::look_at(eye, center, Vec3::Y)
        .unwrap_or_default()
        .into();
    Ok(camera)
}

/// A node's rest transform.
fn rest_transform(n: &gltf::Node) -> NodeTransform {
    match n.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            NodeTransform::Matrix(Mat4::from_cols_array_2d(&matrix))
        }
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => NodeTransform::Trs(Trs {
            translation: Vec3::from(translation),
            rotation: Quat::from_array(rotation),
            scale: Vec3::from(scale),
        }),
    }
}

/// The translation, rotation and scale channels of every animation that target nodes of the
/// scene (morph target weights are skipped with a warning).
fn channels(
    loader: &Loader,
    doc: &gltf::Document,
    nodes: &[RigNode],
    in_scene: &[bool],
) -> Result<Vec<Channel>, SceneError> {
    let buffers = |b: gltf::Buffer| loader.buffers.get(b.index()).map(Vec::as_slice);
    let mut out = vec![];
    for anim in doc.animations() {
        let aname = anim
            .name()
            .map_or(format!("{}", anim.index()), |n| format!("'{n}'"));
        for ch in anim.channels() {
            let node = ch.target().node().index();
            let what = format!("animation {aname} channel {}", ch.index());
            let property = match ch.target().property() {
                gltf::animation::Property::Translation => Property::Translation,
                gltf::animation::Property::Rotation => Property::Rotation,
                gltf::animation::Property::Scale => Property::Scale,
                gltf::animation::Property::MorphTargetWeights => {
                    tracing::warn!(
                        "{}: {what}: morph target weights are not supported: skipped",
                        loader.file.display()
                    );
                    continue;
                }
            };
            if !in_scene[node] {
                continue;
            }
            if matches!(nodes[node].rest, NodeTransform::Matrix(_)) {
                return Err(loader.invalid(format!(
                    "{what} animates node '{}', which has a matrix (glTF allows animating only translation/rotation/scale nodes)",
                    nodes[node].name
                )));
            }
            let sampler = ch.sampler();
            let interpolation = match sampler.interpolation() {
                gltf::animation::Interpolation::Step => Interpolation::Step,
                gltf::animation::Interpolation::Linear => Interpolation::Linear,
                gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
            };
            let (input, output) = (sampler.input(), sampler.output());
            let in_what = format!("input of {what}");
            let out_what = format!("output of {what}");
            check_accessor(loader, &input, &in_what)?;
            check_accessor(loader, &output, &out_what)?;
            let reader = ch.reader(buffers);
            let times: Vec<f32> = reader
                .read_inputs()
                .ok_or_else(|| unreadable(loader, &input, &in_what))?
                .collect();
            let times1: Vec<[f32; 1]> = times.iter().map(|t| [*t]).collect();
            check_finite(loader, &input, &in_what, &times1)?;
            if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
                return Err(loader.invalid(format!(
                    "accessor {} ({in_what}): times must increase strictly, but element {} is {} after {}",
                    input.index(),
                    k + 1,
                    times[k + 1],
                    times[k]
                )));
            }
            let values: Vec<[f32; 4]> = match reader
                .read_outputs()
                .ok_or_else(|| unreadable(loader, &output, &out_what))?
            {
                ReadOutputs::Translations(v) | ReadOutputs::Scales(v) => {
                    v.map(|[x, y, z]| [x, y, z, 0.0]).collect()
                }
                ReadOutputs::Rotations(r) => r.into_f32().collect(),
                ReadOutputs::MorphTargetWeights(_) => {
                    return Err(unreadable(loader, &output, &out_what));
                }
            };
            check_finite(loader, &output, &out_what, &values)?;
            let per_key = if interpolation == Interpolation::CubicSpline {
                3
            } else {
                1
            };
            if values.len() != per_key * times.len() {
                return Err(loader.invalid(format!(
                    "accessor {} ({out_what}): {} values for {} keyframes (expected {})",
                    output.index(),
                    values.len(),
                    times.len(),
                    per_key * times.len()
                )));
            }
            out.push(Channel {
                node,
                property,
                sampler: Sampler {
                    interpolation,
                    times,
                    values: values.into_iter().map(Vec4::from_array).collect(),
                },
            });
        }
    }
    Ok(out)
}
