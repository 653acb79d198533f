//! The C structs of the ABI and their checked conversion into ardet's Rust types.
//!
//! Every enumeration travels as a `uint32_t` and is checked here (a C enum holding an
//! undeclared value would be undefined behaviour in Rust); every pointer is checked for null
//! and every length against the sizes it must hold before a slice is made from it.

use std::ffi::c_char;

use ardet::core::nalgebra::{Isometry3, Point3, Vector3};
use ardet_core::{
    ArFrame, ArMatrix, DepthView, Gravity, ImageView, Intrinsics, Plane, YuvColor, from_arcore,
    from_arkit,
};

use crate::error::FfiError;

/// Which 4x4 matrix `ArdetFrame::pose` holds (all column-major, as the platforms hand them).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArdetPoseKind {
    /// ARCore `Camera.getPose().toMatrix(m, 0)` (or `getDisplayOrientedPose`'s, in the
    /// sensor's orientation): `world_from_camera` of the OpenGL camera.
    ArcorePose = 0,
    /// ARCore `Camera.getViewMatrix(m, 0)`: `camera_from_world` of the OpenGL camera.
    ArcoreView = 1,
    /// ARKit `ARFrame.camera.transform` (a `simd_float4x4`, column-major).
    ArkitTransform = 2,
    /// ARKit `ARCamera.viewMatrix(for: .landscapeRight)`.
    ArkitView = 3,
    /// `world_from_camera` of an OpenCV camera (x right, y down, z forward): ardet's own.
    OpencvWorldFromCamera = 4,
}

/// The frame `ArdetFrame::gravity` is expressed in.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArdetGravityFrame {
    /// The AR world (ARCore and ARKit worlds are y-up: pass `(0, -1, 0)`).
    World = 0,
    /// The OpenCV camera frame (an accelerometer's gravity, remapped to x right, y down,
    /// z forward).
    Camera = 1,
}

/// The layout of an `ArdetImage`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArdetPixelFormat {
    /// Interleaved RGB, `planes[0]`.
    Rgb8 = 0,
    /// Interleaved RGBA, `planes[0]` (alpha ignored).
    Rgba8 = 1,
    /// Interleaved BGRA, `planes[0]` (alpha ignored): `kCVPixelFormatType_32BGRA`, Unity.
    Bgra8 = 2,
    /// `planes[0]` Y, `planes[1]` interleaved U V: ARKit's `capturedImage`.
    Nv12 = 3,
    /// `planes[0]` Y, `planes[1]` interleaved V U: Android's `NV21`.
    Nv21 = 4,
    /// `planes[0]` Y, `planes[1]` U, `planes[2]` V, each with its own row stride.
    I420 = 5,
    /// `planes[0..3]` Y, U, V with the row and pixel strides of Android's `Image.Plane`:
    /// ARCore's `Frame.acquireCameraImage()` (`YUV_420_888`).
    Yuv420888 = 6,
}

/// The YUV → RGB matrix and range of a YUV `ArdetImage` (ignored for RGB layouts).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArdetYuvColor {
    /// BT.601, video range: Android camera images (ARCore).
    Bt601Video = 0,
    /// BT.601, full range (JPEG).
    Bt601Full = 1,
    /// BT.709, video range: `kCVPixelFormatType_420YpCbCr8BiPlanarVideoRange`.
    Bt709Video = 2,
    /// BT.709, full range: `kCVPixelFormatType_420YpCbCr8BiPlanarFullRange` (ARKit).
    Bt709Full = 3,
}

/// Where the scale filter measures a detection's geometry (spec §5.2.1, §5.2.4).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArdetGeometrySource {
    /// The frame's sparse points (the paper's rule).
    Points = 0,
    /// The frame's depth image (`ArdetFrame::depth`); a frame without one measures nothing.
    Depth = 1,
}

/// One plane of an image: `len` bytes from `data`, `row_stride` bytes per row,
/// `pixel_stride` bytes between samples of a row (YUV planes only; 1 planar, 2 interleaved).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ArdetPlane {
    /// The plane's first byte (borrowed for the duration of the call).
    pub data: *const u8,
    /// Bytes readable from `data`.
    pub len: usize,
    /// Bytes from one row to the next.
    pub row_stride: usize,
    /// Bytes from one sample to the next within a row (YUV planes).
    pub pixel_stride: usize,
}

/// A camera image in any `ArdetPixelFormat` (which planes are used: see the format).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ArdetImage {
    /// An `ArdetPixelFormat`.
    pub format: u32,
    /// Width in pixels (the frame's intrinsics' width).
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// An `ArdetYuvColor` (YUV formats only).
    pub yuv_color: u32,
    /// The planes; unused ones may be zeroed.
    pub planes: [ArdetPlane; 3],
}

