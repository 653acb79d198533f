//! The fuzz targets on stable, in the normal `cargo test --workspace`: for every target,
//!
//! - `<target>::corpus` calls it on every committed seed (`fuzz/seeds/<target>/`, which must
//!   exist and hold at least one file: a missing or empty folder fails, never skips) and every
//!   past crash input (`fuzz/regressions/<target>/`, which must exist; `.gitkeep` and other
//!   dot-files are ignored);
//! - `<target>::mutations` calls it on mutated seeds (byte flips, truncation, deletion,
//!   duplication, splicing with another seed, numbers replaced by or inserted as hostile
//!   tokens such as `1e308`, `-1`, `18446744073709551616`, and hostile `u32`s written into
//!   binary formats), 64 cases from a fixed RNG seed (`PROPTEST_CASES` changes the count).
//!
//! Every input runs in a child process (this test binary again, running only `child::run_one`
//! with the input named by environment variables), as under libFuzzer: a panic, an abort, a
//! single allocation over [`MALLOC_LIMIT`] (libFuzzer's `-malloc_limit_mb`, 2 GiB) or a run
//! past [`DEADLINE`] fails the input, names it and shows the child's last stderr lines, and
//! never takes the other tests down. A failing mutated input is written to
//! `target/tmp/fuzz-failures/<target>/`; copy it into `fuzz/regressions/<target>/` (named after
//! the bug) to keep it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use ardet_fuzz_targets::target_by_name;
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

/// How long one input may run (debug build) before it counts as a hang.
const DEADLINE: Duration = Duration::from_secs(30);

/// The largest single allocation a child may make (as `-rss_limit_mb=2048` makes libFuzzer's
/// default `-malloc_limit_mb`).
const MALLOC_LIMIT: usize = 2048 << 20;

/// Environment variables that turn this binary into a child running one input.
const CHILD_TARGET_VAR: &str = "ARDET_FUZZ_CHILD_TARGET";
const CHILD_INPUT_VAR: &str = "ARDET_FUZZ_CHILD_INPUT";

/// Set in a child: allocations over [`MALLOC_LIMIT`] abort it.
static LIMIT_ALLOCATIONS: AtomicBool = AtomicBool::new(false);

/// The system allocator; in a child, a single allocation over [`MALLOC_LIMIT`] prints its size
/// and aborts (a huge allocation is a bug even where overcommit would let it through).
struct LimitingAllocator;

fn check_size(size: usize) {
    if size > MALLOC_LIMIT && LIMIT_ALLOCATIONS.load(Ordering::Relaxed) {
        // No allocation from here on: format the size on the stack.
        let mut digits = [0u8; 20];
        let mut n = size;
        let mut at = digits.len();
        loop {
            at -= 1;
            digits[at] = b'0' + (n % 10) as u8;
            n /= 10;
            if n == 0 {
                break;
            }
        }
        let mut err = std::io::stderr();
        let _ = err.write_all(b"ardet-fuzz: huge allocation of ");
        let _ = err.write_all(&digits[at..]);
        let _ = err.write_all(b" bytes (over the 2 GiB malloc limit)\n");
        std::process::abort();
    }
}

// SAFETY: every call forwards to `System` with the same arguments; `check_size` only reads an
// atomic and may abort the process, which never unwinds.
unsafe impl GlobalAlloc for LimitingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        check_size(layout.size());
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        check_size(layout.size());
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        check_size(new_size);
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: LimitingAllocator = LimitingAllocator;

fn fuzz_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fuzz"))
}

/// The files of `dir`, sorted, without dot-files; fails when the folder is missing.
fn files_in(dir: &Path) -> Vec<PathBuf> {
    let entries = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{} must exist (cannot read it: {e})", dir.display()));
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.expect("a folder entry").path())
        .filter(|p| p.is_file())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| !n.starts_with('.'))
        })
        .collect();
    files.sort();
    files
}

