//! [`ObjectTracker`]: association, life cycle and capacity (spec §5.5.1, §5.5.3, §5.5.5).

use ardet_core::{
    Category, Error, FusedDetection, ObjectContext, ObjectId, ObjectStage, StageKind, UprightView,
};
use nalgebra::Point3;

use crate::config::ObjectConfig;
use crate::error::ObjectError;
use crate::object::{ObjectState, TrackedObject, UpFrame, ViewSample, fit_box};

/// Beyond this distance (metres, along the optical axis) an object is not expected to be
/// detected, so not being seen there does not count towards `lost_after_frames`.
pub const MAX_EXPECTED_RANGE_M: f64 = 8.0;

/// The object stage: associates each fused detection with geometry to a persistent 3D object
/// or starts one (spec §5.5). See the crate docs for the rules.
#[derive(Debug, Clone)]
pub struct ObjectTracker {
    pub(crate) config: ObjectConfig,
    pub(crate) frame: Option<UpFrame>,
    /// Boxed, so that deleting or evicting one moves pointers, not ~200-byte objects: tentative
    /// objects expire every few frames, and each removal shifts the objects behind it.
    #[allow(clippy::vec_box)]
    pub(crate) objects: Vec<Box<TrackedObject>>,
    pub(crate) next_id: u64,
    /// Scratch: candidate pairs `(cost, detection, object index)` of the current frame.
    pairs: Vec<(f64, usize, usize)>,
    /// Scratch: which objects were matched this frame.
    matched: Vec<bool>,
    /// Scratch: per detection, the object it joined.
    joined: Vec<Option<usize>>,
    /// Horizontal hash grid of the objects' centres: association visits only the cells a
    /// detection's gate can reach, so its cost does not grow with the number of objects.
    grid: Grid,
    /// Scratch: candidate object indices of one detection.
    candidates: Vec<usize>,
}

/// Edge of a grid cell, metres.
const CELL_M: f64 = 4.0;

/// The objects' centres bucketed by horizontal cell (`(⌊x·e1/4 m⌋, ⌊x·e3/4 m⌋)`); only ever
/// looked up, never iterated, so the hash order cannot reach a result.
#[derive(Debug, Clone, Default)]
struct Grid {
    cells: std::collections::HashMap<(i64, i64), Vec<ObjectId>>,
    /// The largest half footprint `(w + d)/2` any object has had (never decreases).
    max_half_extent: f64,
}

impl Grid {
    fn key(frame: &UpFrame, p: &Point3<f64>) -> (i64, i64) {
        let cell = |v: f64| (v / CELL_M).floor() as i64;
        (cell(p.coords.dot(&frame.e1)), cell(p.coords.dot(&frame.e3)))
    }

    fn insert(&mut self, key: (i64, i64), id: ObjectId, half_extent: f64) {
        self.cells.entry(key).or_default().push(id);
        self.max_half_extent = self.max_half_extent.max(half_extent);
    }

    fn remove(&mut self, key: (i64, i64), id: ObjectId) {
        if let Some(ids) = self.cells.get_mut(&key) {
            if let Some(i) = ids.iter().position(|&x| x == id) {
                ids.swap_remove(i);
            }
            if ids.is_empty() {
                self.cells.remove(&key);
            }
        }
    }
}

impl PartialEq for ObjectTracker {
    /// Same configuration, gravity frame, objects and id counter (scratch aside).
    fn eq(&self, other: &Self) -> bool {
        self.config == other.config
            && self.frame == other.frame
            && self.objects == other.objects
            && self.next_id == other.next_id
    }
}

impl ObjectTracker {
    /// A stage with no objects; fails on a configuration out of its domain.
    pub fn new(config: ObjectConfig) -> Result<Self, ObjectError> {
        config.validate()?;
        Ok(Self::from_parts(config, None, Vec::new(), 0))
    }

    #[allow(clippy::vec_box)]
    pub(crate) fn from_parts(
        config: ObjectConfig,
        frame: Option<UpFrame>,
        objects: Vec<Box<TrackedObject>>,
        next_id: u64,
    ) -> Self {
        let mut tracker = ObjectTracker {
            config,
            frame,
            objects,
            next_id,
            pairs: Vec::new(),
            matched: Vec::new(),
            joined: Vec::new(),
            grid: Grid::default(),
            candidates: Vec::new(),
        };
        if let Some(frame) = tracker.frame {
            for o in &mut tracker.objects {
                o.cell = Grid::key(&frame, &o.bbox.center);
                let half = 0.5 * (o.bbox.size[0] + o.bbox.size[2]);
                tracker.grid.insert(o.cell, o.id, half);
            }
        }
        tracker
    }

