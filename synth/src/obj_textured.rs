//! Textured OBJ loading: an OBJ with its MTL (through `tobj`, `single_index` and
//! `triangulate`) into a [`Mesh`] with per-vertex texture coordinates, a material per
//! triangle (`usemtl` groups) and the materials themselves ([`Material`]: `Kd` converted from
//! sRGB to linear, `map_Kd` decoded with the `image` crate, `map_d` → an alpha cut-out at
//! 0.5).
//!
//! The plain loader, [`Mesh::load_obj`], is unchanged and ignores MTL files: the project's
//! fixtures and user furniture folders load exactly as before. This loader is what the asset
//! library ([`crate::assets`]) uses.
//!
//! Safety rules (a model folder is untrusted input):
//! - the `mtllib` and every texture path are relative, contain no `..`, no options (`-s …`)
//!   and resolve (after following links) inside the OBJ's folder;
//! - a texture's declared size is read from its header first
//!   (`ImageReader::into_dimensions`) and refused above [`MAX_TEXTURE_SIDE`] texels a side,
//!   before any pixel buffer is allocated;
//! - every failure is a [`SynthError`] that names the file (OBJ, MTL or texture) and the
//!   problem.
//!
//! Textures are shared: materials (of one model, or of every model loaded through the same
//! [`TextureCache`]) that reference the same file get the same `Arc<Texture>`.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use crate::error::{Result, SynthError};
use crate::material::{Material, Texture, srgb_to_linear};
use crate::mesh::{Mesh, ObjImport};

/// Largest accepted texture side, texels (a 4096² RGBA texture is 64 MiB).
pub const MAX_TEXTURE_SIDE: u32 = 4096;

/// The alpha cut-out of a material with `map_d` (the asset library's convention: texels with
/// alpha < 0.5 are discarded).
pub const ALPHA_CUTOFF: f32 = 0.5;

/// Decoded textures by canonical file path, shared between the materials and models loaded
/// through it.
#[derive(Debug, Default)]
pub struct TextureCache {
    textures: HashMap<PathBuf, Arc<Texture>>,
}

impl TextureCache {
    /// Number of distinct decoded files.
    pub fn len(&self) -> usize {
        self.textures.len()
    }

    /// Whether nothing was decoded yet.
    pub fn is_empty(&self) -> bool {
        self.textures.is_empty()
    }

    /// The texture of `path` (decoded once; see [`load_texture`]).
    pub fn get(&mut self, path: &Path) -> Result<Arc<Texture>> {
        let key = std::fs::canonicalize(path).map_err(|e| SynthError::Image {
            path: path.to_path_buf(),
            reason: format!("cannot open: {e}"),
        })?;
        if let Some(t) = self.textures.get(&key) {
            return Ok(t.clone());
        }
        let t = Arc::new(load_texture(path)?);
        self.textures.insert(key, t.clone());
        Ok(t)
    }
}

/// Decodes an image file (PNG or JPEG) into an RGBA8 [`Texture`], checking its declared size
/// first: sides of 1 to [`MAX_TEXTURE_SIDE`] texels.
pub fn load_texture(path: &Path) -> Result<Texture> {
    let refuse = |reason: String| SynthError::Image {
        path: path.to_path_buf(),
        reason,
    };
    let reader = || -> Result<image::ImageReader<std::io::BufReader<std::fs::File>>> {
        image::ImageReader::open(path)
            .map_err(|e| refuse(format!("cannot open: {e}")))?
            .with_guessed_format()
            .map_err(|e| refuse(format!("cannot read: {e}")))
    };
    let (w, h) = reader()?
        .into_dimensions()
        .map_err(|e| refuse(format!("cannot read the image header: {e}")))?;
    if w == 0 || h == 0 || w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
        return Err(refuse(format!(
            "declared size {w}x{h} is outside 1x1 to {MAX_TEXTURE_SIDE}x{MAX_TEXTURE_SIDE}"
        )));
    }
    let mut r = reader()?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_TEXTURE_SIDE);
    limits.max_image_height = Some(MAX_TEXTURE_SIDE);
    r.limits(limits);
    let img = r
        .decode()
        .map_err(|e| refuse(format!("cannot decode: {e}")))?
        .into_rgba8();
    if img.width() != w || img.height() != h {
        return Err(refuse(format!(
            "decoded {}x{} but the header says {w}x{h}",
            img.width(),
            img.height()
        )));
    }
    Ok(Texture {
        width: w,
        height: h,
        rgba: img.into_raw(),
        source: path.to_path_buf(),
    })
}