/// The seeds of `target` (bytes and name); fails when there are none.
fn seeds(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = fuzz_dir().join("seeds").join(target);
    let files = files_in(&dir);
    assert!(
        !files.is_empty(),
        "{} holds no seed: every target needs at least one",
        dir.display()
    );
    files
        .iter()
        .map(|p| {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let bytes =
                std::fs::read(p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()));
            (name, bytes)
        })
        .collect()
}

/// The child side: runs the target and input the environment names (does nothing in a normal
/// test run).
mod child {
    /// One input in a child process (see the crate documentation). Not a test of its own:
    /// ignored in a normal run, run with `--ignored --exact` by `run_target`.
    #[test]
    #[ignore = "the child process of every corpus and mutation test, run by them"]
    fn run_one() {
        let (Ok(target), Ok(input)) = (
            std::env::var(super::CHILD_TARGET_VAR),
            std::env::var(super::CHILD_INPUT_VAR),
        ) else {
            panic!("run only by the corpus and mutation tests (it needs their environment)");
        };
        let f = ardet_fuzz_targets::target_by_name(&target)
            .unwrap_or_else(|| panic!("no target named {target:?}"));
        let bytes = std::fs::read(&input).unwrap_or_else(|e| panic!("cannot read {input}: {e}"));
        super::LIMIT_ALLOCATIONS.store(true, std::sync::atomic::Ordering::Relaxed);
        f(&bytes);
        super::LIMIT_ALLOCATIONS.store(false, std::sync::atomic::Ordering::Relaxed);
    }
}

/// The last `n` lines of `text`.
fn tail(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n      ")
}

/// Runs `target` on `bytes` in a child process; `Err` says why it failed (panic, abort, huge
/// allocation or hang), with the child's last stderr lines.
fn run_target(target: &str, bytes: &[u8]) -> Result<(), String> {
    assert!(
        target_by_name(target).is_some(),
        "no target named {target:?}"
    );
    let dir = tempfile::tempdir().expect("a temporary folder");
    let input = dir.path().join("input");
    std::fs::write(&input, bytes).expect("write the input");
    let stdout_path = dir.path().join("stdout");
    let stderr_path = dir.path().join("stderr");
    let mut child = Command::new(std::env::current_exe().expect("this test binary"))
        .args([
            "--ignored",
            "--exact",
            "child::run_one",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_TARGET_VAR, target)
        .env(CHILD_INPUT_VAR, &input)
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout_path).expect("a stdout file"))
        .stderr(std::fs::File::create(&stderr_path).expect("a stderr file"))
        .spawn()
        .expect("start a child test process");
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for the child") {
            break Some(status);
        }
        if started.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let stdout = std::fs::read_to_string(&stdout_path).unwrap_or_default();
    let stderr = std::fs::read_to_string(&stderr_path).unwrap_or_default();
    match status {
        None => Err(format!(
            "did not finish within {} s (hang?)",
            DEADLINE.as_secs()
        )),
        Some(s) if s.success() && stdout.contains("1 passed") => Ok(()),
        Some(s) => Err(format!(
            "child {s}; its stderr ends:\n      {}",
            tail(&stderr, 6)
        )),
    }
}

/// Every seed and every regression input of `target`.
fn replay_corpus(target: &str) {
    let mut inputs: Vec<(String, Vec<u8>)> = seeds(target)
        .into_iter()
        .map(|(n, b)| (format!("seeds/{target}/{n}"), b))
        .collect();
    for p in files_in(&fuzz_dir().join("regressions").join(target)) {
        let bytes =
            std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()));
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        inputs.push((format!("regressions/{target}/{name}"), bytes));
    }
    let failures: Vec<String> = inputs
        .into_iter()
        .filter_map(|(name, bytes)| {
            run_target(target, &bytes)
                .err()
                .map(|e| format!("{name}: {e}"))
        })
        .collect();
    assert!(
        failures.is_empty(),
        "target {target} fails on committed inputs under fuzz/:\n  {}",
        failures.join("\n  ")
    );
}

