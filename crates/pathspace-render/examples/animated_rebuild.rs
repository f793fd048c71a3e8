//! Cost of one frame of an animated scene: evaluating the rig (moving a mesh) and rebuilding
//! the render scene (BVH, light tables) for it, on the Stanford bunny and the Happy Buddha
//! (meshes from shared/assets/meshes, beside the repository).
//! Run: cargo run --release -p pathspace-render --example animated_rebuild
use pathspace_math::glam::{Quat, Vec4};
use pathspace_math::{Rgb, Vec3};
use pathspace_render::RenderScene;
use pathspace_scene::animation::{Channel, Interpolation, Property, Sampler};
use pathspace_scene::rig::{Attachment, NodeTransform, Rig, RigNode};
use pathspace_scene::{Material, ObjectKind, Scene, Shape, ShapeInstance, Texture};
use std::sync::Arc;
use std::time::Instant;

fn main() {
    let assets =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets/meshes");
    for name in ["stanford-bunny.obj", "happy-buddha-100k.obj"] {
        let mesh = Arc::new(pathspace_scene::io::obj::load_obj(&assets.join(name)).unwrap());
        let mut template = Scene {
            materials: vec![Material::Diffuse {
                reflectance: Texture::Constant(Rgb::splat(0.5)),
            }],
            material_names: vec!["grey".into()],
            ..Scene::default()
        };
        let object = template.push_object(Some("mesh".into()), ObjectKind::Shape(0));
        template.shapes.push(ShapeInstance {
            object,
            type_name: "obj".into(),
            shape: Shape::Mesh(mesh.clone()),
            material: pathspace_scene::MaterialId(0),
            emission: None,
        });
        let triangles = mesh.triangle_count();
        let spin = Quat::from_rotation_y(1.0);
        let rig = Rig {
            nodes: vec![RigNode {
                name: "mesh".into(),
                parent: None,
                rest: NodeTransform::from(Vec3::ZERO),
            }],
            order: vec![0],
            channels: vec![Channel {
                node: 0,
                property: Property::Rotation,
                sampler: Sampler {
                    interpolation: Interpolation::Linear,
                    times: vec![0.0, 1.0],
                    values: vec![Vec4::from(Quat::IDENTITY), Vec4::from(spin)],
                },
            }],
            attachments: vec![(0, Attachment::Shape { shape: 0, mesh })],
            template,
        };
        let (mut eval, mut build) = (vec![], vec![]);
        for k in 0..11 {
            let t = Instant::now();
            let scene = rig.scene_at(k as f32 / 10.0).unwrap();
            eval.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            let r = RenderScene::new(scene);
            build.push(t.elapsed().as_secs_f64() * 1e3);
            std::hint::black_box(r);
        }
        eval.sort_by(f64::total_cmp);
        build.sort_by(f64::total_cmp);
        println!(
            "{name} ({} triangles): per frame, rig evaluation median {:.1} ms, render scene (BVH) rebuild median {:.1} ms (min {:.1})",
            triangles, eval[5], build[5], build[0]
        );
    }
}
