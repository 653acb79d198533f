//! The benchmark workloads, built once here so that the criterion benches (wall-clock) and
//! `ardet-perf-counts` (instruction counts under valgrind) measure the same inputs. Every
//! workload is deterministic: the same bytes on every run and host.

use ardet::orient::upright_view;
use ardet::paper::{PaperConfig, PaperPipeline, paper_pipeline};
use ardet_core::{
    ArFrame, BBox, Category, Detection, Factors, FrameOutput, Geometry, Gravity, ImageView,
    Intrinsics, MapContext, MapObservation, ScaleRange, ScaleTable,
};
use ardet_eval::{CocoAnnotation, CocoCategory, CocoDetection, CocoImage, CocoInstances};
use ardet_map::{MapConfig, OnlineSemanticMap};
use ardet_orient::{Layout, TensorSpec};
use nalgebra::{Affine2, Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::PreprocessOnly;

/// xorshift64*: the workloads' deterministic random numbers.
#[derive(Debug, Clone)]
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in `[0, 1)`, 53 bits.
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in `0..n` (`n ≥ 1`).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
}

/// The orientation workload (spec §8): a 640x480 RGB frame into a 300x300 detector input.
pub mod orient {
    use super::*;

    /// Width of the frame.
    pub const W: u32 = 640;
    /// Height of the frame.
    pub const H: u32 = 480;
    /// Side of the detector input.
    pub const OUT: u32 = 300;

    /// A deterministic textured 640x480 RGB8 frame (smooth gradients plus a hash, so that
    /// nothing is constant).
    pub fn frame_pixels() -> Vec<u8> {
        let mut v = Vec::with_capacity((3 * W * H) as usize);
        let mut state = 0x9e37_79b9_u32;
        for y in 0..H {
            for x in 0..W {
                for c in 0..3u32 {
                    state ^= state << 13;
                    state ^= state >> 17;
                    state ^= state << 5;
                    v.push(((x / 3 + y / 2 + 40 * c + (state & 15)) % 256) as u8);
                }
            }
        }
        v
    }

    /// fx = fy = 500, principal point at the centre.
    pub fn intrinsics() -> Intrinsics {
        Intrinsics::new(500.0, 500.0, 320.0, 240.0, W, H).expect("valid intrinsics")
    }

    /// SSD-MobileNet-like input: 300x300, RGB, `x/127.5 − 1`.
    pub fn ssd_spec(layout: Layout) -> TensorSpec {
        TensorSpec {
            layout,
            scale: 1.0 / 127.5,
            mean: [1.0; 3],
            std: [1.0; 3],
            ..TensorSpec::raw(OUT, OUT)
        }
    }

    /// Stretch the upright canvas onto the whole 300x300 tensor (every output pixel sampled).
    pub fn stretched(view: &ardet_core::UprightView) -> Affine2<f64> {
        let sx = OUT as f64 / view.intrinsics.width as f64;
        let sy = OUT as f64 / view.intrinsics.height as f64;
        let tensor_from_upright =
            Affine2::from_matrix_unchecked(Matrix3::new(sx, 0.0, 0.0, 0.0, sy, 0.0, 0.0, 0.0, 1.0));
        tensor_from_upright * view.upright_from_original
    }

    /// `output_from_original` of the crop canvas at `roll_deg`, stretched onto the 300x300
    /// output (identity pose).
    pub fn crop_stretch(roll_deg: f64) -> Affine2<f64> {
        let view = upright_view(
            &intrinsics(),
            &Isometry3::identity(),
            roll_deg.to_radians(),
            ardet::orient::Canvas::Crop,
        )
        .expect("view");
        stretched(&view)
    }
}

/// The scale filter and fuser workload (spec §5.2, §5.4, §8): one 640x480 frame
/// (fx = fy = 500) at a non-trivial pose, 10 detection boxes of 60–260 px spread over the image.
pub mod scale {
    use super::*;