/// Checks that `name` (a path from an OBJ or MTL file) is a plain relative path without `..`
/// and joins it to `base`.
fn relative_inside(base: &Path, name: &str) -> std::result::Result<PathBuf, String> {
    let name = name.trim();
    if name.is_empty() {
        return Err("empty file name".into());
    }
    if name.starts_with('-') {
        return Err(format!("{name:?}: map options are not supported"));
    }
    let p = Path::new(name);
    if name.contains('\\') {
        return Err(format!("{name:?}: backslashes are not supported"));
    }
    for c in p.components() {
        match c {
            Component::Normal(_) | Component::CurDir => {}
            Component::ParentDir => {
                return Err(format!("{name:?} leaves the model folder (`..`)"));
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(format!(
                    "{name:?} is absolute (must be relative to the model folder)"
                ));
            }
        }
    }
    Ok(base.join(p))
}

/// Whether `path` (which exists) resolves inside `folder` after following links.
fn resolves_inside(folder: &Path, path: &Path) -> std::result::Result<(), String> {
    let (Ok(f), Ok(p)) = (std::fs::canonicalize(folder), std::fs::canonicalize(path)) else {
        // A missing file is reported by whoever opens it.
        return Ok(());
    };
    if p.starts_with(&f) {
        Ok(())
    } else {
        Err(format!(
            "{} resolves outside the model folder {}",
            path.display(),
            folder.display()
        ))
    }
}

impl Mesh {
    /// Loads a textured OBJ with its MTL and textures (see the `obj_textured` module of `ardet-synth`), converts
    /// it to metres and +Y up as `import` says and grounds it. An OBJ without `mtllib` loads
    /// as a plain mesh would (no UVs, no materials) unless it has `vt` lines.
    ///
    /// The result has `uvs.len() == positions.len()` whenever it has materials (vertices
    /// without `vt` get `(0, 0)`), and every `triangle_materials` entry indexes `materials`.
    /// Faces outside any known `usemtl` get a grey default material.
    pub fn load_obj_textured(path: &Path, import: ObjImport) -> Result<Mesh> {
        Self::load_obj_textured_with(path, import, &mut TextureCache::default())
    }

    /// [`Mesh::load_obj_textured`] with a shared texture cache.
    pub fn load_obj_textured_with(
        path: &Path,
        import: ObjImport,
        cache: &mut TextureCache,
    ) -> Result<Mesh> {
        let refuse = |reason: String| SynthError::Obj {
            path: path.to_path_buf(),
            reason,
        };
        let folder = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let options = tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ignore_points: true,
            ignore_lines: true,
        };
        // The MTL loader records the first problem (tobj would only say "material parse
        // error") and the MTL's path.
        let mtl_problem: RefCell<Option<SynthError>> = RefCell::new(None);
        let mtl_paths: RefCell<Vec<PathBuf>> = RefCell::new(Vec::new());
        crate::mesh::check_obj_size(path)?;
        let file = std::fs::File::open(path).map_err(crate::error::io_err(path))?;
        let (models, materials) = tobj::load_obj_buf(
            &mut std::io::BufReader::new(file),
            &options,
            |name: &Path| {
                let fail = |e: SynthError| {
                    mtl_problem.borrow_mut().get_or_insert(e);
                    Err(tobj::LoadError::OpenFileFailed)
                };
                let mtl = match relative_inside(&folder, &name.to_string_lossy()) {
                    Ok(p) => p,
                    Err(reason) => return fail(refuse(format!("mtllib: {reason}"))),
                };
                if let Err(reason) = resolves_inside(&folder, &mtl) {
                    return fail(refuse(format!("mtllib: {reason}")));
                }
                let f = match std::fs::File::open(&mtl) {
                    Ok(f) => f,
                    Err(e) => {
                        return fail(refuse(format!("MTL {}: {e}", mtl.display())));
                    }
                };
                mtl_paths.borrow_mut().push(mtl.clone());
                tobj::load_mtl_buf(&mut std::io::BufReader::new(f))
                    .or_else(|e| fail(refuse(format!("MTL {}: malformed MTL: {e}", mtl.display()))))
            },
        )
        .map_err(|e| {
            mtl_problem
                .borrow_mut()
                .take()
                .unwrap_or_else(|| refuse(format!("cannot parse: {e}")))
        })?;
        if let Some(e) = mtl_problem.into_inner() {
            return Err(e);
        }
        let materials = materials.map_err(|e| refuse(format!("materials: {e}")))?;
        let mtl_path = mtl_paths
            .into_inner()
            .pop()
            .unwrap_or_else(|| path.to_path_buf());

