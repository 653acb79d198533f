//! Shared by the integration tests: proptest strategies for observation streams and a
//! brute-force reference implementation of spec §5.3 that scans every superpoint.

// Test support: each test binary uses part of it, and may unwrap.
#![allow(dead_code, clippy::unwrap_used)]

use ardet_core::nalgebra::{Point3, Vector3};
use ardet_core::{Category, Geometry, MapContext, MapObservation, ScaleRange, ScaleTable};
use proptest::prelude::*;

/// The labels streams use, with (width, height) ranges: a spread of minScale and maxScale.
pub const LABELS: [(&str, [f64; 2], [f64; 2]); 4] = [
    ("chair", [0.35, 1.0], [0.6, 1.3]),
    ("couch", [0.8, 2.5], [0.6, 1.2]),
    ("cup", [0.05, 0.2], [0.06, 0.2]),
    ("dining table", [0.6, 2.5], [0.6, 0.9]),
];

pub fn category(i: usize) -> Category {
    Category::from_name(LABELS[i].0).unwrap()
}

pub fn table() -> ScaleTable {
    let mut t = ScaleTable::new();
    for (i, (_, w, h)) in LABELS.iter().enumerate() {
        t.insert(category(i), ScaleRange::new(*w, *h).unwrap());
    }
    t
}

/// One frame: camera centre and observations.
#[derive(Debug, Clone)]
pub struct Frame {
    pub camera: Point3<f64>,
    pub observations: Vec<MapObservation>,
}

impl Frame {
    pub fn ctx(&self, index: usize) -> MapContext {
        MapContext::new(index as u64, self.camera)
    }
}

const CLUSTERS: [[f64; 3]; 4] = [
    [0.0, 0.0, 2.0],
    [1.2, 0.3, 2.5],
    [-1.0, -0.5, 1.0],
    [0.4, 1.5, -1.5],
];

fn observation() -> impl Strategy<Value = MapObservation> {
    let loc = (0..CLUSTERS.len(), prop::array::uniform3(-0.6..0.6f64)).prop_map(|(c, n)| {
        Point3::new(
            CLUSTERS[c][0] + n[0],
            CLUSTERS[c][1] + n[1],
            CLUSTERS[c][2] + n[2],
        )
    });
    // Discrete scores make ties in p_l common.
    let p_l = prop_oneof![
        0.0..=1.0f64,
        prop::sample::select(vec![0.0, 0.25, 0.5, 1.0])
    ];
    (0..LABELS.len(), p_l, prop::option::weighted(0.85, loc)).prop_map(|(l, p_l, loc)| {
        MapObservation {
            label: category(l),
            p_l,
            geometry: loc.map(|loc| Geometry {
                loc,
                distance_m: 0.0,
                size_m: [0.5, 0.5],
                n_points: 5,
            }),
        }
    })
}

fn camera() -> impl Strategy<Value = Point3<f64>> {
    // A few fixed cameras (repeated views), and free ones, some close to the clusters (d < 1).
    prop_oneof![
        prop::sample::select(vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(3.0, 0.0, 2.0),
            Point3::new(0.0, 0.5, 1.3),
        ]),
        prop::array::uniform3(-4.0..4.0f64).prop_map(Point3::from),
    ]
}

/// A stream of frames at clustered locations, so superpoints merge.
pub fn stream(max_frames: usize) -> impl Strategy<Value = Vec<Frame>> {
    prop::collection::vec(
        (camera(), prop::collection::vec(observation(), 0..6))
            .prop_map(|(camera, observations)| Frame {
                camera,
                observations,
            })
            // The map rejects loc = camera centre; the strategy never makes it.
            .prop_filter("loc at camera", |f| {
                f.observations
                    .iter()
                    .filter_map(|o| o.geometry)
                    .all(|g| g.loc != f.camera)
            }),
        1..max_frames,
    )
}

/// A superpoint of the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct RefSuperpoint {
    pub loc: Point3<f64>,
    pub scores: Vec<(Category, f64)>,
    pub views: Vec<Vector3<f64>>,
    pub scales: Vec<i32>,
    /// Creation number, never reused.
    pub id: usize,
    /// Frame index of the last creation or update.
    pub last_seen: u64,
}

/// spec §5.3 with no index: every query scans every superpoint, `S_update` is recomputed by a
/// full scan after steps 5–6. With `capacity`, the capacity policy by a full scan too: after
/// each frame, while over budget, remove the superpoint of least `(last_seen, id)`.
#[derive(Debug, Clone)]
pub struct BruteForceMap {
    pub scales: ScaleTable,
    pub k_s: f64,
    pub superpoints: Vec<RefSuperpoint>,
    /// `max_superpoints`, or `None` for unbounded.
    pub capacity: Option<usize>,
    /// Frames observed so far: the next frame's index (as [`run`] numbers them).
    pub frames: u64,
    pub next_id: usize,
}

