//! Writes the binary seeds of `fuzz/seeds/` (`map_file`, `decoder_tensors`, `depth_png`)
//! through the real writers, so they stay valid when a format changes:
//!
//! ```text
//! cargo run -p ardet-fuzz-targets --example write_seeds
//! ```
//!
//! The text seeds (sessions, detections, COCO JSON, TOML, trajectories, OBJ) are copied from
//! real project data instead; `fuzz/README.md` says how.

use std::path::{Path, PathBuf};

use ardet_core::nalgebra::Point3;
use ardet_core::{
    Category, Geometry, Intrinsics, MapContext, MapObservation, ScaleRange, ScaleTable,
};
use ardet_fuzz_targets::{DecoderChoice, SeedTensor, encode_decoder_input};
use ardet_map::{MapConfig, OnlineSemanticMap};
use ardet_session::image::{write_depth_png, write_png};
use ardet_session::{DepthMap, RgbImage};

fn seeds_dir(target: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fuzz/seeds")).join(target)
}

fn write(target: &str, name: &str, bytes: &[u8]) {
    let dir = seeds_dir(target);
    std::fs::create_dir_all(&dir).expect("create the seeds folder");
    std::fs::write(dir.join(name), bytes).expect("write a seed");
}

fn category(name: &str) -> Category {
    Category::from_name(name).expect("a COCO name")
}

fn observation(label: &str, p_l: f64, loc: [f64; 3]) -> MapObservation {
    MapObservation {
        label: category(label),
        p_l,
        geometry: Some(Geometry {
            loc: Point3::from(loc),
            distance_m: 0.0,
            size_m: [0.5, 0.9],
            n_points: 8,
        }),
    }
}

fn saved(map: &OnlineSemanticMap) -> Vec<u8> {
    let mut bytes = Vec::new();
    map.save(&mut bytes).expect("save the map");
    bytes
}

fn map_seeds() {
    let mut scales = ScaleTable::new();
    scales.insert(
        category("chair"),
        ScaleRange::new([0.35, 1.0], [0.6, 1.3]).expect("a range"),
    );
    scales.insert(
        category("cup"),
        ScaleRange::new([0.05, 0.15], [0.07, 0.2]).expect("a range"),
    );
    let empty = OnlineSemanticMap::new(MapConfig::with_scales(scales.clone())).expect("a map");
    write("map_file", "empty_two_ranges.map", &saved(&empty));

    let mut map = OnlineSemanticMap::new(MapConfig::with_scales(scales)).expect("a map");
    let mut p_map = Vec::new();
    let frames: [([f64; 3], Vec<MapObservation>); 3] = [
        (
            [0.0, 0.0, 0.0],
            vec![
                observation("chair", 0.8, [0.0, 0.0, 2.0]),
                observation("cup", 0.6, [0.3, 0.7, 1.5]),
            ],
        ),
        (
            [2.0, 0.0, 2.0],
            vec![observation("chair", 0.7, [0.05, 0.0, 2.02])],
        ),
        (
            [0.0, 1.0, 6.0],
            vec![
                observation("chair", 0.9, [0.02, 0.01, 1.98]),
                observation("cup", 0.4, [3.0, 0.7, 1.5]),
            ],
        ),
    ];
    for (i, (c, obs)) in frames.iter().enumerate() {
        map.observe_frame(
            &MapContext::new(i as u64, Point3::from(*c)),
            obs,
            &mut p_map,
        )
        .expect("observe a frame");
    }
    write("map_file", "three_frames_two_labels.map", &saved(&map));

    let shipped = ardet_scale::ScaleDb::shipped();
    let mut map =
        OnlineSemanticMap::new(MapConfig::with_scales(shipped.table().clone())).expect("a map");
    map.observe_frame(
        &MapContext::new(0, Point3::origin()),
        &[observation("tv", 0.9, [0.0, 1.2, 3.0])],
        &mut p_map,
    )
    .expect("observe a frame");
    write(
        "map_file",
        "shipped_scales_one_superpoint.map",
        &saved(&map),
    );
}

fn tensor(shape: &[u32], data: Vec<f32>) -> SeedTensor {
    SeedTensor {
        shape: shape.to_vec(),
        data,
    }
}

