//! The object stage's state as bytes, for the `OBJECTS1` section of the map file (spec
//! §5.5.6): the map crate stores it opaquely in its versioned, CRC-checked file.
//!
//! Layout (little-endian; floats as IEEE-754 bits, so every `f64` round-trips exactly):
//!
//! ```text
//! version u32 (= 1)
//! config: gate_distance f64, min_iou f64, label_share f64, merge_distance f64, confirm_hits u32,
//!         lost_after_frames u32, tentative_timeout_frames u32, min_start_p f64,
//!         max_objects u64 (0 = unbounded), rescore u8,
//!         n_ranges u32, then (category index u8, width 2 × f64, height 2 × f64)
//! frame: present u8, then up, e1, e3 (9 × f64)
//! next_id u64
//! n_objects u64, then per object:
//!   id u64, state u8, n_evidence u32, then (category index u8, evidence f64),
//!   center 3 × f64, size 3 × f64, yaw f64, first_seen u64, last_seen u64, hits u64,
//!   misses_in_view u32, n_samples u32, then (azimuth, width, front 3 ×, eye_height, range,
//!   top_slope, bottom_slope: 9 × f64),
//!   next_sample u32
//! ```
//!
//! Decoding checks every count against the bytes that remain before allocating, every value's
//! domain, and that nothing follows.

use ardet_core::{Category, ObjectId, ScaleRange, ScaleTable};
use nalgebra::{Point3, Unit, Vector3};

use crate::config::ObjectConfig;
use crate::error::ObjectError;
use crate::object::{MAX_SAMPLES, ObjectBox, ObjectState, TrackedObject, UpFrame, ViewSample};
use crate::tracker::ObjectTracker;

/// The tag of the object stage's section in the map file.
pub const SECTION_TAG: [u8; 8] = *b"OBJECTS1";
/// The version of the section's layout.
pub const SECTION_VERSION: u32 = 1;

struct Out(Vec<u8>);

impl Out {
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn vec3(&mut self, v: &Vector3<f64>) {
        v.iter().for_each(|&x| self.f64(x));
    }
}

fn count_u32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