impl BruteForceMap {
    pub fn new(scales: ScaleTable) -> Self {
        BruteForceMap {
            scales,
            k_s: 0.2,
            superpoints: Vec::new(),
            capacity: None,
            frames: 0,
            next_id: 0,
        }
    }

    pub fn bounded(scales: ScaleTable, max_superpoints: usize) -> Self {
        BruteForceMap {
            capacity: Some(max_superpoints),
            ..Self::new(scales)
        }
    }

    /// One frame, with index [`BruteForceMap::frames`].
    pub fn observe(&mut self, frame: &Frame) -> Vec<f64> {
        let p_map = self.observe_updates(frame);
        if let Some(max) = self.capacity {
            while self.superpoints.len() > max {
                let oldest = (0..self.superpoints.len())
                    .min_by_key(|&i| (self.superpoints[i].last_seen, self.superpoints[i].id))
                    .unwrap();
                self.superpoints.remove(oldest);
            }
        }
        self.frames += 1;
        p_map
    }

    fn observe_updates(&mut self, frame: &Frame) -> Vec<f64> {
        let mut p_map = vec![0.5; frame.observations.len()];
        let mut order: Vec<usize> = (0..frame.observations.len())
            .filter(|&i| frame.observations[i].geometry.is_some())
            .collect();
        // Stable sort, descending p_l.
        order.sort_by(|&a, &b| {
            frame.observations[b]
                .p_l
                .partial_cmp(&frame.observations[a].p_l)
                .unwrap()
        });
        for i in order {
            let o = &frame.observations[i];
            p_map[i] = self.one(o.label, o.p_l, o.geometry.unwrap().loc, frame.camera);
        }
        p_map
    }

    fn one(&mut self, l: Category, p_l: f64, loc: Point3<f64>, c: Point3<f64>) -> f64 {
        let range = self.scales.get(l).unwrap();
        let (min_s, max_s) = (range.min_scale(), range.max_scale());
        let d = (loc - c).norm();
        let v_in = (loc - c) / d;
        let s_in = d.log2().round() as i32;
        let before: Vec<(usize, f64)> = self
            .superpoints
            .iter()
            .enumerate()
            .map(|(i, sp)| (i, (sp.loc - loc).norm()))
            .collect();
        let s_in_set: Vec<(usize, f64)> = before
            .iter()
            .copied()
            .filter(|&(_, dd)| dd <= max_s)
            .collect();
        let (v_diff, s_diff) = if s_in_set.is_empty() {
            (180.0, f64::INFINITY)
        } else {
            let mut a = f64::INFINITY;
            let mut s = f64::INFINITY;
            for &(i, _) in &s_in_set {
                for v in &self.superpoints[i].views {
                    a = a.min(v_in.cross(v).norm().atan2(v_in.dot(v)));
                }
                for &x in &self.superpoints[i].scales {
                    s = s.min((s_in as f64 - x as f64).abs());
                }
            }
            (a.to_degrees(), s)
        };
        let w_v = if v_diff < 45.0 {
            0.0
        } else if v_diff <= 90.0 {
            (v_diff - 45.0) / 45.0
        } else {
            1.0
        };
        let w_s = if s_diff < 1.0 / self.k_s {
            self.k_s * s_diff
        } else {
            1.0
        };
        let e_in = (w_v + w_s) / 2.0 * p_l;
        for &(i, dd) in &s_in_set {
            let sp = &mut self.superpoints[i];
            let inc = if dd <= min_s { e_in + 1.0 } else { e_in };
            match sp.scores.iter_mut().find(|(c, _)| *c == l) {
                Some((_, s)) => *s += inc,
                None => {
                    sp.scores.push((l, 0.0 + inc));
                    sp.scores.sort_by_key(|(c, _)| c.index());
                }
            }
            if v_diff >= 45.0 {
                sp.views.push(v_in);
            }
            if s_diff >= 1.0 {
                sp.scales.push(s_in);
            }
            sp.last_seen = self.frames;
        }
        if !before.iter().any(|&(_, dd)| dd <= min_s) {
            self.superpoints.push(RefSuperpoint {
                loc,
                scores: vec![(l, e_in)],
                views: vec![v_in],
                scales: vec![s_in],
                id: self.next_id,
                last_seen: self.frames,
            });
            self.next_id += 1;
        }
        let (mut e_l, mut e_o) = (0.0_f64, 0.0_f64);
        for sp in &self.superpoints {
            if (sp.loc - loc).norm() <= min_s {
                for &(c, s) in &sp.scores {
                    if c == l {
                        e_l = e_l.max(s);
                    } else {
                        e_o = e_o.max(s);
                    }
                }
            }
        }
        if e_l >= e_o {
            (1.0 / (1.0 + (e_o - e_l).exp())).min(1.0 - f64::EPSILON / 2.0)
        } else {
            0.5
        }
    }
}

