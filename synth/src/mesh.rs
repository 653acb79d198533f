//! Triangle meshes: primitive builders (boxes, cylinders, frusta), an OBJ writer, and the OBJ
//! loader (through `tobj`) that normalises any file to metres and +Y up.

use std::path::Path;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Result, SynthError};
pub use crate::material::{Material, Texture};

/// An indexed triangle mesh in an object frame (metres, +Y up; see [`Mesh::normalised`]).
///
/// A textured mesh (an OBJ with an MTL) also has per-vertex texture coordinates and a
/// material per triangle; a plain mesh leaves `uvs`, `triangle_materials` and `materials`
/// empty and is drawn with its object's [`crate::room::Appearance`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Point3<f64>>,
    /// Triangles as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// Per-vertex texture coordinates `(u, v)`, OBJ convention (origin bottom-left; values
    /// outside `[0, 1]` wrap); empty, or as long as `positions`.
    pub uvs: Vec<[f32; 2]>,
    /// Per-triangle index into `materials`; empty, or as long as `triangles`.
    pub triangle_materials: Vec<u32>,
    /// The materials `triangle_materials` refers to.
    pub materials: Vec<Material>,
}

/// Which axis of an OBJ file points up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UpAxis {
    /// +Y up (Wavefront's usual convention, glTF exports, Poly Haven).
    #[default]
    Y,
    /// +Z up (CAD, Blender's world, scans such as YCB): `(x, y, z) → (x, z, −y)`.
    Z,
}

/// Units of an OBJ file.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// Guess: metres unless the largest side exceeds [`AUTO_CM_THRESHOLD`] units, then
    /// centimetres; above [`AUTO_MM_THRESHOLD`], millimetres. Indoor objects are 0.02–3 m, so
    /// a 30-unit sofa is in centimetres and a 2,000-unit one in millimetres.
    #[default]
    Auto,
    /// Metres.
    Metres,
    /// Centimetres.
    Centimetres,
    /// Millimetres.
    Millimetres,
    /// Inches.
    Inches,
}

/// Largest side (file units) still taken as metres by [`Units::Auto`].
pub const AUTO_CM_THRESHOLD: f64 = 10.0;
/// Largest side (file units) still taken as centimetres by [`Units::Auto`].
pub const AUTO_MM_THRESHOLD: f64 = 1000.0;
/// Largest accepted triangle count for one OBJ (a room renders dozens of objects per frame).
pub const MAX_TRIANGLES: usize = 200_000;

/// How to import one OBJ file.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ObjImport {
    /// Units of the file.
    #[serde(default)]
    pub units: Units,
    /// Up axis of the file.
    #[serde(default)]
    pub up: UpAxis,
}

impl Mesh {
    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// Axis-aligned bounds `(min, max)`; `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Point3<f64>, Point3<f64>)> {
        let first = *self.positions.first()?;
        let (mut lo, mut hi) = (first, first);
        for p in &self.positions {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
        Some((lo, hi))
    }

    /// Size `[x, y, z]` of the bounds (width, height, depth); zeros when empty.
    pub fn size(&self) -> [f64; 3] {
        self.bounds()
            .map_or([0.0; 3], |(lo, hi)| [hi.x - lo.x, hi.y - lo.y, hi.z - lo.z])
    }

    /// Whether the mesh carries texture coordinates or materials (a textured mesh).
    pub fn is_textured(&self) -> bool {
        !self.uvs.is_empty() || !self.materials.is_empty()
    }

    /// Appends another mesh. Two plain meshes give a plain mesh. When either is textured, the
    /// result is: texture coordinates for every vertex (`(0, 0)` for the plain part's), a
    /// material for every triangle (the plain part's triangles get a grey default material),
    /// and `other`'s materials appended after this mesh's, its indices shifted accordingly.
    pub fn append(&mut self, other: &Mesh) {
        let textured = self.is_textured() || other.is_textured();
        if textured {
            self.make_textured();
        }
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
        if textured {
            let mut o = other.clone();
            o.make_textured();
            let shift = self.materials.len() as u32;
            self.uvs.extend_from_slice(&o.uvs);
            self.triangle_materials
                .extend(o.triangle_materials.iter().map(|m| m + shift));
            self.materials.extend(o.materials);
        }
    }

