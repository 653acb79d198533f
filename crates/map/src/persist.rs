//! Saving and loading a map: a versioned, checksummed binary file.
//!
//! Layout (all integers and floats little-endian; floats as their IEEE-754 bits, so every `f64`
//! round-trips exactly):
//!
//! ```text
//! magic        8 bytes  "ARDETMAP"
//! version      u32      FORMAT_VERSION
//! payload_len  u64      bytes of payload
//! payload:
//!   k_s, no_geometry_p_map, cell_size_m           3 × f64
//!   n_ranges u32, then per range:                 category index u8, width_m 2 × f64, height_m 2 × f64
//!   n_superpoints u64, then per superpoint:
//!     loc                                         3 × f64
//!     n_scores u32, then (category index u8, score f64) sorted by index
//!     n_views  u32, then view                     3 × f64
//!     n_scales u32, then scale                    i32
//! crc32        u32      CRC-32 (IEEE) of every byte before it
//! ```
//!
//! Loading reads the whole announced length, checks that nothing follows, verifies the checksum,
//! then decodes and validates everything into a fresh map: a truncated, extended or corrupt file
//! is an error and nothing is half-loaded.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::Path;

use ardet_core::{Category, ScaleRange, ScaleTable};
use nalgebra::{Point3, Vector3};

use crate::config::MapConfig;
use crate::error::MapError;
use crate::map::{OnlineSemanticMap, Superpoint};
use crate::small::SmallList;

/// The magic bytes every map file starts with.
pub const MAGIC: &[u8; 8] = b"ARDETMAP";
/// The file format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;
const HEADER_LEN: usize = 8 + 4 + 8;
const CRC_LEN: usize = 4;

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), table-driven.
#[derive(Debug, Clone, Copy)]
struct Crc32(u32);

const CRC_TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
};

impl Crc32 {
    fn new() -> Self {
        Crc32(0xFFFF_FFFF)
    }
    fn update(&mut self, bytes: &[u8]) {
        let mut c = self.0;
        for &b in bytes {
            c = CRC_TABLE[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8);
        }
        self.0 = c;
    }
    fn value(self) -> u32 {
        self.0 ^ 0xFFFF_FFFF
    }
}

/// A writer that checksums what passes through it.
struct CrcWriter<W: Write> {
    inner: W,
    crc: Crc32,
}

impl<W: Write> CrcWriter<W> {
    fn put(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.crc.update(bytes);
        self.inner.write_all(bytes)
    }
    fn f64(&mut self, v: f64) -> std::io::Result<()> {
        self.put(&v.to_bits().to_le_bytes())
    }
    fn u32(&mut self, v: u32) -> std::io::Result<()> {
        self.put(&v.to_le_bytes())
    }
}

/// A list length as the format's `u32`. Lists are far shorter than `u32::MAX`: at most 80
/// labels (one score each), 80 ranges, views pairwise ≥ 45° apart (a view is appended only when
/// it is ≥ 45° from every view of the superpoint, so a few dozen at most) and distinct scales
/// (`s_diff ≥ 1`; `log2` of an `f64` lies in `[-1074, 1024]`).
fn count_u32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

