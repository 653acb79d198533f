//! [`OnlineSemanticMap`]: Alg. 1 of the paper, step by step as spec §5.3 fixes it.

use std::cmp::Ordering;

use ardet_core::{Category, Error, MapContext, MapObservation, ScaleRange, SemanticMap, StageKind};
use nalgebra::{Point3, Vector3};

use crate::config::MapConfig;
use crate::equations::{
    angle_rad, incoming_score, map_probability, scale_index, scale_weight, score_increment,
    view_weight,
};
use crate::error::MapError;
use crate::grid::Grid;
use crate::small::SmallList;

/// One superpoint: `(loc, list_score, list_view, list_scale)` of paper §3.3.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Superpoint {
    /// `loc`, world frame; fixed once created.
    pub(crate) loc: Point3<f64>,
    /// `list_score`: `(label, E_l^sp)` sorted by category index, one entry per label seen.
    pub(crate) scores: SmallList<(Category, f64), 2>,
    /// `list_view`: unit view directions from camera to object.
    pub(crate) views: SmallList<Vector3<f64>, 2>,
    /// `list_scale`: integer scales `s = round(log2 d)`.
    pub(crate) scales: SmallList<i32, 3>,
}

impl Superpoint {
    /// `score_l += increment`, inserting `l` at 0 first if unseen (Eq. 7).
    fn add_score(&mut self, label: Category, increment: f64) {
        match self
            .scores
            .as_slice()
            .binary_search_by_key(&label.index(), |(c, _)| c.index())
        {
            Ok(i) => self.scores.as_mut_slice()[i].1 += increment,
            // Unseen labels start at 0.
            Err(i) => self.scores.insert(i, (label, 0.0 + increment)),
        }
    }

    /// `(E_l, E_o)` of this superpoint: its score of `label` (0 if unseen) and its best score of
    /// any other label (0 if none).
    fn label_and_other_best(&self, label: Category) -> (f64, f64) {
        let mut e_l = 0.0_f64;
        let mut e_o = 0.0_f64;
        for &(c, s) in self.scores.as_slice() {
            if c == label {
                e_l = e_l.max(s);
            } else {
                e_o = e_o.max(s);
            }
        }
        (e_l, e_o)
    }

    /// The best-scoring label; ties go to the lowest category index.
    fn top(&self) -> (Category, f64) {
        let scores = self.scores.as_slice();
        let mut best = scores[0];
        for &(c, s) in &scores[1..] {
            if s > best.1 {
                best = (c, s);
            }
        }
        best
    }
}

/// A read-only view of one superpoint, for drawing (paper Fig. 8: one sphere per superpoint,
/// coloured by its top label, saturation from the score, radius `minScale`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SuperpointView<'a> {
    /// Index in creation order (stable for the life of the map and across save/load).
    pub index: usize,
    /// `loc`, world frame.
    pub loc: Point3<f64>,
    /// The label with the highest score (ties: lowest category index).
    pub top_label: Category,
    /// Its score `E_l^sp`.
    pub top_score: f64,
    /// Every `(label, E_l^sp)`, sorted by category index; never empty.
    pub scores: &'a [(Category, f64)],
    /// `list_view`: unit view directions, in the order they were added; never empty.
    pub views: &'a [Vector3<f64>],
    /// `list_scale`: integer scales, in the order they were added; never empty.
    pub scales: &'a [i32],
}

impl<'a> SuperpointView<'a> {
    fn new(index: usize, sp: &'a Superpoint) -> Self {
        let (top_label, top_score) = sp.top();
        SuperpointView {
            index,
            loc: sp.loc,
            top_label,
            top_score,
            scores: sp.scores.as_slice(),
            views: sp.views.as_slice(),
            scales: sp.scales.as_slice(),
        }
    }
}

