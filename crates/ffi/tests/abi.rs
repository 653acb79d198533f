//! The C ABI called from Rust: an ONNX pipeline made from a model path gives exactly the Rust
//! pipeline's results, whichever layout (RGB8, RGBA8, BGRA8) the frame's image comes in.
//! (`scripts/test-ffi` runs the C program with the app's own detections under valgrind.)

use std::ffi::CString;
use std::path::Path;

use ardet::core::nalgebra::{Isometry3, Vector3};
use ardet::paper::{PaperConfig, paper_pipeline};
use ardet_core::{ArFrame, Gravity, ImageView, Intrinsics};
use ardet_ffi::*;

const SHARED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared");

/// A frame at the identity pose (OpenCV convention), gravity in the camera frame, no points,
/// image or depth.
fn camera_frame(
    [fx, fy, cx, cy]: [f32; 4],
    width: u32,
    height: u32,
    gravity: [f32; 3],
) -> ArdetFrame {
    ArdetFrame {
        index: 0,
        timestamp_s: 0.0,
        pose: [
            1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1.,
        ],
        pose_kind: ArdetPoseKind::OpencvWorldFromCamera as u32,
        fx,
        fy,
        cx,
        cy,
        width,
        height,
        gravity,
        gravity_frame: ArdetGravityFrame::Camera as u32,
        points: std::ptr::null(),
        n_points: 0,
        point_stride: 3,
        image: std::ptr::null(),
        depth: std::ptr::null(),
    }
}

fn plane(data: &[u8], row_stride: usize) -> ArdetPlane {
    ArdetPlane {
        data: data.as_ptr(),
        len: data.len(),
        row_stride,
        pixel_stride: 1,
    }
}

