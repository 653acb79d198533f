//! The paper's pipeline: orientation correction (§3.1), scale-based filtering (§3.2), the
//! online semantic map (§3.3) and the final score (§3.4), each switchable for the ablation rows
//! of the paper's Tables 1 and 2 (SSD, OC+SSD, SF+OC+SSD, OSM+OC+SSD, ALL, and SF+SSD, OSM+SSD).
//!
//! Switching a stage off makes it contribute 1.0, as spec §4 says, with one subtlety: the map
//! needs each detection's `loc`, which the scale filter measures, so with SF off and OSM on the
//! filter still measures geometry but never penalises (`apply_penalty = false`).

use ardet_core::{Detector, Pipeline};
use ardet_fuse::PaperFuser;
use ardet_map::{MapConfig, OnlineSemanticMap};
use ardet_objects::{ObjectConfig, ObjectTracker};
use ardet_orient::{GravityOrientation, OrientConfig};
use ardet_scale::{PaperScaleFilter, ScaleDb, ScaleFilterConfig};

/// Which of the paper's modules run. The names follow the paper's table rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Modules {
    /// OC: orientation correction.
    pub orientation: bool,
    /// SF: scale-based filtering.
    pub scale_filter: bool,
    /// OSM: the online semantic map.
    pub semantic_map: bool,
}

impl Modules {
    /// ALL = OSM+SF+OC+SSD.
    pub const ALL: Modules = Modules {
        orientation: true,
        scale_filter: true,
        semantic_map: true,
    };
    /// SSD: the raw detector.
    pub const NONE: Modules = Modules {
        orientation: false,
        scale_filter: false,
        semantic_map: false,
    };

    /// The paper's row name, e.g. `SF+OC+SSD`; `ALL` when every module runs.
    pub fn row_name(&self) -> String {
        if *self == Self::ALL {
            return "ALL".into();
        }
        let mut parts = Vec::new();
        if self.semantic_map {
            parts.push("OSM");
        }
        if self.scale_filter {
            parts.push("SF");
        }
        if self.orientation {
            parts.push("OC");
        }
        parts.push("SSD");
        parts.join("+")
    }

    /// The rows of the paper's tables (SSD, OC+SSD, SF+OC+SSD, OSM+OC+SSD, ALL) followed by the
    /// two rows the paper does not report (SF+SSD, OSM+SSD).
    pub fn ablation_rows() -> [Modules; 7] {
        let m = |orientation, scale_filter, semantic_map| Modules {
            orientation,
            scale_filter,
            semantic_map,
        };
        [
            m(false, false, false),
            m(true, false, false),
            m(true, true, false),
            m(true, false, true),
            m(true, true, true),
            m(false, true, false),
            m(false, false, true),
        ]
    }
}

impl Default for Modules {
    fn default() -> Self {
        Self::ALL
    }
}

/// Everything the paper preset needs, with the spec's defaults.
#[derive(Debug, Clone)]
pub struct PaperConfig {
    /// Which modules run.
    pub modules: Modules,
    /// Orientation stage settings (canvas policy, undefined-roll threshold).
    pub orientation: OrientConfig,
    /// The per-category scale database (shipped default: all 80 COCO categories).
    pub scale_db: ScaleDb,
    /// Scale filter settings. `apply_penalty` must stay `true`: whether the penalty applies
    /// is `modules.scale_filter` (with SF off and OSM on the filter measures geometry for
    /// the map and judges nothing); `false` here is refused ([`PaperError::Conflict`]).
    pub scale_filter: ScaleFilterConfig,
    /// Map settings. Its `scales` table comes from `scale_db`; a table that is neither the
    /// default nor `scale_db`'s is refused ([`PaperError::Conflict`]).
    pub map: MapConfig,
}

impl Default for PaperConfig {
    fn default() -> Self {
        PaperConfig {
            modules: Modules::ALL,
            orientation: OrientConfig::default(),
            scale_db: ScaleDb::shipped(),
            scale_filter: ScaleFilterConfig::default(),
            map: MapConfig::default(),
        }
    }
}

