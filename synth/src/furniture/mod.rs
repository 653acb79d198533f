//! The furniture catalogue: the project's own meshes for 22 COCO indoor categories (plus a
//! non-COCO counter that holds small objects), their real-world size distributions, the
//! fixture writer (`ardet synth furniture --out fixtures/furniture`), and the library loader
//! for any OBJ folder (with a manifest, or with categories taken from file names).
//!
//! Every shipped mesh is authored in its object frame: metres, +Y up, footprint centred at
//! `x = z = 0`, lowest point at `y = 0`, front facing +Z (a chair's back is at −Z). A placed
//! instance is the mesh scaled per axis to a size drawn from its category's distribution.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ardet_core::Category;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SynthError, io_err};
use crate::mesh::{Mesh, ObjImport};

/// Where an object goes in a room.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// Stands on the floor, anywhere.
    Floor,
    /// Stands on the floor with its back (−Z) against a wall.
    Wall,
    /// Stands on a support surface (a table or counter top).
    OnSupport,
}

/// A real-world size distribution: independent normals per axis, truncated at ±2 sd.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SizeDistribution {
    /// Mean `[width (x), depth (z), height (y)]`, metres.
    pub mean_m: [f64; 3],
    /// Standard deviation per axis, metres.
    pub sd_m: [f64; 3],
    /// Where the numbers come from.
    pub source: String,
}

/// One catalogue entry of the shipped set.
#[derive(Debug, Clone, Copy)]
pub struct CatalogEntry {
    /// File stem (`dining_table` → `dining_table.obj`).
    pub stem: &'static str,
    /// COCO category name, `None` for clutter (counters, no ground truth).
    pub category: Option<&'static str>,
    /// Placement role.
    pub placement: Placement,
    /// Whether small objects may be put on its top.
    pub support: bool,
    /// Mean `[w, d, h]`, metres.
    pub mean_m: [f64; 3],
    /// SD `[w, d, h]`, metres.
    pub sd_m: [f64; 3],
    /// Source or rationale of the size numbers.
    pub source: &'static str,
    builder: fn(&mut Mesh, [f64; 3]),
}

macro_rules! entry {
    ($stem:expr, $cat:expr, $pl:expr, $sup:expr, $mean:expr, $sd:expr, $src:expr, $b:expr) => {
        CatalogEntry {
            stem: $stem,
            category: $cat,
            placement: $pl,
            support: $sup,
            mean_m: $mean,
            sd_m: $sd,
            source: $src,
            builder: $b,
        }
    };
}

use Placement::{Floor, OnSupport, Wall};

