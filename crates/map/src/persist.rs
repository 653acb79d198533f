//! Saving and loading a map: a versioned, checksummed binary file, with room for the data of
//! other crates (extension sections).
//!
//! Layout of version 2, the version written (all integers and floats little-endian; floats as
//! their IEEE-754 bits, so every `f64` round-trips exactly):
//!
//! ```text
//! magic        8 bytes  "ARDETMAP"
//! version      u32      FORMAT_VERSION (2)
//! payload_len  u64      bytes of payload
//! payload:
//!   k_s, no_geometry_p_map, cell_size_m           3 × f64
//!   n_ranges u32, then per range:                 category index u8, width_m 2 × f64, height_m 2 × f64
//!   n_superpoints u64, then per superpoint, in creation order:
//!     loc                                         3 × f64
//!     n_scores u32, then (category index u8, score f64) sorted by index
//!     n_views  u32, then view                     3 × f64
//!     n_scales u32, then scale                    i32
//!     id                                          u64, strictly increasing, < next_id
//!     last_seen                                   u64, ≤ latest_frame
//!   capacity                                      kind u8 (0 unbounded, 1 bounded), max_superpoints u64 (0 when unbounded)
//!   latest_frame                                  u64, the map's frame clock
//!   next_id                                       u64, the id of the next new superpoint
//!   n_sections u32, then per section:             tag [u8; 8] (unique), len u64, len bytes
//! crc32        u32      CRC-32 (IEEE) of every byte before it
//! ```
//!
//! Version 1 is the same without the per-superpoint `id` and `last_seen` and without anything
//! after the last superpoint; it loads as an unbounded map with ids `0..n`, every `last_seen`
//! and the frame clock 0, `next_id = n` and no sections. Version 2 keeps every byte offset of
//! version 1 up to the first superpoint's `id`, so tools that patch the configuration or the
//! first superpoint read both.
//!
//! Loading reads the whole announced length, checks that nothing follows, verifies the checksum,
//! then decodes and validates everything into a fresh map: a truncated, extended or corrupt file
//! is an error and nothing is half-loaded. Every count and length (superpoints, list entries,
//! sections, section bytes) is checked against the payload bytes left before anything is
//! allocated for it.

use std::collections::BTreeSet;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::Path;

use ardet_core::{Category, ScaleRange, ScaleTable};
use nalgebra::{Point3, Vector3};

use crate::config::{MapCapacity, MapConfig};
use crate::error::MapError;
use crate::map::{OnlineSemanticMap, Superpoint};
use crate::small::SmallList;

/// The magic bytes every map file starts with.
pub const MAGIC: &[u8; 8] = b"ARDETMAP";
/// The file format version this build writes; it reads every version from
/// [`OLDEST_FORMAT_VERSION`] up to this one.
pub const FORMAT_VERSION: u32 = 2;
/// The oldest file format version this build reads.
pub const OLDEST_FORMAT_VERSION: u32 = 1;
const HEADER_LEN: usize = 8 + 4 + 8;
const CRC_LEN: usize = 4;

/// An extension section of a map file: opaque bytes that another crate (an object tracker, say)
/// stores in the same checksummed, atomically saved file as the map, under an 8-byte tag.
///
/// The map never interprets the bytes. Tags are any 8 bytes, unique within a file; by
/// convention ASCII, NUL-padded, with a version digit (`*b"TRACKER1"`). Sections come back
/// from [`OnlineSemanticMap::load_with_sections`] in the order they were saved.
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct MapSection {
    /// The section's tag.
    pub tag: [u8; 8],
    /// Its contents.
    pub bytes: Vec<u8>,
}

impl MapSection {
    /// A section of `bytes` tagged `tag`.
    pub fn new(tag: [u8; 8], bytes: Vec<u8>) -> Self {
        MapSection { tag, bytes }
    }
}

impl std::fmt::Debug for MapSection {
    /// The tag and the length only: sections can hold megabytes.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MapSection")
            .field("tag", &format_args!("b\"{}\"", self.tag.escape_ascii()))
            .field("len", &self.bytes.len())
            .finish()
    }
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), slicing by 8 bytes.
#[derive(Debug, Clone, Copy)]
struct Crc32(u32);