impl ObjectTracker {
    /// The stage's whole state (configuration, gravity frame, id counter, every object) as
    /// the bytes of its map-file section.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut o = Out(Vec::with_capacity(128 + self.objects.len() * 400));
        o.u32(SECTION_VERSION);
        let c = &self.config;
        o.f64(c.gate_distance);
        o.f64(c.min_iou);
        o.f64(c.label_share);
        o.f64(c.merge_distance);
        o.u32(c.confirm_hits);
        o.u32(c.lost_after_frames);
        o.u32(c.tentative_timeout_frames);
        o.f64(c.min_start_p);
        o.u64(c.max_objects.map_or(0, |n| n as u64));
        o.u8(u8::from(c.rescore));
        let ranges: Vec<_> = c.scales.iter().collect();
        o.u32(count_u32(ranges.len()));
        for (cat, r) in ranges {
            o.u8(cat.index() as u8);
            r.width_m.iter().chain(&r.height_m).for_each(|&v| o.f64(v));
        }
        match &self.frame {
            Some(f) => {
                o.u8(1);
                o.vec3(&f.up);
                o.vec3(&f.e1);
                o.vec3(&f.e3);
            }
            None => o.u8(0),
        }
        o.u64(self.next_id);
        o.u64(self.objects.len() as u64);
        for obj in &self.objects {
            o.u64(obj.id.0);
            o.u8(obj.state.code());
            o.u32(count_u32(obj.evidence.len()));
            for &(cat, e) in &obj.evidence {
                o.u8(cat.index() as u8);
                o.f64(e);
            }
            o.vec3(&obj.bbox.center.coords);
            obj.bbox.size.iter().for_each(|&v| o.f64(v));
            o.f64(obj.bbox.yaw);
            o.u64(obj.first_seen);
            o.u64(obj.last_seen);
            o.u64(obj.hits);
            o.u32(obj.misses_in_view);
            o.u32(count_u32(obj.samples.len()));
            for s in &obj.samples {
                o.f64(s.azimuth);
                o.f64(s.width);
                o.vec3(&s.front.coords);
                o.f64(s.eye_height);
                o.f64(s.range);
                o.f64(s.top_slope);
                o.f64(s.bottom_slope);
            }
            o.u32(count_u32(obj.next_sample));
        }
        o.0
    }

    /// Reads the bytes of [`ObjectTracker::to_bytes`] back into the same state.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ObjectError> {
        let mut r = In { bytes, pos: 0 };
        let version = r.u32()?;
        if version != SECTION_VERSION {
            return Err(r.corrupt(format!(
                "object section version {version}; this build reads version {SECTION_VERSION}"
            )));
        }
        let mut config = ObjectConfig {
            gate_distance: r.f64()?,
            min_iou: r.f64()?,
            label_share: r.f64()?,
            merge_distance: r.f64()?,
            confirm_hits: r.u32()?,
            lost_after_frames: r.u32()?,
            tentative_timeout_frames: r.u32()?,
            min_start_p: r.f64()?,
            max_objects: match r.u64()? {
                0 => None,
                n => Some(usize::try_from(n).map_err(|_| r.corrupt("max_objects overflows"))?),
            },
            rescore: match r.u8()? {
                0 => false,
                1 => true,
                v => return Err(r.corrupt(format!("rescore flag {v} is neither 0 nor 1"))),
            },
            scales: ScaleTable::new(),
        };
        let n_ranges = r.count(33)?;
        for _ in 0..n_ranges {
            let cat = r.category()?;
            let range = ScaleRange::new([r.f64()?, r.f64()?], [r.f64()?, r.f64()?])
                .map_err(|e| r.corrupt(format!("scale range: {e}")))?;
            if config.scales.insert(cat, range).is_some() {
                return Err(r.corrupt(format!("scale range of {:?} twice", cat.name())));
            }
        }
        config
            .validate()
            .map_err(|e| r.corrupt(format!("configuration: {e}")))?;
        let frame = match r.u8()? {
            0 => None,
            1 => {
                let (up, e1, e3) = (r.unit()?, r.unit()?, r.unit()?);
                Some(UpFrame { up, e1, e3 })
            }
            v => return Err(r.corrupt(format!("frame flag {v} is neither 0 nor 1"))),
        };
        let next_id = r.u64()?;
        // The smallest object is 8 + 1 + 4 + 9 + 7·8 + 3·8 + 4 + 4 + 4 bytes.
        let n_objects = r.count_u64(114)?;
        let mut objects: Vec<Box<TrackedObject>> = Vec::with_capacity(n_objects);
        for _ in 0..n_objects {
            let id = ObjectId(r.u64()?);
            if id.0 >= next_id || objects.last().is_some_and(|p| p.id >= id) {
                return Err(r.corrupt(format!(
                    "object id {} out of order or not below next_id {next_id}",
                    id.0
                )));
            }
            let state = ObjectState::from_code(r.u8()?)
                .ok_or_else(|| r.corrupt("object state code is not 0, 1 or 2"))?;
            let n_evidence = r.count(9)?;
            if n_evidence == 0 || n_evidence > Category::COUNT {
                return Err(r.corrupt(format!("{n_evidence} labels of evidence")));
            }
            let mut evidence: Vec<(Category, f64)> = Vec::with_capacity(n_evidence);
            for _ in 0..n_evidence {
                let cat = r.category()?;
                let e = r.finite()?;
                if evidence
                    .last()
                    .is_some_and(|(c, _)| c.index() >= cat.index())
                {
                    return Err(r.corrupt("evidence labels not sorted"));
                }
                evidence.push((cat, e));
            }
            let center = Point3::from(r.vec3()?);
            let size = [r.finite()?, r.finite()?, r.finite()?];
            let yaw = r.finite()?;
            let (first_seen, last_seen, hits) = (r.u64()?, r.u64()?, r.u64()?);
            let misses_in_view = r.u32()?;
            let n_samples = r.count(72)?;
            if n_samples > MAX_SAMPLES {
                return Err(r.corrupt(format!("{n_samples} view samples (at most {MAX_SAMPLES})")));
            }
            let mut samples = Vec::with_capacity(MAX_SAMPLES);
            for _ in 0..n_samples {
                samples.push(ViewSample {
                    azimuth: r.finite()?,
                    width: r.finite()?,
                    front: Point3::from(r.vec3()?),
                    eye_height: r.finite()?,
                    range: r.finite()?,
                    top_slope: r.finite()?,
                    bottom_slope: r.finite()?,
                });
            }
            let next_sample = r.u32()? as usize;
            if next_sample >= MAX_SAMPLES {
                return Err(r.corrupt(format!("next_sample {next_sample}")));
            }
            objects.push(Box::new(TrackedObject {
                id,
                state,
                evidence,
                bbox: ObjectBox { center, size, yaw },
                first_seen,
                last_seen,
                hits,
                misses_in_view,
                samples,
                next_sample,
                cell: (0, 0),
            }));
        }
        if r.pos != bytes.len() {
            return Err(r.corrupt(format!(
                "{} bytes follow the last object",
                bytes.len() - r.pos
            )));
        }
        Ok(ObjectTracker::from_parts(config, frame, objects, next_id))
    }
}