fn decoder_seeds() {
    // Ultralytics [1, 84, 3]: rows cx, cy, w, h, then 80 class rows; one box per column.
    let n = 3;
    let mut u = vec![0.01f32; 84 * n];
    for (i, (cx, cy, w, h, class, p)) in [
        (100.0, 120.0, 40.0, 80.0, 56usize, 0.9f32),
        (300.0, 200.0, 120.0, 60.0, 60, 0.55),
        (10.0, 10.0, 4.0, 4.0, 41, 0.1),
    ]
    .into_iter()
    .enumerate()
    {
        u[i] = cx;
        u[n + i] = cy;
        u[2 * n + i] = w;
        u[3 * n + i] = h;
        u[(4 + class) * n + i] = p;
    }
    write(
        "decoder_tensors",
        "ultralytics_3_boxes",
        &encode_decoder_input(
            DecoderChoice::Ultralytics,
            (640, 640),
            0.25,
            [8, 16, 32],
            &[tensor(&[1, 84, n as u32], u)],
        ),
    );

    // YOLOX for a 32x32 input: 16 + 4 + 1 = 21 cells of 85 values.
    let cells = 21;
    let mut y = vec![0.0f32; cells * 85];
    for (cell, obj, class) in [(0usize, 0.9f32, 0usize), (17, 0.8, 56), (20, 0.3, 62)] {
        let b = cell * 85;
        y[b] = 0.5;
        y[b + 1] = 0.25;
        y[b + 2] = 0.1;
        y[b + 3] = -0.2;
        y[b + 4] = obj;
        y[b + 5 + class] = 0.95;
    }
    write(
        "decoder_tensors",
        "yolox_32x32_3_boxes",
        &encode_decoder_input(
            DecoderChoice::Yolox,
            (32, 32),
            0.2,
            [8, 16, 32],
            &[tensor(&[1, cells as u32, 85], y)],
        ),
    );

    // TF SSD: boxes [1, 3, 4] (normalised ymin, xmin, ymax, xmax), classes, scores, count.
    let boxes = vec![
        0.1, 0.2, 0.5, 0.6, //
        0.0, 0.0, 1.0, 1.0, //
        0.3, 0.3, 0.31, 0.32,
    ];
    let classes = vec![62.0, 12.0, 44.0]; // chair, an unused id, bottle
    let scores = vec![0.9, 0.8, 0.05];
    let ssd = |with_count: bool| {
        let mut t = vec![
            tensor(&[1, 3, 4], boxes.clone()),
            tensor(&[1, 3], classes.clone()),
            tensor(&[1, 3], scores.clone()),
        ];
        if with_count {
            t.push(tensor(&[1], vec![2.0]));
        }
        encode_decoder_input(DecoderChoice::TfSsd, (300, 300), 0.3, [8, 16, 32], &t)
    };
    write("decoder_tensors", "tf_ssd_3_rows_count_2", &ssd(true));
    write("decoder_tensors", "tf_ssd_3_rows_no_count", &ssd(false));
}

fn png_seed(name: &str, write_png_to: impl FnOnce(&Path)) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join("seed.png");
    write_png_to(&path);
    write(
        "depth_png",
        name,
        &std::fs::read(&path).expect("read the PNG back"),
    );
}

fn depth_seeds() {
    png_seed("depth_8x6_gradient_with_holes.png", |p| {
        let k = Intrinsics::new(6.0, 6.0, 4.0, 3.0, 8, 6).expect("intrinsics");
        let data_m = (0..48)
            .map(|i| {
                if i % 7 == 3 {
                    0.0
                } else {
                    0.5 + 0.05 * i as f32
                }
            })
            .collect();
        write_depth_png(
            p,
            &DepthMap {
                intrinsics: k,
                data_m,
            },
        )
        .expect("write a depth PNG");
    });
    png_seed("rgb_4x2_not_a_depth_map.png", |p| {
        let img = RgbImage {
            width: 4,
            height: 2,
            data: (0..24).map(|i| (i * 10) as u8).collect(),
        };
        write_png(p, &img).expect("write an RGB PNG");
    });
}

fn main() {
    map_seeds();
    decoder_seeds();
    depth_seeds();
    println!("seeds written under {}", seeds_dir("").display());
}
