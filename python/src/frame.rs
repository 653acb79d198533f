//! `Intrinsics` and `Frame`: what the AR framework knows about one camera frame.

use ardet_core::conventions::{rotation_from_matrix, validate_isometry};
use ardet_core::nalgebra::{Isometry3, Matrix3, Point3, Translation3, Vector3};
use ardet_core::{
    ArFrame, ArMatrix, DepthView, Gravity, ImageView, Intrinsics, from_arcore, from_arkit,
};
use pyo3::prelude::*;

use crate::convert::{f64_out, f64_shaped, u8_array, u8_out, vec3};
use crate::error::{core, input};

/// Pinhole intrinsics `K` of an image: focal lengths and principal point in pixels, and the
/// image size.
#[pyclass(name = "Intrinsics", module = "ardet", frozen, from_py_object)]
#[derive(Debug, Clone, Copy)]
pub struct PyIntrinsics(pub Intrinsics);

#[pymethods]
impl PyIntrinsics {
    #[new]
    #[pyo3(signature = (fx, fy, cx, cy, width, height))]
    fn new(fx: f64, fy: f64, cx: f64, cy: f64, width: u32, height: u32) -> PyResult<Self> {
        Intrinsics::new(fx, fy, cx, cy, width, height)
            .map(PyIntrinsics)
            .map_err(core)
    }

    /// Focal length along x, pixels.
    #[getter]
    fn fx(&self) -> f64 {
        self.0.fx
    }
    /// Focal length along y, pixels.
    #[getter]
    fn fy(&self) -> f64 {
        self.0.fy
    }
    /// Principal point x, pixels.
    #[getter]
    fn cx(&self) -> f64 {
        self.0.cx
    }
    /// Principal point y, pixels.
    #[getter]
    fn cy(&self) -> f64 {
        self.0.cy
    }
    /// Image width, pixels.
    #[getter]
    fn width(&self) -> u32 {
        self.0.width
    }
    /// Image height, pixels.
    #[getter]
    fn height(&self) -> u32 {
        self.0.height
    }

    /// `K` as a 3x3 float64 array.
    fn matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        f64_out(py, row_major3(&self.0.matrix()), &[3, 3])
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.0 == other.0
    }

    fn __repr__(&self) -> String {
        let k = &self.0;
        format!(
            "Intrinsics(fx={}, fy={}, cx={}, cy={}, width={}, height={})",
            k.fx, k.fy, k.cx, k.cy, k.width, k.height
        )
    }
}

fn row_major3(m: &Matrix3<f64>) -> Vec<f64> {
    (0..3)
        .flat_map(|r| (0..3).map(move |c| m[(r, c)]))
        .collect()
}

/// One camera frame: intrinsics, pose (`world_from_camera`, OpenCV camera: x right, y down,
/// z forward), gravity, the sparse metric points in the world, and optionally the RGB image
/// and a metric depth map. Owns copies of its arrays.
#[pyclass(name = "Frame", module = "ardet", frozen)]
#[derive(Debug, Clone)]
pub struct PyFrame {
    pub intrinsics: Intrinsics,
    pub world_from_camera: Isometry3<f64>,
    pub gravity: Gravity,
    pub points: Vec<Point3<f64>>,
    /// RGB8, `height x width x 3`, the size of `intrinsics`.
    pub image: Option<Vec<u8>>,
    pub depth: Option<(Vec<f32>, Intrinsics)>,
    pub index: u64,
    pub timestamp_s: f64,
}

impl PyFrame {
    /// The borrowed [`ArFrame`], validated.
    pub fn ar_frame(&self) -> PyResult<ArFrame<'_>> {
        let k = self.intrinsics;
        let mut f = ArFrame::new(k, self.world_from_camera, self.gravity)
            .with_index(self.index)
            .with_timestamp_s(self.timestamp_s)
            .with_points(&self.points);
        if let Some(rgb) = &self.image {
            f = f.with_image(ImageView::rgb8(rgb, k.width, k.height).map_err(core)?);
        }
        if let Some((d, kd)) = &self.depth {
            f = f.with_depth(DepthView::new(d, *kd).map_err(core)?);
        }
        f.validate().map_err(core)?;
        Ok(f)
    }

    /// A frame from Rust values (sessions), unvalidated until used.
    pub fn from_ar_frame(f: &ArFrame<'_>) -> PyResult<Self> {
        let image = match f.image {
            Some(view) => {
                let k = f.intrinsics;
                let mut rgb = Vec::with_capacity(3 * k.width as usize * k.height as usize);
                for y in 0..k.height {
                    match view.rgb8_row(y) {
                        Some(row) => rgb.extend_from_slice(row),
                        None => {
                            (0..k.width).for_each(|x| rgb.extend_from_slice(&view.rgb_at(x, y)))
                        }
                    }
                }
                Some(rgb)
            }
            None => None,
        };
        Ok(PyFrame {
            intrinsics: f.intrinsics,
            world_from_camera: f.world_from_camera,
            gravity: f.gravity,
            points: f.points_in_world.to_vec(),
            image,
            depth: f.depth.map(|d| (d.data().to_vec(), *d.intrinsics())),
            index: f.index,
            timestamp_s: f.timestamp_s,
        })
    }
}

