//! Stanford PLY meshes (ASCII and binary) via `ply-rs-bw`: vertex positions, optional normals
//! (`nx ny nz`) and texture coordinates (`u v`, `s t` or `texture_u texture_v`), polygonal faces
//! triangulated as fans.

use crate::mesh::TriangleMesh;
use pathspace_math::{Vec2, Vec3};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Property};
use std::path::Path;

fn scalar(e: &DefaultElement, keys: &[&str]) -> Option<f32> {
    keys.iter()
        .find_map(|k| e.get(*k))
        .and_then(|p| p.to_f32_lossy())
}

fn index_list(p: &Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListUChar(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListShort(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListUShort(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListInt(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListUInt(v) => v.iter().map(|&x| x as i64).collect(),
        _ => return None,
    })
}

/// Load a PLY file into a mesh.
pub fn load_ply(path: &Path) -> Result<TriangleMesh, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut reader = std::io::BufReader::new(file);
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut reader)
        .map_err(|e| e.to_string())?;
    let verts = ply.payload.get("vertex").ok_or("no 'vertex' element")?;
    let faces = ply.payload.get("face").ok_or("no 'face' element")?;
    let mut mesh = TriangleMesh::default();
    let mut normals = Vec::with_capacity(verts.len());
    let mut uvs = Vec::with_capacity(verts.len());
    for (i, v) in verts.iter().enumerate() {
        let p = (scalar(v, &["x"]), scalar(v, &["y"]), scalar(v, &["z"]));
        let (Some(x), Some(y), Some(z)) = p else {
            return Err(format!("vertex {i} lacks x, y or z"));
        };
        mesh.positions.push(Vec3::new(x, y, z));
        if let (Some(nx), Some(ny), Some(nz)) =
            (scalar(v, &["nx"]), scalar(v, &["ny"]), scalar(v, &["nz"]))
        {
            normals.push(Vec3::new(nx, ny, nz).normalize_or_zero());
        }
        if let (Some(u), Some(w)) = (
            scalar(v, &["u", "s", "texture_u"]),
            scalar(v, &["v", "t", "texture_v"]),
        ) {
            uvs.push(Vec2::new(u, w));
        }
    }
    let n = mesh.positions.len() as i64;
    for (fi, f) in faces.iter().enumerate() {
        let list = f
            .get("vertex_indices")
            .or_else(|| f.get("vertex_index"))
            .and_then(index_list)
            .ok_or_else(|| format!("face {fi} has no vertex_indices list"))?;
        if let Some(&bad) = list.iter().find(|&&i| i < 0 || i >= n) {
            return Err(format!(
                "face {fi} refers to vertex {bad} but there are {n} vertices"
            ));
        }
        for k in 1..list.len().saturating_sub(1) {
            mesh.indices
                .push([list[0] as u32, list[k] as u32, list[k + 1] as u32]);
        }
    }
    if mesh.indices.is_empty() {
        return Err("the file has no faces".into());
    }
    if normals.len() == mesh.positions.len() {
        mesh.normals = Some(normals);
    }
    if uvs.len() == mesh.positions.len() {
        mesh.uvs = Some(uvs);
    }
    Ok(mesh)
}