/// Tokens that break naive number handling, in text formats.
const HOSTILE_TOKENS: &[&str] = &[
    "1e308",
    "-1e308",
    "1e309",
    "-1",
    "0",
    "-0",
    "1e-320",
    "18446744073709551616",
    "18446744073709551615",
    "9223372036854775808",
    "-9223372036854775809",
    "4294967296",
    "4294967295",
    "2147483648",
    "65536",
    "NaN",
    "inf",
    "null",
    "\"\"",
    "[]",
    "{}",
    "[[[[[[[[[[[[[[[[",
    "\u{0}",
    "\u{feff}",
    "\n",
];

/// `u32`s that break naive length and dimension handling, in binary formats.
const HOSTILE_U32: &[u32] = &[
    0,
    1,
    2,
    3,
    84,
    85,
    0x7FFF_FFFF,
    0x8000_0000,
    u32::MAX,
    u32::MAX - 1,
    0x7F80_0000, // +inf as f32
    0xFF80_0000, // -inf as f32
    0x7FC0_0000, // NaN as f32
    0x0000_0001, // the smallest subnormal f32
];

/// One edit of a seed.
#[derive(Debug, Clone)]
enum Mutation {
    /// XOR one byte with a non-zero mask.
    FlipByte(Index, u8),
    /// Keep only a prefix.
    Truncate(Index),
    /// Remove up to `len` bytes.
    Delete(Index, u16),
    /// Repeat up to `len` bytes in place.
    Duplicate(Index, u16),
    /// Insert up to `len` bytes of another seed (offset in it, position here).
    Splice(Index, Index, u16, Index),
    /// Insert a hostile token.
    InsertToken(Index, Index),
    /// Replace one number of the text by a hostile token.
    ReplaceNumber(Index, Index),
    /// Overwrite 4 bytes with a hostile little-endian `u32`.
    OverwriteU32(Index, Index),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<Index>(), 1u8..=255).prop_map(|(i, m)| Mutation::FlipByte(i, m)),
        any::<Index>().prop_map(Mutation::Truncate),
        (any::<Index>(), 1u16..512).prop_map(|(i, n)| Mutation::Delete(i, n)),
        (any::<Index>(), 1u16..512).prop_map(|(i, n)| Mutation::Duplicate(i, n)),
        (any::<Index>(), any::<Index>(), 1u16..1024, any::<Index>())
            .prop_map(|(s, o, n, at)| Mutation::Splice(s, o, n, at)),
        (any::<Index>(), any::<Index>()).prop_map(|(at, t)| Mutation::InsertToken(at, t)),
        (any::<Index>(), any::<Index>()).prop_map(|(n, t)| Mutation::ReplaceNumber(n, t)),
        (any::<Index>(), any::<Index>()).prop_map(|(at, v)| Mutation::OverwriteU32(at, v)),
    ]
}

/// The byte ranges of the numbers of `bytes` (runs of `[0-9.eE+-]` holding a digit).
fn number_ranges(bytes: &[u8]) -> Vec<(usize, usize)> {
    let is_num = |b: u8| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-');
    let mut ranges = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if is_num(bytes[i]) {
            let start = i;
            while i < bytes.len() && is_num(bytes[i]) {
                i += 1;
            }
            if bytes[start..i].iter().any(u8::is_ascii_digit) {
                ranges.push((start, i));
            }
        } else {
            i += 1;
        }
    }
    ranges
}

