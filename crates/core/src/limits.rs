//! The documented limits every input is checked against before it is used, the way
//! image-rs's `Limits` guards its decoders: a number that becomes a size, a count, an index or
//! a loop bound is checked against one of these first (and before anything is allocated for
//! it), so a corrupt or hostile file ends in an error naming the file and the field — never a
//! hang, an abort or a wrapped cast.
//!
//! Each limit is far beyond what a phone's AR session produces and far below where the
//! arithmetic goes wrong:
//!
//! | limit | value | why there |
//! |---|---|---|
//! | [`MAX_COORDINATE_M`] | 1e7 m | above the Earth's radius (an ECEF world fits); the ulp of f64 there is 2 nm, and grid cells of any configured size stay far inside `i64` |
//! | [`MAX_OBJECT_SIZE_M`] | 1e4 m | above any COCO object (a train, an airplane); scale-DB bounds and the map's neighbourhood radii (Alg. 1) derive from it |
//! | [`MAX_IMAGE_SIDE`] | 32,768 px | above a 200-MP phone sensor's long side (16,320) |
//! | [`MAX_IMAGE_PIXELS`] | 2²⁸ px | 268 M pixels: 805 MB as RGB8, 1 GiB as f32 depth |
//! | [`MAX_DEPTH_PIXELS`] | 2²⁴ px | a depth map (4096x4096; phones give 256x192, Kinect-style sensors 640x480) |
//! | [`MAX_TENSOR_ELEMENTS`] | 2²⁸ | 1 GiB of f32: a 4096x4096 NCHW input, or any detector output |
//! | [`MAX_THREADS`] | 256 | worker threads: more only slows down (each spins on a core) |
//! | [`MAX_LINE_BYTES`] | 16 MiB | one JSON line (a frame of `frames.jsonl` with 10,000 points is ~0.6 MB) |
//! | [`MAX_DETECTIONS_PER_FRAME`] | 10,000 | detectors keep ≤ 300 (`max_det`) |
//! | [`MAX_TEXT_FILE_BYTES`] | 64 MiB | a TOML or JSON document read whole (scale DB: 1 MiB, [`MAX_CONFIG_FILE_BYTES`]) |
//! | [`MAX_COCO_FILE_BYTES`] | 1 GiB | a COCO instances or results file (COCO's own train annotations are 450 MB) |
//! | [`MAX_FRAMES`] | 1,000,000 | frames of one generated session (9 h at 30 fps) |
//! | [`MAX_SESSIONS`] | 100,000 | sessions (rooms) of one data set |
//! | [`MAX_DURATION_S`] | 1e6 s | a recording's time span (11.6 days); motion files are minutes |
//!
//! ```
//! use ardet_core::limits;
//! assert!(limits::check_coordinate("loc.x", 3.5).is_ok());
//! let err = limits::check_coordinate("loc.x", 1e29).unwrap_err();
//! assert!(err.to_string().contains("loc.x"));
//! ```

pub use crate::error::readable_number;
use crate::error::{Error, Result};

/// Largest absolute world coordinate, metres.
pub const MAX_COORDINATE_M: f64 = 1e7;
/// Largest object extent or neighbourhood radius, metres.
pub const MAX_OBJECT_SIZE_M: f64 = 1e4;
/// Largest image width or height, pixels.
pub const MAX_IMAGE_SIDE: u32 = 32_768;
/// Largest image area, pixels.
pub const MAX_IMAGE_PIXELS: u64 = 1 << 28;
/// Largest depth map, pixels.
pub const MAX_DEPTH_PIXELS: u64 = 1 << 24;
/// Largest number of elements in one tensor (input or output of a detector).
pub const MAX_TENSOR_ELEMENTS: u64 = 1 << 28;
/// Largest number of worker threads an option may ask for.
pub const MAX_THREADS: usize = 256;
/// Largest line of a JSON-lines file, bytes.
pub const MAX_LINE_BYTES: usize = 16 << 20;
/// Largest number of detections in one frame.
pub const MAX_DETECTIONS_PER_FRAME: usize = 10_000;
/// Points of one frame handed over through the C ABI (ARCore and ARKit give a few hundred to a
/// few thousand; a dense depth back-projection of 256x192 is 49,152).
pub const MAX_POINTS_PER_FRAME: usize = 1 << 22;
/// Largest text document (JSON, TOML) read whole, bytes.
pub const MAX_TEXT_FILE_BYTES: u64 = 64 << 20;
/// Largest COCO instances or results file, bytes.
pub const MAX_COCO_FILE_BYTES: u64 = 1 << 30;
/// Largest configuration file (a scale database, a detector's parameters), bytes.
pub const MAX_CONFIG_FILE_BYTES: u64 = 1 << 20;
/// Largest number of frames of one generated session.
pub const MAX_FRAMES: usize = 1_000_000;
/// Largest number of sessions (rooms) of one data set.
pub const MAX_SESSIONS: usize = 100_000;
/// Largest time span of a recording, seconds.
pub const MAX_DURATION_S: f64 = 1e6;

