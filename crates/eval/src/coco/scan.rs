//! A hand-written scanner for the common shape of a COCO results file: an array of objects with
//! exactly the keys `image_id`, `category_id`, `bbox` (4 numbers) and `score`, in any order.
//! It reads a 100k-detection file several times faster than serde (which spends most of
//! `ardet eval`'s time there), and gives up (`None`) on anything else: another key, a
//! duplicate, an escape in a key, a number out of range, malformed JSON. The caller then takes
//! the serde path, which gives the same values where this one succeeds and the precise error
//! where it fails; a test checks that on random and adversarial documents.
//!
//! Numbers are read as serde_json (feature `float_roundtrip`) reads them: an integer literal
//! into an `f64` field is its magnitude converted and negated for a minus sign (`-0` is
//! `-0.0`), an `i64` field takes integer literals only (not `-0`), any other number is the
//! correctly rounded value of its decimal text (Clinger's exact fast path where the digits fit
//! 2^53 and the power of ten is at most 10^22, the standard library's correctly rounded parser
//! otherwise).

use super::CocoDetection;

/// Documents at least this long per part are scanned in parts (a part of 1 MiB is ~11,000
/// detections; below that the split costs more than it saves).
const PART_MIN_BYTES: usize = 1 << 20;
/// Parts per rayon thread: several, so that the threads stay busy to the end when other work
/// shares the pool (`ardet eval` parses the ground truth beside the results).
const PARTS_PER_THREAD: usize = 4;

/// The detections of `text`, or `None` where this scanner does not read it (module docs).
///
/// A long document is cut into parts at detection boundaries and the parts are scanned at
/// once ([`results_in_parts`]); the result is the same as scanning it whole.
pub(super) fn results(text: &str) -> Option<Vec<CocoDetection>> {
    let parts =
        (text.len() / PART_MIN_BYTES).clamp(1, PARTS_PER_THREAD * rayon::current_num_threads());
    results_in_parts(text, parts)
}

/// [`results`] with the document cut into at most `parts` parts.
///
/// A cut is made before a `{` whose previous non-whitespace byte is a `,`, and the parts are
/// scanned as the runs of detections they must be: the first opens the array, the last closes
/// it, and the bytes between two parts are whitespace, the comma and whitespace. That is
/// exact, not a heuristic: in a document of the common shape every `{` opens a detection
/// (its keys are four fixed strings and its values numbers and one array), so the parts of
/// such a document all scan, to its detections in order; and parts that all scan join, with
/// the checked separators, into a document of the common shape. A document that is not of the
/// common shape (a `{` inside a string, say) thus fails in some part, as it fails whole.
fn results_in_parts(text: &str, parts: usize) -> Option<Vec<CocoDetection>> {
    let b = text.as_bytes();
    // `(end of the part before, start of the next)` of each cut.
    let mut cuts = Vec::new();
    let mut from = 0;
    for i in 1..parts {
        let target = (i * b.len() / parts).max(from);
        let Some(cut) = cut_at_or_after(b, target) else {
            break;
        };
        from = cut.1 + 1;
        cuts.push(cut);
    }
    if cuts.is_empty() {
        return run(b, true, true);
    }
    let mut ranges = Vec::with_capacity(cuts.len() + 1);
    let mut start = 0;
    for &(end, next) in &cuts {
        ranges.push(start..end);
        start = next;
    }
    ranges.push(start..b.len());
    let last = ranges.len() - 1;
    use rayon::prelude::*;
    let scanned: Vec<Option<Vec<CocoDetection>>> = ranges
        .into_par_iter()
        .enumerate()
        .map(|(i, range)| run(&b[range], i == 0, i == last))
        .collect();
    let mut out = Vec::with_capacity(scanned.iter().flatten().map(Vec::len).sum());
    for part in scanned {
        out.extend(part?);
    }
    Some(out)
}

/// The first cut at or after `target`: a `{` at `next ≥ target` whose previous non-whitespace
/// byte is a `,` at `end`.
fn cut_at_or_after(b: &[u8], target: usize) -> Option<(usize, usize)> {
    let mut at = target;
    loop {
        let next = at + b.get(at..)?.iter().position(|&c| c == b'{')?;
        let end = b[..next]
            .iter()
            .rposition(|c| !matches!(c, b' ' | b'\t' | b'\n' | b'\r'));
        if let Some(end) = end.filter(|&end| b[end] == b',') {
            return Some((end, next));
        }
        at = next + 1;
    }
}