    /// Moves object `i` to the cell of its (new) centre.
    fn regrid(&mut self, frame: &UpFrame, i: usize) {
        let o = &mut self.objects[i];
        let key = Grid::key(frame, &o.bbox.center);
        let half = 0.5 * (o.bbox.size[0] + o.bbox.size[2]);
        if key != o.cell {
            self.grid.remove(o.cell, o.id);
            o.cell = key;
            self.grid.insert(key, o.id, half);
        } else {
            self.grid.max_half_extent = self.grid.max_half_extent.max(half);
        }
    }

    /// Fills `self.candidates` with the indices of every object whose centre may lie within
    /// `reach` (horizontally) of `p`, in index order.
    fn candidates_near(&mut self, frame: &UpFrame, p: &Point3<f64>, reach: f64) {
        self.candidates.clear();
        let (x, z) = (p.coords.dot(&frame.e1), p.coords.dot(&frame.e3));
        let cell = |v: f64| (v / CELL_M).floor() as i64;
        let (x0, x1, z0, z1) = (
            cell(x - reach),
            cell(x + reach),
            cell(z - reach),
            cell(z + reach),
        );
        let cells = (x1 - x0 + 1).saturating_mul(z1 - z0 + 1);
        if cells as usize > self.objects.len() || !reach.is_finite() {
            self.candidates.extend(0..self.objects.len());
            return;
        }
        for kx in x0..=x1 {
            for kz in z0..=z1 {
                let Some(ids) = self.grid.cells.get(&(kx, kz)) else {
                    continue;
                };
                for id in ids {
                    if let Ok(i) = self.objects.binary_search_by_key(id, |o| o.id) {
                        self.candidates.push(i);
                    }
                }
            }
        }
        self.candidates.sort_unstable();
    }

    /// The configuration.
    pub fn config(&self) -> &ObjectConfig {
        &self.config
    }

