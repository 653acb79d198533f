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
            index: 0,
            timestamp_s: 0.0,
            pose: [
                1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1.,
            ],
            pose_kind: ArdetPoseKind::OpencvWorldFromCamera as u32,
            fx,
            fy: fx,
            cx,
            cy,
            width: w,
            height: h,
            gravity: [1.0, 0.0, 0.0],
            gravity_frame: ArdetGravityFrame::Camera as u32,
            points: std::ptr::null(),
            n_points: 0,
            point_stride: 3,
            image: &image,
            depth: std::ptr::null(),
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