/// `CRC_TABLES[0]` is the classic byte table; `CRC_TABLES[k][b]` is the CRC of byte `b`
/// followed by `k` zero bytes.
const CRC_TABLES: [[u32; 256]; 8] = {
    let mut tables = [[0u32; 256]; 8];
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
        tables[0][i] = c;
        i += 1;
    }
    let mut t = 1;
    while t < 8 {
        let mut i = 0;
        while i < 256 {
            let prev = tables[t - 1][i];
            tables[t][i] = (prev >> 8) ^ tables[0][(prev & 0xFF) as usize];
            i += 1;
        }
        t += 1;
    }
    tables
};

impl Crc32 {
    fn new() -> Self {
        Crc32(0xFFFF_FFFF)
    }
    fn update(&mut self, bytes: &[u8]) {
        let t = &CRC_TABLES;
        let mut c = self.0;
        let mut chunks = bytes.chunks_exact(8);
        for b in &mut chunks {
            let lo = c ^ u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            c = t[7][(lo & 0xFF) as usize]
                ^ t[6][((lo >> 8) & 0xFF) as usize]
                ^ t[5][((lo >> 16) & 0xFF) as usize]
                ^ t[4][(lo >> 24) as usize]
                ^ t[3][b[4] as usize]
                ^ t[2][b[5] as usize]
                ^ t[1][b[6] as usize]
                ^ t[0][b[7] as usize];
        }
        for &b in chunks.remainder() {
            c = t[0][((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8);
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
    fn u64(&mut self, v: u64) -> std::io::Result<()> {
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

/// Refuses what the format cannot hold: duplicate tags, more than `u32::MAX` sections.
fn check_sections(sections: &[MapSection]) -> Result<u32, MapError> {
    let n = u32::try_from(sections.len()).map_err(|_| MapError::InvalidSections {
        reason: format!("{} sections, at most u32::MAX", sections.len()),
    })?;
    let mut tags = BTreeSet::new();
    for s in sections {
        if !tags.insert(s.tag) {
            return Err(MapError::InvalidSections {
                reason: format!("two sections share the tag b\"{}\"", s.tag.escape_ascii()),
            });
        }
    }
    Ok(n)
}

impl OnlineSemanticMap {
    /// Writes the map (configuration, every superpoint, the frame clock) to `w`, in format
    /// version 2 with no extension section. Buffer `w` if it is a file.
    pub fn save(&self, w: impl Write) -> Result<(), MapError> {
        self.save_with_sections(w, &[])
    }

    /// [`OnlineSemanticMap::save`], followed by `sections` in their order, all under the file's
    /// one checksum. Fails before writing anything when two sections share a tag.
    pub fn save_with_sections(
        &self,
        w: impl Write,
        sections: &[MapSection],
    ) -> Result<(), MapError> {
        let n_sections = check_sections(sections)?;
        let ranges: Vec<(Category, ScaleRange)> =
            self.config().scales.iter().map(|(c, r)| (c, *r)).collect();
        let mut payload_len: u64 = 3 * 8 + 4 + ranges.len() as u64 * (1 + 4 * 8) + 8;
        for sp in self.live_superpoints() {
            payload_len += 3 * 8
                + 4
                + sp.scores.as_slice().len() as u64 * 9
                + 4
                + sp.views.as_slice().len() as u64 * 24
                + 4
                + sp.scales.as_slice().len() as u64 * 4
                + 8
                + 8;
        }
        payload_len += 1 + 8 + 8 + 8 + 4;
        for s in sections {
            payload_len = payload_len.saturating_add(8 + 8 + s.bytes.len() as u64);
        }
        let mut out = CrcWriter {
            inner: w,
            crc: Crc32::new(),
        };
        out.put(MAGIC)?;
        out.u32(FORMAT_VERSION)?;
        out.u64(payload_len)?;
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
        out.u64(self.len() as u64)?;
        for sp in self.live_superpoints() {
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
            out.u64(sp.id as u64)?;
            out.u64(sp.last_seen)?;
        }
        let (kind, max) = match config.capacity {
            MapCapacity::Unbounded => (0u8, 0u64),
            MapCapacity::Bounded { max_superpoints } => (1, max_superpoints as u64),
        };
        out.put(&[kind])?;
        out.u64(max)?;
        out.u64(self.latest_frame())?;
        out.u64(self.next_id() as u64)?;
        out.u32(n_sections)?;
        for s in sections {
            out.put(&s.tag)?;
            out.u64(s.bytes.len() as u64)?;
            out.put(&s.bytes)?;
        }
        let crc = out.crc.value();
        out.inner.write_all(&crc.to_le_bytes())?;
        out.inner.flush()?;
        Ok(())
    }

    /// Reads a map written by [`OnlineSemanticMap::save`] (or by `save_with_sections`, whose
    /// sections are checked and dropped): the same configuration and the same superpoints,
    /// every `f64` bit-exact. Reads format versions 1 and 2.
    pub fn load(r: impl Read) -> Result<Self, MapError> {
        Self::load_with_sections(r).map(|(map, _)| map)
    }

    /// [`OnlineSemanticMap::load`], also returning the file's extension sections in file order
    /// (none for a version-1 file).
    pub fn load_with_sections(mut r: impl Read) -> Result<(Self, Vec<MapSection>), MapError> {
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
        if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&version) {
            return Err(MapError::UnsupportedVersion {
                found: version,
                oldest: OLDEST_FORMAT_VERSION,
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
        decode_payload(payload, version)
    }

    /// [`OnlineSemanticMap::save`] to a file, atomically (see
    /// [`OnlineSemanticMap::save_to_path_with_sections`]).
    pub fn save_to_path(&self, path: impl AsRef<Path>) -> Result<(), MapError> {
        self.save_to_path_with_sections(path, &[])
    }

    /// [`OnlineSemanticMap::save_with_sections`] to a file, atomically: the file is written to a
    /// temporary file beside `path` (`.<name>.tmp-<pid>-<n>`), flushed to disk (`fsync`), renamed
    /// over `path`, and the folder is synced. A crash, a `kill -9` or a full disk at any moment
    /// leaves either the previous file or the new one, whole; never a torn or empty file.
    /// Errors name the file; on error the temporary file is removed.
    ///
    /// A save that is killed leaves its temporary file behind. On Linux, each successful save
    /// then removes the temporaries of earlier saves to the same `path` whose process is gone
    /// (its pid has no `/proc` entry) and that belong to the same user as the saved file; a
    /// save in flight in this process or another live one is never touched. (Only a save
    /// running in another pid namespace on a shared folder could look dead; it would then
    /// fail with an error, its own target untouched.) Elsewhere stale temporaries stay.
    pub fn save_to_path_with_sections(
        &self,
        path: impl AsRef<Path>,
        sections: &[MapSection],
    ) -> Result<(), MapError> {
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
        let tmp = folder.join(temporary_name(&name, std::process::id(), n));
        let write = || -> Result<(), MapError> {
            let file = File::create(&tmp)?;
            let mut w = BufWriter::with_capacity(1 << 16, file);
            self.save_with_sections(&mut w, sections)?;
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
        })?;
        remove_stale_temporaries(folder, &name, path);
        Ok(())
    }

    /// [`OnlineSemanticMap::load`] from a file; errors name the file.
    pub fn load_from_path(path: impl AsRef<Path>) -> Result<Self, MapError> {
        Self::load_from_path_with_sections(path).map(|(map, _)| map)
    }

    /// [`OnlineSemanticMap::load_with_sections`] from a file; errors name the file.
    pub fn load_from_path_with_sections(
        path: impl AsRef<Path>,
    ) -> Result<(Self, Vec<MapSection>), MapError> {
        let path = path.as_ref();
        let read = || -> Result<(Self, Vec<MapSection>), MapError> {
            let file = File::open(path)?;
            Self::load_with_sections(BufReader::new(file))
        };
        read().map_err(|e| e.with_path(path))
    }
}

/// The temporary file of save number `n` of process `pid` to a file named `name`.
fn temporary_name(name: &str, pid: u32, n: u64) -> String {
    format!(".{name}.tmp-{pid}-{n}")
}

/// The pid in `file_name` when it is a temporary file of a save to `name`
/// ([`temporary_name`]), exactly.
fn temporary_pid(file_name: &str, name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix('.')?.strip_prefix(name)?;
    let (pid, n) = rest.strip_prefix(".tmp-")?.split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !(digits(pid) && digits(n)) {
        return None;
    }
    n.parse::<u64>().ok()?;
    pid.parse().ok()
}

/// Removes the temporaries of dead saves to `path` (see
/// [`OnlineSemanticMap::save_to_path_with_sections`]); best effort, errors ignored.
#[cfg(target_os = "linux")]
fn remove_stale_temporaries(folder: &Path, name: &str, path: &Path) {
    use std::os::unix::fs::MetadataExt;

    // Without procfs, a live process cannot be told from a dead one: touch nothing.
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(owner) = std::fs::metadata(path).map(|m| m.uid()) else {
        return;
    };
    let Ok(entries) = std::fs::read_dir(folder) else {
        return;
    };
    let me = std::process::id();
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(pid) = file_name.to_str().and_then(|f| temporary_pid(f, name)) else {
            continue;
        };
        if pid == me || Path::new(&format!("/proc/{pid}")).exists() {
            continue;
        }
        let ours = entry
            .metadata()
            .is_ok_and(|m| m.is_file() && m.uid() == owner);
        if ours {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Stale temporaries are only removed on Linux.
#[cfg(not(target_os = "linux"))]
fn remove_stale_temporaries(_folder: &Path, _name: &str, _path: &Path) {}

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

impl<'a> Cursor<'a> {
    /// The next `len` bytes; `len` must have been checked against the bytes left.
    fn slice(&mut self, len: usize, what: &str) -> Result<&'a [u8], MapError> {
        let end = self.pos.checked_add(len).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(self.corrupt(format!("payload ends inside {what}")));
        };
        let bytes = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(bytes)
    }

    /// A `u64` that must fit in `usize` (ids, budgets).
    fn usize(&mut self, what: &str) -> Result<usize, MapError> {
        let v = self.u64(what)?;
        usize::try_from(v).map_err(|_| self.corrupt(format!("{what} {v} does not fit in usize")))
    }
}

fn decode_payload(
    payload: &[u8],
    version: u32,
) -> Result<(OnlineSemanticMap, Vec<MapSection>), MapError> {
    let v2 = version >= 2;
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
    // The capacity comes after the superpoints (version 2); it is checked there.
    let mut config = MapConfig {
        k_s,
        no_geometry_p_map,
        scales,
        cell_size_m,
        capacity: MapCapacity::Unbounded,
    };
    config.validate().map_err(|e| c.corrupt(e.to_string()))?;

    let min_superpoint_bytes = if v2 { 24 + 12 + 16 } else { 24 + 12 };
    let n_sp = c.count("superpoint count", min_superpoint_bytes, true)?;
    let mut superpoints = Vec::with_capacity(n_sp);
    let mut max_last_seen = 0u64;
    for i in 0..n_sp {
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
        let (id, last_seen) = if v2 {
            let at = c.pos;
            let id = c.usize("superpoint id")?;
            if superpoints
                .last()
                .is_some_and(|prev: &Superpoint| prev.id >= id)
            {
                return Err(MapError::Corrupt {
                    offset: HEADER_LEN + at,
                    reason: format!("superpoint ids not strictly increasing (id {id})"),
                });
            }
            (id, c.u64("last_seen")?)
        } else {
            (i, 0)
        };
        max_last_seen = max_last_seen.max(last_seen);
        superpoints.push(Superpoint {
            loc,
            scores: SmallList::from_vec(scores),
            views: SmallList::from_vec(views),
            scales: SmallList::from_vec(scales),
            id,
            last_seen,
            alive: true,
        });
    }

    let (latest_frame, next_id, sections) = if v2 {
        let at = c.pos;
        let kind = c.u8("capacity kind")?;
        let max = c.u64("max_superpoints")?;
        config.capacity = match (kind, max) {
            (0, 0) => MapCapacity::Unbounded,
            (1, max) => MapCapacity::Bounded {
                max_superpoints: usize::try_from(max).unwrap_or(usize::MAX),
            },
            (0, max) => {
                return Err(c.corrupt(format!("unbounded capacity with max_superpoints {max}")));
            }
            (kind, _) => {
                return Err(MapError::Corrupt {
                    offset: HEADER_LEN + at,
                    reason: format!("capacity kind {kind} (0 unbounded, 1 bounded)"),
                });
            }
        };
        let corrupt_at = |reason: String| MapError::Corrupt {
            offset: HEADER_LEN + at,
            reason,
        };
        config.validate().map_err(|e| corrupt_at(e.to_string()))?;
        if let Some(max) = config.capacity.max_superpoints()
            && n_sp > max
        {
            return Err(corrupt_at(format!(
                "{n_sp} superpoints in a map bounded to {max}"
            )));
        }
        let latest_frame = c.u64("latest_frame")?;
        if max_last_seen > latest_frame {
            return Err(c.corrupt(format!(
                "a superpoint last seen at frame {max_last_seen}, after latest_frame {latest_frame}"
            )));
        }
        let next_id = c.usize("next_id")?;
        if let Some(last) = superpoints.last()
            && last.id >= next_id
        {
            return Err(c.corrupt(format!(
                "superpoint id {} not below next_id {next_id}",
                last.id
            )));
        }
        let n_sections = c.count("section count", 16, false)?;
        let mut sections = Vec::with_capacity(n_sections);
        let mut tags = BTreeSet::new();
        for _ in 0..n_sections {
            let tag = c.take::<8>("section tag")?;
            if !tags.insert(tag) {
                return Err(c.corrupt(format!(
                    "section tag b\"{}\" listed twice",
                    tag.escape_ascii()
                )));
            }
            let len = c.count("section length", 1, true)?;
            let bytes = c.slice(len, "a section")?.to_vec();
            sections.push(MapSection { tag, bytes });
        }
        (latest_frame, next_id, sections)
    } else {
        (0, n_sp, Vec::new())
    };
    if c.pos != payload.len() {
        let what = if v2 {
            "the last section"
        } else {
            "the last superpoint"
        };
        return Err(c.corrupt(format!("{} bytes left after {what}", payload.len() - c.pos)));
    }
    let map = OnlineSemanticMap::from_parts(config, superpoints, latest_frame, next_id);
    Ok((map, sections))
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

    /// Slicing by 8 gives the byte-at-a-time CRC for every length and split.
    #[test]
    fn crc32_by_slices_equals_crc32_by_bytes() {
        let data: Vec<u8> = (0u32..300)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
            .collect();
        let bytewise = |bytes: &[u8]| {
            let mut c = 0xFFFF_FFFFu32;
            for &b in bytes {
                c = CRC_TABLES[0][((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8);
            }
            c ^ 0xFFFF_FFFF
        };
        for len in 0..data.len() {
            for split in [0, 1, 3, 8, 13] {
                let split = split.min(len);
                let mut c = Crc32::new();
                c.update(&data[..split]);
                c.update(&data[split..len]);
                assert_eq!(c.value(), bytewise(&data[..len]), "len {len} split {split}");
            }
        }
    }

    #[test]
    fn temporary_names_are_recognised_exactly() {
        let name = temporary_name("map.bin", 123, 4);
        assert_eq!(name, ".map.bin.tmp-123-4");
        assert_eq!(temporary_pid(&name, "map.bin"), Some(123));
        for other in [
            ".map.bin.tmp-123-",
            ".map.bin.tmp--4",
            ".map.bin.tmp-+12-4",
            ".map.bin.tmp-12-4x",
            ".map.bin.tmp-12",
            "map.bin.tmp-12-4",
            ".map.bin",
            ".other.tmp-12-4",
            ".map.bin.tmp-1.tmp-12-4",
        ] {
            assert_eq!(temporary_pid(other, "map.bin"), None, "{other}");
        }
        // The temporaries of a file named like a temporary are its own, not the other's.
        assert_eq!(
            temporary_pid(".map.bin.tmp-1.tmp-12-4", "map.bin.tmp-1"),
            Some(12)
        );
    }
}
