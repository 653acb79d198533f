//! The harness through its library API, no process: a whole ablation equals the merge of its
//! shards run as separate `RunResults` (serialised through `partial.json` and read back), in
//! any order; recorded detections replay to the simulated detector's results; a merge with a
//! missing or foreign shard is refused.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Result;
use ardet_experiment::{
    AblationOptions, DataSpec, DetectorSpec, Partial, Shard, run_ablation, write_ablation_report,
};

fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("dir") {
            let p = entry.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let name = p
                    .strip_prefix(dir)
                    .expect("inside")
                    .to_string_lossy()
                    .into_owned();
                out.insert(name, std::fs::read(&p).expect("file"));
            }
        }
    }
    out
}

fn options(shard: Shard) -> AblationOptions {
    AblationOptions {
        data: DataSpec {
            sessions: 3,
            frames: Some(4),
            size: Some((160, 120)),
            ..DataSpec::default()
        },
        shard,
        seeds: 1,
        list_detections: false,
        tide: false,
        progress: false,
    }
}

#[test]
fn shards_read_back_and_merged_write_the_whole_runs_bytes() -> Result<()> {
    let dir = tempfile::tempdir()?;
    let whole = dir.path().join("whole");
    std::fs::create_dir(&whole)?;
    let outcome = run_ablation(&options(Shard::WHOLE), &whole)?;
    assert!(outcome.stdout.contains("Table 1") && outcome.sessions == 3);

    let mut parts = Vec::new();
    for index in [2, 1, 3] {
        let d = dir.path().join(format!("shard{index}"));
        std::fs::create_dir(&d)?;
        run_ablation(&options(Shard { index, count: 3 }), &d)?;
        parts.push(Partial::read(&d)?);
    }
    let merged_dir = dir.path().join("merged");
    std::fs::create_dir(&merged_dir)?;
    let merged = write_ablation_report(&Partial::merge(parts.clone())?, &merged_dir)?;
    assert_eq!(merged.stdout, outcome.stdout);
    assert_eq!(files(&merged_dir), files(&whole));

    // A missing shard, and a shard of another run (another seed), are refused.
    let two = parts[..2].to_vec();
    assert!(Partial::merge(two).is_err());
    let other = dir.path().join("other");
    std::fs::create_dir(&other)?;
    let mut foreign = options(Shard { index: 2, count: 3 });
    foreign.data.seed = 9;
    run_ablation(&foreign, &other)?;
    let mut mixed = parts;
    mixed[0] = Partial::read(&other)?;
    let e = Partial::merge(mixed)
        .expect_err("foreign shard")
        .to_string();
    assert!(e.contains("another run"), "{e}");
    Ok(())
}

#[test]
fn recorded_detections_replay_to_the_simulated_detectors_report() -> Result<()> {
    let dir = tempfile::tempdir()?;
    let data = dir.path().join("data");
    let config = {
        let spec = options(Shard::WHOLE).data;
        spec.synth_config()
    };
    std::fs::create_dir(&data)?;
    ardet_synth::generate::write_rooms(2, 0, &config, &data, true, &|| {})?;
    let run = |detector: DetectorSpec, out: &str| -> Result<BTreeMap<String, Vec<u8>>> {
        let mut o = options(Shard::WHOLE);
        o.data.from = Some(data.clone());
        o.data.detector = detector;
        let d = dir.path().join(out);
        std::fs::create_dir(&d)?;
        run_ablation(&o, &d)?;
        Ok(files(&d))
    };
    assert_eq!(
        run(DetectorSpec::Sim, "sim")?,
        run(DetectorSpec::Recorded, "recorded")?
    );
    Ok(())
}

#[test]
fn sharded_seeds_merge_into_the_unsharded_seeds_report() -> Result<()> {
    let dir = tempfile::tempdir()?;
    let with = |shard: Shard| {
        let mut o = options(shard);
        o.seeds = 2;
        o.data.sessions = 2;
        o
    };
    let whole = dir.path().join("whole");
    std::fs::create_dir(&whole)?;
    let outcome = run_ablation(&with(Shard::WHOLE), &whole)?;
    assert!(
        outcome.stdout.contains("over 2 seeds (0, 1)"),
        "{}",
        outcome.stdout
    );
    assert!(whole.join("seeds.json").is_file() && whole.join("seed_1/results.json").is_file());
    let mut parts = Vec::new();
    for index in [1, 2] {
        let d = dir.path().join(format!("s{index}"));
        std::fs::create_dir(&d)?;
        run_ablation(&with(Shard { index, count: 2 }), &d)?;
        parts.push(Partial::read(&d)?);
    }
    let merged = dir.path().join("merged");
    std::fs::create_dir(&merged)?;
    let text = write_ablation_report(&Partial::merge(parts)?, &merged)?.stdout;
    assert_eq!(text, outcome.stdout);
    assert_eq!(files(&merged), files(&whole));
    Ok(())
}

#[test]
fn the_harness_records_what_synth_records() -> Result<()> {
    use ardet_experiment::detection_pass::record_session;
    use ardet_experiment::{AblationSetup, DetectorChoice};
    let config = options(Shard::WHOLE).data.synth_config();
    let session = ardet_synth::generate::generate_session(3, &config)?;
    let setup = AblationSetup::new(
        DetectorChoice::Sim(Box::default()),
        ardet_scale::ScaleDb::shipped(),
    );
    let ours = record_session(&setup, &session, 0)?;
    let synth = ardet_synth::sim_detector::record_session(&Default::default(), &session, 0)?;
    assert_eq!(ours, synth);
    assert!(ours.has_view(ardet_core::View::Original) && ours.has_view(ardet_core::View::Upright));
    Ok(())
}
