//! The paper's published numbers (Li et al., "Object Detection in the Context of Mobile
//! Augmented Reality", ISMAR 2020, section 4.2 "Results").

use serde::Serialize;

/// One configuration's row of the paper's Tables 1 and 2, in percent as printed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperRow {
    /// The configuration, as the paper names it (`SSD`, `OC+SSD`, ..., `ALL`).
    pub name: &'static str,
    /// Table 1 ("AP Metrics"): AP, AP50, AP75, APs, APm, APl (%).
    pub table1: [f64; 6],
    /// Table 2 ("AR Metrics"): AR10, ARs, ARm, ARl (%).
    pub table2: [f64; 4],
}

/// Tables 1 (`tab:apresults`, "AP Metrics") and 2 (`tab:arresults`, "AR Metrics") of the
/// paper, copied digit for digit from its LaTeX source. SSD is SSD MobileNet V1 (COCO) on the
/// original images; OC = orientation correction, SF = scale-based filtering, OSM = online
/// semantic map, ALL = OSM+SF+OC+SSD. The paper's data set: ~2,000 images, 20 categories,
/// 3,384 instances from 12 room-scale ARCore sessions.
pub const PAPER_ROWS: [PaperRow; 5] = [
    PaperRow {
        name: "SSD",
        table1: [8.0, 10.3, 7.4, 0.28, 5.6, 14.7],
        table2: [24.0, 0.1, 6.3, 17.6],
    },
    PaperRow {
        name: "OC+SSD",
        table1: [10.7, 13.8, 10.0, 0.75, 11.0, 17.6],
        table2: [30.0, 0.5, 11.1, 18.3],
    },
    PaperRow {
        name: "SF+OC+SSD",
        table1: [14.6, 18.9, 13.5, 0.60, 14.6, 19.1],
        table2: [24.6, 0.0, 9.6, 15.0],
    },
    PaperRow {
        name: "OSM+OC+SSD",
        table1: [11.3, 14.7, 10.6, 0.63, 12.8, 20.3],
        table2: [26.0, 0.4, 9.6, 16.0],
    },
    PaperRow {
        name: "ALL",
        table1: [20.4, 26.3, 18.9, 0.78, 19.0, 26.0],
        table2: [20.0, 0.0, 7.4, 12.5],
    },
];

/// The paper's rows ([`PAPER_ROWS`]).
pub fn paper_rows() -> &'static [PaperRow] {
    &PAPER_ROWS
}
