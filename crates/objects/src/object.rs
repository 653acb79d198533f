//! One persistent object: its state, label evidence, view samples and the gravity-aligned box
//! fitted to them (spec §5.5.2–§5.5.3).

use ardet_core::{BBox, Category, ObjectId, UprightView};
use nalgebra::{Point3, Unit, Vector3};

/// How far along its life an object is (spec §5.5.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObjectState {
    /// Seen fewer than `confirm_hits` times: not reported as an object yet.
    Tentative,
    /// Seen at least `confirm_hits` times and not lost.
    Confirmed,
    /// Confirmed, then unseen for `lost_after_frames` frames while it should have been in view.
    /// A lost object that is matched again is confirmed again (same id).
    Lost,
}

impl ObjectState {
    /// `tentative`, `confirmed` or `lost`.
    pub fn name(self) -> &'static str {
        match self {
            ObjectState::Tentative => "tentative",
            ObjectState::Confirmed => "confirmed",
            ObjectState::Lost => "lost",
        }
    }

    pub(crate) fn code(self) -> u8 {
        self as u8
    }

    pub(crate) fn from_code(code: u8) -> Option<Self> {
        [
            ObjectState::Tentative,
            ObjectState::Confirmed,
            ObjectState::Lost,
        ]
        .get(usize::from(code))
        .copied()
    }
}

/// The gravity frame the boxes live in: `up = −gravity` (unit), and two horizontal unit axes
/// `e1`, `e3` with `(e1, up, e3)` right-handed. In a +y-up world (ARCore, ARKit, synth,
/// imported data) `e1 = x`, `up = y`, `e3 = z` exactly (spec §5.5.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpFrame {
    /// Up, unit.
    pub up: Unit<Vector3<f64>>,
    /// First horizontal axis (yaw 0 points along it).
    pub e1: Unit<Vector3<f64>>,
    /// Second horizontal axis, `e1 × up`.
    pub e3: Unit<Vector3<f64>>,
}

impl UpFrame {
    /// The frame of a +y-up world.
    pub fn y_up() -> Self {
        UpFrame {
            up: Vector3::y_axis(),
            e1: Vector3::x_axis(),
            e3: Vector3::z_axis(),
        }
    }

    /// The frame whose up is `up`: snapped to the nearest world axis when within 2° of it (a
    /// noisy gravity sample of a gravity-aligned world gives that world's exact axes), else
    /// `e1` is world x (or z when x is within 2° of up) made horizontal.
    pub fn from_up(up: Vector3<f64>) -> Option<Self> {
        let up = Unit::try_new(up, 1e-9)?;
        let snap = 2f64.to_radians().cos();
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            for s in [1.0, -1.0] {
                let a = axis * s;
                if up.dot(&a) >= snap {
                    return Some(Self::build(Unit::new_unchecked(a)));
                }
            }
        }
        Some(Self::build(up))
    }

    fn build(up: Unit<Vector3<f64>>) -> Self {
        let seed = if up.x.abs() < 2f64.to_radians().cos() {
            Vector3::x()
        } else {
            Vector3::z()
        };
        let e1 = Unit::new_normalize(seed - up.into_inner() * seed.dot(&up));
        let e3 = Unit::new_normalize(e1.cross(&up));
        UpFrame { up, e1, e3 }
    }

    /// Horizontal unit direction at azimuth `phi`: `cos φ·e1 − sin φ·e3` (a yaw of `φ` about up
    /// turns `e1` into it).
    pub fn direction(&self, phi: f64) -> Vector3<f64> {
        self.e1.into_inner() * phi.cos() - self.e3.into_inner() * phi.sin()
    }

    /// The azimuth of a horizontal direction (inverse of [`UpFrame::direction`]).
    pub fn azimuth(&self, v: &Vector3<f64>) -> f64 {
        (-v.dot(&self.e3)).atan2(v.dot(&self.e1))
    }

    /// `v` without its vertical component.
    pub fn horizontal(&self, v: &Vector3<f64>) -> Vector3<f64> {
        v - self.up.into_inner() * v.dot(&self.up)
    }
}