/// The shipped catalogue (order = fixture order).
pub const CATALOG: &[CatalogEntry] = &[
    entry!(
        "chair",
        Some("chair"),
        Floor,
        false,
        [0.46, 0.50, 0.86],
        [0.04, 0.04, 0.06],
        "Neufert (Architects' Data): dining chairs 0.40–0.50 m wide, seat 0.43–0.48 m high, overall 0.80–0.95 m",
        build_chair
    ),
    entry!(
        "couch",
        Some("couch"),
        Wall,
        false,
        [1.95, 0.90, 0.84],
        [0.30, 0.07, 0.05],
        "IKEA 2–3 seat sofas (KLIPPAN, EKTORP, KIVIK): 1.8–2.3 m wide, 0.85–0.95 m deep, 0.8–0.9 m high",
        build_couch
    ),
    entry!(
        "bed",
        Some("bed"),
        Wall,
        false,
        [1.45, 2.05, 0.95],
        [0.30, 0.05, 0.10],
        "EU mattress widths 0.9/1.4/1.6/1.8 m, length 2.0 m; headboard 0.8–1.1 m",
        build_bed
    ),
    entry!(
        "dining_table",
        Some("dining table"),
        Floor,
        true,
        [1.40, 0.85, 0.75],
        [0.25, 0.08, 0.02],
        "Neufert: table height 0.72–0.76 m; 4–6 seat tables 1.2–1.8 x 0.8–0.9 m",
        build_table
    ),
    entry!(
        "toilet",
        Some("toilet"),
        Wall,
        false,
        [0.38, 0.66, 0.78],
        [0.02, 0.04, 0.04],
        "EN 997 close-coupled WC pans: 0.36–0.40 m wide, 0.60–0.70 m projection, cistern top 0.75–0.85 m",
        build_toilet
    ),
    entry!(
        "tv",
        Some("tv"),
        OnSupport,
        false,
        [1.00, 0.22, 0.64],
        [0.18, 0.03, 0.10],
        "40–55 inch 16:9 TVs on their stand: 0.90–1.23 m wide, 0.55–0.78 m high",
        build_tv
    ),
    entry!(
        "laptop",
        Some("laptop"),
        OnSupport,
        false,
        [0.33, 0.23, 0.22],
        [0.03, 0.02, 0.02],
        "13–15.6 inch laptops opened at ~100°: 0.30–0.36 x 0.21–0.25 m",
        build_laptop
    ),
    entry!(
        "refrigerator",
        Some("refrigerator"),
        Wall,
        false,
        [0.60, 0.66, 1.80],
        [0.05, 0.03, 0.12],
        "EU free-standing fridge-freezers: 0.55–0.70 m wide (60 cm module), 1.7–2.0 m high",
        build_fridge
    ),
    entry!(
        "oven",
        Some("oven"),
        Wall,
        false,
        [0.60, 0.60, 0.88],
        [0.04, 0.02, 0.02],
        "EN 1116 kitchen module 60 cm; free-standing cookers 0.85–0.90 m (worktop height)",
        build_oven
    ),
    entry!(
        "microwave",
        Some("microwave"),
        OnSupport,
        false,
        [0.48, 0.36, 0.28],
        [0.03, 0.03, 0.02],
        "20–25 L countertop microwaves: 0.44–0.52 x 0.33–0.40 x 0.26–0.30 m",
        build_microwave
    ),
    entry!(
        "sink",
        Some("sink"),
        Wall,
        false,
        [0.62, 0.47, 0.86],
        [0.06, 0.03, 0.02],
        "Bathroom vanity units: 0.5–0.8 m wide, 0.45–0.50 m deep, basin rim 0.85 m (EN 14688 guidance)",
        build_sink
    ),
    entry!(
        "potted_plant",
        Some("potted plant"),
        Floor,
        false,
        [0.45, 0.45, 0.85],
        [0.10, 0.10, 0.25],
        "Indoor floor plants (ficus, monstera) in 25–35 cm pots: 0.5–1.2 m tall",
        build_plant
    ),
    entry!(
        "suitcase",
        Some("suitcase"),
        Floor,
        false,
        [0.44, 0.26, 0.66],
        [0.04, 0.03, 0.08],
        "IATA cabin (0.55 x 0.40 x 0.20 m) to medium check-in (0.68 x 0.45 x 0.27 m) cases",
        build_suitcase
    ),
    entry!(
        "cup",
        Some("cup"),
        OnSupport,
        false,
        [0.085, 0.085, 0.095],
        [0.008, 0.008, 0.01],
        "Standard mugs: 8–9 cm diameter, 9–10 cm high (~0.3 L)",
        build_cup
    ),
    entry!(
        "bottle",
        Some("bottle"),
        OnSupport,
        false,
        [0.075, 0.075, 0.27],
        [0.008, 0.008, 0.04],
        "0.5–1.0 L water and wine bottles: 6.5–8.5 cm diameter, 20–32 cm high",
        build_bottle
    ),
    entry!(
        "book",
        Some("book"),
        OnSupport,
        false,
        [0.16, 0.24, 0.03],
        [0.02, 0.03, 0.01],
        "Trade paperbacks and hardcovers lying flat: 13–19 x 20–28 cm, 1.5–5 cm thick",
        build_book
    ),
    entry!(
        "clock",
        Some("clock"),
        OnSupport,
        false,
        [0.22, 0.08, 0.24],
        [0.04, 0.01, 0.04],
        "Mantel and table clocks: 15–30 cm faces",
        build_clock
    ),
    entry!(
        "vase",
        Some("vase"),
        OnSupport,
        false,
        [0.14, 0.14, 0.28],
        [0.03, 0.03, 0.06],
        "Table vases: 10–20 cm wide, 20–40 cm high",
        build_vase
    ),
    entry!(
        "bowl",
        Some("bowl"),
        OnSupport,
        false,
        [0.17, 0.17, 0.07],
        [0.03, 0.03, 0.01],
        "Cereal to serving bowls: 14–22 cm diameter, 5–9 cm high",
        build_bowl
    ),
    entry!(
        "keyboard",
        Some("keyboard"),
        OnSupport,
        false,
        [0.44, 0.14, 0.03],
        [0.02, 0.01, 0.005],
        "Full-size 104-key keyboards: 0.43–0.46 x 0.12–0.15 m, 2–4 cm high",
        build_keyboard
    ),
    entry!(
        "mouse",
        Some("mouse"),
        OnSupport,
        false,
        [0.065, 0.115, 0.038],
        [0.005, 0.008, 0.004],
        "Desktop mice: 6–7 x 11–12.5 cm, 3.5–4.2 cm high",
        build_mouse
    ),
    entry!(
        "remote",
        Some("remote"),
        OnSupport,
        false,
        [0.05, 0.18, 0.022],
        [0.005, 0.02, 0.004],
        "TV remote controls: 4–6 x 15–21 cm, ~2 cm thick",
        build_remote
    ),
    entry!(
        "counter",
        None,
        Wall,
        true,
        [1.20, 0.50, 0.88],
        [0.25, 0.05, 0.03],
        "Kitchen and sideboard counters: 60 cm modules, 0.85–0.90 m worktop height (EN 1116); clutter, not a COCO category",
        build_counter
    ),
];

// ---- builders: each writes a mesh of size s = [w, d, h] (x, z, y) in the object frame ----

fn build_chair(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    let seat_h = 0.53 * h;
    let leg = 0.08 * w.min(d);
    let (x, z) = (0.5 * w - leg, 0.5 * d - leg);
    for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
        let (cx, cz) = (sx * x, sz * z);
        m.add_box([cx - leg, 0.0, cz - leg], [cx + leg, seat_h, cz + leg]);
    }
    m.add_box(
        [-0.5 * w, seat_h, -0.5 * d],
        [0.5 * w, seat_h + 0.05 * h, 0.5 * d],
    );
    m.add_box(
        [-0.5 * w, seat_h + 0.05 * h, -0.5 * d],
        [0.5 * w, h, -0.5 * d + 0.08 * d],
    );
}

fn build_couch(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    let arm = 0.1 * w.min(1.5);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.12 * h, 0.5 * d]); // plinth
    m.add_box(
        [-0.5 * w + arm, 0.12 * h, -0.5 * d + 0.25 * d],
        [0.5 * w - arm, 0.5 * h, 0.5 * d],
    ); // cushions
    m.add_box(
        [-0.5 * w, 0.12 * h, -0.5 * d],
        [0.5 * w, h, -0.5 * d + 0.25 * d],
    ); // back
    for sx in [-1.0, 1.0] {
        let x0 = sx * (0.5 * w - 0.5 * arm);
        m.add_box(
            [x0 - 0.5 * arm, 0.12 * h, -0.5 * d + 0.25 * d],
            [x0 + 0.5 * arm, 0.72 * h, 0.5 * d],
        );
    }
}