    /// Gives a plain (part of a) mesh UVs `(0, 0)` and a grey default material so that
    /// `uvs` and `triangle_materials` cover every vertex and triangle.
    fn make_textured(&mut self) {
        if self.uvs.len() < self.positions.len() {
            self.uvs.resize(self.positions.len(), [0.0, 0.0]);
        }
        if self.triangle_materials.len() < self.triangles.len() {
            let default = self.materials.len() as u32;
            self.materials
                .push(crate::material::Material::plain("default", [0.5; 3]));
            self.triangle_materials
                .resize(self.triangles.len(), default);
        }
    }

    /// The mesh rotated by `angle_rad` about +Y (right-handed: +Z turns towards +X); UVs and
    /// materials are kept.
    pub fn rotated_y(&self, angle_rad: f64) -> Mesh {
        let (s, c) = angle_rad.sin_cos();
        Mesh {
            positions: self
                .positions
                .iter()
                .map(|p| Point3::new(c * p.x + s * p.z, p.y, -s * p.x + c * p.z))
                .collect(),
            ..self.clone()
        }
    }

    fn quad(&mut self, a: u32, b: u32, c: u32, d: u32) {
        self.triangles.push([a, b, c]);
        self.triangles.push([a, c, d]);
    }

    /// Adds an axis-aligned box from `min` to `max` (12 triangles, outward winding).
    pub fn add_box(&mut self, min: [f64; 3], max: [f64; 3]) {
        let b = self.positions.len() as u32;
        for i in 0..8u32 {
            self.positions.push(Point3::new(
                if i & 1 == 0 { min[0] } else { max[0] },
                if i & 2 == 0 { min[1] } else { max[1] },
                if i & 4 == 0 { min[2] } else { max[2] },
            ));
        }
        // Faces: -x, +x, -y, +y, -z, +z (counter-clockwise seen from outside).
        self.quad(b, b + 4, b + 6, b + 2);
        self.quad(b + 1, b + 3, b + 7, b + 5);
        self.quad(b, b + 1, b + 5, b + 4);
        self.quad(b + 2, b + 6, b + 7, b + 3);
        self.quad(b, b + 2, b + 3, b + 1);
        self.quad(b + 4, b + 5, b + 7, b + 6);
    }

    /// Adds a vertical frustum (a cylinder when `r_bottom == r_top`) with its bottom centre at
    /// `base`, `segments` sides, closed with caps.
    pub fn add_frustum(
        &mut self,
        base: [f64; 3],
        r_bottom: f64,
        r_top: f64,
        height: f64,
        segments: u32,
    ) {
        let segments = segments.max(3);
        let b = self.positions.len() as u32;
        for ring in 0..2u32 {
            let (r, y) = if ring == 0 {
                (r_bottom, base[1])
            } else {
                (r_top, base[1] + height)
            };
            for s in 0..segments {
                let a = std::f64::consts::TAU * s as f64 / segments as f64;
                self.positions
                    .push(Point3::new(base[0] + r * a.cos(), y, base[2] + r * a.sin()));
            }
        }
        let c_bottom = self.positions.len() as u32;
        self.positions.push(Point3::new(base[0], base[1], base[2]));
        let c_top = c_bottom + 1;
        self.positions
            .push(Point3::new(base[0], base[1] + height, base[2]));
        for s in 0..segments {
            let n = (s + 1) % segments;
            self.quad(b + s, b + segments + s, b + segments + n, b + n);
            self.triangles.push([c_bottom, b + s, b + n]);
            self.triangles
                .push([c_top, b + segments + n, b + segments + s]);
        }
    }

    /// The mesh scaled per axis (texture coordinates and materials are kept: a texture
    /// stretches with its surface).
    pub fn scaled(&self, s: [f64; 3]) -> Mesh {
        Mesh {
            positions: self
                .positions
                .iter()
                .map(|p| Point3::new(p.x * s[0], p.y * s[1], p.z * s[2]))
                .collect(),
            ..self.clone()
        }
    }