fn apply(mut bytes: Vec<u8>, m: &Mutation, seeds: &[(String, Vec<u8>)]) -> Vec<u8> {
    // A position in 0..=len.
    let pos = |i: &Index, len: usize| i.index(len + 1);
    match m {
        Mutation::FlipByte(i, mask) => {
            if !bytes.is_empty() {
                let at = i.index(bytes.len());
                bytes[at] ^= mask;
            }
        }
        Mutation::Truncate(i) => {
            let at = pos(i, bytes.len());
            bytes.truncate(at);
        }
        Mutation::Delete(i, n) => {
            let at = pos(i, bytes.len());
            let end = (at + usize::from(*n)).min(bytes.len());
            bytes.drain(at..end);
        }
        Mutation::Duplicate(i, n) => {
            let at = pos(i, bytes.len());
            let end = (at + usize::from(*n)).min(bytes.len());
            let copy = bytes[at..end].to_vec();
            bytes.splice(at..at, copy);
        }
        Mutation::Splice(s, o, n, at) => {
            let other = &s.get(seeds).1;
            let from = pos(o, other.len());
            let end = (from + usize::from(*n)).min(other.len());
            let at = pos(at, bytes.len());
            bytes.splice(at..at, other[from..end].iter().copied());
        }
        Mutation::InsertToken(at, t) => {
            let at = pos(at, bytes.len());
            bytes.splice(at..at, t.get(HOSTILE_TOKENS).bytes());
        }
        Mutation::ReplaceNumber(n, t) => {
            let ranges = number_ranges(&bytes);
            if !ranges.is_empty() {
                let (start, end) = *n.get(&ranges);
                bytes.splice(start..end, t.get(HOSTILE_TOKENS).bytes());
            }
        }
        Mutation::OverwriteU32(at, v) => {
            let value = v.get(HOSTILE_U32).to_le_bytes();
            if bytes.len() >= 4 {
                let at = at.index(bytes.len() - 3);
                bytes[at..at + 4].copy_from_slice(&value);
            } else {
                bytes.extend_from_slice(&value);
            }
        }
    }
    bytes
}

/// Where a failing mutated input is kept for the developer.
fn keep_failure(target: &str, bytes: &[u8]) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("fuzz-failures")
        .join(target);
    let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    let path = dir.join(format!("mutated-{hash:016x}"));
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = std::fs::write(&path, bytes);
    }
    path
}

/// 64 (or `PROPTEST_CASES`) mutated seeds of `target`, from a fixed RNG seed.
fn mutated_seeds(target: &'static str) {
    let seeds = seeds(target);
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64);
    let config = Config {
        cases,
        failure_persistence: None,
        max_shrink_time: 60_000,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let strategy = (any::<Index>(), prop::collection::vec(mutation(), 1..6));
    let result = runner.run(&strategy, |(seed, mutations)| {
        let (name, base) = seed.get(&seeds);
        let bytes = mutations
            .iter()
            .fold(base.clone(), |b, m| apply(b, m, &seeds));
        match run_target(target, &bytes) {
            Ok(()) => Ok(()),
            Err(why) => {
                let kept = keep_failure(target, &bytes);
                Err(TestCaseError::fail(format!(
                    "seed {name} mutated by {mutations:?}: {why}; input kept as {} (copy it into \
                     fuzz/regressions/{target}/ named after the bug)",
                    kept.display()
                )))
            }
        }
    });
    if let Err(e) = result {
        panic!("target {target} fails on a mutated seed: {e}");
    }
}

macro_rules! target_tests {
    ($($target:ident),* $(,)?) => {$(
        mod $target {
            /// Every committed seed and regression input.
            #[test]
            fn corpus() {
                super::replay_corpus(stringify!($target));
            }

            /// Mutated seeds.
            #[test]
            fn mutations() {
                super::mutated_seeds(stringify!($target));
            }
        }
    )*};
}

target_tests!(
    session,
    detections,
    coco_eval,
    scale_db,
    map_file,
    replay_stream,
    motion_file,
    obj_manifest,
    decoder_tensors,
    depth_png,
);

/// Every target of the library has its tests above, and its folders under `fuzz/`.
#[test]
fn every_target_has_folders() {
    for target in ardet_fuzz_targets::TARGETS {
        assert!(
            fuzz_dir().join("seeds").join(target).is_dir(),
            "fuzz/seeds/{target}/ is missing"
        );
        assert!(
            fuzz_dir()
                .join("regressions")
                .join(target)
                .join(".gitkeep")
                .is_file(),
            "fuzz/regressions/{target}/.gitkeep is missing"
        );
        assert!(
            fuzz_dir()
                .join("fuzz_targets")
                .join(format!("{target}.rs"))
                .is_file(),
            "fuzz/fuzz_targets/{target}.rs is missing"
        );
    }
}