        let mut mesh = Mesh::default();
        let mut out_materials = Vec::with_capacity(materials.len());
        for m in &materials {
            out_materials.push(convert_material(m, path, &mtl_path, cache)?);
        }
        let mut default_material: Option<u32> = None;
        let mut any_uv = false;
        for model in &models {
            let m = &model.mesh;
            let (base, n) = mesh.push_tobj_positions(model).map_err(&refuse)?;
            if m.texcoords.is_empty() {
                mesh.uvs
                    .extend(std::iter::repeat_n([0.0f32; 2], n as usize));
            } else {
                if m.texcoords.len() != 2 * n as usize {
                    return Err(refuse(format!(
                        "object {:?}: {} texture coordinates for {n} vertices",
                        model.name,
                        m.texcoords.len() / 2
                    )));
                }
                any_uv = true;
                for (i, t) in m.texcoords.chunks_exact(2).enumerate() {
                    if !(t[0].is_finite() && t[1].is_finite()) {
                        return Err(refuse(format!(
                            "object {:?}: texture coordinate {} is not finite",
                            model.name,
                            i + 1
                        )));
                    }
                    mesh.uvs.push([t[0], t[1]]);
                }
            }
            let material = match m.material_id {
                Some(id) if id < out_materials.len() => {
                    if out_materials[id].texture.is_some() && m.texcoords.is_empty() {
                        return Err(refuse(format!(
                            "object {:?}: material {:?} has a texture but the faces have no `vt`",
                            model.name, out_materials[id].name
                        )));
                    }
                    id as u32
                }
                _ => *default_material.get_or_insert_with(|| {
                    out_materials.push(Material::plain("default", [0.5; 3]));
                    (out_materials.len() - 1) as u32
                }),
            };
            let added = mesh.push_tobj_triangles(model, base, n).map_err(&refuse)?;
            mesh.triangle_materials
                .extend(std::iter::repeat_n(material, added));
        }
        mesh.check_triangle_count().map_err(&refuse)?;
        if materials.is_empty() && default_material.is_some() && !any_uv {
            // No MTL and no `vt`: a plain mesh, exactly what `load_obj` gives.
            mesh.uvs.clear();
            mesh.triangle_materials.clear();
        } else {
            mesh.materials = out_materials;
        }
        mesh.normalised(import).map_err(refuse)
    }
}

