//! Wavefront OBJ meshes via `tobj`. Faces are triangulated (quads and n-gons as fans) and
//! vertices are unique per (position, uv, normal) triple, as in Mitsuba's loader; a missing
//! `.mtl` is ignored.

use crate::mesh::TriangleMesh;
use pathspace_math::{Vec2, Vec3};
use std::path::Path;

/// Load an OBJ file into one mesh (all groups merged).
pub fn load_obj(path: &Path) -> Result<TriangleMesh, String> {
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _materials) = tobj::load_obj(path, &opts).map_err(|e| e.to_string())?;
    let mut mesh = TriangleMesh::default();
    let mut normals: Vec<Vec3> = vec![];
    let mut uvs: Vec<Vec2> = vec![];
    let (mut all_normals, mut all_uvs) = (true, true);
    for m in &models {
        let m = &m.mesh;
        let base = mesh.positions.len() as u32;
        let nv = m.positions.len() / 3;
        mesh.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        if m.normals.len() == nv * 3 {
            normals.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|n| Vec3::new(n[0], n[1], n[2])),
            );
        } else {
            all_normals = false;
        }
        if m.texcoords.len() == nv * 2 {
            uvs.extend(m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], t[1])));
        } else {
            all_uvs = false;
        }
        for tri in m.indices.chunks_exact(3) {
            let idx = [tri[0], tri[1], tri[2]];
            if let Some(&bad) = idx.iter().find(|&&i| i as usize >= nv) {
                return Err(format!(
                    "face refers to vertex {} but the mesh has {} vertices",
                    bad + 1,
                    nv
                ));
            }
            mesh.indices.push(idx.map(|i| i + base));
        }
    }
    if mesh.indices.is_empty() {
        return Err("the file has no faces".into());
    }
    if all_normals && !normals.is_empty() {
        mesh.normals = Some(normals.into_iter().map(|n| n.normalize_or_zero()).collect());
    }
    if all_uvs && !uvs.is_empty() {
        mesh.uvs = Some(uvs);
    }
    Ok(mesh)
}
