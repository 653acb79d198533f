//! Smooth shading normals: per triangle corner, the area-weighted mean of the face normals
//! around the corner's position (vertices welded by position, so split OBJ vertices smooth
//! too) that lie within a crease angle of the triangle's own normal. Faces are drawn
//! double-sided and meshes may have any winding, so each neighbour's normal is first turned to
//! the triangle's side. Built once per scene.

use std::collections::HashMap;

use nalgebra::Vector3;

use crate::raster::SceneMesh;

/// Corner normals of every triangle of `mesh` (unit, on the side of the face normal); a
/// crease of `cos_crease` (cosine of the angle) or sharper keeps the edge hard.
pub(crate) fn corner_normals(mesh: &SceneMesh, cos_crease: f32) -> Vec<[Vector3<f32>; 3]> {
    let n_tri = mesh.triangles.len();
    // Weld: position bits → group.
    let mut group_of = Vec::with_capacity(mesh.positions.len());
    let mut groups: HashMap<[u32; 3], u32> = HashMap::with_capacity(mesh.positions.len());
    for p in &mesh.positions {
        let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let next = groups.len() as u32;
        group_of.push(*groups.entry(key).or_insert(next));
    }
    // Triangles around each group (CSR).
    let n_groups = groups.len();
    let mut start = vec![0u32; n_groups + 1];
    for t in &mesh.triangles {
        for &v in t {
            start[group_of[v as usize] as usize + 1] += 1;
        }
    }
    for i in 0..n_groups {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut around = vec![0u32; 3 * n_tri];
    for (ti, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            let g = group_of[v as usize] as usize;
            around[fill[g] as usize] = ti as u32;
            fill[g] += 1;
        }
    }
    // Area-weighted face normals.
    let weighted: Vec<Vector3<f32>> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            (b - a).cross(&(c - a))
        })
        .collect();
    let mut out = Vec::with_capacity(n_tri);
    for (ti, t) in mesh.triangles.iter().enumerate() {
        let own = mesh.normals[ti];
        let mut corners = [own; 3];
        if own != Vector3::zeros() {
            for (k, &v) in t.iter().enumerate() {
                let g = group_of[v as usize] as usize;
                let mut sum = Vector3::zeros();
                for &o in &around[start[g] as usize..start[g + 1] as usize] {
                    let other = mesh.normals[o as usize];
                    let side = if other.dot(&own) < 0.0 { -1.0 } else { 1.0 };
                    if (other * side).dot(&own) >= cos_crease {
                        sum += weighted[o as usize] * side;
                    }
                }
                corners[k] = sum.try_normalize(1e-12).unwrap_or(own);
            }
        }
        out.push(corners);
    }
    out
}