/// A gravity-aligned 3D box: `center` in the world; `size = [w, h, d]` with `w` along the box's
/// own horizontal x axis (`direction(yaw)`), `h` along up, `d` along its own z axis
/// (`direction(yaw − 90°)`, i.e. `sin ψ·e1 + cos ψ·e3`); `yaw` in `[−π/2, π/2)` radians (a box
/// is the same box after a half turn). In a +y-up world this is a rotation about +y by `yaw`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectBox {
    /// Centre, world frame.
    pub center: Point3<f64>,
    /// `[width, height, depth]`, metres.
    pub size: [f64; 3],
    /// Yaw about up, radians.
    pub yaw: f64,
}

impl ObjectBox {
    /// The 8 corners: bottom face then top face, each counter-clockwise seen from above.
    pub fn corners(&self, frame: &UpFrame) -> [Point3<f64>; 8] {
        let ex = frame.direction(self.yaw) * (0.5 * self.size[0]);
        let ez = (frame.e1.into_inner() * self.yaw.sin() + frame.e3.into_inner() * self.yaw.cos())
            * (0.5 * self.size[2]);
        let ey = frame.up.into_inner() * (0.5 * self.size[1]);
        let c = self.center;
        let mut out = [c; 8];
        let signs = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        for (i, &(sx, sz)) in signs.iter().enumerate() {
            out[i] = c + ex * sx + ez * sz - ey;
            out[i + 4] = c + ex * sx + ez * sz + ey;
        }
        out
    }

    /// The axis-aligned hull of the box's projection into `view`'s image, clamped to the
    /// image; `None` when a corner is less than 5 cm in front of the camera or the hull misses
    /// the image.
    pub fn project(&self, frame: &UpFrame, view: &UprightView) -> Option<BBox> {
        let k = &view.intrinsics;
        let inv = view.world_from_virtual.inverse();
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for corner in self.corners(frame) {
            let p = inv * corner;
            if p.z < 0.05 {
                return None;
            }
            let u = k.fx * p.x / p.z + k.cx;
            let v = k.fy * p.y / p.z + k.cy;
            x0 = x0.min(u);
            y0 = y0.min(v);
            x1 = x1.max(u);
            y1 = y1.max(v);
        }
        let (w, h) = k.size();
        let (x0, y0, x1, y1) = (x0.max(0.0), y0.max(0.0), x1.min(w), y1.min(h));
        (x0 < x1 && y0 < y1)
            .then(|| BBox::new(x0, y0, x1, y1).ok())
            .flatten()
    }
}

/// What one sighting tells about an object's box (spec §5.5.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ViewSample {
    /// Azimuth `φ` of the horizontal direction from the camera to `loc`.
    pub(crate) azimuth: f64,
    /// Apparent metric width `D_w` (Eq. 1).
    pub(crate) width: f64,
    /// `loc` (median of the in-box points: a point on the visible surface).
    pub(crate) front: Point3<f64>,
    /// Height of the camera centre along up.
    pub(crate) eye_height: f64,
    /// Horizontal distance from the camera to `loc`.
    pub(crate) range: f64,
    /// Rise per horizontal metre of the rays through the box's top and bottom edge (at the
    /// box's middle column).
    pub(crate) top_slope: f64,
    pub(crate) bottom_slope: f64,
}