#[test]
fn onnx_pipeline_through_the_abi_equals_the_rust_pipeline_in_every_layout() {
    let model = Path::new(SHARED).join("models/yolox_nano_416.onnx");
    let photo = Path::new(SHARED).join("images/jetson-inference_room_0.jpg");
    let rgb = ardet_session::image::read_png(&photo).expect("the shared photo");
    let (w, h) = (rgb.width, rgb.height);
    let f = 0.9 * w as f64;
    let (fx, cx, cy) = (f as f32, (w / 2) as f32, (h / 2) as f32);

    // The Rust pipeline: the same detector, the same frame (gravity along camera +x: a
    // phone held in landscape, so orientation correction turns the frame by 90°).
    let detector = ardet_detect::OnnxDetector::from_file(&model).expect("model and runtime");
    let mut rust = paper_pipeline(detector, PaperConfig::default()).expect("pipeline");
    let k = Intrinsics::new(fx as f64, fx as f64, cx as f64, cy as f64, w, h).expect("k");
    let image = ImageView::rgb8(&rgb.data, w, h).expect("view");
    let frame =
        ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(Vector3::x())).with_image(image);
    let want = rust.run(&frame).expect("rust run");
    assert!(!want.detections.is_empty(), "the photo shows objects");

    let path = CString::new(model.to_str().expect("UTF-8")).expect("no NUL");
    let mut config = std::mem::MaybeUninit::<ArdetConfig>::uninit();
    // SAFETY: writable config.
    assert_eq!(
        unsafe { ardet_config_default(config.as_mut_ptr()) },
        ArdetStatus::Ok
    );
    let mut config = unsafe { config.assume_init() };
    config.onnx_model_path = path.as_ptr();

    let rgba: Vec<u8> = rgb
        .data
        .chunks(3)
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    let bgra: Vec<u8> = rgb
        .data
        .chunks(3)
        .flat_map(|p| [p[2], p[1], p[0], 255])
        .collect();
    let layouts = [
        (ArdetPixelFormat::Rgb8, &rgb.data, 3),
        (ArdetPixelFormat::Rgba8, &rgba, 4),
        (ArdetPixelFormat::Bgra8, &bgra, 4),
    ];
    for (format, data, bpp) in layouts {
        let mut p = std::ptr::null_mut();
        // SAFETY: valid config and out pointer.
        let status = unsafe { ardet_pipeline_new(&config, &mut p) };
        assert_eq!(status, ArdetStatus::Ok, "{:?}", last_error());
        let mut image = ArdetImage {
            format: format as u32,
            width: w,
            height: h,
            yuv_color: 0,
            planes: [plane(&[], 0); 3],
        };
        image.planes[0] = plane(data, bpp * w as usize);
        let frame = ArdetFrame {
            image: &image,
            ..camera_frame([fx, fx, cx, cy], w, h, [1.0, 0.0, 0.0])
        };
        let mut results = vec![ArdetResult::default(); 64];
        let mut n = 0usize;
        // SAFETY: live handle, valid frame and buffers.
        let status = unsafe {
            ardet_pipeline_run(
                p,
                &frame,
                std::ptr::null(),
                0,
                results.as_mut_ptr(),
                results.len(),
                &mut n,
            )
        };
        assert_eq!(status, ArdetStatus::Ok, "{format:?}: {:?}", last_error());
        assert_eq!(n, want.detections.len(), "{format:?}");
        let upright = want.upright.expect("upright");
        for (r, d) in results[..n].iter().zip(&want.detections) {
            let b = d.bbox_in_original(&upright);
            assert_eq!(
                [r.x0, r.y0, r.x1, r.y1],
                [b.x0, b.y0, b.x1, b.y1],
                "{format:?}"
            );
            assert_eq!(
                (r.label, r.p, r.p_l),
                (d.label.coco_id(), d.p, d.p_l),
                "{format:?}"
            );
        }
        // App detections given to an ONNX pipeline are refused, naming the argument.
        let det = ArdetDetection {
            x0: 1.0,
            y0: 1.0,
            x1: 9.0,
            y1: 9.0,
            label: 1,
            score: 0.5,
        };
        let status = unsafe {
            ardet_pipeline_run(
                p,
                &frame,
                &det,
                1,
                results.as_mut_ptr(),
                results.len(),
                &mut n,
            )
        };
        assert_eq!(status, ArdetStatus::InvalidArgument);
        assert!(last_error().contains("ONNX"), "{}", last_error());
        // SAFETY: the handle is live and used by nobody else.
        unsafe { ardet_pipeline_free(p) };
    }

    // A model that does not exist: an I/O error naming the path, and no handle.
    let missing = CString::new("/nonexistent/model.onnx").expect("no NUL");
    config.onnx_model_path = missing.as_ptr();
    let mut p = std::ptr::null_mut();
    assert_eq!(
        unsafe { ardet_pipeline_new(&config, &mut p) },
        ArdetStatus::Io
    );
    assert!(p.is_null());
    assert!(
        last_error().contains("/nonexistent/model.onnx"),
        "{}",
        last_error()
    );
}

fn last_error() -> String {
    // SAFETY: ardet_last_error never returns null and the string lives until the next call.
    unsafe { std::ffi::CStr::from_ptr(ardet_last_error()) }
        .to_string_lossy()
        .into_owned()
}

/// Always the same detection (the app's detector of the depth test).
struct Fixed(ardet_core::Detection);

impl ardet_core::Detector for Fixed {
    fn detect(
        &mut self,
        _: &ardet_core::DetectContext<'_, '_>,
        out: &mut Vec<ardet_core::Detection>,
    ) -> ardet_core::Result<()> {
        out.push(self.0);
        Ok(())
    }
}