struct In<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl In<'_> {
    fn corrupt(&self, reason: impl Into<String>) -> ObjectError {
        ObjectError::Corrupt {
            offset: self.pos,
            reason: reason.into(),
        }
    }
    fn take<const N: usize>(&mut self) -> Result<[u8; N], ObjectError> {
        let end = self.pos.checked_add(N).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(self.corrupt(format!("truncated: {N} more bytes expected")));
        };
        let mut out = [0u8; N];
        out.copy_from_slice(&self.bytes[self.pos..end]);
        self.pos = end;
        Ok(out)
    }
    fn u8(&mut self) -> Result<u8, ObjectError> {
        Ok(self.take::<1>()?[0])
    }
    fn u32(&mut self) -> Result<u32, ObjectError> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    fn u64(&mut self) -> Result<u64, ObjectError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    fn f64(&mut self) -> Result<f64, ObjectError> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn finite(&mut self) -> Result<f64, ObjectError> {
        let v = self.f64()?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.corrupt(format!("non-finite value {v}")))
        }
    }
    fn vec3(&mut self) -> Result<Vector3<f64>, ObjectError> {
        Ok(Vector3::new(self.finite()?, self.finite()?, self.finite()?))
    }
    fn unit(&mut self) -> Result<Unit<Vector3<f64>>, ObjectError> {
        let v = self.vec3()?;
        if (v.norm() - 1.0).abs() > 1e-9 {
            return Err(self.corrupt("gravity frame axis is not a unit vector"));
        }
        Ok(Unit::new_unchecked(v))
    }
    fn category(&mut self) -> Result<Category, ObjectError> {
        let i = self.u8()?;
        Category::from_index(usize::from(i))
            .ok_or_else(|| self.corrupt(format!("category index {i} (0..80)")))
    }
    /// A `u32` count of items of at least `min_item_bytes` each, checked against what remains.
    fn count(&mut self, min_item_bytes: usize) -> Result<usize, ObjectError> {
        let n = self.u32()? as usize;
        self.check_room(n, min_item_bytes)
    }
    fn count_u64(&mut self, min_item_bytes: usize) -> Result<usize, ObjectError> {
        let n = usize::try_from(self.u64()?).unwrap_or(usize::MAX);
        self.check_room(n, min_item_bytes)
    }
    fn check_room(&self, n: usize, min_item_bytes: usize) -> Result<usize, ObjectError> {
        let remaining = self.bytes.len() - self.pos;
        if n.checked_mul(min_item_bytes)
            .is_none_or(|need| need > remaining)
        {
            return Err(self.corrupt(format!(
                "count {n} needs at least {min_item_bytes} bytes each, only {remaining} remain"
            )));
        }
        Ok(n)
    }
}