/// A metric depth image registered to the colour camera (ARCore `acquireDepthImage16Bits`
/// converted to metres, ARKit `sceneDepth.depthMap`): `width·height` floats, row-major, metres
/// along the optical axis, 0 or negative for no depth.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ArdetDepth {
    /// The values (borrowed for the duration of the call).
    pub data: *const f32,
    /// Floats readable from `data`.
    pub len: usize,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The depth camera's focal lengths and principal point, pixels.
    pub fx: f32,
    /// See `fx`.
    pub fy: f32,
    /// See `fx`.
    pub cx: f32,
    /// See `fx`.
    pub cy: f32,
}

/// One AR frame, as the AR framework delivers it.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ArdetFrame {
    /// Frame number within the session (increasing).
    pub index: u64,
    /// Capture time, seconds.
    pub timestamp_s: f64,
    /// The camera pose or view matrix, column-major (see `pose_kind`).
    pub pose: [f32; 16],
    /// An `ArdetPoseKind`.
    pub pose_kind: u32,
    /// Colour camera intrinsics in pixels of the image as delivered (ARCore
    /// `Camera.getImageIntrinsics()`, ARKit `camera.intrinsics`).
    pub fx: f32,
    /// See `fx`.
    pub fy: f32,
    /// See `fx`.
    pub cx: f32,
    /// See `fx`.
    pub cy: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The direction of gravity (pointing down), any length > 0.
    pub gravity: [f32; 3],
    /// An `ArdetGravityFrame`.
    pub gravity_frame: u32,
    /// World points, `point_stride` floats apart, x y z first (ARCore
    /// `PointCloud.getPoints()`: x y z confidence, stride 4; ARKit `rawFeaturePoints.points`:
    /// `simd_float3`, stride 4). May be null when `n_points` is 0.
    pub points: *const f32,
    /// Number of points.
    pub n_points: usize,
    /// Floats from one point to the next, ≥ 3.
    pub point_stride: usize,
    /// The camera image, or null (required by `ardet_pipeline_upright_image` and by an ONNX
    /// pipeline).
    pub image: *const ArdetImage,
    /// The depth image, or null.
    pub depth: *const ArdetDepth,
}

/// A detection from the app's own detector, in the pixels of the upright image
/// (`ArdetUpright`; with orientation correction off that is the original image).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ArdetDetection {
    /// Left, top, right, bottom, pixels.
    pub x0: f32,
    /// See `x0`.
    pub y0: f32,
    /// See `x0`.
    pub x1: f32,
    /// See `x0`.
    pub y1: f32,
    /// COCO category id (1 = person … 90 = toothbrush).
    pub label: u32,
    /// The detector's probability `p_l`, in [0, 1].
    pub score: f32,
}

/// One detection after the pipeline: its box in the original image, every factor of
/// Eq. 9 and the geometry the scale filter measured.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ArdetResult {
    /// The box in the original image's pixels (hull of the upright box's rotated corners).
    pub x0: f64,
    /// See `x0`.
    pub y0: f64,
    /// See `x0`.
    pub x1: f64,
    /// See `x0`.
    pub y1: f64,
    /// COCO category id.
    pub label: u32,
    /// 1 when `loc`, `distance_m`, `size_m` and `n_points` hold a measurement, else 0.
    pub has_geometry: u32,
    /// The final score `p = p_scale · p_map · p_l` (Eq. 9).
    pub p: f64,
    /// The detector's probability.
    pub p_l: f64,
    /// The scale filter's factor (Eq. 2).
    pub p_scale: f64,
    /// The semantic map's factor (Eq. 8).
    pub p_map: f64,
    /// `loc`, the median of the points in the box, world frame, metres.
    pub loc: [f64; 3],
    /// Distance from the camera centre to `loc`, metres.
    pub distance_m: f64,
    /// Metric width and height `(D_w, D_h)` of Eq. 1, metres.
    pub size_m: [f64; 2],
    /// Points inside the box.
    pub n_points: u64,
}

/// The upright virtual camera of a frame (paper §3.1).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ArdetUpright {
    /// The roll θ the frame is rotated by, radians.
    pub roll_rad: f64,
    /// The upright image's width in pixels.
    pub width: u32,
    /// The upright image's height in pixels.
    pub height: u32,
    /// `upright_from_original`, a 3x3 affine, row-major: upright pixel =
    /// `M · (x, y, 1)` of an original pixel.
    pub upright_from_original: [f64; 9],
    /// The upright camera's intrinsics.
    pub fx: f64,
    /// See `fx`.
    pub fy: f64,
    /// See `fx`.
    pub cx: f64,
    /// See `fx`.
    pub cy: f64,
}