impl ViewSample {
    /// The sample of one detection; `None` when the camera looks straight down at `loc` or an
    /// edge ray runs parallel to the ground or away from the object.
    pub(crate) fn measure(
        frame: &UpFrame,
        view: &UprightView,
        bbox: &BBox,
        loc: &Point3<f64>,
        width_m: f64,
    ) -> Option<Self> {
        let c = Point3::from(view.world_from_virtual.translation.vector);
        let v = loc - c;
        let vh = frame.horizontal(&v);
        let range = vh.norm();
        if range < 1e-6 || !width_m.is_finite() {
            return None;
        }
        let vh = vh / range;
        let k = &view.intrinsics;
        let u = 0.5 * (bbox.x0 + bbox.x1);
        let slope = |row: f64| -> Option<f64> {
            let ray = view.world_from_virtual.rotation
                * Vector3::new((u - k.cx) / k.fx, (row - k.cy) / k.fy, 1.0);
            let along = ray.dot(&vh);
            (along > 1e-6).then(|| ray.dot(&frame.up) / along)
        };
        let (a, b) = (slope(bbox.y0)?, slope(bbox.y1)?);
        Some(ViewSample {
            azimuth: frame.azimuth(&vh),
            width: width_m,
            front: *loc,
            eye_height: c.coords.dot(&frame.up),
            range,
            top_slope: a.max(b),
            bottom_slope: a.min(b),
        })
    }

    /// The heights of the object's top and bottom seen in this view, for an object extending
    /// `extent` metres along the view behind `loc`: an edge ray that runs down from the camera
    /// (camera above that edge) meets the far side of the object, one that runs up meets the
    /// near side (the vertical plane through `loc`).
    pub(crate) fn heights(&self, extent: f64) -> (f64, f64) {
        let at = |slope: f64, far: bool| {
            self.eye_height + slope * (self.range + if far { extent } else { 0.0 })
        };
        (
            at(self.top_slope, self.top_slope < 0.0),
            at(self.bottom_slope, self.bottom_slope > 0.0),
        )
    }
}

/// At most this many view samples per object; older ones are overwritten in turn.
pub const MAX_SAMPLES: usize = 16;

/// One persistent object (spec §5.5).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackedObject {
    pub(crate) id: ObjectId,
    pub(crate) state: ObjectState,
    /// `(label, evidence)` sorted by category index: the sum of the final `p` of every
    /// detection of that label associated with the object.
    pub(crate) evidence: Vec<(Category, f64)>,
    pub(crate) bbox: ObjectBox,
    pub(crate) first_seen: u64,
    pub(crate) last_seen: u64,
    pub(crate) hits: u64,
    pub(crate) misses_in_view: u32,
    pub(crate) samples: Vec<ViewSample>,
    pub(crate) next_sample: usize,
    /// The tracker's grid cell of `bbox.center` (derived, not saved).
    pub(crate) cell: (i64, i64),
}

impl TrackedObject {
    /// The object's id (never reused).
    pub fn id(&self) -> ObjectId {
        self.id
    }
    /// Its state.
    pub fn state(&self) -> ObjectState {
        self.state
    }
    /// The gravity-aligned box fitted to its views.
    pub fn bbox(&self) -> &ObjectBox {
        &self.bbox
    }
    /// Frame index of its first sighting.
    pub fn first_seen(&self) -> u64 {
        self.first_seen
    }
    /// Frame index of its last sighting.
    pub fn last_seen(&self) -> u64 {
        self.last_seen
    }
    /// How many detections were associated with it (one per frame at most).
    pub fn views(&self) -> u64 {
        self.hits
    }
    /// Every `(label, evidence)`, sorted by category index.
    pub fn evidence(&self) -> &[(Category, f64)] {
        &self.evidence
    }

    /// The label with the most evidence (ties: lowest category index) and that evidence.
    pub fn label(&self) -> (Category, f64) {
        let mut best = self.evidence[0];
        for &(c, e) in &self.evidence[1..] {
            if e > best.1 {
                best = (c, e);
            }
        }
        best
    }

    /// Evidence of `label` and the best evidence of any other label (`E_l`, `E_o`).
    pub fn label_and_other(&self, label: Category) -> (f64, f64) {
        let (mut e_l, mut e_o) = (0.0_f64, 0.0_f64);
        for &(c, e) in &self.evidence {
            if c == label {
                e_l = e;
            } else {
                e_o = e_o.max(e);
            }
        }
        (e_l, e_o)
    }

    /// The object's confidence for 3D evaluation: `E_top / (Σ_l E_l + 1)` — grows with the
    /// evidence gathered and shrinks with label disagreement (spec §5.5.3).
    pub fn score(&self) -> f64 {
        let total: f64 = self.evidence.iter().map(|&(_, e)| e).sum();
        self.label().1 / (total + 1.0)
    }

