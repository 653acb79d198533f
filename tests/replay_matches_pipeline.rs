//! `ardet replay` equals the frame-by-frame paper pipeline (issue 3, item 7): random sessions
//! run through `paper_pipeline` (scale filter and map on, orientation on or off) give, for
//! every detection, the same `p_scale`, `p_map` and `p` as the replay of the stream of
//! `(camera centre, label, p_l, loc, size)` the pipeline measured — to 1e-9.

use std::process::Command;

use ardet::core::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use ardet::core::{
    ArFrame, BBox, Category, DetectContext, Detection, Detector, Gravity, Intrinsics,
};
use ardet::paper::{Modules, PaperConfig, paper_pipeline};
use ardet_tests::{Rng, ardet_binary};
use serde_json::{Value, json};

const LABELS: [&str; 5] = ["chair", "couch", "dining table", "cup", "tv"];

/// Boxes drawn anew each frame around a few fixed objects (by projection, with jitter and
/// random labels), plus a box on empty image (no geometry).
struct RandomBoxes {
    rng: Rng,
    objects: Vec<Point3<f64>>,
}

impl Detector for RandomBoxes {
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet::core::Result<()> {
        let k = ctx.upright.intrinsics;
        let camera_from_world = ctx.upright.world_from_virtual.inverse();
        for object in &self.objects {
            let Some(p) = k.project(&(camera_from_world * object)) else {
                continue;
            };
            let depth = (camera_from_world * object).z;
            let half_w = self.rng.range(0.2, 0.8) * k.fx / depth;
            let half_h = self.rng.range(0.2, 0.8) * k.fy / depth;
            out.push(Detection {
                bbox: BBox::new(p.x - half_w, p.y - half_h, p.x + half_w, p.y + half_h)?,
                label: Category::from_name(LABELS[self.rng.below(LABELS.len())])?,
                // Quantised scores make ties within a frame common.
                p_l: (self.rng.range(0.1, 1.0) * 20.0).round() / 20.0,
            });
        }
        out.push(Detection {
            bbox: BBox::new(0.0, 0.0, 4.0, 4.0)?,
            label: Category::from_name("cup")?,
            p_l: 0.5,
        });
        Ok(())
    }
}

fn session(seed: u64, modules: Modules) -> (Vec<Value>, Vec<[f64; 3]>) {
    let mut rng = Rng(seed);
    let objects: Vec<Point3<f64>> = (0..4)
        .map(|_| {
            Point3::new(
                rng.range(-1.5, 1.5),
                rng.range(-0.5, 0.5),
                rng.range(1.5, 4.0),
            )
        })
        .collect();
    let detector = RandomBoxes {
        rng: Rng(seed ^ 0xabcdef),
        objects: objects.clone(),
    };
    let mut pipeline = paper_pipeline(
        detector,
        PaperConfig {
            modules,
            ..PaperConfig::default()
        },
    )
    .expect("preset");
    let k = Intrinsics::new(500.0, 480.0, 320.0, 240.0, 640, 480).expect("valid");
    let mut stream = Vec::new();
    let mut factors = Vec::new();
    for index in 0..12 {
        // The camera wanders and rolls; the points are noisy samples around each object.
        let roll = rng.range(-1.7, 1.7);
        let pose = Isometry3::from_parts(
            Translation3::new(
                rng.range(-0.5, 0.5),
                rng.range(-0.2, 0.2),
                rng.range(-0.5, 0.3),
            ),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), rng.range(-0.2, 0.2))
                * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll),
        );
        let points: Vec<Point3<f64>> = objects
            .iter()
            .flat_map(|o| {
                (0..15)
                    .map(|_| {
                        o + Vector3::new(
                            rng.range(-0.3, 0.3),
                            rng.range(-0.3, 0.3),
                            rng.range(-0.3, 0.3),
                        )
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        let frame = ArFrame::new(k, pose, Gravity::InWorld(Vector3::y()))
            .with_index(index)
            .with_points(&points);
        let output = pipeline.run(&frame).expect("pipeline runs");
        let c = frame.camera_center();
        let detections: Vec<Value> = output
            .detections
            .iter()
            .map(|d| {
                factors.push([d.p_scale, d.p_map, d.p]);
                let (loc, size) = match d.geometry {
                    Some(g) => (json!([g.loc.x, g.loc.y, g.loc.z]), json!(g.size_m)),
                    None => (Value::Null, Value::Null),
                };
                json!({"label": d.label.name(), "p": d.p_l, "loc": loc, "size": size})
            })
            .collect();
        stream.push(json!({"camera_center": [c.x, c.y, c.z], "detections": detections}));
    }
    (stream, factors)
}

#[test]
fn replay_of_the_measured_stream_equals_the_pipeline() {
    let ardet = ardet_binary();
    let dir = tempfile::tempdir().expect("tempdir");
    let (mut checked, mut without_geometry, mut penalised) = (0, 0, 0);
    for seed in 0..16u64 {
        let modules = Modules {
            orientation: seed % 2 == 0,
            ..Modules::ALL
        };
        let (stream, factors) = session(seed, modules);
        let path = dir.path().join(format!("stream_{seed}.jsonl"));
        let text: String = stream.iter().map(|l| format!("{l}\n")).collect();
        std::fs::write(&path, text).expect("write stream");
        let output = Command::new(&ardet)
            .arg("replay")
            .arg(&path)
            .output()
            .expect("ardet starts");
        assert!(
            output.status.success(),
            "replay failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        let lines: Vec<Value> = String::from_utf8(output.stdout)
            .expect("UTF-8")
            .lines()
            .map(|l| serde_json::from_str(l).expect("JSON line"))
            .collect();
        assert_eq!(
            lines.len(),
            factors.len(),
            "seed {seed}: one line per detection"
        );
        for (line, [p_scale, p_map, p]) in lines.iter().zip(&factors) {
            let get = |k: &str| {
                line[k]
                    .as_f64()
                    .unwrap_or_else(|| panic!("{k} missing in {line}"))
            };
            assert!(
                (get("p_scale") - p_scale).abs() <= 1e-9,
                "seed {seed}: p_scale {line} vs {p_scale}"
            );
            assert!(
                (get("p_map") - p_map).abs() <= 1e-9,
                "seed {seed}: p_map {line} vs {p_map}"
            );
            assert!((get("p") - p).abs() <= 1e-9, "seed {seed}: p {line} vs {p}");
            checked += 1;
            without_geometry += usize::from(*p_map == 0.5 && *p_scale == 1.0);
            penalised += usize::from(*p_scale == 0.5);
        }
    }
    // The streams exercise both branches of the filter and the no-geometry bypass.
    assert!(checked > 500, "{checked}");
    assert!(
        without_geometry > 16 && penalised > 10,
        "{without_geometry} bypassed, {penalised} penalised"
    );
}
