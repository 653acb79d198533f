//! ardet's types as rerun archetypes: pure conversions, no recording involved.
//!
//! Positions, sizes and pixels are `f32` in rerun; every factor and geometry value is kept as
//! `f64` in `AnyValues` columns so that it reads back bit for bit.

use std::sync::Arc;

use ardet_core::nalgebra::{Isometry3, Matrix3, Point3, Rotation3, UnitQuaternion};
use ardet_core::{BBox, Category, FusedDetection, Geometry, ImageView, Intrinsics, ObjectId};
use ardet_map::OnlineSemanticMap;
use ardet_objects::ObjectTracker;
use rerun::external::arrow::array::{
    ArrayRef, FixedSizeListArray, Float64Array, StringArray, UInt64Array,
};
use rerun::external::arrow::datatypes::Float64Type;

/// Colour of the VIO points.
const POINT_COLOUR: [u8; 3] = [170, 170, 170];

/// One detection's factors (spec §5.4: `p = p_scale · p_map · p_l`) and geometry: what
/// [`crate::RerunLog::log_detection_factors`] logs at `loc`. A [`FusedDetection`] converts
/// into it; a stream without boxes (`ardet replay`) builds it directly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectionFactors {
    /// The detector's label.
    pub label: Category,
    /// The final probability `p`.
    pub p: f64,
    /// The detector's probability `p_l`.
    pub p_l: f64,
    /// The scale filter's factor `p_scale` (Eq. 2).
    pub p_scale: f64,
    /// The semantic map's factor `p_map` (Eq. 8).
    pub p_map: f64,
    /// `loc`, `d`, `(D_w, D_h)` when the box held enough points.
    pub geometry: Option<Geometry>,
    /// The persistent object the detection joined, if any.
    pub object: Option<ObjectId>,
}

impl From<&FusedDetection> for DetectionFactors {
    fn from(d: &FusedDetection) -> Self {
        DetectionFactors {
            label: d.label,
            p: d.p,
            p_l: d.p_l,
            p_scale: d.p_scale,
            p_map: d.p_map,
            geometry: d.geometry,
            object: d.object,
        }
    }
}

/// The 80 COCO categories as an annotation context: class id = official COCO id.
pub fn coco_context() -> rerun::AnnotationContext {
    rerun::AnnotationContext::new(Category::all().map(|c| {
        let [r, g, b] = c.colour();
        (
            c.coco_id() as u16,
            c.name(),
            rerun::datatypes::Rgba32::from_rgb(r, g, b),
        )
    }))
}

/// `K` as a pinhole (OpenCV camera: x right, y down, z forward, `RDF`).
pub fn pinhole(k: &Intrinsics) -> rerun::Pinhole {
    let (fx, fy, cx, cy) = (k.fx as f32, k.fy as f32, k.cx as f32, k.cy as f32);
    // Column-major: the columns of K.
    rerun::Pinhole::new([[fx, 0.0, 0.0], [0.0, fy, 0.0], [cx, cy, 1.0]])
        .with_resolution([k.width as f32, k.height as f32])
        .with_camera_xyz(rerun::components::ViewCoordinates::RDF)
        .with_image_plane_distance(0.3)
}

fn quaternion(q: &UnitQuaternion<f64>) -> rerun::Quaternion {
    let c = q.coords;
    rerun::Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32])
}

fn position(p: &Point3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

/// A pose `parent_from_child` as a transform.
pub fn transform(parent_from_child: &Isometry3<f64>) -> rerun::Transform3D {
    let t = parent_from_child.translation.vector;
    rerun::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        quaternion(&parent_from_child.rotation),
    )
}

/// An image as RGB8 (any layout `ImageView` holds is converted pixel by pixel).
pub fn image(view: &ImageView<'_>) -> rerun::Image {
    let (w, h) = (view.width(), view.height());
    let mut rgb = Vec::with_capacity(3 * w as usize * h as usize);
    for y in 0..h {
        match view.rgb8_row(y) {
            Some(row) => rgb.extend_from_slice(&row[..3 * w as usize]),
            None => (0..w).for_each(|x| rgb.extend_from_slice(&view.rgb_at(x, y))),
        }
    }
    rerun::Image::from_rgb24(rgb, [w, h])
}

/// VIO points.
pub fn points(points: &[Point3<f64>]) -> rerun::Points3D {
    rerun::Points3D::new(points.iter().map(position))
        .with_colors([rerun::Color::from_rgb(
            POINT_COLOUR[0],
            POINT_COLOUR[1],
            POINT_COLOUR[2],
        )])
        .with_radii([rerun::Radius::new_ui_points(2.0)])
}