fn build_bed(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    let frame_h = 0.3 * h;
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, frame_h, 0.5 * d]); // frame
    m.add_box(
        [-0.48 * w, frame_h, -0.45 * d],
        [0.48 * w, 0.55 * h, 0.49 * d],
    ); // mattress
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, h, -0.45 * d]); // headboard
    m.add_box(
        [-0.4 * w, 0.55 * h, -0.43 * d],
        [-0.05 * w, 0.64 * h, -0.3 * d],
    ); // pillows
    m.add_box(
        [0.05 * w, 0.55 * h, -0.43 * d],
        [0.4 * w, 0.64 * h, -0.3 * d],
    );
}

fn build_table(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    let top = 0.045;
    let leg = 0.035;
    m.add_box([-0.5 * w, h - top, -0.5 * d], [0.5 * w, h, 0.5 * d]);
    let (x, z) = (0.5 * w - 0.06, 0.5 * d - 0.06);
    for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
        m.add_box(
            [sx * x - leg, 0.0, sz * z - leg],
            [sx * x + leg, h - top, sz * z + leg],
        );
    }
}

fn build_counter(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box(
        [-0.5 * w + 0.02, 0.0, -0.5 * d],
        [0.5 * w - 0.02, 0.1, 0.5 * d - 0.05],
    ); // toe kick
    m.add_box(
        [-0.5 * w, 0.1, -0.5 * d],
        [0.5 * w, h - 0.04, 0.5 * d - 0.02],
    ); // carcass
    m.add_box([-0.5 * w, h - 0.04, -0.5 * d], [0.5 * w, h, 0.5 * d]); // worktop
    let n = ((w / 0.6).round() as i32).max(1);
    for i in 0..n {
        let x0 = -0.5 * w + w * (i as f64 + 0.5) / n as f64;
        m.add_box(
            [x0 - 0.04, h - 0.2, 0.5 * d - 0.02],
            [x0 + 0.04, h - 0.17, 0.5 * d],
        ); // handles
    }
}

fn build_toilet(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box(
        [-0.5 * w, 0.45 * h, -0.5 * d],
        [0.5 * w, h, -0.5 * d + 0.25 * d],
    ); // cistern
    m.add_frustum([0.0, 0.0, 0.1 * d], 0.25 * w, 0.25 * w, 0.3 * h, 12); // pedestal
    m.add_frustum([0.0, 0.3 * h, 0.1 * d], 0.45 * w, 0.5 * w, 0.22 * h, 16); // bowl
    m.add_box(
        [-0.3 * w, 0.3 * h, -0.5 * d + 0.2 * d],
        [0.3 * w, 0.52 * h, 0.05 * d],
    ); // neck
    m.add_box(
        [-0.5 * w, 0.52 * h, -0.25 * d],
        [0.5 * w, 0.55 * h, 0.5 * d],
    ); // seat
}

fn build_tv(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.3 * w, 0.0, -0.5 * d], [0.3 * w, 0.03, 0.5 * d]); // foot
    m.add_box([-0.04 * w, 0.03, -0.1 * d], [0.04 * w, 0.15 * h, 0.1 * d]); // neck
    m.add_box([-0.5 * w, 0.12 * h, -0.15 * d], [0.5 * w, h, 0.15 * d]); // panel
}

fn build_laptop(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.08 * h, 0.5 * d]); // base
    m.add_box(
        [-0.5 * w, 0.08 * h, -0.5 * d],
        [0.5 * w, h, -0.5 * d + 0.04 * d],
    ); // screen
    m.add_box(
        [-0.42 * w, 0.08 * h, -0.3 * d],
        [0.42 * w, 0.1 * h, 0.1 * d],
    ); // keys
}

fn build_fridge(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.02, -0.5 * d], [0.5 * w, h, 0.46 * d]); // body
    m.add_box([-0.49 * w, 0.02, 0.46 * d], [0.49 * w, 0.6 * h, 0.5 * d]); // freezer door
    m.add_box([-0.49 * w, 0.61 * h, 0.46 * d], [0.49 * w, h, 0.5 * d]); // fridge door
    m.add_box(
        [0.35 * w, 0.65 * h, 0.5 * d],
        [0.4 * w, 0.9 * h, 0.5 * d + 0.03],
    ); // handles
    m.add_box(
        [0.35 * w, 0.35 * h, 0.5 * d],
        [0.4 * w, 0.55 * h, 0.5 * d + 0.03],
    );
    m.add_box([-0.45 * w, 0.0, -0.45 * d], [0.45 * w, 0.02, 0.45 * d]); // feet
}

fn build_oven(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, h - 0.02, 0.47 * d]);
    m.add_box(
        [-0.45 * w, 0.12 * h, 0.47 * d],
        [0.45 * w, 0.72 * h, 0.5 * d],
    ); // door
    m.add_box(
        [-0.4 * w, 0.76 * h, 0.47 * d],
        [0.4 * w, 0.8 * h, 0.5 * d + 0.02],
    ); // handle
    for (x, z) in [(-0.22, -0.2), (0.22, -0.2), (-0.22, 0.2), (0.22, 0.2)] {
        m.add_frustum([x * w, h - 0.02, z * d], 0.1 * w, 0.1 * w, 0.02, 12); // hobs
    }
    for i in 0..4 {
        let x = -0.3 * w + 0.2 * w * i as f64;
        m.add_box(
            [x - 0.02, 0.82 * h, 0.47 * d],
            [x + 0.02, 0.86 * h, 0.5 * d + 0.02],
        ); // knobs
    }
}