fn out_of_range(field: &str, value: f64, limit: String) -> Error {
    Error::OutOfRange {
        field: field.to_owned(),
        value,
        limit,
    }
}

/// A world coordinate: finite and `|x| ≤` [`MAX_COORDINATE_M`].
pub fn check_coordinate(field: &str, x: f64) -> Result<f64> {
    if !x.is_finite() {
        return Err(Error::NonFinite {
            field: field.to_owned(),
            value: x,
        });
    }
    if x.abs() > MAX_COORDINATE_M {
        return Err(out_of_range(
            field,
            x,
            format!("|x| ≤ {MAX_COORDINATE_M:e} m (ardet_core::limits::MAX_COORDINATE_M)"),
        ));
    }
    Ok(x)
}

/// Every component of a point or vector through [`check_coordinate`], naming `field.x` etc.
pub fn check_point(field: &str, p: &[f64; 3]) -> Result<()> {
    for (axis, &c) in ["x", "y", "z"].iter().zip(p) {
        if !c.is_finite() || c.abs() > MAX_COORDINATE_M {
            check_coordinate(&format!("{field}.{axis}"), c)?;
        }
    }
    Ok(())
}

/// A metric size or radius: finite, `≥ 0` and `≤` [`MAX_OBJECT_SIZE_M`].
pub fn check_object_size(field: &str, x: f64) -> Result<f64> {
    if !x.is_finite() {
        return Err(Error::NonFinite {
            field: field.to_owned(),
            value: x,
        });
    }
    if !(0.0..=MAX_OBJECT_SIZE_M).contains(&x) {
        return Err(out_of_range(
            field,
            x,
            format!("0 ≤ x ≤ {MAX_OBJECT_SIZE_M:e} m (ardet_core::limits::MAX_OBJECT_SIZE_M)"),
        ));
    }
    Ok(x)
}

/// An image size: both sides in `1..=`[`MAX_IMAGE_SIDE`] and the area ≤ [`MAX_IMAGE_PIXELS`].
/// `field` names the pair, e.g. `intrinsics` (the error says `intrinsics.width`).
pub fn check_image_size(field: &str, width: u64, height: u64) -> Result<()> {
    for (name, v) in [("width", width), ("height", height)] {
        if v == 0 || v > u64::from(MAX_IMAGE_SIDE) {
            return Err(out_of_range(
                &format!("{field}.{name}"),
                v as f64,
                format!("1 ≤ side ≤ {MAX_IMAGE_SIDE} px (ardet_core::limits::MAX_IMAGE_SIDE)"),
            ));
        }
    }
    let area = width * height; // ≤ 2^30: cannot overflow
    if area > MAX_IMAGE_PIXELS {
        return Err(out_of_range(
            &format!("{field}.width·height"),
            area as f64,
            format!("≤ {MAX_IMAGE_PIXELS} pixels (ardet_core::limits::MAX_IMAGE_PIXELS)"),
        ));
    }
    Ok(())
}

/// The element count of a tensor shape, checked: no overflow, ≤ [`MAX_TENSOR_ELEMENTS`].
pub fn tensor_elements(field: &str, shape: &[usize]) -> Result<usize> {
    let mut n: u64 = 1;
    for &d in shape {
        n = u64::try_from(d)
            .ok()
            .and_then(|d| n.checked_mul(d))
            .filter(|&n| n <= MAX_TENSOR_ELEMENTS)
            .ok_or_else(|| {
                out_of_range(
                    field,
                    shape.iter().map(|&d| d as f64).product(),
                    format!(
                        "shape {shape:?}: ≤ {MAX_TENSOR_ELEMENTS} elements \
                         (ardet_core::limits::MAX_TENSOR_ELEMENTS)"
                    ),
                )
            })?;
    }
    usize::try_from(n).map_err(|_| {
        out_of_range(
            field,
            n as f64,
            "elements must fit in this platform's usize".into(),
        )
    })
}

/// A thread count: `1..=`[`MAX_THREADS`].
pub fn check_threads(field: &str, n: usize) -> Result<usize> {
    if n == 0 || n > MAX_THREADS {
        return Err(out_of_range(
            field,
            n as f64,
            format!("1 ≤ threads ≤ {MAX_THREADS} (ardet_core::limits::MAX_THREADS)"),
        ));
    }
    Ok(n)
}