    /// The mesh translated so that its footprint is centred at `x = z = 0` and its lowest
    /// point is at `y = 0` (the object frame of every placed object). Texture coordinates and
    /// materials are kept.
    pub fn grounded(&self) -> Mesh {
        let Some((lo, hi)) = self.bounds() else {
            return self.clone();
        };
        let shift = Vector3::new(-0.5 * (lo.x + hi.x), -lo.y, -0.5 * (lo.z + hi.z));
        Mesh {
            positions: self.positions.iter().map(|p| p + shift).collect(),
            ..self.clone()
        }
    }

    /// The mesh as OBJ text (`o name`, `v`, `f` lines; 1-based indices, 0.1 mm precision).
    pub fn to_obj(&self, name: &str) -> String {
        use std::fmt::Write as _;
        let mut s = String::with_capacity(32 * (self.positions.len() + self.triangles.len()));
        let _ = writeln!(
            s,
            "# ardet-synth furniture mesh: {name} (metres, +Y up, front +Z)"
        );
        let _ = writeln!(s, "o {name}");
        for p in &self.positions {
            let _ = writeln!(s, "v {} {} {}", fmt4(p.x), fmt4(p.y), fmt4(p.z));
        }
        for t in &self.triangles {
            let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        s
    }

    /// Loads an OBJ through `tobj` (every object and group merged; quads and n-gons
    /// triangulated; a missing `mtllib` or texture is not an error), converts it to metres and
    /// +Y up as `import` says, and grounds it ([`Mesh::grounded`]).
    ///
    /// Refused with [`SynthError::Obj`]: unreadable or malformed files, no triangles, a
    /// non-finite vertex, an index out of range, a flat or degenerate extent, more than
    /// [`MAX_TRIANGLES`] triangles.
    pub fn load_obj(path: &Path, import: ObjImport) -> Result<Mesh> {
        let refuse = |reason: String| SynthError::Obj {
            path: path.to_path_buf(),
            reason,
        };
        let options = tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ignore_points: true,
            ignore_lines: true,
        };
        check_obj_size(path)?;
        // Materials are loaded on demand only; ignore them (and their absence) entirely.
        let (models, _materials) = tobj::load_obj_buf(
            &mut std::io::BufReader::new(
                std::fs::File::open(path).map_err(crate::error::io_err(path))?,
            ),
            &options,
            |_| Ok(Default::default()),
        )
        .map_err(|e| refuse(format!("cannot parse: {e}")))?;
        let mut mesh = Mesh::default();
        for model in &models {
            let (base, n) = mesh.push_tobj_positions(model).map_err(&refuse)?;
            mesh.push_tobj_triangles(model, base, n).map_err(&refuse)?;
        }
        mesh.check_triangle_count().map_err(&refuse)?;
        mesh.normalised(import).map_err(refuse)
    }

    /// Appends a tobj model's vertex positions (checked finite); returns the index of its
    /// first vertex in `self` and its vertex count. Shared by the plain and textured loaders.
    pub(crate) fn push_tobj_positions(
        &mut self,
        model: &tobj::Model,
    ) -> std::result::Result<(u32, u32), String> {
        let m = &model.mesh;
        if m.positions.len() % 3 != 0 {
            return Err(format!("object {:?}: ragged positions", model.name));
        }
        let base = self.positions.len() as u32;
        let n = (m.positions.len() / 3) as u32;
        for (i, v) in m.positions.chunks_exact(3).enumerate() {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(format!(
                    "object {:?}: vertex {} is not finite",
                    model.name,
                    i + 1
                ));
            }
            self.positions
                .push(Point3::new(v[0] as f64, v[1] as f64, v[2] as f64));
        }
        Ok((base, n))
    }

    /// Appends a tobj model's triangles (indices checked below `n`, offset by `base`);
    /// returns how many.
    pub(crate) fn push_tobj_triangles(
        &mut self,
        model: &tobj::Model,
        base: u32,
        n: u32,
    ) -> std::result::Result<usize, String> {
        let before = self.triangles.len();
        for t in model.mesh.indices.chunks_exact(3) {
            if t.iter().any(|&i| i >= n) {
                return Err(format!("object {:?}: face index out of range", model.name));
            }
            self.triangles.push([base + t[0], base + t[1], base + t[2]]);
        }
        Ok(self.triangles.len() - before)
    }

    /// A loaded mesh must have faces, and at most [`MAX_TRIANGLES`].
    pub(crate) fn check_triangle_count(&self) -> std::result::Result<(), String> {
        if self.triangles.is_empty() {
            return Err("no faces".into());
        }
        if self.triangles.len() > MAX_TRIANGLES {
            return Err(format!(
                "{} triangles exceed the limit of {MAX_TRIANGLES}",
                self.triangles.len()
            ));
        }
        Ok(())
    }

    /// Applies the up axis and units of `import`, then grounds the mesh. Fails (with the
    /// reason) on a degenerate extent.
    pub fn normalised(mut self, import: ObjImport) -> std::result::Result<Mesh, String> {
        if import.up == UpAxis::Z {
            for p in &mut self.positions {
                *p = Point3::new(p.x, p.z, -p.y);
            }
        }
        let size = self.size();
        let largest = size.iter().cloned().fold(0.0, f64::max);
        let smallest = size.iter().cloned().fold(f64::INFINITY, f64::min);
        if largest <= 0.0 || smallest <= largest * 1e-4 {
            return Err(format!(
                "degenerate extent {size:?} (flat or empty geometry)"
            ));
        }
        let scale = match import.units {
            Units::Metres => 1.0,
            Units::Centimetres => 0.01,
            Units::Millimetres => 0.001,
            Units::Inches => 0.0254,
            Units::Auto if largest > AUTO_MM_THRESHOLD => 0.001,
            Units::Auto if largest > AUTO_CM_THRESHOLD => 0.01,
            Units::Auto => 1.0,
        };
        Ok(self.scaled([scale; 3]).grounded())
    }
}