/// Labelled axis-aligned boxes in pixels (`x0, y0, x1, y1`).
pub fn boxes2d(boxes: &[(BBox, Category, String)]) -> rerun::Boxes2D {
    rerun::Boxes2D::from_mins_and_sizes(
        boxes.iter().map(|(b, _, _)| [b.x0 as f32, b.y0 as f32]),
        boxes
            .iter()
            .map(|(b, _, _)| [(b.x1 - b.x0) as f32, (b.y1 - b.y0) as f32]),
    )
    .with_class_ids(boxes.iter().map(|(_, c, _)| c.coco_id() as u16))
    .with_labels(boxes.iter().map(|(_, _, l)| l.as_str()))
}

fn f64s(values: impl Iterator<Item = Option<f64>>) -> ArrayRef {
    Arc::new(values.collect::<Float64Array>())
}

fn u64s(values: impl Iterator<Item = Option<u64>>) -> ArrayRef {
    Arc::new(values.collect::<UInt64Array>())
}

fn strings<'a>(values: impl Iterator<Item = &'a str>) -> ArrayRef {
    Arc::new(values.map(Some).collect::<StringArray>())
}

fn vectors<const N: usize>(values: impl Iterator<Item = Option<[f64; N]>>) -> ArrayRef {
    Arc::new(
        FixedSizeListArray::from_iter_primitive::<Float64Type, _, _>(
            values.map(|v| v.map(|v| v.map(Some))),
            N as i32,
        ),
    )
}

/// The factor columns of detections, one value per detection: `label` (COCO name), `p`,
/// `p_l`, `p_scale`, `p_map` and, null without geometry, `loc` (world, m), `d_m`, `size_m`
/// (`[D_w, D_h]`), `n_points`, then `object` (null when none).
pub fn factor_values(detections: &[DetectionFactors]) -> rerun::AnyValues {
    let g = |f: fn(&Geometry) -> f64| f64s(detections.iter().map(|d| d.geometry.as_ref().map(f)));
    rerun::AnyValues::default()
        .with_component_from_data("label", strings(detections.iter().map(|d| d.label.name())))
        .with_component_from_data("p", f64s(detections.iter().map(|d| Some(d.p))))
        .with_component_from_data("p_l", f64s(detections.iter().map(|d| Some(d.p_l))))
        .with_component_from_data("p_scale", f64s(detections.iter().map(|d| Some(d.p_scale))))
        .with_component_from_data("p_map", f64s(detections.iter().map(|d| Some(d.p_map))))
        .with_component_from_data(
            "loc",
            vectors(
                detections
                    .iter()
                    .map(|d| d.geometry.map(|g| g.loc.coords.into())),
            ),
        )
        .with_component_from_data("d_m", g(|g| g.distance_m))
        .with_component_from_data(
            "size_m",
            vectors(detections.iter().map(|d| d.geometry.map(|g| g.size_m))),
        )
        .with_component_from_data(
            "n_points",
            u64s(
                detections
                    .iter()
                    .map(|d| d.geometry.map(|g| g.n_points as u64)),
            ),
        )
        .with_component_from_data(
            "object",
            u64s(detections.iter().map(|d| d.object.map(|o| o.0))),
        )
}

/// The text shown beside a detection: `chair 0.42` (its final `p`).
pub fn detection_label(label: Category, p: f64) -> String {
    format!("{} {p:.2}", label.name())
}

/// Detections at their `loc` (only those with geometry; `det` is each one's index in the
/// frame's list).
pub fn located_detections(detections: &[DetectionFactors]) -> (rerun::Points3D, rerun::AnyValues) {
    let located: Vec<(usize, DetectionFactors)> = detections
        .iter()
        .enumerate()
        .filter(|(_, d)| d.geometry.is_some())
        .map(|(i, d)| (i, *d))
        .collect();
    let factors: Vec<DetectionFactors> = located.iter().map(|(_, d)| *d).collect();
    let points = rerun::Points3D::new(
        factors
            .iter()
            .filter_map(|d| d.geometry.map(|g| position(&g.loc))),
    )
    .with_class_ids(factors.iter().map(|d| d.label.coco_id() as u16))
    .with_labels(factors.iter().map(|d| detection_label(d.label, d.p)))
    .with_radii([rerun::Radius::new_ui_points(6.0)]);
    let values = factor_values(&factors)
        .with_component_from_data("det", u64s(located.iter().map(|(i, _)| Some(*i as u64))));
    (points, values)
}