fn build_microwave(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.02 * h, -0.5 * d], [0.5 * w, h, 0.48 * d]);
    m.add_box(
        [-0.48 * w, 0.08 * h, 0.48 * d],
        [0.2 * w, 0.92 * h, 0.5 * d],
    ); // door
    m.add_box([0.25 * w, 0.2 * h, 0.48 * d], [0.45 * w, 0.85 * h, 0.5 * d]); // panel
    m.add_box([-0.45 * w, 0.0, -0.45 * d], [0.45 * w, 0.02 * h, 0.45 * d]); // feet
}

fn build_sink(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, h - 0.2, 0.5 * d]); // vanity
    m.add_box([-0.5 * w, h - 0.2, -0.5 * d], [0.5 * w, h - 0.18, 0.5 * d]); // top slab
    m.add_frustum([0.0, h - 0.18, 0.05 * d], 0.28 * w, 0.36 * w, 0.1, 20); // basin
    m.add_box([-0.02, h - 0.18, -0.45 * d], [0.02, h, -0.4 * d]); // tap
    m.add_box([-0.02, h - 0.02, -0.45 * d], [0.02, h, -0.28 * d]);
}

fn build_plant(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    let r = 0.25 * w.min(d);
    m.add_frustum([0.0, 0.0, 0.0], 0.8 * r, r, 0.3 * h, 16); // pot
    m.add_frustum([0.0, 0.3 * h, 0.0], 0.04 * w, 0.03 * w, 0.3 * h, 8); // stem
    m.add_frustum([0.0, 0.45 * h, 0.0], 0.5 * w.min(d), 0.1 * w, 0.55 * h, 10); // foliage
    m.add_box(
        [-0.5 * w, 0.5 * h, -0.06 * d],
        [0.5 * w, 0.55 * h, 0.06 * d],
    ); // leaves
    m.add_box(
        [-0.06 * w, 0.6 * h, -0.5 * d],
        [0.06 * w, 0.65 * h, 0.5 * d],
    );
}

fn build_suitcase(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.06 * h, -0.5 * d], [0.5 * w, 0.9 * h, 0.5 * d]);
    for sx in [-1.0, 1.0] {
        m.add_box(
            [sx * 0.4 * w - 0.03, 0.0, -0.4 * d],
            [sx * 0.4 * w + 0.03, 0.06 * h, -0.2 * d],
        ); // wheels
        m.add_box(
            [sx * 0.3 * w - 0.012, 0.9 * h, -0.42 * d],
            [sx * 0.3 * w + 0.012, h, -0.36 * d],
        ); // handle bars
    }
    m.add_box([-0.3 * w, 0.97 * h, -0.42 * d], [0.3 * w, h, -0.36 * d]);
}

fn build_cup(m: &mut Mesh, s: [f64; 3]) {
    let (w, h) = (s[0], s[2]);
    m.add_frustum([0.0, 0.0, 0.0], 0.4 * w, 0.44 * w, h, 16);
    m.add_box(
        [0.44 * w, 0.25 * h, -0.06 * w],
        [0.5 * w, 0.75 * h, 0.06 * w],
    ); // handle
    m.add_box(
        [0.4 * w, 0.25 * h, -0.06 * w],
        [0.5 * w, 0.32 * h, 0.06 * w],
    );
    m.add_box(
        [0.4 * w, 0.68 * h, -0.06 * w],
        [0.5 * w, 0.75 * h, 0.06 * w],
    );
}

fn build_bottle(m: &mut Mesh, s: [f64; 3]) {
    let (w, h) = (s[0], s[2]);
    m.add_frustum([0.0, 0.0, 0.0], 0.5 * w, 0.5 * w, 0.6 * h, 16);
    m.add_frustum([0.0, 0.6 * h, 0.0], 0.5 * w, 0.18 * w, 0.2 * h, 16);
    m.add_frustum([0.0, 0.8 * h, 0.0], 0.16 * w, 0.16 * w, 0.2 * h, 12);
}

fn build_book(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.12 * h, 0.5 * d]); // back cover
    m.add_box(
        [-0.48 * w, 0.12 * h, -0.49 * d],
        [0.49 * w, 0.88 * h, 0.49 * d],
    ); // pages
    m.add_box([-0.5 * w, 0.88 * h, -0.5 * d], [0.5 * w, h, 0.5 * d]); // front cover
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [-0.46 * w, h, 0.5 * d]); // spine
}

fn build_clock(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.1 * h, 0.5 * d]); // base
    let r = 0.45 * w.min(0.9 * h);
    let cy = 0.1 * h + r;
    let mut face = Mesh::default();
    face.add_frustum([0.0, 0.0, 0.0], r, r, d, 24);
    // A vertical disc facing +Z: rotate the vertical cylinder by +90° about x.
    for p in &mut face.positions {
        *p = nalgebra::Point3::new(p.x, cy - p.z, -0.5 * d + p.y);
    }
    m.append(&face);
    m.add_box(
        [-0.01 * w, cy, 0.5 * d],
        [0.01 * w, cy + 0.8 * r, 0.5 * d + 0.01],
    ); // hands
    m.add_box(
        [0.0, cy - 0.01 * w, 0.5 * d],
        [0.55 * r, cy + 0.01 * w, 0.5 * d + 0.01],
    );
}