/// Scans one part: `[` first where `open`, then detections separated by commas, then `]` and
/// the end of the document where `close`, else the end of the part after a detection (the
/// whole document is the part that opens and closes).
fn run(b: &[u8], open: bool, close: bool) -> Option<Vec<CocoDetection>> {
    let mut s = Scanner { b, at: 0 };
    s.skip_ws();
    // A detection is ~90 bytes of JSON: reserve from the size, never more than it allows.
    let mut out = Vec::with_capacity(b.len() / 96);
    if open {
        s.expect(b'[')?;
        s.skip_ws();
        if close && s.peek() == Some(b']') {
            s.at += 1;
            s.skip_ws();
            return (s.at == b.len()).then_some(out);
        }
    }
    loop {
        out.push(s.detection()?);
        s.skip_ws();
        if !close && s.peek().is_none() {
            return Some(out);
        }
        match s.next()? {
            b',' => s.skip_ws(),
            b']' if close => break,
            _ => return None,
        }
    }
    s.skip_ws();
    (s.at == s.b.len()).then_some(out)
}

struct Scanner<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Scanner<'a> {
    #[inline]
    fn peek(&self) -> Option<u8> {
        self.b.get(self.at).copied()
    }

    #[inline]
    fn next(&mut self) -> Option<u8> {
        let c = self.peek()?;
        self.at += 1;
        Some(c)
    }

    #[inline]
    fn expect(&mut self, c: u8) -> Option<()> {
        (self.next()? == c).then_some(())
    }

    /// JSON's whitespace: space, tab, line feed, carriage return.
    #[inline]
    fn skip_ws(&mut self) {
        while let Some(b' ' | b'\t' | b'\n' | b'\r') = self.peek() {
            self.at += 1;
        }
    }

    /// One `{…}` with each of the four keys exactly once, and nothing else.
    fn detection(&mut self) -> Option<CocoDetection> {
        self.expect(b'{')?;
        let (mut image_id, mut category_id, mut bbox, mut score) = (None, None, None, None);
        loop {
            self.skip_ws();
            let key = self.key()?;
            self.skip_ws();
            self.expect(b':')?;
            self.skip_ws();
            match key {
                Key::ImageId if image_id.is_none() => image_id = Some(self.integer()?),
                Key::CategoryId if category_id.is_none() => category_id = Some(self.integer()?),
                Key::Score if score.is_none() => score = Some(self.float()?),
                Key::Bbox if bbox.is_none() => bbox = Some(self.bbox()?),
                _ => return None,
            }
            self.skip_ws();
            match self.next()? {
                b',' => {}
                b'}' => break,
                _ => return None,
            }
        }
        Some(CocoDetection {
            image_id: image_id?,
            category_id: category_id?,
            bbox: bbox?,
            score: score?,
        })
    }

    /// One of the four keys, spelled exactly (another key, or one with an escape, gives up:
    /// serde would ignore or decode it).
    #[inline]
    fn key(&mut self) -> Option<Key> {
        let rest = &self.b[self.at..];
        let (key, len) = [
            (Key::ImageId, &b"\"image_id\""[..]),
            (Key::CategoryId, b"\"category_id\""),
            (Key::Bbox, b"\"bbox\""),
            (Key::Score, b"\"score\""),
        ]
        .into_iter()
        .find_map(|(key, spelled)| rest.starts_with(spelled).then_some((key, spelled.len())))?;
        self.at += len;
        Some(key)
    }

    fn bbox(&mut self) -> Option<[f64; 4]> {
        self.expect(b'[')?;
        let mut v = [0.0; 4];
        for (k, slot) in v.iter_mut().enumerate() {
            self.skip_ws();
            *slot = self.float()?;
            self.skip_ws();
            self.expect(if k == 3 { b']' } else { b',' })?;
        }
        Some(v)
    }

    /// A JSON number at the cursor, `-? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)?`,
    /// scanned once: its sign, its digits as an integer while they fit 19 (the decimal point
    /// dropped), how many of them follow the point, and its extent.
    #[inline]
    fn number(&mut self) -> Option<Number> {
        let start = self.at;
        let negative = self.peek() == Some(b'-');
        if negative {
            self.at += 1;
        }
        // (digits, how many): wrapping, read only where there are at most 19 (no wrap).
        let mut acc = (0u64, 0usize);
        let push = |acc: &mut (u64, usize), c: u8| {
            acc.0 = acc.0.wrapping_mul(10).wrapping_add(u64::from(c - b'0'));
            acc.1 += 1;
        };
        match self.next()? {
            b'0' => push(&mut acc, b'0'),
            c @ b'1'..=b'9' => {
                push(&mut acc, c);
                while let Some(c @ b'0'..=b'9') = self.peek() {
                    push(&mut acc, c);
                    self.at += 1;
                }
            }
            _ => return None,
        }
        let mut fraction = None;
        if self.peek() == Some(b'.') {
            self.at += 1;
            let before = acc.1;
            while let Some(c @ b'0'..=b'9') = self.peek() {
                push(&mut acc, c);
                self.at += 1;
            }
            if acc.1 == before {
                return None;
            }
            fraction = Some(acc.1 - before);
        }
        let mut exponent = false;
        if let Some(b'e' | b'E') = self.peek() {
            self.at += 1;
            if let Some(b'+' | b'-') = self.peek() {
                self.at += 1;
            }
            let e = self.at;
            while let Some(b'0'..=b'9') = self.peek() {
                self.at += 1;
            }
            if self.at == e {
                return None;
            }
            exponent = true;
        }
        Some(Number {
            start,
            negative,
            digits: (acc.1 <= 19).then_some(acc.0),
            fraction,
            exponent,
        })
    }

    /// A JSON integer that fits `i64` (serde refuses a fraction or exponent for an `i64`).
    fn integer(&mut self) -> Option<i64> {
        let n = self.number()?;
        if n.fraction.is_some() || n.exponent {
            return None;
        }
        let magnitude = match n.digits {
            Some(m) => m,
            None => self.magnitude(&n)?,
        };
        if n.negative {
            // serde_json reads `-0` as the float `-0.0`, which an `i64` field refuses.
            if magnitude == 0 {
                return None;
            }
            0i64.checked_sub_unsigned(magnitude)
        } else {
            i64::try_from(magnitude).ok()
        }
    }

    /// The magnitude of an integer literal as serde_json reads it: a `u64` (more than 19
    /// digits are parsed again, checked; past `u64::MAX` it gives up).
    #[cold]
    fn magnitude(&self, n: &Number) -> Option<u64> {
        match n.digits {
            Some(m) => Some(m),
            None => {
                let digits = &self.b[n.start + usize::from(n.negative)..self.at];
                std::str::from_utf8(digits).ok()?.parse().ok()
            }
        }
    }

    /// A JSON number as an `f64`, exactly as serde_json reads it (module docs).
    fn float(&mut self) -> Option<f64> {
        /// Exact powers of ten (10^22 is the largest that is).
        const POW10: [f64; 23] = [
            1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
            1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
        ];
        let n = self.number()?;
        let sign = |v: f64| if n.negative { -v } else { v };
        let value = match (n.digits, n.fraction, n.exponent) {
            // serde_json: an integer literal is its u64 magnitude converted, negated for a
            // minus sign (`-0` is `-0.0`); one past u64::MAX gives up here.
            (Some(m), None, false) => sign(m as f64),
            (None, None, false) => sign(self.magnitude(&n)? as f64),
            // Clinger's fast path: both operands exact, one rounding.
            (Some(m), Some(k), false) if m <= 1 << 53 && k <= 22 => sign(m as f64 / POW10[k]),
            // The standard library's parser is correctly rounded, as serde_json's is with
            // `float_roundtrip`; the text is ASCII (scanned above).
            _ => std::str::from_utf8(&self.b[n.start..self.at])
                .ok()?
                .parse()
                .ok()?,
        };
        // serde_json refuses a number that overflows.
        value.is_finite().then_some(value)
    }
}