impl OnlineSemanticMap {
    /// Writes the map (configuration and every superpoint) to `w`. Buffer `w` if it is a file.
    pub fn save(&self, w: impl Write) -> Result<(), MapError> {
        let sps = self.superpoints();
        let ranges: Vec<(Category, ScaleRange)> =
            self.config().scales.iter().map(|(c, r)| (c, *r)).collect();
        let mut payload_len: u64 = 3 * 8 + 4 + ranges.len() as u64 * (1 + 4 * 8) + 8;
        for sp in sps {
            payload_len += 3 * 8
                + 4
                + sp.scores.as_slice().len() as u64 * 9
                + 4
                + sp.views.as_slice().len() as u64 * 24
                + 4
                + sp.scales.as_slice().len() as u64 * 4;
        }
        let mut out = CrcWriter {
            inner: w,
            crc: Crc32::new(),
        };
        out.put(MAGIC)?;
        out.u32(FORMAT_VERSION)?;
        out.put(&payload_len.to_le_bytes())?;
        let config = self.config();
        out.f64(config.k_s)?;
        out.f64(config.no_geometry_p_map)?;
        out.f64(config.cell_size_m)?;
        out.u32(count_u32(ranges.len()))?;
        for (c, r) in &ranges {
            out.put(&[c.index() as u8])?;
            for v in [r.width_m[0], r.width_m[1], r.height_m[0], r.height_m[1]] {
                out.f64(v)?;
            }
        }
        out.put(&(sps.len() as u64).to_le_bytes())?;
        for sp in sps {
            for v in sp.loc.iter() {
                out.f64(*v)?;
            }
            let (scores, views, scales) = (
                sp.scores.as_slice(),
                sp.views.as_slice(),
                sp.scales.as_slice(),
            );
            out.u32(count_u32(scores.len()))?;
            for (c, s) in scores {
                out.put(&[c.index() as u8])?;
                out.f64(*s)?;
            }
            out.u32(count_u32(views.len()))?;
            for v in views {
                for x in v.iter() {
                    out.f64(*x)?;
                }
            }
            out.u32(count_u32(scales.len()))?;
            for s in scales {
                out.put(&s.to_le_bytes())?;
            }
        }
        let crc = out.crc.value();
        out.inner.write_all(&crc.to_le_bytes())?;
        out.inner.flush()?;
        Ok(())
    }

    /// Reads a map written by [`OnlineSemanticMap::save`]: the same configuration and the same
    /// superpoints, every `f64` bit-exact.
    pub fn load(mut r: impl Read) -> Result<Self, MapError> {
        let mut header = [0u8; HEADER_LEN];
        let got = read_up_to(&mut r, &mut header)?;
        let magic_len = got.min(MAGIC.len());
        if header[..magic_len] != MAGIC[..magic_len] || got == 0 {
            return Err(MapError::NotAMapFile {
                found: header[..magic_len].to_vec(),
                expected: MAGIC,
            });
        }
        if got < HEADER_LEN {
            return Err(MapError::Truncated {
                expected_bytes: HEADER_LEN as u64,
                found_bytes: got as u64,
            });
        }
        let version = u32::from_le_bytes([header[8], header[9], header[10], header[11]]);
        if version != FORMAT_VERSION {
            return Err(MapError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&header[12..20]);
        let payload_len = u64::from_le_bytes(len_bytes);
        let expected_bytes = (HEADER_LEN as u64)
            .saturating_add(payload_len)
            .saturating_add(CRC_LEN as u64);
        let rest_len = payload_len.saturating_add(CRC_LEN as u64);
        // No allocation up front from the announced length: a corrupt length only costs what
        // the input really holds.
        let mut rest = Vec::new();
        (&mut r).take(rest_len).read_to_end(&mut rest)?;
        if (rest.len() as u64) < rest_len {
            return Err(MapError::Truncated {
                expected_bytes,
                found_bytes: (HEADER_LEN + rest.len()) as u64,
            });
        }
        if read_up_to(&mut r, &mut [0u8; 1])? != 0 {
            return Err(MapError::TrailingData { expected_bytes });
        }
        let (payload, crc_bytes) = rest.split_at(rest.len() - CRC_LEN);
        let stored = u32::from_le_bytes([crc_bytes[0], crc_bytes[1], crc_bytes[2], crc_bytes[3]]);
        let mut crc = Crc32::new();
        crc.update(&header);
        crc.update(payload);
        let computed = crc.value();
        if stored != computed {
            return Err(MapError::ChecksumMismatch { stored, computed });
        }
        decode_payload(payload)
    }

    /// [`OnlineSemanticMap::save`] to a file, atomically: the map is written to a temporary
    /// file beside `path` (`.<name>.tmp-<pid>-<n>`), flushed to disk (`fsync`), renamed over `path`
    /// and the folder is synced. A crash, a `kill -9` or a full disk at any moment leaves
    /// either the previous file or the new one, whole; never a torn or empty file. Errors name
    /// the file; on error the temporary file is removed.
    pub fn save_to_path(&self, path: impl AsRef<Path>) -> Result<(), MapError> {
        let path = path.as_ref();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let folder = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        // pid and a per-process counter: two saves in flight never share a temporary file.
        static SAVES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = SAVES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = folder.join(format!(".{name}.tmp-{}-{n}", std::process::id()));
        let write = || -> Result<(), MapError> {
            let file = File::create(&tmp)?;
            let mut w = BufWriter::new(file);
            self.save(&mut w)?;
            let file = w.into_inner().map_err(|e| MapError::from(e.into_error()))?;
            file.sync_all()?;
            drop(file);
            std::fs::rename(&tmp, path)?;
            // The rename itself survives a power cut once the folder is synced.
            File::open(folder)?.sync_all()?;
            Ok(())
        };
        write().map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            e.with_path(path)
        })
    }

    /// [`OnlineSemanticMap::load`] from a file; errors name the file.
    pub fn load_from_path(path: impl AsRef<Path>) -> Result<Self, MapError> {
        let path = path.as_ref();
        let read = || -> Result<Self, MapError> {
            let file = File::open(path)?;
            Self::load(BufReader::new(file))
        };
        read().map_err(|e| e.with_path(path))
    }
}