fn build_vase(m: &mut Mesh, s: [f64; 3]) {
    let (w, h) = (s[0], s[2]);
    m.add_frustum([0.0, 0.0, 0.0], 0.3 * w, 0.5 * w, 0.45 * h, 16);
    m.add_frustum([0.0, 0.45 * h, 0.0], 0.5 * w, 0.2 * w, 0.35 * h, 16);
    m.add_frustum([0.0, 0.8 * h, 0.0], 0.2 * w, 0.3 * w, 0.2 * h, 16);
}

fn build_bowl(m: &mut Mesh, s: [f64; 3]) {
    let (w, h) = (s[0], s[2]);
    m.add_frustum([0.0, 0.0, 0.0], 0.22 * w, 0.35 * w, 0.15 * h, 20);
    m.add_frustum([0.0, 0.15 * h, 0.0], 0.35 * w, 0.5 * w, 0.85 * h, 20);
}

fn build_keyboard(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.6 * h, 0.5 * d]);
    for row in 0..4 {
        let z0 = -0.4 * d + row as f64 * 0.2 * d;
        m.add_box([-0.46 * w, 0.6 * h, z0], [0.3 * w, h, z0 + 0.15 * d]); // key rows
    }
    m.add_box([0.34 * w, 0.6 * h, -0.4 * d], [0.46 * w, h, 0.35 * d]); // numpad
}

fn build_mouse(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.5 * h, 0.5 * d]);
    m.add_box([-0.4 * w, 0.5 * h, -0.35 * d], [0.4 * w, h, 0.3 * d]);
    m.add_box([-0.03 * w, h, 0.05 * d], [0.03 * w, 1.0 * h, 0.25 * d]);
}

fn build_remote(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.7 * h, 0.5 * d]);
    for i in 0..5 {
        let z0 = -0.35 * d + i as f64 * 0.14 * d;
        m.add_box([-0.3 * w, 0.7 * h, z0], [0.3 * w, h, z0 + 0.08 * d]); // buttons
    }
}

impl CatalogEntry {
    /// The entry's mesh at its mean size, grounded.
    pub fn mesh(&self) -> Mesh {
        let mut m = Mesh::default();
        (self.builder)(&mut m, self.mean_m);
        m.grounded()
    }

    /// The COCO category, `None` for clutter.
    pub fn coco_category(&self) -> Option<Category> {
        self.category.and_then(|n| Category::from_name(n).ok())
    }

    fn size(&self) -> SizeDistribution {
        SizeDistribution {
            mean_m: self.mean_m,
            sd_m: self.sd_m,
            source: self.source.to_owned(),
        }
    }
}

/// The manifest of a furniture folder (`manifest.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Manifest format version ([`MANIFEST_VERSION`]).
    pub version: u32,
    /// One entry per mesh file.
    #[serde(rename = "mesh")]
    pub meshes: Vec<ManifestEntry>,
}

/// Current manifest version.
pub const MANIFEST_VERSION: u32 = 1;

/// One mesh file of a manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// File name relative to the manifest's folder, inside it (`..` and absolute paths are
    /// refused; a symbolic link placed in the folder may point anywhere).
    pub file: String,
    /// COCO category name or id; absent for clutter (placed and rendered, never ground truth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub category: Option<String>,
    /// Placement role (default: from the category's built-in entry, else `floor`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placement: Option<Placement>,
    /// Whether small objects may stand on it (default: from the built-in entry, else false).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<bool>,
    /// Units and up axis of the file (per-file override).
    #[serde(default, skip_serializing_if = "is_default_import")]
    pub import: ObjImport,
    /// Real-world size distribution (default: the built-in one of its category, else the
    /// mesh's own normalised size with a 5 % spread).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<SizeDistribution>,
}

fn is_default_import(i: &ObjImport) -> bool {
    *i == ObjImport::default()
}

/// One usable furniture model.
#[derive(Debug, Clone)]
pub struct FurnitureModel {
    /// Name (file stem).
    pub name: String,
    /// COCO category, `None` for clutter.
    pub category: Option<Category>,
    /// Placement role.
    pub placement: Placement,
    /// Whether small objects may stand on it.
    pub support: bool,
    /// The mesh, normalised and grounded.
    pub mesh: Arc<Mesh>,
    /// Real-world sizes.
    pub size: SizeDistribution,
}

/// A set of furniture models.
#[derive(Debug, Clone, Default)]
pub struct FurnitureLibrary {
    /// The models, in manifest (or sorted file-name) order.
    pub models: Vec<FurnitureModel>,
    /// A textured asset library ([`crate::assets`]): when set, rooms are typed rooms built
    /// from it ([`crate::layout`]) and `models` holds its models' furniture entries.
    pub assets: Option<Arc<crate::assets::AssetLibrary>>,
}

/// The shipped fixture folder, `fixtures/furniture/` of this repository.
pub fn fixture_dir() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/furniture"
    ))
}