    /// Every object alive (tentative, confirmed and lost), in creation (id) order.
    pub fn objects(&self) -> impl ExactSizeIterator<Item = &TrackedObject> + '_ {
        self.objects.iter().map(|o| &**o)
    }

    /// The object with id `id`, if it is still kept.
    pub fn object(&self, id: ObjectId) -> Option<&TrackedObject> {
        self.objects
            .binary_search_by_key(&id, |o| o.id)
            .ok()
            .map(|i| &*self.objects[i])
    }

    /// The gravity frame of the boxes (`None` before the first frame).
    pub fn up_frame(&self) -> Option<&UpFrame> {
        self.frame.as_ref()
    }

    /// How many objects are kept.
    pub fn len(&self) -> usize {
        self.objects.len()
    }

    /// Whether no object is kept.
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }

    /// Processes one frame (the [`ObjectStage`] call): associate, start, update states, evict.
    /// On error nothing has changed.
    pub fn observe_frame(
        &mut self,
        frame_index: u64,
        up: nalgebra::Vector3<f64>,
        view: &UprightView,
        detections: &mut [FusedDetection],
    ) -> Result<(), ObjectError> {
        self.validate(detections)?;
        if self.frame.is_none() {
            self.frame = UpFrame::from_up(up);
        }
        let Some(frame) = self.frame else {
            return Err(ObjectError::NonFinite {
                field: "gravity".into(),
            });
        };
        let camera = Point3::from(view.world_from_virtual.translation.vector);
        self.associate(&frame, view, camera, detections);
        self.start_new(frame_index, &frame, view, detections);
        self.update_states(frame_index, &frame, view, detections);
        self.merge_duplicates(&frame, detections);
        if self.config.rescore {
            self.rescore(detections);
        }
        self.evict();
        Ok(())
    }

    fn validate(&self, detections: &[FusedDetection]) -> Result<(), ObjectError> {
        for (i, d) in detections.iter().enumerate() {
            let Some(g) = d.geometry else { continue };
            if self.config.scales.get(d.label).is_none() {
                return Err(ObjectError::UnknownCategory {
                    index: i,
                    name: d.label.name(),
                });
            }
            let finite = g.loc.coords.iter().all(|v| v.is_finite())
                && g.size_m.iter().all(|v| v.is_finite())
                && d.p.is_finite();
            if !finite {
                return Err(ObjectError::NonFinite {
                    field: format!("detections[{i}].geometry"),
                });
            }
        }
        Ok(())
    }

    fn max_scale(&self, label: Category) -> f64 {
        self.config.scales.get(label).map_or(1.0, |r| r.max_scale())
    }

    /// Greedy association by ascending cost (spec §5.5.1).
    fn associate(
        &mut self,
        frame: &UpFrame,
        view: &UprightView,
        camera: Point3<f64>,
        detections: &mut [FusedDetection],
    ) {
        self.pairs.clear();
        for (di, d) in detections.iter().enumerate() {
            let Some(g) = d.geometry else { continue };
            let vh = frame
                .horizontal(&(g.loc - camera))
                .try_normalize(1e-9)
                .unwrap_or_default();
            let phi = frame.azimuth(&vh);
            // The gate radius is `gate_distance · min(maxScale(l_d), maxScale(l_o))`, so no
            // object's centre beyond this reach of `loc` can pass it: the detection's own gate
            // radius plus the largest half footprint.
            let det_scale = self.max_scale(d.label);
            let reach = self.config.gate_distance * det_scale + self.grid.max_half_extent;
            self.candidates_near(frame, &g.loc, reach);
            for &oi in &self.candidates {
                let o = &self.objects[oi];
                let b = &o.bbox;
                let scale = det_scale.min(self.max_scale(o.label().0));
                let gate = self.config.gate_distance * scale;
                // Cheap bound first: the implied centre is at most (w + d)/2 from `loc`.
                let dh_loc = frame.horizontal(&(g.loc - b.center)).norm();
                if dh_loc - 0.5 * (b.size[0] + b.size[2]) > gate {
                    continue;
                }
                let (e_l, _) = o.label_and_other(d.label);
                let (top, e_top) = o.label();
                if top != d.label && e_l < self.config.label_share * e_top {
                    continue;
                }
                // The detection's implied centre: its surface point pushed back by half the
                // object's extent along the view.
                let (sin, cos) = (phi - b.yaw).sin_cos();
                let along = b.size[0] * cos.abs() + b.size[2] * sin.abs();
                let implied = g.loc + vh * (0.5 * along);
                let dh = frame.horizontal(&(implied - b.center)).norm();
                let distance = dh / scale;
                if distance > self.config.gate_distance {
                    continue;
                }
                let iou = b.project(frame, view).map(|p| p.iou(&d.bbox));
                if iou.is_some_and(|iou| iou < self.config.min_iou) {
                    continue;
                }
                let cost = distance + (1.0 - iou.unwrap_or(0.0));
                self.pairs.push((cost, di, oi));
            }
        }
        // Ties: detection order, then creation order.
        self.pairs
            .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        self.matched.clear();
        self.matched.resize(self.objects.len(), false);
        self.joined.clear();
        self.joined.resize(detections.len(), None);
        for &(_, di, oi) in &self.pairs {
            if self.joined[di].is_none() && !self.matched[oi] {
                self.joined[di] = Some(oi);
                self.matched[oi] = true;
            }
        }
    }

    fn start_new(
        &mut self,
        frame_index: u64,
        frame: &UpFrame,
        view: &UprightView,
        detections: &[FusedDetection],
    ) {
        for (di, d) in detections.iter().enumerate() {
            if self.joined[di].is_some() || d.p < self.config.min_start_p {
                continue;
            }
            let Some(g) = d.geometry else { continue };
            let Some(sample) = ViewSample::measure(frame, view, &d.bbox, &g.loc, g.size_m[0])
            else {
                continue;
            };
            let max_side = 2.0 * self.max_scale(d.label);
            let object = TrackedObject {
                id: ObjectId(self.next_id),
                state: ObjectState::Tentative,
                evidence: Vec::new(),
                bbox: fit_box(frame, &[sample], max_side),
                first_seen: frame_index,
                last_seen: frame_index,
                hits: 0,
                misses_in_view: 0,
                samples: Vec::with_capacity(crate::object::MAX_SAMPLES),
                next_sample: 0,
                cell: (0, 0),
            };
            self.next_id += 1;
            let mut object = object;
            object.cell = Grid::key(frame, &object.bbox.center);
            let half = 0.5 * (object.bbox.size[0] + object.bbox.size[2]);
            self.grid.insert(object.cell, object.id, half);
            self.objects.push(Box::new(object));
            self.matched.push(true);
            self.joined[di] = Some(self.objects.len() - 1);
        }
    }

    fn update_states(
        &mut self,
        frame_index: u64,
        frame: &UpFrame,
        view: &UprightView,
        detections: &mut [FusedDetection],
    ) {
        for (di, d) in detections.iter_mut().enumerate() {
            let Some(oi) = self.joined[di] else { continue };
            let Some(g) = d.geometry else { continue };
            let max_side = 2.0 * self.max_scale(d.label);
            let o = &mut self.objects[oi];
            if let Some(sample) = ViewSample::measure(frame, view, &d.bbox, &g.loc, g.size_m[0]) {
                o.add_sample(sample);
                o.bbox = fit_box(frame, &o.samples, max_side);
            }
            o.add_evidence(d.label, d.p);
            o.hits += 1;
            o.last_seen = frame_index;
            o.misses_in_view = 0;
            if o.hits >= u64::from(self.config.confirm_hits) {
                o.state = ObjectState::Confirmed;
            }
            d.object = Some(o.id);
            self.regrid(frame, oi);
        }
        let inverse = view.world_from_virtual.inverse();
        let k = view.intrinsics;
        let (w, h) = k.size();
        let (lost_after, timeout) = (
            self.config.lost_after_frames,
            self.config.tentative_timeout_frames,
        );
        // Only objects within the farthest point of the view frustum at MAX_EXPECTED_RANGE_M
        // can be in view.
        let corner = |c: f64, size: f64, f: f64| c.max(size - c) / f;
        let reach = MAX_EXPECTED_RANGE_M
            * (1.0 + corner(k.cx, w, k.fx).powi(2) + corner(k.cy, h, k.fy).powi(2)).sqrt();
        let camera = Point3::from(view.world_from_virtual.translation.vector);
        self.candidates_near(frame, &camera, reach);
        for &oi in &self.candidates {
            let o = &mut self.objects[oi];
            if self.matched.get(oi).copied().unwrap_or(false) {
                continue;
            }
            if o.state == ObjectState::Confirmed {
                let p = inverse * o.bbox.center;
                let in_view = p.z > 0.1 && p.z <= MAX_EXPECTED_RANGE_M && {
                    let u = k.fx * p.x / p.z + k.cx;
                    let v = k.fy * p.y / p.z + k.cy;
                    (0.0..w).contains(&u) && (0.0..h).contains(&v)
                };
                if in_view {
                    o.misses_in_view += 1;
                    if o.misses_in_view >= lost_after {
                        o.state = ObjectState::Lost;
                    }
                }
            }
        }
        // Tentative objects unseen for too long are deleted; their ids are never reused.
        let expired = |o: &TrackedObject| {
            o.state == ObjectState::Tentative
                && frame_index.saturating_sub(o.last_seen) >= u64::from(timeout)
        };
        for o in self.objects.iter().filter(|o| expired(o)) {
            self.grid.remove(o.cell, o.id);
        }
        self.objects.retain(|o| !expired(o));
    }

    fn index_of(&self, id: ObjectId) -> Option<usize> {
        self.objects.binary_search_by_key(&id, |o| o.id).ok()
    }

    /// Merges each object seen this frame into an older duplicate (spec §5.5.1): same best
    /// label, centres within `merge_distance · maxScale(l)` horizontally, vertical overlap,
    /// and not both seen in this frame. The older id survives; the detections follow it.
    fn merge_duplicates(&mut self, frame: &UpFrame, detections: &mut [FusedDetection]) {
        for di in 0..detections.len() {
            let Some(id) = detections[di].object else {
                continue;
            };
            let Some(i) = self.index_of(id) else { continue };
            let (label, _) = self.objects[i].label();
            let reach = self.config.merge_distance * self.max_scale(label);
            let a = self.objects[i].bbox;
            let seen_now = |other: ObjectId| detections.iter().any(|d| d.object == Some(other));
            // The first (oldest) object that qualifies, among those the grid puts in reach.
            self.candidates_near(frame, &a.center, reach);
            let partner = self.candidates.iter().copied().find(|&j| {
                let o = &self.objects[j];
                let b = &o.bbox;
                o.id != id
                    && o.label().0 == label
                    && frame.horizontal(&(b.center - a.center)).norm() <= reach
                    && (b.center - a.center).dot(&frame.up).abs() < 0.5 * (a.size[1] + b.size[1])
                    && !seen_now(o.id)
            });
            let Some(j) = partner else { continue };
            let (keep, gone) = if self.objects[j].id < id {
                (j, i)
            } else {
                (i, j)
            };
            let removed = self.objects.remove(gone);
            self.grid.remove(removed.cell, removed.id);
            let keep = if gone < keep { keep - 1 } else { keep };
            let max_side = 2.0 * self.max_scale(label);
            let confirm = u64::from(self.config.confirm_hits);
            let survivor = &mut self.objects[keep];
            for &(c, e) in &removed.evidence {
                survivor.add_evidence(c, e);
            }
            for s in removed.samples.iter().take(crate::object::MAX_SAMPLES) {
                if survivor.samples.len() < crate::object::MAX_SAMPLES {
                    survivor.samples.push(*s);
                }
            }
            survivor.bbox = fit_box(frame, &survivor.samples, max_side);
            survivor.hits += removed.hits;
            survivor.first_seen = survivor.first_seen.min(removed.first_seen);
            survivor.last_seen = survivor.last_seen.max(removed.last_seen);
            survivor.misses_in_view = 0;
            if survivor.hits >= confirm || removed.state != ObjectState::Tentative {
                survivor.state = ObjectState::Confirmed;
            }
            let survivor_id = survivor.id;
            self.regrid(frame, keep);
            for d in detections.iter_mut() {
                if d.object == Some(removed.id) {
                    d.object = Some(survivor_id);
                }
            }
        }
    }

    /// The object-evidence fuser (spec §5.5.4, Eq. O1): `p ← p · σ(E_l − E_o)` with `E_l`,
    /// `E_o` the detection's object's evidence of its label and of the best other label
    /// (this detection included); `p ← p · ½` for a detection with no object.
    fn rescore(&self, detections: &mut [FusedDetection]) {
        for d in detections.iter_mut() {
            let factor = match d.object.and_then(|id| self.object(id)) {
                Some(o) => {
                    let (e_l, e_o) = o.label_and_other(d.label);
                    1.0 / (1.0 + (e_o - e_l).exp())
                }
                None => 0.5,
            };
            d.p = (d.p * factor).clamp(0.0, 1.0);
        }
    }

    /// Evicts past `max_objects`: least recently seen first, lost before tentative before
    /// confirmed; ties by creation order (spec §5.5.5).
    fn evict(&mut self) {
        let Some(max) = self.config.max_objects else {
            return;
        };
        if self.objects.len() <= max {
            return;
        }
        // Past the budget, evict down to 7/8 of it in one pass (a low-water mark), so that a
        // stream of new objects pays one O(n) pass per max/8 of them, not one per object.
        let keep = max - max / 8;
        let rank = |o: &TrackedObject| {
            let class = match o.state {
                ObjectState::Lost => 0u8,
                ObjectState::Tentative => 1,
                ObjectState::Confirmed => 2,
            };
            (class, o.last_seen, o.id)
        };
        let mut ranked: Vec<(u8, u64, ObjectId)> = self.objects.iter().map(|o| rank(o)).collect();
        let victims = ranked.len() - keep;
        ranked.select_nth_unstable(victims - 1);
        ranked.truncate(victims);
        ranked.sort_unstable_by_key(|&(_, _, id)| id);
        let gone = |id: ObjectId| ranked.binary_search_by_key(&id, |&(_, _, id)| id).is_ok();
        for o in self.objects.iter().filter(|o| gone(o.id)) {
            self.grid.remove(o.cell, o.id);
        }
        self.objects.retain(|o| !gone(o.id));
    }
}

impl ObjectStage for ObjectTracker {
    fn associate(
        &mut self,
        ctx: &ObjectContext<'_, '_>,
        detections: &mut [FusedDetection],
    ) -> ardet_core::Result<()> {
        let up = ctx
            .frame
            .gravity
            .in_world(&ctx.frame.world_from_camera)
            .map(|g| -g)?;
        self.observe_frame(ctx.frame.index, up, ctx.upright, detections)
            .map_err(|e| Error::stage(StageKind::Objects, e))
    }
}