/// Reads until `buf` is full or the input ends; returns the bytes read.
fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> Result<usize, MapError> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e.into()),
        }
    }
    Ok(got)
}

/// A bounds-checked reader over the payload; offsets in errors are file offsets.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn corrupt(&self, reason: impl Into<String>) -> MapError {
        MapError::Corrupt {
            offset: HEADER_LEN + self.pos,
            reason: reason.into(),
        }
    }

    fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N], MapError> {
        let end = self.pos.checked_add(N).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(self.corrupt(format!("payload ends inside {what}")));
        };
        let mut out = [0u8; N];
        out.copy_from_slice(&self.bytes[self.pos..end]);
        self.pos = end;
        Ok(out)
    }

    fn u8(&mut self, what: &str) -> Result<u8, MapError> {
        Ok(self.take::<1>(what)?[0])
    }

    fn u32(&mut self, what: &str) -> Result<u32, MapError> {
        Ok(u32::from_le_bytes(self.take(what)?))
    }

    fn i32(&mut self, what: &str) -> Result<i32, MapError> {
        Ok(i32::from_le_bytes(self.take(what)?))
    }

    fn u64(&mut self, what: &str) -> Result<u64, MapError> {
        Ok(u64::from_le_bytes(self.take(what)?))
    }

    fn finite(&mut self, what: &str) -> Result<f64, MapError> {
        let at = self.pos;
        let v = f64::from_bits(self.u64(what)?);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(MapError::Corrupt {
                offset: HEADER_LEN + at,
                reason: format!("{what} is not finite ({v})"),
            })
        }
    }

    /// A finite coordinate within ±[`ardet_core::limits::MAX_COORDINATE_M`].
    fn coordinate(&mut self, what: &str) -> Result<f64, MapError> {
        let at = self.pos;
        let v = self.finite(what)?;
        if v.abs() > ardet_core::limits::MAX_COORDINATE_M {
            return Err(MapError::Corrupt {
                offset: HEADER_LEN + at,
                reason: format!(
                    "{what} {v} beyond ±{:e} m (ardet_core::limits::MAX_COORDINATE_M)",
                    ardet_core::limits::MAX_COORDINATE_M
                ),
            });
        }
        Ok(v)
    }

    /// A count of items of at least `item_bytes` each, bounded by the bytes left.
    fn count(&mut self, what: &str, item_bytes: usize, wide: bool) -> Result<usize, MapError> {
        let n = if wide {
            self.u64(what)?
        } else {
            u64::from(self.u32(what)?)
        };
        let left = (self.bytes.len() - self.pos) as u64;
        if n.saturating_mul(item_bytes as u64) > left {
            return Err(self.corrupt(format!("{what} {n} does not fit in the {left} bytes left")));
        }
        Ok(n as usize)
    }

    fn category(&mut self, what: &str) -> Result<Category, MapError> {
        let at = self.pos;
        let i = self.u8(what)?;
        Category::from_index(usize::from(i)).ok_or(MapError::Corrupt {
            offset: HEADER_LEN + at,
            reason: format!("{what} {i} is not a category index (0..80)"),
        })
    }
}