/// A file read whole: its length ≤ `limit` bytes, checked from its metadata before reading.
pub fn check_file_size(field: &str, len: u64, limit: u64) -> Result<()> {
    if len > limit {
        return Err(out_of_range(
            field,
            len as f64,
            format!("files read whole are ≤ {limit} bytes (ardet_core::limits)"),
        ));
    }
    Ok(())
}

/// A time span: finite and `0 ≤ dt ≤` [`MAX_DURATION_S`].
pub fn check_duration(field: &str, dt_s: f64) -> Result<f64> {
    if !dt_s.is_finite() || !(0.0..=MAX_DURATION_S).contains(&dt_s) {
        return Err(out_of_range(
            field,
            dt_s,
            format!("0 ≤ span ≤ {MAX_DURATION_S:e} s (ardet_core::limits::MAX_DURATION_S)"),
        ));
    }
    Ok(dt_s)
}

/// A `u64` read from a file into a narrower integer, without wrapping.
pub fn narrow<T: TryFrom<u64>>(field: &str, v: u64) -> Result<T> {
    T::try_from(v).map_err(|_| {
        out_of_range(
            field,
            v as f64,
            format!("must fit in {} bits", std::mem::size_of::<T>() * 8),
        )
    })
}

/// Reads a whole text file after checking its size against `limit` (before allocating).
pub fn read_text_file(path: &std::path::Path, limit: u64) -> std::io::Result<String> {
    use std::io::Read;
    let file = std::fs::File::open(path)?;
    let len = file.metadata()?.len();
    if len > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{len} bytes: files read whole are ≤ {limit} bytes (ardet_core::limits)"),
        ));
    }
    let mut text = String::with_capacity(len as usize);
    // `take` guards a file that grows while it is read.
    file.take(limit + 1).read_to_string(&mut text)?;
    if text.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("grew beyond {limit} bytes while being read"),
        ));
    }
    Ok(text)
}

/// Reads one line of a JSON-lines stream into `buf` (cleared first), refusing lines longer than
/// [`MAX_LINE_BYTES`] without buffering them. Returns `Ok(false)` at the end of the stream.
pub fn read_line_limited(r: &mut impl std::io::BufRead, buf: &mut String) -> std::io::Result<bool> {
    use std::io::{BufRead, Read};
    buf.clear();
    let mut bytes = Vec::new();
    let n = r
        .by_ref()
        .take(MAX_LINE_BYTES as u64 + 1)
        .read_until(b'\n', &mut bytes)?;
    if n == 0 {
        return Ok(false);
    }
    if n > MAX_LINE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("line longer than {MAX_LINE_BYTES} bytes (ardet_core::limits::MAX_LINE_BYTES)"),
        ));
    }
    if bytes.last() == Some(&b'\n') {
        bytes.pop();
        if bytes.last() == Some(&b'\r') {
            bytes.pop();
        }
    }
    *buf = String::from_utf8(bytes)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tensor_shapes_that_overflow_are_refused() {
        // 84 · 2^62 wraps to 0 in usize arithmetic: the count must not.
        assert!(tensor_elements("t", &[1, 84, 1 << 62]).is_err());
        assert!(tensor_elements("t", &[usize::MAX, usize::MAX]).is_err());
        assert_eq!(tensor_elements("t", &[1, 84, 8400]).ok(), Some(705_600));
        assert_eq!(tensor_elements("t", &[]).ok(), Some(1));
        assert_eq!(tensor_elements("t", &[3, 0]).ok(), Some(0));
    }

    #[test]
    fn image_sizes() {
        assert!(check_image_size("k", 640, 480).is_ok());
        assert!(check_image_size("k", 100_000, 100_000).is_err());
        assert!(check_image_size("k", 32_768, 32_768).is_err()); // 2^30 px
        assert!(check_image_size("k", 0, 1).is_err());
    }

    #[test]
    fn narrowing_never_wraps() {
        assert!(narrow::<u32>("category_id", (1 << 32) + 62).is_err());
        assert_eq!(narrow::<u32>("category_id", 62).ok(), Some(62));
    }

    #[test]
    fn long_lines_are_refused_without_buffering_them() {
        let text = format!("short\n{}\nlast", "x".repeat(MAX_LINE_BYTES + 10));
        let mut r = std::io::BufReader::new(text.as_bytes());
        let mut line = String::new();
        assert!(read_line_limited(&mut r, &mut line).expect("first"));
        assert_eq!(line, "short");
        assert!(read_line_limited(&mut r, &mut line).is_err());
    }
}