/// Errors building the paper preset.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PaperError {
    /// The scale filter configuration is invalid.
    #[error("scale filter configuration: {source}")]
    ScaleFilter {
        /// The cause.
        #[source]
        source: ardet_scale::ScaleError,
    },
    /// A config field contradicts the field that decides it.
    #[error("paper config {field}: {reason}")]
    Conflict {
        /// The field, e.g. `scale_filter.apply_penalty`.
        field: &'static str,
        /// Which field decides it instead.
        reason: &'static str,
    },
    /// The map configuration is invalid.
    #[error("semantic map configuration: {source}")]
    Map {
        /// The cause.
        #[source]
        source: ardet_map::MapError,
    },
    /// The object stage configuration is invalid.
    #[error("object stage configuration: {source}")]
    Objects {
        /// The cause.
        #[source]
        source: ardet_objects::ObjectError,
    },
}

/// The paper's pipeline over any detector `D`.
///
/// A module switched off is `None`, which behaves as the stage's `()` no-op (`Option<T>`'s
/// stage impls in `ardet-core`): identity orientation, `p_scale = 1`, `p_map = 1`.
pub type PaperPipeline<D> = Pipeline<
    Option<GravityOrientation>,
    D,
    Option<PaperScaleFilter>,
    Option<OnlineSemanticMap>,
    PaperFuser,
>;

/// The paper's pipeline followed by the object stage (spec §5.5): persistent 3D objects.
pub type ObjectPipeline<D> = Pipeline<
    Option<GravityOrientation>,
    D,
    Option<PaperScaleFilter>,
    Option<OnlineSemanticMap>,
    PaperFuser,
    ObjectTracker,
>;

/// [`paper_pipeline`] followed by an [`ObjectTracker`] with `objects` (its `scales` come from
/// `config.scale_db`, like the map's; a table that is neither empty nor `scale_db`'s is
/// refused). With `objects.rescore` off, every factor and `p` equal the paper pipeline's;
/// only `object` is set.
pub fn paper_pipeline_with_objects<D: Detector>(
    detector: D,
    config: PaperConfig,
    objects: ObjectConfig,
) -> Result<ObjectPipeline<D>, PaperError> {
    if !objects.scales.is_empty() && &objects.scales != config.scale_db.table() {
        return Err(PaperError::Conflict {
            field: "objects.scales",
            reason: "the object stage's maxScale comes from scale_db; set scale_db instead",
        });
    }
    let objects = ObjectConfig {
        scales: config.scale_db.table().clone(),
        ..objects
    };
    let tracker = ObjectTracker::new(objects).map_err(|source| PaperError::Objects { source })?;
    Ok(paper_pipeline(detector, config)?.with_objects(tracker))
}

