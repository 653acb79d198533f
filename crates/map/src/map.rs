//! [`OnlineSemanticMap`]: Alg. 1 of the paper, step by step as spec §5.3 fixes it.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

use ardet_core::{Category, Error, MapContext, MapObservation, ScaleRange, SemanticMap, StageKind};
use nalgebra::{Point3, Vector3};

use crate::config::{MapCapacity, MapConfig};
use crate::equations::{
    angle_rad, incoming_score, map_probability, scale_index, scale_weight, score_increment,
    view_weight,
};
use crate::error::MapError;
use crate::grid::Grid;
use crate::small::SmallList;

/// A cosine between two unit views above this means an angle below 45° beyond any rounding.
const CLEARLY_WITHIN_45_DEG: f64 = std::f64::consts::FRAC_1_SQRT_2 + 1e-6;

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
    /// Number in creation order over the life of the map, never reused ([`SuperpointView::index`]).
    pub(crate) id: usize,
    /// The map's frame clock when this superpoint was last created or updated.
    pub(crate) last_seen: u64,
    /// `false` once evicted: a tombstone, skipped by queries, until the next compaction.
    pub(crate) alive: bool,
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
    /// The superpoint's id: its number in creation order, counted from 0 over the life of the
    /// map (kept by save and load; [`OnlineSemanticMap::clear`] starts again at 0) and never
    /// reused. While no superpoint has been evicted — always, in an unbounded map — the ids are
    /// exactly `0..len()`, the superpoints' positions in [`OnlineSemanticMap::snapshot`]; after
    /// evictions ([`crate::MapCapacity::Bounded`]) they have gaps, and the snapshot stays in
    /// increasing id order. [`OnlineSemanticMap::superpoint`] finds a superpoint by its id.
    /// (Only if the counter reached `usize::MAX`, which takes 2³² superpoints on a 32-bit target
    /// and never happens on a 64-bit one, would the ids be renumbered, in creation order.)
    pub index: usize,
    /// The map's frame clock when this superpoint was last created or updated (in some
    /// detection's `S_in`): the frame index, when frame indices never decrease
    /// ([`crate::MapCapacity`]). 0 for superpoints loaded from a version-1 map file.
    pub last_seen: u64,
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
    fn new(sp: &'a Superpoint) -> Self {
        let (top_label, top_score) = sp.top();
        SuperpointView {
            index: sp.id,
            last_seen: sp.last_seen,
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
/// - [`MapConfig::capacity`] may bound the number of superpoints ([`MapCapacity`]: the least
///   recently seen are evicted after each frame); the default, unbounded, is Alg. 1 exactly.
#[derive(Debug, Clone)]
pub struct OnlineSemanticMap {
    config: MapConfig,
    /// Every superpoint in creation order (ids strictly increasing), evicted ones included as
    /// tombstones (`alive == false`, lists emptied) until the next compaction. Positions in
    /// this list are what the grid and `s_in` hold; they change only at a compaction.
    superpoints: Vec<Superpoint>,
    /// Number of live superpoints.
    live: usize,
    grid: Grid,
    /// The frame clock: the highest frame index observed (0 before the first frame).
    latest_frame: u64,
    /// The id the next new superpoint gets.
    next_id: usize,
    /// Bounded maps only: a min-heap of `(last_seen, id)` holding the current key of every live
    /// superpoint, plus stale keys (a superpoint seen again, or evicted) dropped when popped.
    recency: BinaryHeap<Reverse<(u64, usize)>>,
    /// Scratch: processing order of the current frame.
    order: Vec<usize>,
    /// Scratch: `S_in` as `(position, D)`, sorted by position (= by id).
    s_in: Vec<(usize, f64)>,
}

impl PartialEq for OnlineSemanticMap {
    /// Same configuration, frame clock and id counter, and the same live superpoints (ids and
    /// `last_seen` included) in the same order (the grid, tombstones and scratch buffers follow
    /// from them or do not matter).
    fn eq(&self, other: &Self) -> bool {
        self.config == other.config
            && self.latest_frame == other.latest_frame
            && self.next_id == other.next_id
            && self.live == other.live
            && self.live_superpoints().eq(other.live_superpoints())
    }
}

/// The live superpoints of a map in creation order, as views; an exact-size iterator.
#[derive(Debug, Clone)]
struct Live<'a> {
    superpoints: std::slice::Iter<'a, Superpoint>,
    left: usize,
}

impl<'a> Iterator for Live<'a> {
    type Item = SuperpointView<'a>;

    fn next(&mut self) -> Option<Self::Item> {
        let sp = self.superpoints.by_ref().find(|sp| sp.alive)?;
        self.left -= 1;
        Some(SuperpointView::new(sp))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.left, Some(self.left))
    }
}

impl ExactSizeIterator for Live<'_> {}

impl OnlineSemanticMap {
    /// An empty map; fails on a configuration out of its domain.
    pub fn new(config: MapConfig) -> Result<Self, MapError> {
        config.validate()?;
        Ok(Self::from_parts(config, Vec::new(), 0, 0))
    }