    /// The frame's intrinsics.
    pub fn intrinsics() -> Intrinsics {
        Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).expect("valid intrinsics")
    }

    /// The camera's pose.
    pub fn pose() -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(1.5, 1.4, -0.7),
            UnitQuaternion::from_euler_angles(0.2, 0.9, -0.1),
        )
    }

    /// `n` world points: 90 % project into the 640x480 image at 0.5–6 m, 10 % are behind.
    pub fn points(n: usize, rng: &mut Rng) -> Vec<Point3<f64>> {
        let k = intrinsics();
        (0..n)
            .map(|i| {
                let z = rng.range(0.5, 6.0);
                let (u, v) = (rng.range(0.0, 640.0), rng.range(0.0, 480.0));
                let z = if i % 10 == 9 { -z } else { z };
                let in_camera = Point3::new((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
                pose() * in_camera
            })
            .collect()
    }

    /// 10 detections of 10 different COCO labels.
    pub fn detections(rng: &mut Rng) -> Vec<Detection> {
        let labels = [
            "chair",
            "couch",
            "tv",
            "cup",
            "bottle",
            "book",
            "dining table",
            "potted plant",
            "laptop",
            "bed",
        ];
        labels
            .iter()
            .map(|name| {
                let (w, h) = (rng.range(60.0, 260.0), rng.range(60.0, 260.0));
                let (x, y) = (rng.range(0.0, 640.0 - w), rng.range(0.0, 480.0 - h));
                Detection {
                    bbox: BBox::new(x, y, x + w, y + h).expect("ordered corners"),
                    label: Category::from_name(name).expect("COCO name"),
                    p_l: rng.range(0.3, 0.95),
                }
            })
            .collect()
    }

    /// The fuser workload: 10 detections and their factors (`p_scale` 0.5 for ~30 %, `p_map`
    /// in 0.5–1).
    pub fn fuse_inputs() -> (Vec<Detection>, Vec<Factors>) {
        let mut rng = Rng(0xf05e);
        let dets = detections(&mut rng);
        let factors = dets
            .iter()
            .map(|d| {
                let p_scale = if rng.unit() < 0.3 { 0.5 } else { 1.0 };
                Factors::new(d.p_l, p_scale, rng.range(0.5, 1.0))
            })
            .collect();
        (dets, factors)
    }

    /// The points and detections of the `n_points` case (its own seed per size).
    pub fn frame(n_points: usize) -> (Vec<Point3<f64>>, Vec<Detection>) {
        let mut rng = Rng(0x5ca1_ab1e ^ n_points as u64);
        let world = points(n_points, &mut rng);
        (world, detections(&mut rng))
    }
}

/// The online semantic map workload (spec §5.3, §8): superpoints on a cubic lattice of 0.5 m
/// pitch (one per 0.125 m³), built through `observe_frame` itself with the chair range of spec
/// §5.2's example (minScale 0.35 m, maxScale 1.3 m: ~70 superpoints in each `S_in`). Queries
/// are jittered lattice points, each seen from about 2 m along +z: every query lands within
/// minScale of a superpoint and comes within a few degrees of its view at the same scale, so
/// the map keeps its size and shape while a benchmark runs (scores grow, nothing is appended).
pub mod map {
    use super::*;

    /// The lattice pitch.
    pub const PITCH_M: f64 = 0.5;
    /// Lattice steps between the walk and the lattice's faces: 3 · 0.5 m > maxScale 1.3 m.
    const MARGIN: usize = 3;
    /// Where each query's camera stands relative to it.
    pub const CAMERA_OFFSET: Vector3<f64> = Vector3::new(0.0, 0.0, -2.0);

    /// The one label of the workload.
    pub fn chair() -> Category {
        Category::from_name("chair").expect("COCO has chairs")
    }

    fn config() -> MapConfig {
        let mut scales = ScaleTable::new();
        scales.insert(
            chair(),
            ScaleRange::new([0.35, 1.0], [0.6, 1.3]).expect("valid range"),
        );
        MapConfig::with_scales(scales)
    }

    /// A chair of 0.5 x 0.9 m seen from 2 m at `loc`.
    pub fn observation(loc: Point3<f64>, p_l: f64) -> MapObservation {
        MapObservation {
            label: chair(),
            p_l,
            geometry: Some(Geometry {
                loc,
                distance_m: 2.0,
                size_m: [0.5, 0.9],
                n_points: 20,
            }),
        }
    }

    /// How the queries move through the map.
    #[derive(Debug, Clone, Copy)]
    pub enum Queries {
        /// Independent positions anywhere in the map: the worst case for caches.
        Scattered,
        /// A random walk of 0.5 m steps inside one 2 m block in the middle of the map, as a
        /// handheld camera's detections move: the locality a session has.
        Walk,
    }

    /// A map of `n` superpoints on the lattice (side `ceil(n^(1/3))`), and `count` query
    /// positions.
    pub fn lattice_map(
        n: usize,
        count: usize,
        queries: Queries,
    ) -> (OnlineSemanticMap, Vec<Point3<f64>>) {
        let side = (n as f64).cbrt().ceil() as usize;
        let mut map = OnlineSemanticMap::new(config()).expect("valid config");
        let mut p_map = Vec::new();
        'build: for x in 0..side {
            for y in 0..side {
                for z in 0..side {
                    if map.len() == n {
                        break 'build;
                    }
                    let loc = Point3::new(x as f64, y as f64, z as f64) * PITCH_M;
                    p_map.clear();
                    map.observe_frame(
                        &MapContext::new(0, loc + CAMERA_OFFSET),
                        &[observation(loc, 0.8)],
                        &mut p_map,
                    )
                    .expect("valid observation");
                }
            }
        }
        assert_eq!(map.len(), n);
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        // The lattice index of the walk's current position.
        let full_planes = n / (side * side); // x planes filled completely
        assert!(
            full_planes > 2 * MARGIN + 1,
            "lattice too small for the walk"
        );
        let mut at = [full_planes / 2, side / 2, side / 2];
        let queries = (0..count)
            .map(|_| {
                let [x, y, z] = match queries {
                    Queries::Scattered => {
                        let i = (rng.unit() * n as f64) as usize;
                        [i / (side * side), (i / side) % side, i % side]
                    }
                    Queries::Walk => {
                        // One lattice step (0.5 m) along a random axis, inside the same 4x4x4
                        // block of sites (2 m wide) in the middle of the lattice at every map
                        // size: the same work and working set, so only the size of the map
                        // differs. The block is MARGIN steps (> maxScale) from the faces: every
                        // S_in is a full ball.
                        let axis = (rng.unit() * 3.0) as usize % 3;
                        let limit = if axis == 0 { full_planes } else { side };
                        let (lo, hi) = (limit / 2 - 2, limit / 2 + 1);
                        assert!(lo >= MARGIN && hi + MARGIN < limit, "lattice too small");
                        let up = rng.unit() < 0.5;
                        at[axis] = match (up, at[axis]) {
                            (true, a) if a < hi => a + 1,
                            (false, a) if a > lo => a - 1,
                            (_, a) if a < hi => a + 1,
                            (_, a) => a - 1,
                        };
                        at
                    }
                };
                // Jittered by < 0.15 m per axis: always within minScale of that superpoint.
                let jitter =
                    Vector3::new(rng.unit(), rng.unit(), rng.unit()).map(|u| 0.3 * u - 0.15);
                Point3::new(x as f64, y as f64, z as f64) * PITCH_M + jitter
            })
            .collect();
        (map, queries)
    }

    /// The paper workload: 2,000 superpoints and frames of 10 walk detections each (scores
    /// 0.9, 0.85, …); each frame is seen from its first detection's camera (`frame_camera`).
    pub fn paper_frames(n_frames: usize) -> (OnlineSemanticMap, Vec<Vec<MapObservation>>) {
        let (map, queries) = lattice_map(2_000, 10 * n_frames, Queries::Walk);
        let frames = queries
            .chunks(10)
            .map(|q| {
                q.iter()
                    .enumerate()
                    .map(|(j, &loc)| observation(loc, 0.9 - 0.05 * j as f64))
                    .collect()
            })
            .collect();
        (map, frames)
    }

    /// The camera a [`paper_frames`] frame is seen from.
    pub fn frame_camera(frame: &[MapObservation]) -> Point3<f64> {
        frame[0].geometry.map_or(Point3::origin(), |g| g.loc) + CAMERA_OFFSET
    }
}