fn decode_payload(payload: &[u8]) -> Result<OnlineSemanticMap, MapError> {
    let mut c = Cursor {
        bytes: payload,
        pos: 0,
    };
    let k_s = c.finite("k_s")?;
    let no_geometry_p_map = c.finite("no_geometry_p_map")?;
    let cell_size_m = c.finite("cell_size_m")?;
    let mut scales = ScaleTable::new();
    let n_ranges = c.count("range count", 33, false)?;
    for _ in 0..n_ranges {
        let category = c.category("range category")?;
        let mut v = [0.0; 4];
        for x in &mut v {
            *x = c.finite("scale range bound")?;
        }
        let range = ScaleRange {
            width_m: [v[0], v[1]],
            height_m: [v[2], v[3]],
        };
        if scales.insert(category, range).is_some() {
            return Err(c.corrupt(format!("range of {category} listed twice")));
        }
    }
    let config = MapConfig {
        k_s,
        no_geometry_p_map,
        scales,
        cell_size_m,
    };
    config.validate().map_err(|e| c.corrupt(e.to_string()))?;

    let n_sp = c.count("superpoint count", 24 + 12, true)?;
    let mut superpoints = Vec::with_capacity(n_sp);
    for _ in 0..n_sp {
        let loc = Point3::new(
            c.coordinate("superpoint loc")?,
            c.coordinate("superpoint loc")?,
            c.coordinate("superpoint loc")?,
        );
        let n = c.count("score count", 9, false)?;
        if n == 0 {
            return Err(c.corrupt("superpoint without scores"));
        }
        let mut scores: Vec<(Category, f64)> = Vec::with_capacity(n);
        for _ in 0..n {
            let label = c.category("score label")?;
            let score = c.finite("score")?;
            if scores
                .last()
                .is_some_and(|(prev, _)| prev.index() >= label.index())
            {
                return Err(c.corrupt("score labels not strictly increasing"));
            }
            if score < 0.0 {
                return Err(c.corrupt(format!("negative score {score}")));
            }
            scores.push((label, score));
        }
        let n = c.count("view count", 24, false)?;
        if n == 0 {
            return Err(c.corrupt("superpoint without views"));
        }
        let mut views = Vec::with_capacity(n);
        for _ in 0..n {
            views.push(Vector3::new(
                c.finite("view")?,
                c.finite("view")?,
                c.finite("view")?,
            ));
        }
        let n = c.count("scale count", 4, false)?;
        if n == 0 {
            return Err(c.corrupt("superpoint without scales"));
        }
        let mut scales = Vec::with_capacity(n);
        for _ in 0..n {
            scales.push(c.i32("scale")?);
        }
        superpoints.push(Superpoint {
            loc,
            scores: SmallList::from_vec(scores),
            views: SmallList::from_vec(views),
            scales: SmallList::from_vec(scales),
        });
    }
    if c.pos != payload.len() {
        return Err(c.corrupt(format!(
            "{} bytes left after the last superpoint",
            payload.len() - c.pos
        )));
    }
    Ok(OnlineSemanticMap::from_parts(config, superpoints))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_standard_check_value() {
        let mut c = Crc32::new();
        c.update(b"123456789");
        assert_eq!(c.value(), 0xCBF4_3926);
    }
}