/// Formats with at most 4 decimals, trailing zeros trimmed (`-0` written as `0`).
fn fmt4(x: f64) -> String {
    let mut s = format!("{x:.4}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" { "0".into() } else { s }
}

/// OBJ files are parsed whole: refuse anything but a regular file (a device never ends), and
/// one beyond [`ardet_core::limits::MAX_TEXT_FILE_BYTES`] from its size, before tobj reads it.
pub(crate) fn check_obj_size(path: &Path) -> Result<()> {
    let meta = std::fs::metadata(path).map_err(crate::error::io_err(path))?;
    if !meta.is_file() {
        return Err(SynthError::Obj {
            path: path.to_path_buf(),
            reason: "not a regular file".into(),
        });
    }
    let len = meta.len();
    ardet_core::limits::check_file_size("size", len, ardet_core::limits::MAX_TEXT_FILE_BYTES)
        .map_err(|e| SynthError::Obj {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_and_frustum_have_expected_counts_and_bounds() {
        let mut m = Mesh::default();
        m.add_box([0.0, 0.0, 0.0], [1.0, 2.0, 3.0]);
        assert_eq!((m.positions.len(), m.n_triangles()), (8, 12));
        assert_eq!(m.size(), [1.0, 2.0, 3.0]);
        let mut c = Mesh::default();
        c.add_frustum([0.0, 0.0, 0.0], 1.0, 0.5, 2.0, 8);
        assert_eq!(c.n_triangles(), 8 * 4);
        let s = c.size();
        assert!((s[0] - 2.0).abs() < 1e-12 && (s[1] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn box_winding_is_outward() {
        let mut m = Mesh::default();
        m.add_box([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]);
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let n = (b - a).cross(&(c - a));
            let centre = (a.coords + b.coords + c.coords) / 3.0;
            assert!(n.dot(&centre) > 0.0, "inward face {t:?}");
        }
    }

    #[test]
    fn obj_round_trip_through_tobj() {
        let mut m = Mesh::default();
        m.add_box([-0.25, 0.0, -0.1], [0.25, 0.8, 0.1]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.obj");
        std::fs::write(&path, m.to_obj("b")).unwrap();
        let back = Mesh::load_obj(&path, ObjImport::default()).unwrap();
        assert_eq!(back.n_triangles(), 12);
        for (got, want) in back.size().iter().zip([0.5, 0.8, 0.2]) {
            assert!((got - want).abs() < 1e-6, "{got} vs {want}");
        }
    }

    #[test]
    fn units_and_up_axis_are_normalised() {
        let mut m = Mesh::default();
        m.add_box([0.0, 0.0, 0.0], [50.0, 20.0, 90.0]); // cm, +Z up: 0.9 m tall
        let n = m
            .clone()
            .normalised(ObjImport {
                units: Units::Auto,
                up: UpAxis::Z,
            })
            .unwrap();
        let s = n.size();
        assert!(
            (s[0] - 0.5).abs() < 1e-12 && (s[1] - 0.9).abs() < 1e-12 && (s[2] - 0.2).abs() < 1e-12,
            "{s:?}"
        );
        let (lo, _) = n.bounds().unwrap();
        assert!(lo.y.abs() < 1e-12);
        let mut flat = Mesh::default();
        flat.add_box([0.0, 0.0, 0.0], [1.0, 0.0, 1.0]);
        assert!(flat.normalised(ObjImport::default()).is_err());
    }

    #[test]
    fn append_scale_ground_and_rotate_keep_uvs_and_materials_consistent() {
        let mut plain = Mesh::default();
        plain.add_box([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
        let mut textured = Mesh::default();
        textured.add_box([2.0, 0.0, 0.0], [3.0, 1.0, 1.0]);
        textured.uvs = (0..8).map(|i| [i as f32, 0.5]).collect();
        textured.materials = vec![
            Material::plain("a", [1.0, 0.0, 0.0]),
            Material::plain("b", [0.0, 1.0, 0.0]),
        ];
        textured.triangle_materials = (0..12).map(|i| (i % 2) as u32).collect();
        // Plain + plain stays plain.
        let mut pp = plain.clone();
        pp.append(&plain);
        assert!(!pp.is_textured());
        // Plain + textured: every vertex and triangle covered, indices shifted.
        let mut pt = plain.clone();
        pt.append(&textured);
        assert_eq!(pt.uvs.len(), 16);
        assert_eq!(pt.triangle_materials.len(), 24);
        assert_eq!(pt.materials.len(), 3);
        assert_eq!(pt.materials[0].name, "default");
        assert!(pt.triangle_materials[..12].iter().all(|&m| m == 0));
        assert_eq!(&pt.triangle_materials[12..14], &[1, 2]);
        assert_eq!(pt.uvs[8..], textured.uvs[..]);
        // Textured + plain and textured + textured.
        let mut tp = textured.clone();
        tp.append(&plain);
        assert_eq!((tp.uvs.len(), tp.triangle_materials.len()), (16, 24));
        assert!(tp.triangle_materials[12..].iter().all(|&m| m == 2));
        let mut tt = textured.clone();
        tt.append(&textured);
        assert_eq!(tt.materials.len(), 4);
        assert_eq!(&tt.triangle_materials[12..14], &[2, 3]);
        for m in [&pt, &tp, &tt] {
            assert!(
                m.triangle_materials
                    .iter()
                    .all(|&i| (i as usize) < m.materials.len())
            );
            for derived in [m.scaled([2.0, 1.0, 0.5]), m.grounded(), m.rotated_y(1.0)] {
                assert_eq!(derived.uvs, m.uvs);
                assert_eq!(derived.triangle_materials, m.triangle_materials);
                assert_eq!(derived.materials, m.materials);
            }
        }
        // A quarter turn maps +Z to +X.
        let mut z = Mesh::default();
        z.positions.push(Point3::new(0.0, 0.0, 1.0));
        let r = z.rotated_y(std::f64::consts::FRAC_PI_2);
        assert!((r.positions[0] - Point3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn bad_obj_files_are_refused_with_a_reason() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("empty.obj");
        std::fs::write(&p, "# nothing\nv 0 0 0\n").unwrap();
        let e = Mesh::load_obj(&p, ObjImport::default()).unwrap_err();
        assert!(e.to_string().contains("no faces"), "{e}");
        let p = dir.path().join("range.obj");
        std::fs::write(&p, "v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap();
        assert!(Mesh::load_obj(&p, ObjImport::default()).is_err());
        let p = dir.path().join("nan.obj");
        std::fs::write(&p, "v 0 0 0\nv 1 nan 0\nv 0 1 1\nf 1 2 3\n").unwrap();
        assert!(Mesh::load_obj(&p, ObjImport::default()).is_err());
        assert!(Mesh::load_obj(&dir.path().join("missing.obj"), ObjImport::default()).is_err());
    }
}