/// The whole pipeline but the DNN (spec §8) on a frame rolled by 30°: the orientation stage,
/// the fused warp of a 640x480 RGB frame into a 300x300 tensor, the scale filter on 10
/// detections and 300 points, the semantic map with 2,000 superpoints, and the fuser.
pub mod pipeline {
    use super::*;

    const ROLL_RAD: f64 = 30.0 * std::f64::consts::PI / 180.0;

    /// The inputs of the frame (the frame borrows them).
    #[derive(Debug)]
    pub struct Inputs {
        /// The camera's intrinsics.
        pub intrinsics: Intrinsics,
        /// Rolled by 30° about the optical axis, 1.5 m above the floor, looking along +z.
        pub pose: Isometry3<f64>,
        /// The frame's RGB8 pixels.
        pub image: Vec<u8>,
        /// 10 chair-sized clusters of 30 points each, 2–4 m away: 300 points.
        pub points: Vec<Point3<f64>>,
        /// The cluster centres (camera frame).
        centres: Vec<Point3<f64>>,
    }

    /// The frame's inputs.
    pub fn inputs() -> Inputs {
        let intrinsics =
            Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).expect("valid intrinsics");
        let pose = Isometry3::from_parts(
            Translation3::new(0.0, -1.5, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -ROLL_RAD),
        );
        let image: Vec<u8> = (0..640 * 480 * 3).map(|i| (i * 7 % 251) as u8).collect();
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let centres: Vec<Point3<f64>> = (0..10)
            .map(|i| {
                Point3::new(
                    -1.2 + 0.27 * i as f64,
                    -0.2 + 0.04 * i as f64,
                    2.0 + 0.2 * i as f64,
                )
            })
            .collect();
        let points = centres
            .iter()
            .flat_map(|c| {
                let size = Vector3::new(0.5, 0.9, 0.5);
                (0..30)
                    .map(|_| {
                        let u = Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
                        pose * (c + size.component_mul(&u))
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        Inputs {
            intrinsics,
            pose,
            image,
            points,
            centres,
        }
    }

    impl Inputs {
        /// World y down in this workload.
        pub fn gravity(&self) -> Gravity {
            Gravity::InWorld(Vector3::new(0.0, 1.0, 0.0))
        }

        /// The frame the pipeline runs on.
        pub fn frame(&self) -> ArFrame<'_> {
            let view = ImageView::rgb8(&self.image, 640, 480).expect("valid image");
            ArFrame::new(self.intrinsics, self.pose, self.gravity())
                .with_points(&self.points)
                .with_image(view)
        }

        /// The paper pipeline whose detector returns each cluster's box in the upright frame
        /// the pipeline chooses, with 2,000 superpoints elsewhere in the room (a 0.8 m lattice
        /// behind the camera), after one run of the frame (which adds its own superpoints):
        /// the state every later run of the frame starts from.
        pub fn warm_pipeline(&self, output: &mut FrameOutput) -> PaperPipeline<PreprocessOnly> {
            let g_cam = self
                .pose
                .rotation
                .inverse_transform_vector(&Vector3::new(0.0, 1.0, 0.0));
            let upright = upright_view(
                &self.intrinsics,
                &self.pose,
                g_cam.x.atan2(g_cam.y),
                ardet::orient::Canvas::Expand,
            )
            .expect("upright view");
            let chair = Category::from_name("chair").expect("COCO has chairs");
            let boxes: Vec<Detection> = self
                .centres
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    let p = upright
                        .intrinsics
                        .project(&(upright.world_from_virtual.inverse() * (self.pose * c)))
                        .expect("in front");
                    let half = 0.3 * upright.intrinsics.fx / c.z;
                    Detection {
                        bbox: BBox::new(p.x - half, p.y - 1.6 * half, p.x + half, p.y + 1.6 * half)
                            .expect("finite box"),
                        label: chair,
                        p_l: 0.3 + 0.05 * i as f64,
                    }
                })
                .collect();
            let detector = PreprocessOnly::new(300, boxes);
            let mut pipeline =
                paper_pipeline(detector, PaperConfig::default()).expect("paper preset");
            let mut p_map = Vec::new();
            let map = pipeline
                .map
                .as_mut()
                .expect("the paper preset runs the map");
            for i in 0..2000 {
                let loc = Point3::new(
                    (i % 20) as f64 * 0.8 - 8.0,
                    ((i / 20) % 10) as f64 * 0.8 - 4.0,
                    -2.0 - (i / 200) as f64 * 0.8,
                );
                let observation = MapObservation {
                    label: chair,
                    p_l: 0.6,
                    geometry: Some(Geometry {
                        loc,
                        distance_m: 2.0,
                        size_m: [0.5, 0.9],
                        n_points: 20,
                    }),
                };
                map.observe_frame(
                    &MapContext::new(0, loc + Vector3::new(0.0, 0.0, 2.0)),
                    &[observation],
                    &mut p_map,
                )
                .expect("valid observation");
            }
            pipeline
                .run_into(&self.frame(), output)
                .expect("pipeline runs");
            assert_eq!(output.detections.len(), 10);
            assert!(
                output.detections.iter().all(|d| d.geometry.is_some()),
                "every box holds points"
            );
            assert!(pipeline.map.as_ref().is_some_and(|m| m.len() >= 2000));
            pipeline
        }
    }
}