/// The online semantic map of paper §3.3 (Alg. 1), as spec §5.3 specifies it.
///
/// Per frame ([`OnlineSemanticMap::observe_frame`], or the [`SemanticMap`] trait), the
/// observations with geometry are processed in descending `p_l` (ties keep input order), each
/// one fully — `S_in`, `E_in`, superpoint updates, a possible new superpoint, then its `p_map` —
/// before the next, so a detection's `p_map` sees the detections of the same frame processed
/// before it. Observations without geometry get `no_geometry_p_map` and leave the map alone.
///
/// Choices where the paper is silent:
/// - `d` and `v_in` are computed from `loc` and the frame's camera centre (`d = ‖loc − c‖`, as
///   in §5.2); [`ardet_core::Geometry::distance_m`] and `size_m` are not used.
/// - A frame is validated in full before anything changes: on error (a label missing from the
///   scale table, non-finite `loc` or camera centre, `p_l ∉ [0, 1]`, `loc = c`) the map is
///   unchanged and no `p_map` is pushed.
/// - The label check covers every observation, with geometry or not (spec §5.2: a category
///   the database lacks is an error).
/// - `p_map` never reaches 1 ([`crate::equations::map_probability`]).
#[derive(Debug, Clone)]
pub struct OnlineSemanticMap {
    config: MapConfig,
    superpoints: Vec<Superpoint>,
    grid: Grid,
    /// Scratch: processing order of the current frame.
    order: Vec<usize>,
    /// Scratch: `S_in` as `(index, D)`, sorted by index.
    s_in: Vec<(usize, f64)>,
}

impl PartialEq for OnlineSemanticMap {
    /// Same configuration and same superpoints in the same order (the grid and scratch buffers
    /// follow from them).
    fn eq(&self, other: &Self) -> bool {
        self.config == other.config && self.superpoints == other.superpoints
    }
}

impl OnlineSemanticMap {
    /// An empty map; fails on a configuration out of its domain.
    pub fn new(config: MapConfig) -> Result<Self, MapError> {
        config.validate()?;
        Ok(Self::from_parts(config, Vec::new()))
    }