/// Writes every catalogue mesh as `<stem>.obj` plus `manifest.toml` into `dir` (created if
/// needed). Returns the written paths. The output is deterministic.
pub fn write_fixtures(dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut written = Vec::new();
    let mut manifest = Manifest {
        version: MANIFEST_VERSION,
        meshes: Vec::new(),
    };
    for e in CATALOG {
        let file = format!("{}.obj", e.stem);
        let path = dir.join(&file);
        std::fs::write(&path, e.mesh().to_obj(e.stem)).map_err(io_err(&path))?;
        written.push(path);
        manifest.meshes.push(ManifestEntry {
            file,
            category: e.category.map(str::to_owned),
            placement: Some(e.placement),
            support: Some(e.support),
            import: ObjImport::default(),
            size: Some(e.size()),
        });
    }
    let path = dir.join("manifest.toml");
    let text = toml::to_string(&manifest).map_err(|e| SynthError::Manifest {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    let header = "# ardet-synth furniture: written by `ardet synth furniture --out <dir>`.\n\
                  # Sizes are [width (x), depth (z), height (y)] in metres, normal, truncated at ±2 sd.\n";
    std::fs::write(&path, format!("{header}{text}")).map_err(io_err(&path))?;
    written.push(path);
    Ok(written)
}

impl FurnitureLibrary {
    /// The shipped catalogue built in memory (the same geometry as the fixture files, without
    /// the OBJ round trip).
    pub fn builtin() -> Self {
        FurnitureLibrary {
            models: CATALOG
                .iter()
                .map(|e| FurnitureModel {
                    name: e.stem.to_owned(),
                    category: e.coco_category(),
                    placement: e.placement,
                    support: e.support,
                    mesh: Arc::new(e.mesh()),
                    size: e.size(),
                })
                .collect(),
            assets: None,
        }
    }

    /// Loads a folder of OBJ files through `tobj`. With a `manifest.toml`, exactly the files it
    /// lists; without, every `*.obj` (sorted by name) with its category from the file stem
    /// (`dining_table_2.obj` → "dining table": trailing digits dropped, `_` and `-` as spaces;
    /// a stem that is no COCO name is clutter).
    pub fn load_dir(dir: &Path) -> Result<Self> {
        let manifest_path = dir.join("manifest.toml");
        let manifest = if manifest_path.exists() {
            let text = ardet_core::limits::read_text_file(
                &manifest_path,
                ardet_core::limits::MAX_CONFIG_FILE_BYTES,
            )
            .map_err(io_err(&manifest_path))?;
            let m: Manifest = toml::from_str(&text).map_err(|e| SynthError::Manifest {
                path: manifest_path.clone(),
                reason: e.to_string(),
            })?;
            if m.version != MANIFEST_VERSION {
                return Err(SynthError::Manifest {
                    path: manifest_path,
                    reason: format!("version {} (supported: {MANIFEST_VERSION})", m.version),
                });
            }
            m
        } else {
            let mut files: Vec<String> = std::fs::read_dir(dir)
                .map_err(io_err(dir))?
                .filter_map(|e| e.ok())
                .filter_map(|e| e.file_name().into_string().ok())
                .filter(|n| n.to_ascii_lowercase().ends_with(".obj"))
                .collect();
            files.sort();
            Manifest {
                version: MANIFEST_VERSION,
                meshes: files
                    .into_iter()
                    .map(|file| ManifestEntry {
                        category: category_from_stem(&file).map(|c| c.name().to_owned()),
                        file,
                        placement: None,
                        support: None,
                        import: ObjImport::default(),
                        size: None,
                    })
                    .collect(),
            }
        };
        let mut models = Vec::with_capacity(manifest.meshes.len());
        for entry in &manifest.meshes {
            models.push(load_entry(dir, &manifest_path, entry)?);
        }
        if models.is_empty() {
            return Err(SynthError::Manifest {
                path: manifest_path,
                reason: format!("no OBJ files in {}", dir.display()),
            });
        }
        Ok(FurnitureLibrary {
            models,
            assets: None,
        })
    }

    /// A library of textured assets ([`crate::assets::AssetLibrary::load`]) for typed rooms.
    pub fn from_assets(assets: crate::assets::AssetLibrary) -> Self {
        FurnitureLibrary {
            models: assets.models.iter().map(|m| m.furniture.clone()).collect(),
            assets: Some(Arc::new(assets)),
        }
    }

    /// The distinct COCO categories in the library, sorted by COCO id.
    pub fn categories(&self) -> Vec<Category> {
        let mut c: Vec<Category> = self.models.iter().filter_map(|m| m.category).collect();
        c.sort_by_key(|c| c.coco_id());
        c.dedup();
        c
    }
}

fn load_entry(dir: &Path, manifest_path: &Path, entry: &ManifestEntry) -> Result<FurnitureModel> {
    // The manifest names files of its own folder only (fuzz regression
    // `manifest-absolute-path-dev-zero`: `file = "/dev/zero"` read without end).
    if let Some(why) = crate::session::unsafe_relative_path(&entry.file) {
        return Err(SynthError::Manifest {
            path: manifest_path.to_path_buf(),
            reason: format!(
                "file {:?}: {why} (a manifest names files inside its own folder)",
                entry.file
            ),
        });
    }
    let path = dir.join(&entry.file);
    let category = match &entry.category {
        None => None,
        Some(c) => Some(c.parse::<Category>().map_err(|e| SynthError::Manifest {
            path: manifest_path.to_path_buf(),
            reason: format!("{}: category {c:?}: {e}", entry.file),
        })?),
    };
    let builtin = category.and_then(|c| CATALOG.iter().find(|e| e.coco_category() == Some(c)));
    let mesh = Mesh::load_obj(&path, entry.import)?;
    let size = match (&entry.size, builtin) {
        (Some(s), _) => s.clone(),
        (None, Some(b)) => b.size(),
        (None, None) => {
            let s = mesh.size();
            let mean = [s[0], s[2], s[1]];
            SizeDistribution {
                mean_m: mean,
                sd_m: mean.map(|x| 0.05 * x),
                source: "the mesh's own normalised size, 5 % spread (no category size known)"
                    .into(),
            }
        }
    };
    for (axis, (m, sd)) in ["width", "depth", "height"]
        .iter()
        .zip(size.mean_m.iter().zip(size.sd_m.iter()))
    {
        if !(m.is_finite() && *m > 0.0 && sd.is_finite() && *sd >= 0.0 && 2.0 * sd < *m) {
            return Err(SynthError::Manifest {
                path: manifest_path.to_path_buf(),
                reason: format!(
                    "{}: size {axis}: mean {m} m, sd {sd} m (need mean > 2 sd ≥ 0)",
                    entry.file
                ),
            });
        }
    }
    Ok(FurnitureModel {
        name: Path::new(&entry.file)
            .file_stem()
            .map_or_else(|| entry.file.clone(), |s| s.to_string_lossy().into_owned()),
        category,
        placement: entry.placement.or(builtin.map(|b| b.placement)).unwrap_or(
            if size.mean_m[2] < 0.4 {
                Placement::OnSupport
            } else {
                Placement::Floor
            },
        ),
        support: entry
            .support
            .or(builtin.map(|b| b.support))
            .unwrap_or(false),
        mesh: Arc::new(mesh),
        size,
    })
}

/// The COCO category named by a file stem, if any (see [`FurnitureLibrary::load_dir`]).
pub fn category_from_stem(file: &str) -> Option<Category> {
    let stem = Path::new(file)
        .file_stem()?
        .to_string_lossy()
        .to_ascii_lowercase();
    let name: String = stem.replace(['_', '-'], " ");
    let name = name.trim_end_matches(|c: char| c.is_ascii_digit() || c == ' ');
    Category::from_name(name).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::UpAxis;

    #[test]
    fn catalogue_covers_twenty_coco_categories_with_sources() {
        let lib = FurnitureLibrary::builtin();
        assert!(lib.categories().len() >= 20, "{:?}", lib.categories());
        for e in CATALOG {
            assert!(
                e.category.is_none() || e.coco_category().is_some(),
                "{}",
                e.stem
            );
            assert!(e.source.len() > 20, "{}", e.stem);
            let s = e.mesh().size();
            // Mesh size matches the declared mean (x = width, y = height, z = depth).
            for (got, want) in [
                (s[0], e.mean_m[0]),
                (s[1], e.mean_m[2]),
                (s[2], e.mean_m[1]),
            ] {
                assert!(
                    (got - want).abs() < 0.08 * want + 0.035,
                    "{}: {s:?} vs {:?}",
                    e.stem,
                    e.mean_m
                );
            }
        }
    }

    #[test]
    fn chair_has_four_legs_seat_and_back() {
        let chair = CATALOG.iter().find(|e| e.stem == "chair").unwrap().mesh();
        // 4 legs + seat + back = 6 boxes of 12 triangles.
        assert_eq!(chair.n_triangles(), 6 * 12);
        // Below the seat, the footprint is four separate columns: the centre is empty.
        let seat_h = 0.5 * 0.86;
        let under_centre = chair
            .positions
            .iter()
            .any(|p| p.y < seat_h && p.x.abs() < 0.1 && p.z.abs() < 0.1);
        assert!(!under_centre);
    }

    #[test]
    fn category_from_file_names() {
        assert_eq!(
            category_from_stem("dining_table_2.obj"),
            Category::from_name("dining table").ok()
        );
        assert_eq!(
            category_from_stem("Chair.obj"),
            Category::from_name("chair").ok()
        );
        assert_eq!(
            category_from_stem("potted-plant.obj"),
            Category::from_name("potted plant").ok()
        );
        assert_eq!(category_from_stem("bookshelf.obj"), None);
    }

    #[test]
    fn shipped_fixtures_are_current_and_load_through_tobj() {
        let dir = fixture_dir();
        let lib = FurnitureLibrary::load_dir(&dir).unwrap();
        assert_eq!(lib.models.len(), CATALOG.len());
        let builtin = FurnitureLibrary::builtin();
        for (a, b) in lib.models.iter().zip(&builtin.models) {
            assert_eq!(a.category, b.category);
            assert_eq!(a.mesh.n_triangles(), b.mesh.n_triangles(), "{}", a.name);
            let (sa, sb) = (a.mesh.size(), b.mesh.size());
            for i in 0..3 {
                assert!((sa[i] - sb[i]).abs() < 2e-4, "{}: {sa:?} vs {sb:?}", a.name);
            }
        }
        // The committed files are what the generator writes now.
        let tmp = tempfile::tempdir().unwrap();
        for path in write_fixtures(tmp.path()).unwrap() {
            let name = path.file_name().unwrap();
            let committed = std::fs::read(dir.join(name)).unwrap();
            assert_eq!(
                std::fs::read(&path).unwrap(),
                committed,
                "{name:?} is stale: rerun `ardet synth furniture`"
            );
        }
        let total: u64 = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().metadata().unwrap().len())
            .sum();
        assert!(total < 1 << 20, "fixtures are {total} bytes");
    }

    #[test]
    fn folder_without_manifest_takes_categories_from_names() {
        let tmp = tempfile::tempdir().unwrap();
        let mut m = Mesh::default();
        m.add_box([0.0, 0.0, 0.0], [40.0, 80.0, 40.0]); // centimetres
        std::fs::write(tmp.path().join("chair_3.obj"), m.to_obj("c")).unwrap();
        std::fs::write(tmp.path().join("shelf.obj"), m.to_obj("s")).unwrap();
        let lib = FurnitureLibrary::load_dir(tmp.path()).unwrap();
        assert_eq!(lib.models[0].category, Category::from_name("chair").ok());
        assert_eq!(lib.models[1].category, None);
        assert!((lib.models[1].mesh.size()[1] - 0.8).abs() < 1e-9);
        assert_eq!(lib.models[1].size.mean_m, [0.4, 0.4, 0.8]);
    }

    #[test]
    fn bad_manifest_is_refused_with_the_file() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(
            tmp.path().join("manifest.toml"),
            "version = 1\n[[mesh]]\nfile = \"x.obj\"\ncategory = \"spaceship\"\n",
        )
        .unwrap();
        let e = FurnitureLibrary::load_dir(tmp.path())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("manifest.toml") && e.contains("spaceship"),
            "{e}"
        );
    }

    fn shared_obj_dir() -> PathBuf {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/obj"))
    }

    /// The per-file settings of `../shared/obj/` (from its README and a look at the extents):
    /// file, category (None = clutter), up axis.
    const SHARED: &[(&str, Option<&str>, UpAxis)] = &[
        ("polyhaven_cc0/sofa_03.obj", Some("couch"), UpAxis::Y),
        (
            "polyhaven_cc0/wooden_table_02.obj",
            Some("dining table"),
            UpAxis::Y,
        ),
        (
            "polyhaven_cc0/painted_wooden_stool.obj",
            Some("chair"),
            UpAxis::Y,
        ),
        ("polyhaven_cc0/tea_set_01.obj", None, UpAxis::Y),
        ("polyhaven_cc0/painted_wooden_cabinet.obj", None, UpAxis::Y),
        (
            "polyhaven_cc0/painted_wooden_cabinet_02.obj",
            None,
            UpAxis::Y,
        ),
        ("polyhaven_cc0/wooden_bookshelf_worn.obj", None, UpAxis::Y),
        (
            "ycb_ccby/006_mustard_bottle_textured.obj",
            Some("bottle"),
            UpAxis::Z,
        ),
        ("tri_bsd3/evo_bowl_col.obj", Some("bowl"), UpAxis::Z),
        ("pybullet_zlib/mug.obj", Some("cup"), UpAxis::Z),
    ];

    #[test]
    fn every_shared_real_world_obj_loads_or_is_refused_with_a_reason() {
        let dir = shared_obj_dir();
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .flat_map(|d| std::fs::read_dir(d.unwrap().path()).into_iter().flatten())
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "obj"))
            .collect();
        files.sort();
        assert_eq!(files.len(), SHARED.len(), "{files:?}");
        let mut report = Vec::new();
        for path in &files {
            let rel = path
                .strip_prefix(&dir)
                .unwrap()
                .to_string_lossy()
                .into_owned();
            let (_, _, up) = SHARED
                .iter()
                .find(|(f, _, _)| *f == rel)
                .unwrap_or_else(|| panic!("{rel} has no settings"));
            match Mesh::load_obj(
                path,
                ObjImport {
                    units: crate::mesh::Units::Auto,
                    up: *up,
                },
            ) {
                Ok(m) => {
                    let s = m.size();
                    // Normalised: grounded, +Y up, metres (every file is an indoor object < 3 m).
                    assert!(m.bounds().unwrap().0.y.abs() < 1e-9);
                    assert!(s.iter().all(|x| *x > 0.01 && *x < 3.0), "{rel}: {s:?}");
                    report.push(format!(
                        "loads   {rel}: {} triangles, {:.3} x {:.3} x {:.3} m",
                        m.n_triangles(),
                        s[0],
                        s[1],
                        s[2]
                    ));
                }
                Err(e) => report.push(format!("refused {rel}: {e}")),
            }
        }
        println!("{}", report.join("\n"));
        // The up-axis overrides put the tall side up: the bottle stands, the mug's handle is horizontal.
        let bottle = Mesh::load_obj(
            &dir.join("ycb_ccby/006_mustard_bottle_textured.obj"),
            ObjImport {
                up: UpAxis::Z,
                ..ObjImport::default()
            },
        )
        .unwrap();
        assert!(bottle.size()[1] > 0.18, "{:?}", bottle.size());
        let sofa =
            Mesh::load_obj(&dir.join("polyhaven_cc0/sofa_03.obj"), ObjImport::default()).unwrap();
        assert!((sofa.size()[0] - 2.73).abs() < 0.01);
        assert!(report.iter().all(|l| l.starts_with("loads")), "{report:?}");
    }

    #[test]
    fn shared_real_world_objs_furnish_a_room_through_a_manifest() {
        let dir = shared_obj_dir();
        let tmp = tempfile::tempdir().unwrap();
        let mut manifest = Manifest {
            version: MANIFEST_VERSION,
            meshes: Vec::new(),
        };
        for (file, cat, up) in SHARED {
            // A manifest names files of its own folder: link the shared meshes in.
            let link = tmp.path().join(file);
            std::fs::create_dir_all(link.parent().unwrap()).unwrap();
            std::os::unix::fs::symlink(dir.join(file), link).unwrap();
            manifest.meshes.push(ManifestEntry {
                file: (*file).to_owned(),
                category: cat.map(str::to_owned),
                placement: None,
                support: None,
                import: ObjImport {
                    units: crate::mesh::Units::Metres,
                    up: *up,
                },
                size: None,
            });
        }
        std::fs::write(
            tmp.path().join("manifest.toml"),
            toml::to_string(&manifest).unwrap(),
        )
        .unwrap();
        let lib = FurnitureLibrary::load_dir(tmp.path()).unwrap();
        assert_eq!(lib.models.len(), SHARED.len());
        // Unknown-category meshes keep their own size; known ones use the category's sizes.
        let shelf = lib
            .models
            .iter()
            .find(|m| m.name == "wooden_bookshelf_worn")
            .unwrap();
        assert!(
            (shelf.size.mean_m[2] - 2.063).abs() < 0.01,
            "{:?}",
            shelf.size.mean_m
        );
        let room =
            crate::room::Room::generate(4, &lib, &crate::room::RoomConfig::default()).unwrap();
        assert!(room.objects.len() >= 3);
    }
}