/// A C string argument, or `None` for null; `field` names it in errors.
///
/// # Safety
/// `s` is null or a NUL-terminated string readable for the duration of the call.
pub(crate) unsafe fn optional_str(s: *const c_char, field: &str) -> Result<Option<&str>, FfiError> {
    if s.is_null() {
        return Ok(None);
    }
    // SAFETY: the caller's contract: a NUL-terminated string.
    let c = unsafe { std::ffi::CStr::from_ptr(s) };
    c.to_str()
        .map(Some)
        .map_err(|_| FfiError::invalid(format!("{field} is not UTF-8")))
}

/// `len` elements from `data` (null allowed only for `len == 0`).
///
/// # Safety
/// Non-null `data` is readable for `len` elements for the duration of the borrow.
unsafe fn slice<'a, T>(data: *const T, len: usize, field: &str) -> Result<&'a [T], FfiError> {
    if len == 0 {
        return Ok(&[]);
    }
    if data.is_null() {
        return Err(FfiError::null(&format!("{field}.data")));
    }
    if len
        .checked_mul(std::mem::size_of::<T>())
        .is_none_or(|n| n > isize::MAX as usize)
    {
        return Err(FfiError::invalid(format!("{field}.len {len} is too large")));
    }
    // SAFETY: non-null, within isize::MAX bytes, and readable for `len` elements by the
    // caller's contract.
    Ok(unsafe { std::slice::from_raw_parts(data, len) })
}

fn yuv_color(code: u32) -> Result<YuvColor, FfiError> {
    Ok(match code {
        0 => YuvColor::BT601_VIDEO,
        1 => YuvColor::BT601_FULL,
        2 => YuvColor::BT709_VIDEO,
        3 => YuvColor::BT709_FULL,
        other => {
            return Err(FfiError::invalid(format!(
                "image.yuv_color {other} is not an ArdetYuvColor (0-3)"
            )));
        }
    })
}

/// The image as an [`ImageView`], every plane validated.
///
/// # Safety
/// The planes the format uses satisfy [`ArdetPlane`]'s contract.
pub(crate) unsafe fn image_view(image: &ArdetImage) -> Result<ImageView<'_>, FfiError> {
    // SAFETY: forwarded from the caller.
    let plane = |i: usize| unsafe {
        let p = &image.planes[i];
        slice(p.data, p.len, &format!("image.planes[{i}]"))
            .map(|d| Plane::new(d, p.row_stride, p.pixel_stride))
    };
    let (w, h) = (image.width, image.height);
    let view = match image.format {
        0 => {
            let p = plane(0)?;
            ImageView::rgb8_with_stride(p.data, w, h, p.row_stride)
        }
        1 => {
            let p = plane(0)?;
            ImageView::rgba8(p.data, w, h, p.row_stride)
        }
        2 => {
            let p = plane(0)?;
            ImageView::bgra8(p.data, w, h, p.row_stride)
        }
        3 | 4 => {
            let (y, c) = (plane(0)?, plane(1)?);
            let color = yuv_color(image.yuv_color)?;
            if image.format == 3 {
                ImageView::nv12(y.data, y.row_stride, c.data, c.row_stride, w, h, color)
            } else {
                ImageView::nv21(y.data, y.row_stride, c.data, c.row_stride, w, h, color)
            }
        }
        5 => {
            let (y, u, v) = (plane(0)?, plane(1)?, plane(2)?);
            let color = yuv_color(image.yuv_color)?;
            ImageView::i420(
                y.data,
                y.row_stride,
                u.data,
                u.row_stride,
                v.data,
                v.row_stride,
                w,
                h,
                color,
            )
        }
        6 => {
            let color = yuv_color(image.yuv_color)?;
            ImageView::yuv_420_888(plane(0)?, plane(1)?, plane(2)?, w, h, color)
        }
        other => {
            return Err(FfiError::invalid(format!(
                "image.format {other} is not an ArdetPixelFormat (0-6)"
            )));
        }
    };
    view.map_err(|e| FfiError::invalid(format!("image: {e}")))
}