    /// A map holding `superpoints` (already validated), with its grid built.
    pub(crate) fn from_parts(config: MapConfig, superpoints: Vec<Superpoint>) -> Self {
        let mut grid = Grid::new(config.cell_size_m);
        for (i, sp) in superpoints.iter().enumerate() {
            grid.insert(i, sp.loc);
        }
        OnlineSemanticMap {
            config,
            superpoints,
            grid,
            order: Vec::new(),
            s_in: Vec::new(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &MapConfig {
        &self.config
    }

    /// Number of superpoints.
    pub fn len(&self) -> usize {
        self.superpoints.len()
    }

    /// Whether the map holds no superpoint.
    pub fn is_empty(&self) -> bool {
        self.superpoints.is_empty()
    }

    /// Removes every superpoint (a new session), keeping the configuration.
    pub fn clear(&mut self) {
        self.superpoints.clear();
        self.grid = Grid::new(self.config.cell_size_m);
    }

    pub(crate) fn superpoints(&self) -> &[Superpoint] {
        &self.superpoints
    }

    /// Superpoint `index` (creation order), if it exists.
    pub fn superpoint(&self, index: usize) -> Option<SuperpointView<'_>> {
        self.superpoints
            .get(index)
            .map(|sp| SuperpointView::new(index, sp))
    }

    /// Every superpoint in creation order, read-only.
    pub fn snapshot(&self) -> impl ExactSizeIterator<Item = SuperpointView<'_>> + '_ {
        self.superpoints
            .iter()
            .enumerate()
            .map(|(i, sp)| SuperpointView::new(i, sp))
    }

    /// Updates the map with one frame and pushes one `p_map` per observation onto `p_map`, in
    /// input order (Alg. 1, spec §5.3 steps 1–7).
    pub fn observe_frame(
        &mut self,
        ctx: &MapContext,
        observations: &[MapObservation],
        p_map: &mut Vec<f64>,
    ) -> Result<(), MapError> {
        self.validate_frame(ctx, observations)?;
        let base = p_map.len();
        p_map.resize(base + observations.len(), self.config.no_geometry_p_map);

        let mut order = std::mem::take(&mut self.order);
        order.clear();
        order.extend((0..observations.len()).filter(|&i| observations[i].geometry.is_some()));
        // Descending p_l; ties keep input order (a stable order, without the stable sort's
        // buffer).
        order.sort_unstable_by(|&a, &b| {
            observations[b]
                .p_l
                .partial_cmp(&observations[a].p_l)
                .unwrap_or(Ordering::Equal)
                .then(a.cmp(&b))
        });
        for &i in &order {
            let obs = &observations[i];
            if let Some(geometry) = &obs.geometry {
                p_map[base + i] =
                    self.observe_one(obs.label, obs.p_l, geometry.loc, ctx.camera_center)?;
            }
        }
        self.order = order;
        Ok(())
    }

    /// Checks everything `observe_frame` relies on, before any change.
    fn validate_frame(
        &self,
        ctx: &MapContext,
        observations: &[MapObservation],
    ) -> Result<(), MapError> {
        // Finite and within ±MAX_COORDINATE_M: beyond, grid keys saturate and distances lose
        // every digit that matters (field names are formatted on the error path only).
        let finite = |field: &dyn Fn() -> String, v: f64| {
            if !v.is_finite() {
                Err(MapError::NonFinite {
                    field: field(),
                    value: v,
                })
            } else if v.abs() > ardet_core::limits::MAX_COORDINATE_M {
                Err(MapError::CoordinateOutOfRange {
                    field: field(),
                    value: v,
                })
            } else {
                Ok(())
            }
        };
        for (axis, v) in ["x", "y", "z"].iter().zip(ctx.camera_center.iter()) {
            finite(&|| format!("camera_center.{axis}"), *v)?;
        }
        for (i, obs) in observations.iter().enumerate() {
            if self.config.scales.get(obs.label).is_none() {
                return Err(MapError::UnknownCategory {
                    category: obs.label,
                });
            }
            if !(0.0..=1.0).contains(&obs.p_l) {
                return Err(MapError::NotAProbability {
                    field: format!("observations[{i}].p_l"),
                    value: obs.p_l,
                });
            }
            if let Some(g) = &obs.geometry {
                for (axis, v) in ["x", "y", "z"].iter().zip(g.loc.iter()) {
                    finite(&|| format!("observations[{i}].geometry.loc.{axis}"), *v)?;
                }
                let d = (g.loc - ctx.camera_center).norm();
                if d == 0.0 {
                    return Err(MapError::LocAtCamera {
                        field: format!("observations[{i}].geometry.loc"),
                    });
                }
                if !d.is_finite() {
                    return Err(MapError::NonFinite {
                        field: format!("observations[{i}] distance from the camera"),
                        value: d,
                    });
                }
            }
        }
        Ok(())
    }

    fn range(&self, label: Category) -> Result<&ScaleRange, MapError> {
        self.config
            .scales
            .get(label)
            .ok_or(MapError::UnknownCategory { category: label })
    }

    /// One detection with geometry: steps 1–7 of spec §5.3; returns its `p_map`.
    fn observe_one(
        &mut self,
        label: Category,
        p_l: f64,
        loc: Point3<f64>,
        camera_center: Point3<f64>,
    ) -> Result<f64, MapError> {
        let range = *self.range(label)?;
        let min_scale = range.min_scale();
        let max_scale = range.max_scale();

        // Step 1: v_in = (loc − c)/‖loc − c‖, s_in = round(log2 d) (Eq. 3).
        let offset = loc - camera_center;
        let d = offset.norm();
        let v_in = offset / d;
        let s_in = scale_index(d);

        // Step 2: S_in = superpoints within maxScale(l) (state before this detection).
        self.collect_within(&loc, max_scale);

        // Step 3: v_diff, s_diff: minima over every view / scale of every sp in S_in.
        let (v_diff_deg, s_diff) = if self.s_in.is_empty() {
            (180.0, f64::INFINITY)
        } else {
            let mut angle = f64::INFINITY;
            let mut s_diff = f64::INFINITY;
            for &(i, _) in &self.s_in {
                let sp = &self.superpoints[i];
                for v in sp.views.as_slice() {
                    angle = angle.min(angle_rad(&v_in, v));
                }
                for &s in sp.scales.as_slice() {
                    s_diff = s_diff.min((i64::from(s_in) - i64::from(s)).unsigned_abs() as f64);
                }
            }
            (angle.to_degrees(), s_diff)
        };

        // Step 4: w_v (Eq. 5), w_s (Eq. 6), E_in (Eq. 4).
        let w_v = view_weight(v_diff_deg);
        let w_s = scale_weight(s_diff, self.config.k_s);
        let e_in = incoming_score(w_v, w_s, p_l);

        // Step 5: update every sp in S_in (Eq. 7) and append v_in / s_in.
        let append_view = v_diff_deg >= 45.0;
        let append_scale = s_diff >= 1.0;
        let mut any_within_min = false;
        for &(i, dist) in &self.s_in {
            let sp = &mut self.superpoints[i];
            sp.add_score(label, score_increment(e_in, dist, min_scale));
            if append_view {
                sp.views.push(v_in);
            }
            if append_scale {
                sp.scales.push(s_in);
            }
            any_within_min |= dist <= min_scale;
        }

        // Step 6: a new superpoint when none (before this detection) lies within minScale(l).
        let new_index = if any_within_min {
            None
        } else {
            let index = self.superpoints.len();
            self.superpoints.push(Superpoint {
                loc,
                scores: SmallList::one((label, e_in)),
                views: SmallList::one(v_in),
                scales: SmallList::one(s_in),
            });
            self.grid.insert(index, loc);
            Some(index)
        };

        // Step 7: S_update = sps within minScale(l) after steps 5–6: the members of S_in within
        // minScale (superpoints never move, and minScale ≤ maxScale) plus the new one.
        let mut e_l = 0.0_f64;
        let mut e_o = 0.0_f64;
        let within_min = self
            .s_in
            .iter()
            .filter(|&&(_, dist)| dist <= min_scale)
            .map(|&(i, _)| i);
        for i in within_min.chain(new_index) {
            let (l, o) = self.superpoints[i].label_and_other_best(label);
            e_l = e_l.max(l);
            e_o = e_o.max(o);
        }
        Ok(map_probability(e_l, e_o))
    }

    /// Fills `self.s_in` with `(index, D)` of every superpoint with `D = ‖sp.loc − center‖ ≤
    /// radius_m`, sorted by index: exactly what a scan of all superpoints in order yields.
    fn collect_within(&mut self, center: &Point3<f64>, radius_m: f64) {
        let OnlineSemanticMap {
            superpoints,
            grid,
            s_in,
            ..
        } = self;
        s_in.clear();
        // A cell lookup costs a few distance tests: past this many cells, scanning is cheaper.
        let max_cells = superpoints.len() as u64 / 4 + 64;
        let indexed = grid.for_each_candidate(center, radius_m, max_cells, |e| {
            let dist = (e.loc - center).norm();
            if dist <= radius_m {
                s_in.push((e.index, dist));
            }
        });
        if indexed {
            s_in.sort_unstable_by_key(|&(i, _)| i);
        } else {
            s_in.extend(superpoints.iter().enumerate().filter_map(|(i, sp)| {
                let dist = (sp.loc - center).norm();
                (dist <= radius_m).then_some((i, dist))
            }));
        }
    }
}

impl SemanticMap for OnlineSemanticMap {
    /// [`OnlineSemanticMap::observe_frame`], its error wrapped as a semantic-map stage error.
    fn observe(
        &mut self,
        ctx: &MapContext,
        observations: &[MapObservation],
        p_map: &mut Vec<f64>,
    ) -> ardet_core::Result<()> {
        self.observe_frame(ctx, observations, p_map)
            .map_err(|e| Error::stage(StageKind::SemanticMap, e))
    }
}

#[cfg(test)]
#[path = "map_tests.rs"]
mod tests;