/// SplitMix64: a tiny seeded generator for long deterministic streams.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// A long stream: a camera walking around the clusters, 1–8 detections a frame.
pub fn long_stream(seed: u64, n_frames: usize) -> Vec<Frame> {
    let mut rng = SplitMix(seed);
    (0..n_frames)
        .map(|f| {
            let t = f as f64 * 0.05;
            let camera = Point3::new(3.0 * t.cos(), 0.3 * rng.unit(), 3.0 * t.sin());
            let n = 1 + rng.below(8);
            let observations = (0..n)
                .map(|_| {
                    let c = CLUSTERS[rng.below(CLUSTERS.len())];
                    let loc = Point3::new(
                        c[0] + rng.range(-0.5, 0.5),
                        c[1] + rng.range(-0.5, 0.5),
                        c[2] + rng.range(-0.5, 0.5),
                    );
                    MapObservation {
                        label: category(rng.below(LABELS.len())),
                        p_l: rng.unit(),
                        geometry: (rng.unit() < 0.9).then_some(Geometry {
                            loc,
                            distance_m: 0.0,
                            size_m: [0.5, 0.5],
                            n_points: 5,
                        }),
                    }
                })
                .collect();
            Frame {
                camera,
                observations,
            }
        })
        .collect()
}

/// Bit patterns of everything a superpoint holds, for bit-exact comparisons.
pub fn bits(map: &ardet_map::OnlineSemanticMap) -> Vec<Vec<u64>> {
    map.snapshot()
        .map(|sp| {
            let mut v: Vec<u64> = sp.loc.iter().map(|x| x.to_bits()).collect();
            for (c, s) in sp.scores {
                v.push(c.index() as u64);
                v.push(s.to_bits());
            }
            v.push(u64::MAX);
            v.extend(sp.views.iter().flat_map(|w| w.iter().map(|x| x.to_bits())));
            v.push(u64::MAX);
            v.extend(sp.scales.iter().map(|&s| s as u64));
            v
        })
        .collect()
}

/// The reference's superpoints in the same form as [`bits`].
pub fn ref_bits(map: &BruteForceMap) -> Vec<Vec<u64>> {
    map.superpoints
        .iter()
        .map(|sp| {
            let mut v: Vec<u64> = sp.loc.iter().map(|x| x.to_bits()).collect();
            for (c, s) in &sp.scores {
                v.push(c.index() as u64);
                v.push(s.to_bits());
            }
            v.push(u64::MAX);
            v.extend(sp.views.iter().flat_map(|w| w.iter().map(|x| x.to_bits())));
            v.push(u64::MAX);
            v.extend(sp.scales.iter().map(|&s| s as u64));
            v
        })
        .collect()
}

pub fn new_map(cell_size_m: f64) -> ardet_map::OnlineSemanticMap {
    let mut config = ardet_map::MapConfig::with_scales(table());
    config.cell_size_m = cell_size_m;
    ardet_map::OnlineSemanticMap::new(config).unwrap()
}

/// [`new_map`] bounded to `max_superpoints`.
pub fn new_bounded_map(cell_size_m: f64, max_superpoints: usize) -> ardet_map::OnlineSemanticMap {
    let mut config = ardet_map::MapConfig::with_scales(table());
    config.cell_size_m = cell_size_m;
    config.capacity = ardet_map::MapCapacity::Bounded { max_superpoints };
    ardet_map::OnlineSemanticMap::new(config).unwrap()
}

/// `(id, last_seen)` of every superpoint, in snapshot order.
pub fn ids(map: &ardet_map::OnlineSemanticMap) -> Vec<(usize, u64)> {
    map.snapshot().map(|sp| (sp.index, sp.last_seen)).collect()
}

/// The reference's `(id, last_seen)` in the same form as [`ids`].
pub fn ref_ids(map: &BruteForceMap) -> Vec<(usize, u64)> {
    map.superpoints
        .iter()
        .map(|sp| (sp.id, sp.last_seen))
        .collect()
}

/// Feeds `frames` to `map`; returns the bit patterns of every p_map.
pub fn run(map: &mut ardet_map::OnlineSemanticMap, frames: &[Frame]) -> Vec<u64> {
    let mut out = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        map.observe_frame(&f.ctx(i), &f.observations, &mut out)
            .unwrap();
    }
    out.iter().map(|p| p.to_bits()).collect()
}

/// CRC-32 (IEEE), bit by bit: an independent implementation of the map file's checksum.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                0xEDB8_8320 ^ (crc >> 1)
            } else {
                crc >> 1
            };
        }
    }
    !crc
}