/// Builds the paper's pipeline around `detector` (see [`PaperPipeline`]).
pub fn paper_pipeline<D: Detector>(
    detector: D,
    config: PaperConfig,
) -> Result<PaperPipeline<D>, PaperError> {
    let modules = config.modules;
    // Two fields of the config are decided by other fields; a value that contradicts them is
    // refused rather than silently replaced.
    if !config.scale_filter.apply_penalty {
        return Err(PaperError::Conflict {
            field: "scale_filter.apply_penalty",
            reason: "the penalty follows modules.scale_filter (with the filter off and the map \
                     on, geometry is measured and no penalty applied); leave it true",
        });
    }
    if config.map.scales != MapConfig::default().scales
        && &config.map.scales != config.scale_db.table()
    {
        return Err(PaperError::Conflict {
            field: "map.scales",
            reason: "the map's minScale/maxScale come from scale_db; set scale_db instead",
        });
    }
    let orientation = modules
        .orientation
        .then(|| GravityOrientation::new(config.orientation));
    let scale_config = ScaleFilterConfig {
        apply_penalty: modules.scale_filter,
        ..config.scale_filter
    };
    let map_config = MapConfig {
        scales: config.scale_db.table().clone(),
        ..config.map
    };
    let scale_filter = PaperScaleFilter::new(config.scale_db, scale_config)
        .map_err(|source| PaperError::ScaleFilter { source })?;
    // Geometry is measured whenever the filter or the map needs it.
    let scale_filter = (modules.scale_filter || modules.semantic_map).then_some(scale_filter);
    let map = OnlineSemanticMap::new(map_config).map_err(|source| PaperError::Map { source })?;
    let map = modules.semantic_map.then_some(map);
    Ok(Pipeline::from_stages(
        orientation,
        detector,
        scale_filter,
        map,
        PaperFuser,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ardet_core::nalgebra::{Isometry3, Point3, Vector3};
    use ardet_core::{
        ArFrame, BBox, Category, DetectContext, Detection, Gravity, Intrinsics, Result,
    };

    #[test]
    fn contradicting_config_fields_are_refused_not_overridden() {
        let mut config = PaperConfig::default();
        config.scale_filter.apply_penalty = false;
        let e = paper_pipeline((), config).err().map(|e| e.to_string());
        assert!(
            e.as_deref()
                .is_some_and(|e| e.contains("scale_filter.apply_penalty")),
            "{e:?}"
        );
        let mut config = PaperConfig::default();
        let mut table = ardet_core::ScaleTable::new();
        let chair = Category::from_name("chair").expect("COCO");
        table.insert(
            chair,
            ardet_core::ScaleRange::new([0.1, 0.2], [0.1, 0.2]).expect("valid"),
        );
        config.map.scales = table;
        let e = paper_pipeline((), config).err().map(|e| e.to_string());
        assert!(
            e.as_deref().is_some_and(|e| e.contains("map.scales")),
            "{e:?}"
        );
        // The scale database's own table is what the preset uses anyway: accepted.
        let mut config = PaperConfig::default();
        config.map.scales = config.scale_db.table().clone();
        assert!(paper_pipeline((), config).is_ok());
        // Modules off are `None`, their stages' no-ops.
        let p = paper_pipeline(
            (),
            PaperConfig {
                modules: Modules::NONE,
                ..PaperConfig::default()
            },
        )
        .expect("valid");
        assert!(p.orientation.is_none() && p.scale_filter.is_none() && p.map.is_none());
    }

    #[test]
    fn row_names_follow_the_paper() {
        let names: Vec<String> = Modules::ablation_rows()
            .iter()
            .map(Modules::row_name)
            .collect();
        assert_eq!(
            names,
            [
                "SSD",
                "OC+SSD",
                "SF+OC+SSD",
                "OSM+OC+SSD",
                "ALL",
                "SF+SSD",
                "OSM+SSD"
            ]
        );
    }

    /// A "book" the size of a wardrobe: 1.2 m x 1.6 m at 2.5 m.
    struct GiantBook;
    impl Detector for GiantBook {
        fn detect(&mut self, _: &DetectContext<'_, '_>, out: &mut Vec<Detection>) -> Result<()> {
            out.push(Detection {
                bbox: BBox::new(200.0, 80.0, 440.0, 400.0)?,
                label: Category::from_name("book")?,
                p_l: 0.8,
            });
            Ok(())
        }
    }

    fn run(modules: Modules) -> ardet_core::FusedDetection {
        let points: Vec<Point3<f64>> = (0..49)
            .map(|i| {
                Point3::new(
                    -0.5 + 1.0 * (i % 7) as f64 / 6.0,
                    -0.6 + 1.2 * (i / 7) as f64 / 6.0,
                    2.5,
                )
            })
            .collect();
        let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).unwrap();
        let frame = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(Vector3::y()))
            .with_points(&points);
        let mut pipeline = paper_pipeline(
            GiantBook,
            PaperConfig {
                modules,
                ..PaperConfig::default()
            },
        )
        .unwrap();
        pipeline.run(&frame).unwrap().detections[0]
    }

    #[test]
    fn each_switch_contributes_one_when_off() {
        let raw = run(Modules::NONE);
        assert_eq!((raw.p_scale, raw.p_map, raw.p), (1.0, 1.0, 0.8));
        assert!(
            raw.geometry.is_none(),
            "nothing needs geometry in the raw row"
        );

        let sf = run(Modules {
            scale_filter: true,
            ..Modules::NONE
        });
        assert_eq!(sf.p_scale, 0.5, "a 1.2 m x 1.6 m book is implausible");
        assert_eq!(sf.p_map, 1.0);

        let osm = run(Modules {
            semantic_map: true,
            ..Modules::NONE
        });
        assert_eq!(osm.p_scale, 1.0, "SF off never penalises");
        assert!(osm.geometry.is_some(), "but the map still gets loc");
        // First sighting, empty map: v_diff = 180, s_diff = ∞ so w_v = w_s = 1 and
        // E_in = (1 + 1)/2 · 0.8; the new superpoint holds {book: E_in} (no reward: S_in was
        // empty), so E_l = 0.8, E_o = 0 and p_map = 1/(1 + e^(0 − 0.8)).
        assert!(
            (osm.p_map - 1.0 / (1.0 + (-0.8f64).exp())).abs() < 1e-12,
            "{}",
            osm.p_map
        );
    }
}