/// The four corners of an upright-pixel box mapped into the original image, as a closed
/// strip.
pub fn box_in_original(
    b: &BBox,
    original_from_upright: &ardet_core::nalgebra::Affine2<f64>,
) -> Vec<[f32; 2]> {
    let corners = [
        (b.x0, b.y0),
        (b.x1, b.y0),
        (b.x1, b.y1),
        (b.x0, b.y1),
        (b.x0, b.y0),
    ];
    corners
        .iter()
        .map(|&(x, y)| {
            let p = original_from_upright.transform_point(&ardet_core::nalgebra::Point2::new(x, y));
            [p.x as f32, p.y as f32]
        })
        .collect()
}

/// The map's superpoints at their `loc`, coloured by their best label (class id = its COCO
/// id), with `superpoint` (id), `label`, `score` (`E_l^sp` of the best label), `views` and
/// `last_seen` per point.
pub fn superpoints(map: &OnlineSemanticMap) -> (rerun::Points3D, rerun::AnyValues) {
    let sps: Vec<_> = map.snapshot().collect();
    let points = rerun::Points3D::new(sps.iter().map(|s| position(&s.loc)))
        .with_class_ids(sps.iter().map(|s| s.top_label.coco_id() as u16))
        .with_radii([rerun::Radius::new_ui_points(4.0)]);
    let values = rerun::AnyValues::default()
        .with_component_from_data("superpoint", u64s(sps.iter().map(|s| Some(s.index as u64))))
        .with_component_from_data("label", strings(sps.iter().map(|s| s.top_label.name())))
        .with_component_from_data("score", f64s(sps.iter().map(|s| Some(s.top_score))))
        .with_component_from_data(
            "views",
            u64s(sps.iter().map(|s| Some(s.views.len() as u64))),
        )
        .with_component_from_data("last_seen", u64s(sps.iter().map(|s| Some(s.last_seen))));
    (points, values)
}

/// The tracker's objects as gravity-aligned boxes (`#id label` labels, class id = COCO id),
/// with `id`, `label`, `state`, `score`, `center`, `size` (`[w, h, d]`, m), `yaw` (rad) and
/// `views` per box. Empty before the tracker's first frame.
pub fn objects(tracker: &ObjectTracker) -> (rerun::Boxes3D, rerun::AnyValues) {
    let Some(frame) = tracker.up_frame() else {
        return (
            rerun::Boxes3D::from_half_sizes(std::iter::empty::<[f32; 3]>()),
            rerun::AnyValues::default(),
        );
    };
    let objects: Vec<_> = tracker.objects().collect();
    let rotations = objects.iter().map(|o| {
        let yaw = o.bbox().yaw;
        // The box's own axes (ardet_objects::ObjectBox): x along direction(yaw), y up,
        // z = sin ψ·e1 + cos ψ·e3; right-handed.
        let x = frame.direction(yaw);
        let z = frame.e1.into_inner() * yaw.sin() + frame.e3.into_inner() * yaw.cos();
        let r =
            Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, frame.up.into_inner(), z]));
        quaternion(&UnitQuaternion::from_rotation_matrix(&r))
    });
    let boxes = rerun::Boxes3D::from_centers_and_half_sizes(
        objects.iter().map(|o| position(&o.bbox().center)),
        objects.iter().map(|o| {
            let s = o.bbox().size;
            [0.5 * s[0] as f32, 0.5 * s[1] as f32, 0.5 * s[2] as f32]
        }),
    )
    .with_quaternions(rotations)
    .with_class_ids(objects.iter().map(|o| o.label().0.coco_id() as u16))
    .with_labels(
        objects
            .iter()
            .map(|o| format!("#{} {}", o.id().0, o.label().0.name())),
    );
    let values = rerun::AnyValues::default()
        .with_component_from_data("id", u64s(objects.iter().map(|o| Some(o.id().0))))
        .with_component_from_data("label", strings(objects.iter().map(|o| o.label().0.name())))
        .with_component_from_data("state", strings(objects.iter().map(|o| o.state().name())))
        .with_component_from_data("score", f64s(objects.iter().map(|o| Some(o.score()))))
        .with_component_from_data(
            "center",
            vectors(objects.iter().map(|o| Some(o.bbox().center.coords.into()))),
        )
        .with_component_from_data("size", vectors(objects.iter().map(|o| Some(o.bbox().size))))
        .with_component_from_data("yaw", f64s(objects.iter().map(|o| Some(o.bbox().yaw))))
        .with_component_from_data("views", u64s(objects.iter().map(|o| Some(o.views()))));
    (boxes, values)
}