/// The four keys of a detection.
#[derive(Clone, Copy)]
enum Key {
    ImageId,
    CategoryId,
    Bbox,
    Score,
}

/// A scanned number (see [`Scanner::number`]).
struct Number {
    start: usize,
    negative: bool,
    /// All the digits as one integer, where there are at most 19.
    digits: Option<u64>,
    /// How many digits follow the decimal point, if there is one.
    fraction: Option<usize>,
    exponent: bool,
}
#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::super::fast;
    use super::*;

    /// Bit patterns, so that `-0.0` and `0.0` differ.
    fn bits(d: &[CocoDetection]) -> Vec<(i64, i64, [u64; 4], u64)> {
        d.iter()
            .map(|d| {
                let b = d.bbox.map(f64::to_bits);
                (d.image_id, d.category_id, b, d.score.to_bits())
            })
            .collect()
    }

    /// The scanner where it reads `text`, checked against serde there.
    fn agree(text: &str) -> Option<Vec<CocoDetection>> {
        let scanned = results(text);
        if let Some(s) = &scanned {
            let serde = fast::results(text);
            // serde also validates sizes; the scanner's caller does that after it.
            if s.iter().all(|d| fast::size_ok(&d.bbox)) {
                let serde =
                    serde.unwrap_or_else(|| panic!("serde refused what the scanner read: {text}"));
                assert_eq!(bits(s), bits(&serde), "{text}");
            }
        }
        scanned
    }

    #[test]
    fn hand_written_cases() {
        let one = |fields: &str| format!("[{{{fields}}}]");
        let d = agree(&one(
            r#""image_id": 3, "category_id":-7,"bbox":[1, 2.5 ,1e1,2E-1], "score":-0"#,
        ))
        .expect("the common shape");
        assert_eq!(d[0].image_id, 3);
        assert_eq!(d[0].category_id, -7);
        assert_eq!(d[0].bbox, [1.0, 2.5, 10.0, 0.2]);
        assert_eq!(d[0].score.to_bits(), (-0.0f64).to_bits());
        // Keys in any order, every JSON whitespace, the empty array.
        agree(&one(
            "\r\n\t\"score\" : 0.125 ,\"bbox\":[0,0,0,0],\"category_id\":1,\"image_id\":2 ",
        ))
        .expect("any order");
        assert_eq!(agree(" [ ] ").expect("empty").len(), 0);
        // Decimals past the fast path (19+ digits, long fractions) and exponents.
        let d = agree(&one(
            r#""image_id":1,"category_id":1,"bbox":[0.1234567890123456789012,123456789012345678.5,2.5e-3,7e22],"score":0.30000000000000004"#,
        ))
        .expect("long numbers");
        assert_eq!(d[0].bbox[0], 0.123_456_789_012_345_68);
        assert_eq!(d[0].score, 0.1 + 0.2);
        // Integer literals of 20 digits up to u64::MAX (past it, serde's own float parse).
        let d = agree(&one(
            r#""image_id":1,"category_id":1,"bbox":[10000000000000000000,18446744073709551615,0,0],"score":-10000000000000000000"#,
        ))
        .expect("20-digit integers");
        assert_eq!(d[0].bbox[..2], [1e19, 18_446_744_073_709_551_615u64 as f64]);
        assert_eq!(d[0].score, -1e19);
        // What it leaves to serde: another key, an escaped key, a duplicate, -0 as an id, an
        // integer past u64, a fraction in an id, trailing text, bad numbers.
        let base = r#""image_id":1,"category_id":1,"bbox":[0,0,1,1],"score":0.5"#;
        for text in [
            one(&format!(r#"{base},"area":1"#)),
            one(r#""image\u005fid":1,"category_id":1,"bbox":[0,0,1,1],"score":0.5"#),
            one(&format!(r#"{base},"score":0.5"#)),
            one(r#""image_id":-0,"category_id":1,"bbox":[0,0,1,1],"score":0.5"#),
            one(r#""image_id":1,"category_id":1,"bbox":[0,0,1,1],"score":123456789012345678901"#),
            one(r#""image_id":1.0,"category_id":1,"bbox":[0,0,1,1],"score":0.5"#),
            one(r#""image_id":1,"category_id":1,"bbox":[0,0,1],"score":0.5"#),
            one(r#""image_id":1,"category_id":1,"bbox":[0,0,1,1],"score":1e400"#),
            one(r#""image_id":1,"category_id":1,"bbox":[0,0,1,1],"score":01"#),
            one(r#""image_id":1,"category_id":1,"bbox":[0,0,1,1],"score":.5"#),
            one(r#""image_id":1,"category_id":1,"bbox":[0,0,1,1]"#),
            format!("[{{{base}}}] x"),
            format!("[{{{base}}},]"),
            String::new(),
        ] {
            assert!(agree(&text).is_none(), "scanned: {text}");
        }
        // serde agrees on the ones it reads: the unknown key is ignored, the escape decoded.
        assert!(fast::results(&one(&format!(r#"{base},"area":1"#))).is_some());
    }

    fn number() -> impl Strategy<Value = String> {
        proptest::string::string_regex(
            "-?(0|[1-9][0-9]{0,21})(\\.[0-9]{1,24})?([eE][+-]?[0-9]{1,3})?",
        )
        .expect("valid regex")
    }

    fn integer() -> impl Strategy<Value = String> {
        proptest::string::string_regex("-?(0|[1-9][0-9]{0,19})").expect("valid regex")
    }

    fn ws() -> impl Strategy<Value = String> {
        proptest::string::string_regex("[ \t\r\n]{0,2}").expect("valid regex")
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Wherever the scanner reads a document, serde reads the same bits (and the scanner
        /// reads every document of the common shape whose numbers are in range).
        #[test]
        fn the_scanner_reads_what_serde_reads(
            dets in proptest::collection::vec(
                (integer(), integer(), [number(), number(), number(), number()], number(), 0..24usize, ws()),
                0..6,
            ),
        ) {
            let text = format!("[{}]", dets.iter().map(|(i, c, b, s, order, w)| {
                let mut fields = [
                    format!("\"image_id\"{w}:{w}{i}"),
                    format!("\"category_id\":{c}{w}"),
                    format!("\"bbox\":[{w}{}]", b.join(&format!(",{w}"))),
                    format!("{w}\"score\":{s}"),
                ];
                // One of the 24 orders.
                let mut k = *order;
                for n in (1..4).rev() {
                    fields.swap(n, k % (n + 1));
                    k /= n + 1;
                }
                format!("{{{}}}", fields.join(","))
            }).collect::<Vec<_>>().join(","));
            let scanned = agree(&text);
            let in_range = dets.iter().all(|(i, c, b, s, _, _)| {
                let id_ok = |t: &str| t.parse::<i64>().is_ok() && t != "-0";
                let float_ok = |t: &str| {
                    let integral = !t.contains(['.', 'e', 'E']);
                    t.parse::<f64>().is_ok_and(f64::is_finite)
                        && (!integral || t.trim_start_matches('-').parse::<u64>().is_ok())
                };
                id_ok(i) && id_ok(c) && b.iter().all(|t| float_ok(t)) && float_ok(s)
            });
            prop_assert_eq!(scanned.is_some(), in_range, "{}", text);
            // In parts (up to one per detection), the same detections, or the same refusal.
            let whole = scanned.as_deref().map(bits);
            for parts in [2, 3, 7] {
                let split = results_in_parts(&text, parts);
                prop_assert_eq!(split.as_deref().map(bits), whole.clone(), "{} parts: {}", parts, text);
            }
        }

        /// Documents cut anywhere a `{` follows a `,`, including inside strings and after a
        /// trailing comma: in parts they are read exactly when they are read whole.
        #[test]
        fn parts_refuse_what_the_whole_refuses(
            dets in proptest::collection::vec(0..6usize, 1..6),
            sep in ws(),
        ) {
            let base = r#""image_id":1,"category_id":2,"bbox":[0,0,1,1],"score":0.5"#;
            let text = format!("[{}]", dets.iter().map(|kind| match kind {
                0 | 1 => format!("{{{base}}}"),
                2 => format!("{{{base},\"note\":\"a,{{b\"}}"),
                3 => format!("{{{base}}}{sep},"),
                4 => format!("{sep}{{{sep}{base}{sep}}}{sep}"),
                _ => format!("{{\"image_id\":{{}},{base}}}"),
            }).collect::<Vec<_>>().join(&format!(",{sep}")));
            let whole = run(text.as_bytes(), true, true).as_deref().map(bits);
            for parts in 1..=8 {
                let split = results_in_parts(&text, parts);
                prop_assert_eq!(split.as_deref().map(bits), whole.clone(), "{} parts: {}", parts, text);
            }
        }
    }

    #[test]
    fn a_long_document_is_read_in_parts_as_it_is_whole() {
        let det = |i: usize| {
            format!(
                r#"{{"image_id":{i},"category_id":{},"bbox":[{}.5,2,3,4],"score":0.{i}}}"#,
                i % 7,
                i % 13
            )
        };
        // Past two parts' minimum, so that `results` itself splits where it has threads.
        let n = 2 * PART_MIN_BYTES / 60;
        let text = format!("[{}]", (0..n).map(det).collect::<Vec<_>>().join(",\n "));
        let whole = run(text.as_bytes(), true, true).expect("the common shape");
        assert_eq!(whole.len(), n);
        for parts in [1, 2, 5] {
            let split = results_in_parts(&text, parts).expect("the common shape in parts");
            assert_eq!(bits(&split), bits(&whole), "{parts} parts");
        }
        assert_eq!(bits(&results(&text).expect("scanned")), bits(&whole));
        // A string with a `{` after a comma, past the middle: refused in parts as whole.
        let bad = text.replacen(
            &det(n * 3 / 4),
            r#"{"image_id":1,"category_id":2,"bbox":[0,0,1,1],"score":0.5,"x":",{"}"#,
            1,
        );
        assert!(run(bad.as_bytes(), true, true).is_none());
        assert!(results_in_parts(&bad, 2).is_none());
    }
}