fn convert_material(
    m: &tobj::Material,
    obj_path: &Path,
    mtl_path: &Path,
    cache: &mut TextureCache,
) -> Result<Material> {
    let refuse = |reason: String| SynthError::Obj {
        path: obj_path.to_path_buf(),
        reason: format!(
            "MTL {}: material {:?}: {reason}",
            mtl_path.display(),
            m.name
        ),
    };
    // Texture errors name the texture, and say who referenced it.
    let mut texture_of = |p: &Path, key: &str| {
        cache.get(p).map_err(|e| match e {
            SynthError::Image { path, reason } => SynthError::Image {
                path,
                reason: format!(
                    "{reason} ({key} of material {:?} in {})",
                    m.name,
                    mtl_path.display()
                ),
            },
            e => e,
        })
    };
    let folder = mtl_path.parent().unwrap_or(Path::new("."));
    let texture_path = |name: &str| -> Result<PathBuf> {
        let p = relative_inside(folder, name).map_err(|r| refuse(format!("texture {r}")))?;
        resolves_inside(folder, &p).map_err(|r| refuse(format!("texture {r}")))?;
        Ok(p)
    };
    let mut texture = match &m.diffuse_texture {
        Some(name) => Some(texture_of(&texture_path(name)?, "map_Kd")?),
        None => None,
    };
    let kd = m.diffuse.unwrap_or(if texture.is_some() {
        [1.0; 3]
    } else {
        [0.8; 3]
    });
    if !kd.iter().all(|c| c.is_finite() && *c >= 0.0) {
        return Err(refuse(format!("Kd {kd:?}: need finite values ≥ 0")));
    }
    let alpha_cutoff = match &m.dissolve_texture {
        None => None,
        Some(name) => {
            let p = texture_path(name)?;
            let Some(base) = &texture else {
                return Err(refuse(format!("map_d {name:?} without map_Kd")));
            };
            let alpha = texture_of(&p, "map_d")?;
            if !Arc::ptr_eq(&alpha, base) {
                // A separate alpha map: its alpha channel (or red, when opaque) becomes the
                // diffuse texture's alpha.
                if (alpha.width, alpha.height) != (base.width, base.height) {
                    return Err(refuse(format!(
                        "map_d {name:?} is {}x{} but map_Kd is {}x{}",
                        alpha.width, alpha.height, base.width, base.height
                    )));
                }
                let opaque = alpha.rgba.chunks_exact(4).all(|t| t[3] == 255);
                let mut merged = (**base).clone();
                for (dst, src) in merged
                    .rgba
                    .chunks_exact_mut(4)
                    .zip(alpha.rgba.chunks_exact(4))
                {
                    dst[3] = if opaque { src[0] } else { src[3] };
                }
                texture = Some(Arc::new(merged));
            }
            Some(ALPHA_CUTOFF)
        }
    };
    Ok(Material {
        name: m.name.clone(),
        albedo_linear: kd.map(|c| srgb_to_linear(c.min(1.0))),
        texture,
        alpha_cutoff,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Units;

    const QUAD_OBJ: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0.2\nv 0 1 0.2\n\
                            vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl a\nf 1/1 2/2 3/3\n\
                            usemtl b\nf 1/1 3/3 4/4\n";

    fn write_png(path: &Path, w: u32, h: u32) {
        let img = image::RgbaImage::from_fn(w, h, |x, y| {
            image::Rgba([
                (x * 40) as u8,
                (y * 40) as u8,
                7,
                if x == 0 { 0 } else { 255 },
            ])
        });
        img.save(path).unwrap();
    }

    fn metres() -> ObjImport {
        ObjImport {
            units: Units::Metres,
            ..ObjImport::default()
        }
    }

    #[test]
    fn usemtl_groups_uvs_kd_textures_and_alpha_are_loaded() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.obj"), QUAD_OBJ).unwrap();
        std::fs::write(
            dir.path().join("m.mtl"),
            "newmtl a\nKd 0.5 0.5 0.5\nmap_Kd t.png\nmap_d t.png\n\nnewmtl b\nKd 1 0 0\nmap_Kd t.png\n",
        )
        .unwrap();
        write_png(&dir.path().join("t.png"), 4, 3);
        let m = Mesh::load_obj_textured(&dir.path().join("m.obj"), metres()).unwrap();
        assert_eq!(m.n_triangles(), 2);
        assert_eq!(m.uvs.len(), m.positions.len());
        assert_eq!(m.triangle_materials, vec![0, 1]);
        assert_eq!(m.materials.len(), 2);
        let (a, b) = (&m.materials[0], &m.materials[1]);
        assert_eq!((a.name.as_str(), b.name.as_str()), ("a", "b"));
        assert!((a.albedo_linear[0] - srgb_to_linear(0.5)).abs() < 1e-6);
        assert_eq!(b.albedo_linear, [1.0, 0.0, 0.0]);
        assert_eq!(a.alpha_cutoff, Some(0.5));
        assert_eq!(b.alpha_cutoff, None);
        let (ta, tb) = (a.texture.as_ref().unwrap(), b.texture.as_ref().unwrap());
        assert!(
            Arc::ptr_eq(ta, tb),
            "one decoded texture for both materials"
        );
        assert_eq!((ta.width, ta.height, ta.rgba.len()), (4, 3, 48));
        // Row 0 is the image's top row: texel (1, 0) has green 0.
        assert_eq!(&ta.rgba[4..8], &[40, 0, 7, 255]);
        // Every vertex got its vt (tobj splits the vertices per `usemtl` group: 3 + 3).
        assert_eq!(m.positions.len(), 6);
        for t in &m.triangles {
            let corners: Vec<[f32; 2]> = t.iter().map(|&i| m.uvs[i as usize]).collect();
            assert!(corners.contains(&[0.0, 0.0]) && corners.contains(&[1.0, 1.0]));
        }
    }

    #[test]
    fn a_plain_obj_loads_as_the_plain_loader_does() {
        let dir = tempfile::tempdir().unwrap();
        let mut b = Mesh::default();
        b.add_box([0.0, 0.0, 0.0], [0.4, 0.3, 0.2]);
        let p = dir.path().join("b.obj");
        std::fs::write(&p, b.to_obj("b")).unwrap();
        let t = Mesh::load_obj_textured(&p, ObjImport::default()).unwrap();
        let plain = Mesh::load_obj(&p, ObjImport::default()).unwrap();
        assert_eq!(t, plain);
        assert!(t.uvs.is_empty() && t.materials.is_empty());
    }

    fn broken(obj: &str, mtl: &str, files: &[(&str, &[u8])]) -> String {
        let dir = tempfile::tempdir().unwrap();
        let model = dir.path().join("model");
        std::fs::create_dir(&model).unwrap();
        std::fs::write(model.join("m.obj"), obj).unwrap();
        std::fs::write(model.join("m.mtl"), mtl).unwrap();
        for (name, bytes) in files {
            std::fs::write(dir.path().join(name), bytes).unwrap();
        }
        write_png(&dir.path().join("outside.png"), 2, 2);
        Mesh::load_obj_textured(&model.join("m.obj"), metres())
            .unwrap_err()
            .to_string()
    }

    /// A PNG signature and an IHDR chunk declaring `w x h` (nothing after it).
    fn png_header(w: u32, h: u32) -> Vec<u8> {
        let mut v = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
        let mut chunk = b"IHDR".to_vec();
        chunk.extend_from_slice(&w.to_be_bytes());
        chunk.extend_from_slice(&h.to_be_bytes());
        chunk.extend_from_slice(&[8, 6, 0, 0, 0]);
        v.extend_from_slice(&13u32.to_be_bytes());
        v.extend_from_slice(&chunk);
        v.extend_from_slice(&crc32(&chunk).to_be_bytes());
        // The start of an image data chunk (the decoder reads up to it), then nothing.
        let mut idat = b"IDAT".to_vec();
        idat.extend_from_slice(&[0x78, 0x9c, 0, 0]);
        v.extend_from_slice(&4u32.to_be_bytes());
        v.extend_from_slice(&idat);
        v.extend_from_slice(&crc32(&idat).to_be_bytes());
        v
    }

    fn crc32(data: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in data {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }

    #[test]
    fn bad_files_are_refused_naming_the_file() {
        let mtl = |tex: &str| format!("newmtl a\nKd 1 1 1\nmap_Kd {tex}\nnewmtl b\nKd 1 1 1\n");
        // Missing texture.
        let e = broken(QUAD_OBJ, &mtl("nothere.png"), &[]);
        assert!(
            e.contains("nothere.png") && e.contains("cannot open"),
            "{e}"
        );
        // `..` and absolute texture paths.
        let e = broken(QUAD_OBJ, &mtl("../outside.png"), &[]);
        assert!(
            e.contains("m.mtl") && e.contains("leaves the model folder"),
            "{e}"
        );
        let e = broken(QUAD_OBJ, &mtl("/etc/passwd"), &[]);
        assert!(e.contains("m.mtl") && e.contains("absolute"), "{e}");
        // A texture link pointing outside the folder.
        #[cfg(unix)]
        {
            let dir = tempfile::tempdir().unwrap();
            let model = dir.path().join("model");
            std::fs::create_dir(&model).unwrap();
            write_png(&dir.path().join("outside.png"), 2, 2);
            std::os::unix::fs::symlink(dir.path().join("outside.png"), model.join("t.png"))
                .unwrap();
            std::fs::write(model.join("m.obj"), QUAD_OBJ).unwrap();
            std::fs::write(model.join("m.mtl"), mtl("t.png")).unwrap();
            let e = Mesh::load_obj_textured(&model.join("m.obj"), metres())
                .unwrap_err()
                .to_string();
            assert!(e.contains("outside the model folder"), "{e}");
        }
        // Truncated PNG.
        let dir = tempfile::tempdir().unwrap();
        write_png(&dir.path().join("full.png"), 64, 64);
        let full = std::fs::read(dir.path().join("full.png")).unwrap();
        let obj_with = |name: &str, bytes: &[u8]| {
            let d = tempfile::tempdir().unwrap();
            std::fs::write(d.path().join("m.obj"), QUAD_OBJ).unwrap();
            std::fs::write(d.path().join("m.mtl"), mtl(name)).unwrap();
            std::fs::write(d.path().join(name), bytes).unwrap();
            Mesh::load_obj_textured(&d.path().join("m.obj"), metres())
                .unwrap_err()
                .to_string()
        };
        let e = obj_with("cut.png", &full[..full.len() / 2]);
        assert!(e.contains("cut.png") && e.contains("decode"), "{e}");
        // A huge declared size is refused from the header alone.
        let e = obj_with("huge.png", &png_header(100_000, 100_000));
        assert!(e.contains("huge.png") && e.contains("100000x100000"), "{e}");
        // Not an image at all.
        let e = obj_with("junk.png", b"hello");
        assert!(e.contains("junk.png"), "{e}");
        // Missing MTL, `..` mtllib, malformed MTL, malformed OBJ.
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("m.obj");
        std::fs::write(&p, QUAD_OBJ).unwrap();
        let e = Mesh::load_obj_textured(&p, metres())
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.mtl"), "{e}");
        std::fs::write(&p, QUAD_OBJ.replace("mtllib m.mtl", "mtllib ../m.mtl")).unwrap();
        let e = Mesh::load_obj_textured(&p, metres())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.obj") && e.contains("leaves the model folder"),
            "{e}"
        );
        std::fs::write(&p, QUAD_OBJ).unwrap();
        std::fs::write(d.path().join("m.mtl"), "newmtl a\nKd 1 x 1\n").unwrap();
        let e = Mesh::load_obj_textured(&p, metres())
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.mtl") && e.contains("malformed MTL"), "{e}");
        std::fs::write(d.path().join("m.mtl"), "newmtl a\nKd 1 1 1\n").unwrap();
        std::fs::write(&p, "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 1\nf 1 2 7\n").unwrap();
        let e = Mesh::load_obj_textured(&p, metres())
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.obj"), "{e}");
        // A textured material on faces without `vt`.
        std::fs::write(
            &p,
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 1\nusemtl a\nf 1 2 3\n",
        )
        .unwrap();
        std::fs::write(d.path().join("m.mtl"), mtl("t.png")).unwrap();
        write_png(&d.path().join("t.png"), 2, 2);
        let e = Mesh::load_obj_textured(&p, metres())
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.obj") && e.contains("no `vt`"), "{e}");
    }
}
