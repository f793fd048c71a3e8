//! Mesh primitives as triangle meshes in node space: positions, normals (none when absent:
//! glTF 2.0 asks for flat normals then, which the renderer's geometric normal is), the first
//! texture coordinate set (flipped to pathspace's bottom-left origin), and
//! indices of triangle lists, strips and fans.

use super::Loader;
use super::data::{check_accessor, check_finite, unreadable};
use crate::error::SceneError;
use crate::limits::MAX_COORDINATE;
use crate::mesh::TriangleMesh;
use gltf::mesh::{Mode, Primitive};
use pathspace_math::{Vec2, Vec3};

/// The triangles of a primitive, or `None` (with a warning) for points and lines, which have
/// no area to render.
pub fn primitive_mesh(
    loader: &Loader,
    mesh: &gltf::Mesh,
    prim: &Primitive,
) -> Result<Option<TriangleMesh>, SceneError> {
    let name = mesh
        .name()
        .map_or(format!("{}", mesh.index()), |n| format!("'{n}'"));
    let what = |attr: &str| format!("{attr} of mesh {name} primitive {}", prim.index());
    match prim.mode() {
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => {}
        m => {
            tracing::warn!(
                "{}: mesh {name} primitive {} is drawn as {m:?}, not triangles: skipped",
                loader.file.display(),
                prim.index()
            );
            return Ok(None);
        }
    }
    let buffers = |b: gltf::Buffer| loader.buffers.get(b.index()).map(Vec::as_slice);
    let reader = prim.reader(buffers);

    let pos_acc = prim
        .get(&gltf::Semantic::Positions)
        .ok_or_else(|| loader.invalid(format!("{} is missing", what("POSITION"))))?;
    check_accessor(loader, &pos_acc, &what("POSITION"))?;
    let positions: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or_else(|| unreadable(loader, &pos_acc, &what("POSITION")))?
        .collect();
    check_finite(loader, &pos_acc, &what("POSITION"), &positions)?;
    if let Some(k) = positions
        .iter()
        .position(|p| p.iter().any(|x| x.abs() > MAX_COORDINATE))
    {
        return Err(loader.invalid(format!(
            "accessor {} ({}): element {k} exceeds ±{MAX_COORDINATE:e}",
            pos_acc.index(),
            what("POSITION")
        )));
    }
    let n = positions.len();

    let normals = match prim.get(&gltf::Semantic::Normals) {
        None => None,
        Some(a) => {
            check_accessor(loader, &a, &what("NORMAL"))?;
            let v: Vec<[f32; 3]> = reader
                .read_normals()
                .ok_or_else(|| unreadable(loader, &a, &what("NORMAL")))?
                .collect();
            check_finite(loader, &a, &what("NORMAL"), &v)?;
            check_count(loader, &a, &what("NORMAL"), v.len(), n)?;
            Some(
                v.into_iter()
                    .map(|x| Vec3::from(x).normalize_or_zero())
                    .collect(),
            )
        }
    };
    let uvs = match prim.get(&gltf::Semantic::TexCoords(0)) {
        None => None,
        Some(a) => {
            check_accessor(loader, &a, &what("TEXCOORD_0"))?;
            let v: Vec<[f32; 2]> = reader
                .read_tex_coords(0)
                .ok_or_else(|| unreadable(loader, &a, &what("TEXCOORD_0")))?
                .into_f32()
                .collect();
            check_finite(loader, &a, &what("TEXCOORD_0"), &v)?;
            check_count(loader, &a, &what("TEXCOORD_0"), v.len(), n)?;
            // glTF's uv origin is the top-left of the image, pathspace's the bottom-left.
            Some(v.into_iter().map(|[u, v]| Vec2::new(u, 1.0 - v)).collect())
        }
    };
    let order: Vec<u32> = match prim.indices() {
        None => (0..n as u32).collect(),
        Some(a) => {
            check_accessor(loader, &a, &what("indices"))?;
            let v: Vec<u32> = reader
                .read_indices()
                .ok_or_else(|| unreadable(loader, &a, &what("indices")))?
                .into_u32()
                .collect();
            if let Some(k) = v.iter().position(|&i| i as usize >= n) {
                return Err(loader.invalid(format!(
                    "accessor {} ({}): index {} at element {k} is out of range (the primitive has {n} vertices)",
                    a.index(),
                    what("indices"),
                    v[k]
                )));
            }
            v
        }
    };
    let indices = triangles(prim.mode(), &order);
    let mut m = TriangleMesh {
        positions: positions.into_iter().map(Vec3::from).collect(),
        normals,
        uvs,
        indices,
    };
    m.remove_degenerate();
    m.drop_flat_normals();
    Ok(Some(m))
}

/// Refuse an attribute whose count differs from the positions'.
fn check_count(
    loader: &Loader,
    a: &gltf::Accessor,
    what: &str,
    got: usize,
    expected: usize,
) -> Result<(), SceneError> {
    if got != expected {
        return Err(loader.invalid(format!(
            "accessor {} ({what}): {got} elements, but POSITION has {expected}",
            a.index()
        )));
    }
    Ok(())
}

/// Triangles of a list, strip or fan (glTF 2.0 §3.7.2.1), counter-clockwise as given.
fn triangles(mode: Mode, v: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (0..v.len().saturating_sub(2))
            .map(|i| {
                // Every other triangle of a strip reverses to keep the winding.
                if i % 2 == 0 {
                    [v[i], v[i + 1], v[i + 2]]
                } else {
                    [v[i + 1], v[i], v[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..v.len().saturating_sub(1))
            .map(|i| [v[0], v[i], v[i + 1]])
            .collect(),
        _ => v.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
    }
}