/// `world_from_camera` from a 4x4 rigid transform (rows as written in maths).
fn pose_from_4x4(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Isometry3<f64>> {
    let (m, _) = f64_shaped(obj, field, &[Some(4), Some(4)])?;
    if m[12..16] != [0.0, 0.0, 0.0, 1.0] {
        return Err(input(format!(
            "{field}: the last row must be [0, 0, 0, 1], got {:?}",
            &m[12..16]
        )));
    }
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let rotation = rotation_from_matrix(field, &r).map_err(core)?;
    let t = Translation3::new(m[3], m[7], m[11]);
    let pose = Isometry3::from_parts(t, rotation);
    validate_isometry(field, &pose).map_err(core)?;
    Ok(pose)
}

/// The 16 column-major values of an ARCore/ARKit matrix: 16 values as the SDK hands them
/// (column-major), or a 4x4 array as the matrix reads (transposed to column-major here).
fn column_major(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<[f64; 16]> {
    let (m, shape) = crate::convert::f64_array(obj, field)?;
    let mut out = [0.0; 16];
    match shape.as_slice() {
        [16] => out.copy_from_slice(&m),
        [4, 4] => {
            for r in 0..4 {
                for c in 0..4 {
                    out[c * 4 + r] = m[r * 4 + c];
                }
            }
        }
        _ => {
            return Err(input(format!(
                "{field}: expected 16 column-major values or a 4x4 matrix, got shape {shape:?}"
            )));
        }
    }
    Ok(out)
}

fn pose_kind(kind: &str) -> PyResult<ArMatrix> {
    match kind {
        "pose" => Ok(ArMatrix::Pose),
        "view" => Ok(ArMatrix::View),
        other => Err(input(format!(
            "kind: expected \"pose\" (camera pose, world_from_camera) or \"view\" (view matrix), got {other:?}"
        ))),
    }
}

fn gravity_of(
    in_world: Option<&Bound<'_, PyAny>>,
    in_camera: Option<&Bound<'_, PyAny>>,
) -> PyResult<Gravity> {
    let g = match (in_world, in_camera) {
        (Some(w), None) => Gravity::InWorld(Vector3::from(vec3(w, "gravity_in_world")?)),
        (None, Some(c)) => Gravity::InCamera(Vector3::from(vec3(c, "gravity_in_camera")?)),
        (None, None) => {
            return Err(input(
                "gravity: give gravity_in_world or gravity_in_camera (a vector pointing down)",
            ));
        }
        (Some(_), Some(_)) => {
            return Err(input(
                "gravity: give gravity_in_world or gravity_in_camera, not both",
            ));
        }
    };
    g.validate().map_err(core)?;
    Ok(g)
}

/// What every constructor takes beside the pose: gravity, points, image, depth, index, time.
struct Extras<'a, 'py> {
    gravity_in_world: Option<&'a Bound<'py, PyAny>>,
    gravity_in_camera: Option<&'a Bound<'py, PyAny>>,
    points: Option<&'a Bound<'py, PyAny>>,
    image: Option<&'a Bound<'py, PyAny>>,
    depth: Option<&'a Bound<'py, PyAny>>,
    depth_intrinsics: Option<PyIntrinsics>,
    index: u64,
    timestamp_s: f64,
}

/// A frame from an ARCore/ARKit matrix (`convert`: [`from_arcore`] or [`from_arkit`]);
/// gravity defaults to the SDKs' world −y.
fn from_sdk(
    convert: fn(&[f64; 16], ArMatrix) -> ardet_core::Result<Isometry3<f64>>,
    intrinsics: PyIntrinsics,
    matrix: &Bound<'_, PyAny>,
    kind: &str,
    extras: Extras<'_, '_>,
) -> PyResult<PyFrame> {
    let pose = convert(&column_major(matrix, "matrix")?, pose_kind(kind)?).map_err(core)?;
    let gravity = match (extras.gravity_in_world, extras.gravity_in_camera) {
        (None, None) => Gravity::arcore_world(),
        (w, c) => gravity_of(w, c)?,
    };
    build(intrinsics, pose, gravity, extras)
}

fn build(
    intrinsics: PyIntrinsics,
    world_from_camera: Isometry3<f64>,
    gravity: Gravity,
    extras: Extras<'_, '_>,
) -> PyResult<PyFrame> {
    let Extras {
        points,
        image,
        depth,
        depth_intrinsics,
        index,
        timestamp_s,
        ..
    } = extras;
    let k = intrinsics.0;
    let points = match points {
        Some(p) => {
            // (N, 3) points, or ARCore's PointCloud rows (x, y, z, confidence).
            let (v, shape) = crate::convert::f64_array(p, "points")?;
            let stride = match shape.as_slice() {
                [_, 3] => 3,
                [_, 4] => 4,
                [0] => 3,
                _ => {
                    return Err(input(format!(
                        "points: expected shape (N, 3), or (N, 4) with ARCore's confidence last, got {shape:?}"
                    )));
                }
            };
            v.chunks_exact(stride)
                .map(|c| Point3::new(c[0], c[1], c[2]))
                .collect()
        }
        None => Vec::new(),
    };
    let image = match image {
        Some(img) => {
            let (bytes, shape) = u8_array(img, "image")?;
            let want = [k.height as usize, k.width as usize, 3];
            if shape != want {
                return Err(input(format!(
                    "image: expected an RGB array of shape (height, width, 3) = {want:?} (the intrinsics' size), got {shape:?}"
                )));
            }
            Some(bytes)
        }
        None => None,
    };
    let depth = match depth {
        Some(d) => {
            let (v, shape) = f64_shaped(d, "depth", &[None, None])?;
            let kd = match depth_intrinsics {
                Some(kd) => kd.0,
                None if shape == [k.height as usize, k.width as usize] => k,
                None => {
                    return Err(input(format!(
                        "depth_intrinsics: required when the depth map ({}x{}) is not the image's size ({}x{})",
                        shape[1], shape[0], k.width, k.height
                    )));
                }
            };
            if shape != [kd.height as usize, kd.width as usize] {
                return Err(input(format!(
                    "depth: shape {shape:?} disagrees with depth_intrinsics {}x{}",
                    kd.width, kd.height
                )));
            }
            Some((v.into_iter().map(|x| x as f32).collect(), kd))
        }
        None => None,
    };
    let frame = PyFrame {
        intrinsics: k,
        world_from_camera,
        gravity,
        points,
        image,
        depth,
        index,
        timestamp_s,
    };
    frame.ar_frame()?;
    Ok(frame)
}

#[pymethods]
impl PyFrame {
    /// A frame whose pose is a 4x4 `world_from_camera` in the OpenCV camera convention.
    #[new]
    #[pyo3(signature = (intrinsics, world_from_camera, *, gravity_in_world=None, gravity_in_camera=None, points=None, image=None, depth=None, depth_intrinsics=None, index=0, timestamp_s=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        intrinsics: PyIntrinsics,
        world_from_camera: &Bound<'_, PyAny>,
        gravity_in_world: Option<&Bound<'_, PyAny>>,
        gravity_in_camera: Option<&Bound<'_, PyAny>>,
        points: Option<&Bound<'_, PyAny>>,
        image: Option<&Bound<'_, PyAny>>,
        depth: Option<&Bound<'_, PyAny>>,
        depth_intrinsics: Option<PyIntrinsics>,
        index: u64,
        timestamp_s: f64,
    ) -> PyResult<Self> {
        let pose = pose_from_4x4(world_from_camera, "world_from_camera")?;
        let gravity = gravity_of(gravity_in_world, gravity_in_camera)?;
        let extras = Extras {
            gravity_in_world,
            gravity_in_camera,
            points,
            image,
            depth,
            depth_intrinsics,
            index,
            timestamp_s,
        };
        build(intrinsics, pose, gravity, extras)
    }

    /// A frame from ARCore's matrices: `Camera.getPose().toMatrix()` (`kind="pose"`) or
    /// `Camera.getViewMatrix()` (`kind="view"`), 16 column-major values or a 4x4 array.
    /// Gravity defaults to ARCore's world −y.
    #[staticmethod]
    #[pyo3(signature = (intrinsics, matrix, *, kind="pose", gravity_in_world=None, gravity_in_camera=None, points=None, image=None, depth=None, depth_intrinsics=None, index=0, timestamp_s=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn from_arcore(
        intrinsics: PyIntrinsics,
        matrix: &Bound<'_, PyAny>,
        kind: &str,
        gravity_in_world: Option<&Bound<'_, PyAny>>,
        gravity_in_camera: Option<&Bound<'_, PyAny>>,
        points: Option<&Bound<'_, PyAny>>,
        image: Option<&Bound<'_, PyAny>>,
        depth: Option<&Bound<'_, PyAny>>,
        depth_intrinsics: Option<PyIntrinsics>,
        index: u64,
        timestamp_s: f64,
    ) -> PyResult<Self> {
        from_sdk(
            from_arcore,
            intrinsics,
            matrix,
            kind,
            Extras {
                gravity_in_world,
                gravity_in_camera,
                points,
                image,
                depth,
                depth_intrinsics,
                index,
                timestamp_s,
            },
        )
    }

    /// A frame from ARKit's matrices: `ARCamera.transform` (`kind="pose"`) or
    /// `ARCamera.viewMatrix(for: .landscapeRight)` (`kind="view"`), 16 column-major values
    /// or a 4x4 array. Gravity defaults to ARKit's world −y (`.gravity` alignment).
    #[staticmethod]
    #[pyo3(signature = (intrinsics, matrix, *, kind="pose", gravity_in_world=None, gravity_in_camera=None, points=None, image=None, depth=None, depth_intrinsics=None, index=0, timestamp_s=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn from_arkit(
        intrinsics: PyIntrinsics,
        matrix: &Bound<'_, PyAny>,
        kind: &str,
        gravity_in_world: Option<&Bound<'_, PyAny>>,
        gravity_in_camera: Option<&Bound<'_, PyAny>>,
        points: Option<&Bound<'_, PyAny>>,
        image: Option<&Bound<'_, PyAny>>,
        depth: Option<&Bound<'_, PyAny>>,
        depth_intrinsics: Option<PyIntrinsics>,
        index: u64,
        timestamp_s: f64,
    ) -> PyResult<Self> {
        from_sdk(
            from_arkit,
            intrinsics,
            matrix,
            kind,
            Extras {
                gravity_in_world,
                gravity_in_camera,
                points,
                image,
                depth,
                depth_intrinsics,
                index,
                timestamp_s,
            },
        )
    }

    /// The intrinsics of the image.
    #[getter]
    fn intrinsics(&self) -> PyIntrinsics {
        PyIntrinsics(self.intrinsics)
    }

    /// `world_from_camera` as a 4x4 float64 array (OpenCV camera).
    #[getter]
    fn world_from_camera<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.world_from_camera.to_homogeneous();
        let v: Vec<f64> = (0..4)
            .flat_map(|r| (0..4).map(move |c| m[(r, c)]))
            .collect();
        f64_out(py, v, &[4, 4])
    }

    /// Unit gravity in the camera frame (pointing down).
    #[getter]
    fn gravity_in_camera<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let g = self
            .gravity
            .in_camera(&self.world_from_camera)
            .map_err(core)?;
        f64_out(py, vec![g.x, g.y, g.z], &[3])
    }

    /// The sparse points, `(N, 3)` float64, world frame, metres.
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v: Vec<f64> = self.points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        f64_out(py, v, &[self.points.len(), 3])
    }

    /// The RGB image, `(height, width, 3)` uint8, or `None`.
    #[getter]
    fn image<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let k = self.intrinsics;
        self.image
            .as_ref()
            .map(|rgb| u8_out(py, rgb.clone(), &[k.height as usize, k.width as usize, 3]))
            .transpose()
    }

    /// The depth map, `(h, w)` float64 metres (0 = no depth), or `None`.
    #[getter]
    fn depth<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.depth
            .as_ref()
            .map(|(d, kd)| {
                let v = d.iter().map(|&x| x as f64).collect();
                f64_out(py, v, &[kd.height as usize, kd.width as usize])
            })
            .transpose()
    }

    /// The frame's index.
    #[getter]
    fn index(&self) -> u64 {
        self.index
    }

    /// Capture time, seconds.
    #[getter]
    fn timestamp_s(&self) -> f64 {
        self.timestamp_s
    }

    fn __repr__(&self) -> String {
        format!(
            "Frame(index={}, {}x{}, {} points, image={}, depth={})",
            self.index,
            self.intrinsics.width,
            self.intrinsics.height,
            self.points.len(),
            self.image.is_some(),
            self.depth.is_some()
        )
    }
}