    pub(crate) fn add_evidence(&mut self, label: Category, p: f64) {
        match self
            .evidence
            .binary_search_by_key(&label.index(), |(c, _)| c.index())
        {
            Ok(i) => self.evidence[i].1 += p,
            Err(i) => self.evidence.insert(i, (label, p)),
        }
    }

    pub(crate) fn add_sample(&mut self, sample: ViewSample) {
        if self.samples.len() < MAX_SAMPLES {
            self.samples.push(sample);
        } else {
            self.samples[self.next_sample] = sample;
        }
        self.next_sample = (self.next_sample + 1) % MAX_SAMPLES;
    }
}

/// Median of `values` (even count: mean of the two middle values), reordering in place.
fn median(values: &mut [f64]) -> f64 {
    let (n, mid) = (values.len(), values.len() / 2);
    let (lower, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    let m = *m;
    if n % 2 == 0 {
        let below = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (below + m)
    } else {
        m
    }
}

/// Views closer than this in azimuth (modulo a half turn) cannot separate width from depth.
const MIN_AZIMUTH_SPREAD_RAD: f64 = 20.0 * std::f64::consts::PI / 180.0;
/// Weight λ of the square-footprint prior in the width/depth fit, in views.
const PRIOR_WEIGHT: f64 = 1.0;

/// Fits the gravity-aligned box to an object's view samples (spec §5.5.2); `max_side` bounds
/// every side (`2·maxScale(l)`). `samples` must not be empty.
pub(crate) fn fit_box(frame: &UpFrame, samples: &[ViewSample], max_side: f64) -> ObjectBox {
    let n = samples.len().min(MAX_SAMPLES);
    let mut buf = [0.0_f64; MAX_SAMPLES];
    let mut fill = |f: &dyn Fn(&ViewSample) -> f64| -> f64 {
        for (b, s) in buf.iter_mut().zip(samples) {
            *b = f(s);
        }
        median(&mut buf[..n])
    };
    let clamp = |x: f64| x.clamp(0.01, max_side.max(0.01));
    // sin/cos of every azimuth once; sin(φ − ψ) and cos(φ − ψ) by the difference formulas.
    let mut trig = [(0.0_f64, 0.0_f64); MAX_SAMPLES];
    for (t, s) in trig.iter_mut().zip(samples) {
        *t = s.azimuth.sin_cos();
    }

    // Width and depth from the apparent widths W_i = w·|sin(φ_i − ψ)| + d·|cos(φ_i − ψ)|, by
    // least squares with a prior pulling both sides towards the median apparent width W̃
    // (weight λ = 1, one view's worth): Σ (W_i − a_i·w − b_i·d)² + λ((w − W̃)² + (d − W̃)²).
    // Few or similar views then give a square footprint instead of a degenerate one.
    let prior = fill(&|s| s.width);
    // Views that can separate width from depth: one at least 20° (modulo a half turn) from the
    // first kept view.
    let (sin_0, cos_0) = trig[0];
    let spread = trig[1..n].iter().any(|&(sin_phi, cos_phi)| {
        (sin_phi * cos_0 - cos_phi * sin_0).abs() >= MIN_AZIMUTH_SPREAD_RAD.sin()
    });
    let (width, depth, yaw) = if spread {
        // The least-squares (w, d) and objective at yaw ψ; `None` when singular.
        let fit = |psi: f64| -> Option<(f64, f64, f64)> {
            let (sin_psi, cos_psi) = psi.sin_cos();
            let (mut aa, mut ab, mut bb) = (PRIOR_WEIGHT, 0.0, PRIOR_WEIGHT);
            let (mut aw, mut bw) = (PRIOR_WEIGHT * prior, PRIOR_WEIGHT * prior);
            let mut ww = 2.0 * PRIOR_WEIGHT * prior * prior;
            for (s, &(sin_phi, cos_phi)) in samples.iter().zip(&trig) {
                let a = (sin_phi * cos_psi - cos_phi * sin_psi).abs();
                let b = (cos_phi * cos_psi + sin_phi * sin_psi).abs();
                aa += a * a;
                ab += a * b;
                bb += b * b;
                aw += a * s.width;
                bw += b * s.width;
                ww += s.width * s.width;
            }
            let det = aa * bb - ab * ab;
            if det <= 1e-12 {
                return None;
            }
            let w = clamp((aw * bb - bw * ab) / det);
            let d = clamp((bw * aa - aw * ab) / det);
            // The objective expanded (prior included).
            let residual =
                ww - 2.0 * (w * aw + d * bw) + w * w * aa + 2.0 * w * d * ab + d * d * bb;
            Some((residual, w, d))
        };
        // Coarse to fine: 10° steps over [0°, 90°), then 2° steps within ±8° of the best
        // (ties: the first evaluated).
        let consider = |best: &mut (f64, f64, f64, f64), deg: f64| {
            let psi = deg.rem_euclid(90.0).to_radians();
            if let Some((r, w, d)) = fit(psi)
                && r < best.0
            {
                *best = (r, w, d, psi);
            }
        };
        let mut best = (f64::INFINITY, prior, prior, 0.0);
        for step in 0..9 {
            consider(&mut best, 10.0 * step as f64);
        }
        let coarse = best.3.to_degrees().round();
        for offset in [-8.0, -6.0, -4.0, -2.0, 2.0, 4.0, 6.0, 8.0] {
            consider(&mut best, coarse + offset);
        }
        (best.1, best.2, best.3)
    } else {
        // One side only: the box faces the mean view direction, square footprint.
        let (s, c) = trig[..n]
            .iter()
            .fold((0.0, 0.0), |(s, c), &(sin, cos)| (s + sin, c + cos));
        let w = clamp(prior);
        (w, w, s.atan2(c) - std::f64::consts::FRAC_PI_2)
    };
    let yaw = wrap_half_turn(yaw);

    // Centre: each view's surface point pushed back by half the box's extent along the view;
    // heights: each view's edge rays cut at the near or far side of the fitted footprint.
    let (sin_yaw, cos_yaw) = yaw.sin_cos();
    let (e1, e3) = (frame.e1.into_inner(), frame.e3.into_inner());
    let mut c1s = [0.0_f64; MAX_SAMPLES];
    let mut c3s = [0.0_f64; MAX_SAMPLES];
    let mut tops = [0.0_f64; MAX_SAMPLES];
    let mut bottoms = [0.0_f64; MAX_SAMPLES];
    for (i, (s, &(sin_phi, cos_phi))) in samples.iter().zip(&trig).enumerate() {
        let sin = sin_phi * cos_yaw - cos_phi * sin_yaw;
        let cos = cos_phi * cos_yaw + sin_phi * sin_yaw;
        let extent = width * cos.abs() + depth * sin.abs();
        let c = s.front.coords + (e1 * cos_phi - e3 * sin_phi) * (0.5 * extent);
        c1s[i] = c.dot(&e1);
        c3s[i] = c.dot(&e3);
        (tops[i], bottoms[i]) = s.heights(extent);
    }
    let (c1, c3) = (median(&mut c1s[..n]), median(&mut c3s[..n]));
    let (top, bottom) = (median(&mut tops[..n]), median(&mut bottoms[..n]));
    let height = clamp(top - bottom);
    let cu = 0.5 * (top + bottom);
    let center = Point3::from(
        frame.e1.into_inner() * c1 + frame.up.into_inner() * cu + frame.e3.into_inner() * c3,
    );
    ObjectBox {
        center,
        size: [width, height, depth],
        yaw,
    }
}

/// `angle` in `[−π/2, π/2)`.
pub(crate) fn wrap_half_turn(angle: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let a = (angle + 0.5 * pi).rem_euclid(pi) - 0.5 * pi;
    if a >= 0.5 * pi { a - pi } else { a }
}