#[test]
fn depth_geometry_through_the_abi_equals_the_rust_pipeline() {
    // A 640x480 camera looking at a wall 2 m away; a 160x120 depth image registered to it.
    let (w, h, dw, dh) = (640u32, 480u32, 160u32, 120u32);
    let depth: Vec<f32> = (0..dw * dh).map(|i| 2.0 + 0.001 * (i % 7) as f32).collect();
    let chair = ardet_core::Detection {
        bbox: ardet_core::BBox::new(200.0, 100.0, 440.0, 380.0).expect("box"),
        label: ardet_core::Category::from_name("chair").expect("COCO"),
        p_l: 0.75,
    };
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, w, h).expect("k");
    let kd = Intrinsics::new(125.0, 125.0, 80.0, 60.0, dw, dh).expect("k_d");
    let frame = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(Vector3::y()))
        .with_depth(ardet_core::DepthView::new(&depth, kd).expect("depth"));
    let mut config = PaperConfig::default();
    config.scale_filter.geometry = ardet::scale::GeometrySource::Depth;
    let mut rust = paper_pipeline(Fixed(chair), config).expect("pipeline");
    let want = rust.run(&frame).expect("rust run");
    let want = want.detections[0];
    assert!(
        want.geometry.is_some(),
        "the depth image gives the chair a geometry"
    );

    let mut c = std::mem::MaybeUninit::<ArdetConfig>::uninit();
    // SAFETY: writable config.
    assert_eq!(
        unsafe { ardet_config_default(c.as_mut_ptr()) },
        ArdetStatus::Ok
    );
    let mut c = unsafe { c.assume_init() };
    c.geometry_source = 7;
    let mut p = std::ptr::null_mut();
    assert_eq!(
        unsafe { ardet_pipeline_new(&c, &mut p) },
        ArdetStatus::InvalidArgument
    );
    assert!(last_error().contains("geometry_source"), "{}", last_error());
    c.geometry_source = ArdetGeometrySource::Depth as u32;
    assert_eq!(unsafe { ardet_pipeline_new(&c, &mut p) }, ArdetStatus::Ok);
    let d = ArdetDepth {
        data: depth.as_ptr(),
        len: depth.len(),
        width: dw,
        height: dh,
        fx: 125.0,
        fy: 125.0,
        cx: 80.0,
        cy: 60.0,
    };
    let frame = ArdetFrame {
        depth: &d,
        ..camera_frame([500.0, 500.0, 320.0, 240.0], w, h, [0.0, 1.0, 0.0])
    };
    let det = ArdetDetection {
        x0: 200.0,
        y0: 100.0,
        x1: 440.0,
        y1: 380.0,
        label: chair.label.coco_id(),
        score: 0.75,
    };
    let mut results = [ArdetResult::default(); 4];
    let mut n = 0;
    // SAFETY: live handle, valid frame, detections and buffers.
    let status = unsafe { ardet_pipeline_run(p, &frame, &det, 1, results.as_mut_ptr(), 4, &mut n) };
    assert_eq!(status, ArdetStatus::Ok, "{}", last_error());
    assert_eq!(n, 1);
    let (r, g) = (results[0], want.geometry.expect("geometry"));
    assert_eq!(r.has_geometry, 1);
    assert_eq!(
        (r.p, r.p_scale, r.p_map),
        (want.p, want.p_scale, want.p_map)
    );
    assert_eq!(r.loc, [g.loc.x, g.loc.y, g.loc.z]);
    assert_eq!(
        (r.distance_m, r.size_m, r.n_points),
        (g.distance_m, g.size_m, g.n_points as u64)
    );
    // A depth buffer shorter than its declared size is refused, naming the field.
    let short = ArdetDepth {
        len: depth.len() - 1,
        ..d
    };
    let frame = ArdetFrame {
        depth: &short,
        ..frame
    };
    let status = unsafe { ardet_pipeline_run(p, &frame, &det, 1, results.as_mut_ptr(), 4, &mut n) };
    assert_eq!(status, ArdetStatus::InvalidArgument);
    assert!(last_error().contains("frame.depth"), "{}", last_error());
    // SAFETY: the handle is live and used by nobody else.
    unsafe { ardet_pipeline_free(p) };
}