    /// A map holding `superpoints` (already validated: alive, ids strictly increasing and below
    /// `next_id`, `last_seen ≤ latest_frame`, at most the budget), with its grid and recency
    /// heap built.
    pub(crate) fn from_parts(
        config: MapConfig,
        superpoints: Vec<Superpoint>,
        latest_frame: u64,
        next_id: usize,
    ) -> Self {
        let mut grid = Grid::new(config.cell_size_m);
        for (i, sp) in superpoints.iter().enumerate() {
            grid.insert(i, sp.loc);
        }
        let mut map = OnlineSemanticMap {
            config,
            live: superpoints.len(),
            superpoints,
            grid,
            latest_frame,
            next_id,
            recency: BinaryHeap::new(),
            order: Vec::new(),
            s_in: Vec::new(),
        };
        map.rebuild_recency();
        map
    }

    /// The configuration.
    pub fn config(&self) -> &MapConfig {
        &self.config
    }

    /// Number of superpoints.
    pub fn len(&self) -> usize {
        self.live
    }

    /// Whether the map holds no superpoint.
    pub fn is_empty(&self) -> bool {
        self.live == 0
    }

    /// Removes every superpoint (a new session), keeping the configuration; ids start again at
    /// 0 and the frame clock at 0.
    pub fn clear(&mut self) {
        self.superpoints.clear();
        self.live = 0;
        self.grid = Grid::new(self.config.cell_size_m);
        self.latest_frame = 0;
        self.next_id = 0;
        self.recency.clear();
    }

    /// The frame clock: the highest [`MapContext::frame_index`] observed since the map was
    /// created or cleared (kept by save and load; 0 before the first frame and for a
    /// version-1 map file). New and updated superpoints get it as their `last_seen`.
    pub fn latest_frame(&self) -> u64 {
        self.latest_frame
    }

