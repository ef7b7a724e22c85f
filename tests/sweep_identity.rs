//! A sweep folder belongs to one sweep: a fresh sweep does not wipe an earlier one's journal,
//! `--resume` continues only the same scene, spec and shard, and `merge` takes only a complete
//! shard set of one sweep, every shard finished.

mod support {
    pub mod scratch;
    pub mod sweep;
}

use shiftlab::batch::runner::journal_path;
use shiftlab::batch::{SweepOptions, SweepSpec, merge};
use shiftlab::scene::Scene;
use std::path::{Path, PathBuf};

use support::sweep::{scene, sweep};

/// Four cases of 50 ms (a sweep's machinery, not its figures, is tested here).
fn spec(masses: &str) -> SweepSpec {
    let text = format!(
        r#"(set: [(path: "solver.duration_s", value: 0.05)],
            parameters: [(path: "bodies[vehicle].mass_kg", values: List([{masses}]))])"#
    );
    let spec: SweepSpec = shiftlab::scene::parse_ron("<test spec>", &text).expect("parses");
    spec.validate().expect("valid");
    spec
}

fn out(name: &str) -> support::scratch::Scratch {
    support::scratch::unmade("shiftlab_identity", name)
}

/// One worker: the identity checks do not depend on the job count.
fn options(dir: &Path, shard: (usize, usize), resume: bool) -> SweepOptions {
    support::sweep::options(dir, 1, shard, resume)
}

const MASSES: &str = "1900.0, 2000.0, 2100.0, 2200.0";

#[test]
fn a_fresh_sweep_does_not_wipe_an_earlier_journal() {
    let dir = out("fresh");
    sweep(&scene(), &spec(MASSES), &options(&dir, (0, 1), false)).unwrap();
    let journal = std::fs::read_to_string(journal_path(&dir)).unwrap();
    let e = sweep(&scene(), &spec("1.0, 2.0"), &options(&dir, (0, 1), false)).unwrap_err();
    assert!(e.to_string().contains("earlier sweep (4 cases)"), "{e}");
    assert!(e.to_string().contains("--resume"), "{e}");
    assert_eq!(
        std::fs::read_to_string(journal_path(&dir)).unwrap(),
        journal
    );
}

#[test]
fn resume_continues_only_the_same_scene_spec_and_shard() {
    let dir = out("resume");
    let (base, spec) = (scene(), spec(MASSES));
    sweep(&base, &spec, &options(&dir, (0, 2), false)).unwrap();
    let journal = std::fs::read_to_string(journal_path(&dir)).unwrap();
    let refused = |base: &Scene, spec: &SweepSpec, shard, says: &str| {
        let e = sweep(base, spec, &options(&dir, shard, true)).unwrap_err();
        assert!(e.to_string().contains(says), "{e}");
        assert_eq!(
            std::fs::read_to_string(journal_path(&dir)).unwrap(),
            journal
        );
    };
    // Another scene (only the spec used to be compared).
    let mut other = base.clone();
    other.road.grade_rad = 0.05;
    refused(&other, &spec, (0, 2), "the scene");
    // Another spec, with spec.json deleted (its rows used to be kept).
    std::fs::remove_file(dir.join("spec.json")).unwrap();
    refused(&base, &super_spec(), (0, 2), "the spec");
    // Another shard.
    refused(&base, &spec, (1, 2), "the shard (1/2 there, 2/2 here)");
    // Without its identity, a journal is nobody's to continue.
    let identity = std::fs::read(dir.join("sweep.json")).unwrap();
    std::fs::remove_file(dir.join("sweep.json")).unwrap();
    refused(&base, &spec, (0, 2), "cannot be continued");
    // The same sweep resumes.
    std::fs::write(dir.join("sweep.json"), identity).unwrap();
    let report = sweep(&base, &spec, &options(&dir, (0, 2), true)).unwrap();
    assert_eq!((report.ran, report.finished), (0, 2));
}

/// The spec of the tests with one more value.
fn super_spec() -> SweepSpec {
    spec("1900.0, 2000.0, 2100.0, 2200.0, 2300.0")
}

#[test]
fn merge_takes_only_a_complete_finished_shard_set_of_one_sweep() {
    let (base, spec) = (scene(), spec(MASSES));
    let shard_dirs: Vec<_> = (0..3)
        .map(|i| {
            let dir = out(&format!("shard{i}"));
            sweep(&base, &spec, &options(&dir, (i, 3), false)).unwrap();
            dir
        })
        .collect();
    let shards: Vec<PathBuf> = shard_dirs.iter().map(|d| d.to_path_buf()).collect();
    let merged = out("merged");
    let refused = |dirs: &[PathBuf], says: &str| {
        let e = merge(dirs, &merged).unwrap_err();
        assert!(e.to_string().contains(says), "{e}");
    };
    refused(&shards[..2], "shard 3 of 3 missing");
    refused(
        &[shards[0].clone(), shards[1].clone(), shards[1].clone()],
        "are both shard 2/3",
    );
    // A shard of the same spec run on another scene.
    let mut other = base.clone();
    other.road.grade_rad = 0.05;
    let foreign = out("foreign");
    sweep(&other, &spec, &options(&foreign, (2, 3), false)).unwrap();
    refused(
        &[shards[0].clone(), shards[1].clone(), foreign.to_path_buf()],
        "another sweep",
    );
    // An unfinished shard: a case cut from its journal.
    let cut = out("cut");
    std::fs::create_dir_all(&cut).unwrap();
    for f in ["sweep.json", "spec.json"] {
        std::fs::copy(shards[0].join(f), cut.join(f)).unwrap();
    }
    let journal = std::fs::read_to_string(journal_path(&shards[0])).unwrap();
    std::fs::write(journal_path(&cut), journal.lines().next().unwrap()).unwrap();
    refused(
        &[cut.to_path_buf(), shards[1].clone(), shards[2].clone()],
        "shard 1/3 in",
    );
    assert_eq!(merge(&shards, &merged).unwrap(), 4);
    // The merged folder is one whole sweep: it merges on its own.
    assert_eq!(merge(&[merged.to_path_buf()], &out("again")).unwrap(), 4);
}
