//! The shipped catalogue as data: one [`CatalogEntry`] per category of the fixture set, in
//! fixture order, each naming its size distribution, placement role, the source of its
//! numbers and the procedural builder ([`super::builders`]) of its mesh.

use ardet_core::Category;

use super::builders;
use super::{Placement, SizeDistribution};
use crate::mesh::Mesh;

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
    /// Mean `[width (x), depth (z), height (y)]`, metres (also the size [`CatalogEntry::mesh`]
    /// builds the mesh at).
    pub mean_m: [f64; 3],
    /// Standard deviation `[width (x), depth (z), height (y)]`, metres (sizes are normal,
    /// truncated at ±2 sd).
    pub sd_m: [f64; 3],
    /// Source or rationale of the size numbers.
    pub source: &'static str,
    /// Writes the mesh at a size `[width, depth, height]` (metres) in the object frame.
    builder: fn(&mut Mesh, [f64; 3]),
}

/// The shipped catalogue (order = fixture order).
pub const CATALOG: &[CatalogEntry] = &[
    CatalogEntry {
        stem: "chair",
        category: Some("chair"),
        placement: Placement::Floor,
        support: false,
        mean_m: [0.46, 0.50, 0.86],
        sd_m: [0.04, 0.04, 0.06],
        source: "Neufert (Architects' Data): dining chairs 0.40–0.50 m wide, seat 0.43–0.48 m high, overall 0.80–0.95 m",
        builder: builders::build_chair,
    },
    CatalogEntry {
        stem: "couch",
        category: Some("couch"),
        placement: Placement::Wall,
        support: false,
        mean_m: [1.95, 0.90, 0.84],
        sd_m: [0.30, 0.07, 0.05],
        source: "IKEA 2–3 seat sofas (KLIPPAN, EKTORP, KIVIK): 1.8–2.3 m wide, 0.85–0.95 m deep, 0.8–0.9 m high",
        builder: builders::build_couch,
    },
    CatalogEntry {
        stem: "bed",
        category: Some("bed"),
        placement: Placement::Wall,
        support: false,
        mean_m: [1.45, 2.05, 0.95],
        sd_m: [0.30, 0.05, 0.10],
        source: "EU mattress widths 0.9/1.4/1.6/1.8 m, length 2.0 m; headboard 0.8–1.1 m",
        builder: builders::build_bed,
    },
    CatalogEntry {
        stem: "dining_table",
        category: Some("dining table"),
        placement: Placement::Floor,
        support: true,
        mean_m: [1.40, 0.85, 0.75],
        sd_m: [0.25, 0.08, 0.02],
        source: "Neufert: table height 0.72–0.76 m; 4–6 seat tables 1.2–1.8 x 0.8–0.9 m",
        builder: builders::build_table,
    },
    CatalogEntry {
        stem: "toilet",
        category: Some("toilet"),
        placement: Placement::Wall,
        support: false,
        mean_m: [0.38, 0.66, 0.78],
        sd_m: [0.02, 0.04, 0.04],
        source: "EN 997 close-coupled WC pans: 0.36–0.40 m wide, 0.60–0.70 m projection, cistern top 0.75–0.85 m",
        builder: builders::build_toilet,
    },
    CatalogEntry {
        stem: "tv",
        category: Some("tv"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [1.00, 0.22, 0.64],
        sd_m: [0.18, 0.03, 0.10],
        source: "40–55 inch 16:9 TVs on their stand: 0.90–1.23 m wide, 0.55–0.78 m high",
        builder: builders::build_tv,
    },
    CatalogEntry {
        stem: "laptop",
        category: Some("laptop"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.33, 0.23, 0.22],
        sd_m: [0.03, 0.02, 0.02],
        source: "13–15.6 inch laptops opened at ~100°: 0.30–0.36 x 0.21–0.25 m",
        builder: builders::build_laptop,
    },
    CatalogEntry {
        stem: "refrigerator",
        category: Some("refrigerator"),
        placement: Placement::Wall,
        support: false,
        mean_m: [0.60, 0.66, 1.80],
        sd_m: [0.05, 0.03, 0.12],
        source: "EU free-standing fridge-freezers: 0.55–0.70 m wide (60 cm module), 1.7–2.0 m high",
        builder: builders::build_fridge,
    },
    CatalogEntry {
        stem: "oven",
        category: Some("oven"),
        placement: Placement::Wall,
        support: false,
        mean_m: [0.60, 0.60, 0.88],
        sd_m: [0.04, 0.02, 0.02],
        source: "EN 1116 kitchen module 60 cm; free-standing cookers 0.85–0.90 m (worktop height)",
        builder: builders::build_oven,
    },
    CatalogEntry {
        stem: "microwave",
        category: Some("microwave"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.48, 0.36, 0.28],
        sd_m: [0.03, 0.03, 0.02],
        source: "20–25 L countertop microwaves: 0.44–0.52 x 0.33–0.40 x 0.26–0.30 m",
        builder: builders::build_microwave,
    },
    CatalogEntry {
        stem: "sink",
        category: Some("sink"),
        placement: Placement::Wall,
        support: false,
        mean_m: [0.62, 0.47, 0.86],
        sd_m: [0.06, 0.03, 0.02],
        source: "Bathroom vanity units: 0.5–0.8 m wide, 0.45–0.50 m deep, basin rim 0.85 m (EN 14688 guidance)",
        builder: builders::build_sink,
    },
    CatalogEntry {
        stem: "potted_plant",
        category: Some("potted plant"),
        placement: Placement::Floor,
        support: false,
        mean_m: [0.45, 0.45, 0.85],
        sd_m: [0.10, 0.10, 0.25],
        source: "Indoor floor plants (ficus, monstera) in 25–35 cm pots: 0.5–1.2 m tall",
        builder: builders::build_plant,
    },
    CatalogEntry {
        stem: "suitcase",
        category: Some("suitcase"),
        placement: Placement::Floor,
        support: false,
        mean_m: [0.44, 0.26, 0.66],
        sd_m: [0.04, 0.03, 0.08],
        source: "IATA cabin (0.55 x 0.40 x 0.20 m) to medium check-in (0.68 x 0.45 x 0.27 m) cases",
        builder: builders::build_suitcase,
    },
    CatalogEntry {
        stem: "cup",
        category: Some("cup"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.085, 0.085, 0.095],
        sd_m: [0.008, 0.008, 0.01],
        source: "Standard mugs: 8–9 cm diameter, 9–10 cm high (~0.3 L)",
        builder: builders::build_cup,
    },
    CatalogEntry {
        stem: "bottle",
        category: Some("bottle"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.075, 0.075, 0.27],
        sd_m: [0.008, 0.008, 0.04],
        source: "0.5–1.0 L water and wine bottles: 6.5–8.5 cm diameter, 20–32 cm high",
        builder: builders::build_bottle,
    },
    CatalogEntry {
        stem: "book",
        category: Some("book"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.16, 0.24, 0.03],
        sd_m: [0.02, 0.03, 0.01],
        source: "Trade paperbacks and hardcovers lying flat: 13–19 x 20–28 cm, 1.5–5 cm thick",
        builder: builders::build_book,
    },
    CatalogEntry {
        stem: "clock",
        category: Some("clock"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.22, 0.08, 0.24],
        sd_m: [0.04, 0.01, 0.04],
        source: "Mantel and table clocks: 15–30 cm faces",
        builder: builders::build_clock,
    },
    CatalogEntry {
        stem: "vase",
        category: Some("vase"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.14, 0.14, 0.28],
        sd_m: [0.03, 0.03, 0.06],
        source: "Table vases: 10–20 cm wide, 20–40 cm high",
        builder: builders::build_vase,
    },
    CatalogEntry {
        stem: "bowl",
        category: Some("bowl"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.17, 0.17, 0.07],
        sd_m: [0.03, 0.03, 0.01],
        source: "Cereal to serving bowls: 14–22 cm diameter, 5–9 cm high",
        builder: builders::build_bowl,
    },
    CatalogEntry {
        stem: "keyboard",
        category: Some("keyboard"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.44, 0.14, 0.03],
        sd_m: [0.02, 0.01, 0.005],
        source: "Full-size 104-key keyboards: 0.43–0.46 x 0.12–0.15 m, 2–4 cm high",
        builder: builders::build_keyboard,
    },
    CatalogEntry {
        stem: "mouse",
        category: Some("mouse"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.065, 0.115, 0.038],
        sd_m: [0.005, 0.008, 0.004],
        source: "Desktop mice: 6–7 x 11–12.5 cm, 3.5–4.2 cm high",
        builder: builders::build_mouse,
    },
    CatalogEntry {
        stem: "remote",
        category: Some("remote"),
        placement: Placement::OnSupport,
        support: false,
        mean_m: [0.05, 0.18, 0.022],
        sd_m: [0.005, 0.02, 0.004],
        source: "TV remote controls: 4–6 x 15–21 cm, ~2 cm thick",
        builder: builders::build_remote,
    },
    CatalogEntry {
        stem: "counter",
        category: None,
        placement: Placement::Wall,
        support: true,
        mean_m: [1.20, 0.50, 0.88],
        sd_m: [0.25, 0.05, 0.03],
        source: "Kitchen and sideboard counters: 60 cm modules, 0.85–0.90 m worktop height (EN 1116); clutter, not a COCO category",
        builder: builders::build_counter,
    },
];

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

    /// The entry's size distribution, owned.
    pub(super) fn size(&self) -> SizeDistribution {
        SizeDistribution {
            mean_m: self.mean_m,
            sd_m: self.sd_m,
            source: self.source.to_owned(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::furniture::FurnitureLibrary;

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
}