/// A COCO bbox evaluation set (spec §7) with the statistics of
/// `tests/reference/coco_speed.py write`: 80 COCO categories, 0–15 GT per image (small,
/// medium and large, 3 % crowds), 0–2 jittered detections per GT and 20–60 false positives per
/// image (150 on 5 % of the images), scores to 3 decimals (ties).
pub mod eval {
    use super::*;

    fn round2(x: f64) -> f64 {
        (x * 100.0).round() / 100.0
    }

    /// The ground truth and detections of `n_images` images.
    pub fn synthetic_set(n_images: usize) -> (CocoInstances, Vec<CocoDetection>) {
        let mut rng = Rng(0x00c0_ffee_1234_5678);
        let categories = CocoCategory::coco80();
        let cat_ids: Vec<i64> = categories.iter().map(|c| c.id).collect();
        let sizes = [12.0, 48.0, 160.0];
        let mut images = Vec::with_capacity(n_images);
        let mut annotations = Vec::new();
        let mut dets = Vec::new();
        let mut ann_id = 1;
        for img in 1..=n_images as i64 {
            images.push(CocoImage {
                id: img,
                width: Some(640),
                height: Some(480),
                file_name: None,
            });
            for _ in 0..rng.below(16) {
                let cat = cat_ids[rng.below(cat_ids.len())];
                let size = sizes[rng.below(3)];
                let (w, h) = (size * rng.range(0.5, 1.6), size * rng.range(0.5, 1.6));
                let (x, y) = (rng.range(0.0, 600.0), rng.range(0.0, 440.0));
                annotations.push(CocoAnnotation {
                    id: ann_id,
                    image_id: img,
                    category_id: cat,
                    bbox: [round2(x), round2(y), round2(w), round2(h)],
                    area: round2(w * h),
                    iscrowd: rng.unit() < 0.03,
                });
                ann_id += 1;
                for _ in 0..rng.below(3) {
                    let j = [(); 4].map(|()| rng.range(-0.15, 0.15));
                    dets.push(CocoDetection {
                        image_id: img,
                        category_id: cat,
                        bbox: [
                            round2(x + j[0] * w),
                            round2(y + j[1] * h),
                            round2(w * (1.0 + j[2])),
                            round2(h * (1.0 + j[3])),
                        ],
                        score: (rng.unit() * 1000.0).round() / 1000.0,
                    });
                }
            }
            let n_fp = if rng.unit() > 0.05 {
                20 + rng.below(40)
            } else {
                150
            };
            for _ in 0..n_fp {
                let size = sizes[rng.below(3)];
                dets.push(CocoDetection {
                    image_id: img,
                    category_id: cat_ids[rng.below(cat_ids.len())],
                    bbox: [
                        round2(rng.range(0.0, 600.0)),
                        round2(rng.range(0.0, 440.0)),
                        round2(size * rng.range(0.5, 1.6)),
                        round2(size * rng.range(0.5, 1.6)),
                    ],
                    score: (rng.unit() * 600.0).round() / 1000.0,
                });
            }
        }
        (
            CocoInstances {
                images,
                annotations,
                categories,
            },
            dets,
        )
    }
}