/// The pose as `world_from_camera` (OpenCV camera).
pub(crate) fn pose(frame: &ArdetFrame) -> Result<Isometry3<f64>, FfiError> {
    let m: [f64; 16] = frame.pose.map(f64::from);
    let fail = |e: ardet_core::Error| FfiError::invalid(format!("frame.pose: {e}"));
    match frame.pose_kind {
        0 => from_arcore(&m, ArMatrix::Pose).map_err(fail),
        1 => from_arcore(&m, ArMatrix::View).map_err(fail),
        2 => from_arkit(&m, ArMatrix::Pose).map_err(fail),
        3 => from_arkit(&m, ArMatrix::View).map_err(fail),
        4 => {
            let matrix = ardet::core::nalgebra::Matrix4::from_column_slice(&m);
            let rotation = ardet_core::conventions::rotation_from_matrix(
                "frame.pose",
                &matrix.fixed_view::<3, 3>(0, 0).into_owned(),
            )
            .map_err(fail)?;
            let t = matrix.fixed_view::<3, 1>(0, 3).into_owned();
            let bottom = [m[3], m[7], m[11], m[15]];
            if bottom != [0.0, 0.0, 0.0, 1.0] {
                return Err(FfiError::invalid(format!(
                    "frame.pose: last row {bottom:?} is not [0, 0, 0, 1]"
                )));
            }
            Ok(Isometry3::from_parts(t.into(), rotation))
        }
        other => Err(FfiError::invalid(format!(
            "frame.pose_kind {other} is not an ArdetPoseKind (0-4)"
        ))),
    }
}

/// The frame's points, converted into `out` (reused between frames).
///
/// # Safety
/// `frame.points` satisfies its field's contract.
pub(crate) unsafe fn points(
    frame: &ArdetFrame,
    out: &mut Vec<Point3<f64>>,
) -> Result<(), FfiError> {
    out.clear();
    if frame.n_points == 0 {
        return Ok(());
    }
    if frame.point_stride < 3 {
        return Err(FfiError::invalid(format!(
            "frame.point_stride {} is less than 3",
            frame.point_stride
        )));
    }
    let limit = ardet_core::limits::MAX_POINTS_PER_FRAME;
    if frame.n_points > limit {
        return Err(FfiError::invalid(format!(
            "frame.n_points {} exceeds the limit of {limit}",
            frame.n_points
        )));
    }
    let len = (frame.n_points - 1)
        .checked_mul(frame.point_stride)
        .and_then(|n| n.checked_add(3))
        .ok_or_else(|| FfiError::invalid("frame.n_points · frame.point_stride overflows".into()))?;
    // SAFETY: the caller's contract covers `n_points` points `point_stride` floats apart.
    let data = unsafe { slice(frame.points, len, "frame.points")? };
    out.extend(
        (0..frame.n_points)
            .map(|i| &data[i * frame.point_stride..i * frame.point_stride + 3])
            .map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)),
    );
    Ok(())
}

/// The frame as an [`ArFrame`] borrowing `points`, validated.
///
/// # Safety
/// `frame.image` and `frame.depth` are null or satisfy their fields' contracts.
pub(crate) unsafe fn ar_frame<'a>(
    frame: &'a ArdetFrame,
    points: &'a [Point3<f64>],
) -> Result<ArFrame<'a>, FfiError> {
    let intrinsics = Intrinsics::new(
        frame.fx as f64,
        frame.fy as f64,
        frame.cx as f64,
        frame.cy as f64,
        frame.width,
        frame.height,
    )
    .map_err(|e| FfiError::invalid(format!("frame intrinsics: {e}")))?;
    let g = Vector3::from(frame.gravity.map(f64::from));
    let gravity = match frame.gravity_frame {
        0 => Gravity::InWorld(g),
        1 => Gravity::InCamera(g),
        other => {
            return Err(FfiError::invalid(format!(
                "frame.gravity_frame {other} is not an ArdetGravityFrame (0-1)"
            )));
        }
    };
    let mut ar = ArFrame::new(intrinsics, pose(frame)?, gravity)
        .with_index(frame.index)
        .with_timestamp_s(frame.timestamp_s)
        .with_points(points);
    // SAFETY: forwarded from the caller.
    if let Some(image) = unsafe { frame.image.as_ref() } {
        ar = ar.with_image(unsafe { image_view(image)? });
    }
    // SAFETY: forwarded from the caller.
    if let Some(depth) = unsafe { frame.depth.as_ref() } {
        let k = Intrinsics::new(
            depth.fx as f64,
            depth.fy as f64,
            depth.cx as f64,
            depth.cy as f64,
            depth.width,
            depth.height,
        )
        .map_err(|e| FfiError::invalid(format!("frame.depth intrinsics: {e}")))?;
        let data = unsafe { slice(depth.data, depth.len, "frame.depth")? };
        let view =
            DepthView::new(data, k).map_err(|e| FfiError::invalid(format!("frame.depth: {e}")))?;
        ar = ar.with_depth(view);
    }
    ar.validate()
        .map_err(|e| FfiError::invalid(format!("frame: {e}")))?;
    Ok(ar)
}
