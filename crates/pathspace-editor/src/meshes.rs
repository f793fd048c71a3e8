//! The scene's geometry for the page's 3D view (docs/editor-protocol.md "Scene meshes"): every
//! shape as triangles in world space — meshes as loaded, analytic spheres and disks
//! tessellated — in one binary frame of format 3, and the render camera as JSON.

use pathspace_math::Vec3;
use pathspace_scene::{Camera, Scene, Shape};
use serde_json::{Value, json};

/// The frame format of a scene-mesh frame.
pub const FORMAT_MESHES: u32 = 3;

/// Shape kinds in a mesh frame.
pub const KIND_MESH: u32 = 0;
/// An analytic sphere, tessellated.
pub const KIND_SPHERE: u32 = 1;
/// An analytic disk, tessellated.
pub const KIND_DISK: u32 = 2;

/// Flag: the shape's vertex normals follow its positions.
pub const FLAG_NORMALS: u32 = 1;
/// Flag: the shape emits light (an area light).
pub const FLAG_EMISSIVE: u32 = 2;

/// Rings and segments of a tessellated sphere; segments of a disk.
const SPHERE_RINGS: u32 = 24;
const SPHERE_SEGMENTS: u32 = 48;
const DISK_SEGMENTS: u32 = 64;

/// One shape as triangles.
struct Tessellated {
    kind: u32,
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    indices: Vec<[u32; 3]>,
}

fn tessellate(shape: &Shape) -> Tessellated {
    match shape {
        Shape::Mesh(m) => Tessellated {
            kind: KIND_MESH,
            positions: m.positions.clone(),
            normals: m.normals.clone(),
            indices: m.indices.clone(),
        },
        Shape::Sphere { center, radius, .. } => {
            let (mut positions, mut normals, mut indices) = (vec![], vec![], vec![]);
            for r in 0..=SPHERE_RINGS {
                let theta = std::f32::consts::PI * r as f32 / SPHERE_RINGS as f32;
                for s in 0..=SPHERE_SEGMENTS {
                    let phi = std::f32::consts::TAU * s as f32 / SPHERE_SEGMENTS as f32;
                    let n = Vec3::new(
                        theta.sin() * phi.cos(),
                        theta.cos(),
                        theta.sin() * phi.sin(),
                    );
                    positions.push(*center + n * *radius);
                    normals.push(n);
                }
            }
            let row = SPHERE_SEGMENTS + 1;
            for r in 0..SPHERE_RINGS {
                for s in 0..SPHERE_SEGMENTS {
                    let (a, b) = (r * row + s, (r + 1) * row + s);
                    // Counter-clockwise seen from outside.
                    if r > 0 {
                        indices.push([a, a + 1, b]);
                    }
                    if r + 1 < SPHERE_RINGS {
                        indices.push([a + 1, b + 1, b]);
                    }
                }
            }
            Tessellated {
                kind: KIND_SPHERE,
                positions,
                normals: Some(normals),
                indices,
            }
        }
        Shape::Disk { to_world } => {
            let n = to_world.normal(Vec3::Z).normalize_or_zero();
            let mut positions = vec![to_world.point(Vec3::ZERO)];
            for s in 0..DISK_SEGMENTS {
                let phi = std::f32::consts::TAU * s as f32 / DISK_SEGMENTS as f32;
                positions.push(to_world.point(Vec3::new(phi.cos(), phi.sin(), 0.0)));
            }
            let indices = (0..DISK_SEGMENTS)
                .map(|s| [0, 1 + s, 1 + (s + 1) % DISK_SEGMENTS])
                .collect();
            Tessellated {
                kind: KIND_DISK,
                normals: Some(vec![n; positions.len()]),
                positions,
                indices,
            }
        }
    }
}

/// The scene's shapes as one binary frame: the 32-byte frame header (`generation` 0,
/// `revision`, iterations, width and height 0, format 3), then u32 shape count, and per
/// shape five u32 — object id, kind (0 mesh, 1 sphere, 2 disk), flags (1 normals,
/// 2 emissive), vertex count V, triangle count T — then V × 3 f32 positions, V × 3 f32
/// normals when flagged, T × 3 u32 indices. Little-endian throughout.
pub fn encode(scene: &Scene, revision: u64) -> Vec<u8> {
    let shapes: Vec<(u32, u32, Tessellated)> = scene
        .shapes
        .iter()
        .map(|s| {
            let t = tessellate(&s.shape);
            let mut flags = 0;
            if t.normals.is_some() {
                flags |= FLAG_NORMALS;
            }
            if s.emission.is_some() {
                flags |= FLAG_EMISSIVE;
            }
            (s.object.0, flags, t)
        })
        .collect();
    let body: usize = shapes
        .iter()
        .map(|(_, _, t)| {
            20 + t.positions.len() * 12 * (1 + t.normals.is_some() as usize) + t.indices.len() * 12
        })
        .sum();
    let mut out = Vec::with_capacity(36 + body);
    out.extend_from_slice(&0u64.to_le_bytes());
    out.extend_from_slice(&revision.to_le_bytes());
    for v in [0u32, 0, 0, FORMAT_MESHES, shapes.len() as u32] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let vecs = |out: &mut Vec<u8>, vs: &[Vec3]| {
        for v in vs {
            for x in v.to_array() {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
    };
    for (object, flags, t) in &shapes {
        for v in [
            *object,
            t.kind,
            *flags,
            t.positions.len() as u32,
            t.indices.len() as u32,
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        vecs(&mut out, &t.positions);
        if let Some(n) = &t.normals {
            vecs(&mut out, n);
        }
        for tri in &t.indices {
            for i in tri {
                out.extend_from_slice(&i.to_le_bytes());
            }
        }
    }
    out
}

/// The render camera at `time` for a `width × height` image, for the 3D view: `position`,
/// `target` (position + forward), `forward`, `up` (unit), `fov_y` (vertical field of view in
/// degrees), `aspect` (width / height), `near`, `far`.
pub fn camera_json(camera: &Camera, width: u32, height: u32, time: f32) -> Value {
    let to_world = camera.to_world.at(time);
    let position = to_world.point(Vec3::ZERO);
    let forward = to_world.vector(Vec3::Z).normalize_or_zero();
    let up = to_world.vector(Vec3::Y).normalize_or_zero();
    let (_, tan_y) = camera.tan_half_fov(width, height);
    json!({
        "position": position.to_array(),
        "target": (position + forward).to_array(),
        "forward": forward.to_array(),
        "up": up.to_array(),
        "fov_y": 2.0 * tan_y.atan().to_degrees(),
        "aspect": width as f32 / height as f32,
        "near": camera.near_clip,
        "far": camera.far_clip,
    })
}