    /// The live superpoints in creation order.
    pub(crate) fn live_superpoints(&self) -> impl Iterator<Item = &Superpoint> + '_ {
        self.superpoints.iter().filter(|sp| sp.alive)
    }

    /// The id the next new superpoint gets.
    pub(crate) fn next_id(&self) -> usize {
        self.next_id
    }

    /// The superpoint whose id ([`SuperpointView::index`]) is `index`, if it exists (it may
    /// have been evicted). `O(1)` while nothing has been evicted, `O(log n)` after.
    pub fn superpoint(&self, index: usize) -> Option<SuperpointView<'_>> {
        let position = match self.superpoints.get(index) {
            // Without evictions, ids are positions.
            Some(sp) if sp.id == index => index,
            _ => self
                .superpoints
                .binary_search_by_key(&index, |sp| sp.id)
                .ok()?,
        };
        let sp = &self.superpoints[position];
        sp.alive.then(|| SuperpointView::new(sp))
    }

    /// Every superpoint in creation order (increasing id), read-only.
    pub fn snapshot(&self) -> impl ExactSizeIterator<Item = SuperpointView<'_>> + '_ {
        Live {
            superpoints: self.superpoints.iter(),
            left: self.live,
        }
    }

    /// Updates the map with one frame and pushes one `p_map` per observation onto `p_map`, in
    /// input order (Alg. 1, spec §5.3 steps 1–7); then, when the map is bounded, evicts the
    /// least recently seen superpoints until it is within its budget ([`MapCapacity`]).
    pub fn observe_frame(
        &mut self,
        ctx: &MapContext,
        observations: &[MapObservation],
        p_map: &mut Vec<f64>,
    ) -> Result<(), MapError> {
        self.validate_frame(ctx, observations)?;
        self.latest_frame = self.latest_frame.max(ctx.frame_index);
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
        let mut result = Ok(());
        for &i in &order {
            let obs = &observations[i];
            if let Some(geometry) = &obs.geometry {
                match self.observe_one(obs.label, obs.p_l, geometry.loc, ctx.camera_center) {
                    Ok(p) => p_map[base + i] = p,
                    Err(e) => {
                        result = Err(e);
                        break;
                    }
                }
            }
        }
        self.order = order;
        // Even after an (unreachable: the frame was validated) error, the budget holds.
        self.enforce_capacity();
        result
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
            // `v_diff` only decides w_v (Eq. 5) and whether v_in is appended, and both are the
            // same for every `v_diff < 45°`: once a view is clearly within 45° (cosine above
            // cos 45° + 1e-6, far beyond rounding), its exact angle is taken and the other
            // views are skipped. Every result is the same as with the full minimum.
            let mut under_45 = false;
            for &(i, _) in &self.s_in {
                let sp = &self.superpoints[i];
                if !under_45 {
                    for v in sp.views.as_slice() {
                        if v_in.dot(v) > CLEARLY_WITHIN_45_DEG {
                            angle = angle.min(angle_rad(&v_in, v));
                            under_45 = true;
                            break;
                        }
                        angle = angle.min(angle_rad(&v_in, v));
                    }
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
        let now = self.latest_frame;
        let bounded = self.is_bounded();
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
            // Seen now (capacity policy); the old heap key goes stale.
            if sp.last_seen != now {
                sp.last_seen = now;
                if bounded {
                    self.recency.push(Reverse((now, sp.id)));
                }
            }
        }

        // Step 6: a new superpoint when none (before this detection) lies within minScale(l).
        let new_index = if any_within_min {
            None
        } else {
            let id = self.new_id();
            let index = self.superpoints.len();
            self.superpoints.push(Superpoint {
                loc,
                scores: SmallList::one((label, e_in)),
                views: SmallList::one(v_in),
                scales: SmallList::one(s_in),
                id,
                last_seen: now,
                alive: true,
            });
            self.live += 1;
            self.grid.insert(index, loc);
            if bounded {
                self.recency.push(Reverse((now, id)));
            }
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

    /// Fills `self.s_in` with `(position, D)` of every live superpoint with
    /// `D = ‖sp.loc − center‖ ≤ radius_m`, sorted by position: exactly what a scan of all
    /// superpoints in creation order yields.
    fn collect_within(&mut self, center: &Point3<f64>, radius_m: f64) {
        let OnlineSemanticMap {
            superpoints,
            grid,
            s_in,
            live,
            ..
        } = self;
        s_in.clear();
        // Tombstones stay in the grid until a compaction; without any, skip the check.
        let any_dead = *live != superpoints.len();
        // A cell lookup costs a few distance tests: past this many cells, scanning is cheaper.
        let max_cells = superpoints.len() as u64 / 4 + 64;
        let indexed = grid.for_each_candidate(center, radius_m, max_cells, |e| {
            let dist = (e.loc - center).norm();
            if dist <= radius_m && (!any_dead || superpoints[e.index].alive) {
                s_in.push((e.index, dist));
            }
        });
        if indexed {
            s_in.sort_unstable_by_key(|&(i, _)| i);
        } else {
            s_in.extend(superpoints.iter().enumerate().filter_map(|(i, sp)| {
                let dist = (sp.loc - center).norm();
                (dist <= radius_m && sp.alive).then_some((i, dist))
            }));
        }
    }

    fn is_bounded(&self) -> bool {
        self.config.capacity != MapCapacity::Unbounded
    }

    /// The next id. Ids are `usize` and never reused: should the counter ever reach
    /// `usize::MAX` (only conceivable on a 32-bit target, after 2³² superpoints), every
    /// superpoint is first renumbered by its position (creation order is kept).
    fn new_id(&mut self) -> usize {
        if self.next_id == usize::MAX {
            self.renumber();
        }
        let id = self.next_id;
        self.next_id += 1;
        id
    }

    /// Gives every superpoint, tombstones included, its position as id. Positions do not
    /// change (the caller's `s_in` stays valid).
    fn renumber(&mut self) {
        for (i, sp) in self.superpoints.iter_mut().enumerate() {
            sp.id = i;
        }
        self.next_id = self.superpoints.len();
        self.rebuild_recency();
    }

    /// The capacity policy ([`MapCapacity`]): evicts the live superpoint of least
    /// `(last_seen, id)` while the map is over its budget; `O(log n)` amortised per eviction.
    fn enforce_capacity(&mut self) {
        let Some(max) = self.config.capacity.max_superpoints() else {
            return;
        };
        // Stale keys are at most twice the live ones (plus slack): amortised O(1) per push.
        if self.recency.len() > 2 * self.live + 64 {
            self.rebuild_recency();
        }
        while self.live > max {
            let Some(Reverse((last_seen, id))) = self.recency.pop() else {
                // Unreachable: every live superpoint has its key in the heap.
                break;
            };
            let Ok(position) = self.superpoints.binary_search_by_key(&id, |sp| sp.id) else {
                continue; // evicted and compacted away
            };
            let sp = &mut self.superpoints[position];
            if !sp.alive || sp.last_seen != last_seen {
                continue; // a stale key
            }
            // A tombstone: the lists' memory is freed; queries skip it.
            sp.alive = false;
            sp.scores = SmallList::from_vec(Vec::new());
            sp.views = SmallList::from_vec(Vec::new());
            sp.scales = SmallList::from_vec(Vec::new());
            self.live -= 1;
        }
        let dead = self.superpoints.len() - self.live;
        if dead >= self.live.max(64) {
            self.compact();
        }
    }

    /// Drops the tombstones and rebuilds the grid from the live superpoints: `O(n)`, run once
    /// the tombstones outnumber `max(n, 64)`, so amortised `O(1)` per eviction.
    fn compact(&mut self) {
        if self.live == self.superpoints.len() {
            return;
        }
        self.superpoints.retain(|sp| sp.alive);
        self.grid.rebuild(
            self.superpoints
                .iter()
                .enumerate()
                .map(|(i, sp)| (i, sp.loc)),
        );
    }

    /// Refills the recency heap with the key of every live superpoint (bounded maps only).
    fn rebuild_recency(&mut self) {
        let mut keys = std::mem::take(&mut self.recency).into_vec();
        keys.clear();
        if self.is_bounded() {
            keys.extend(
                self.live_superpoints()
                    .map(|sp| Reverse((sp.last_seen, sp.id))),
            );
        }
        self.recency = BinaryHeap::from(keys);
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
