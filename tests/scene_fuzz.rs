//! A stable "mini-fuzz" of the scene loader, run by `cargo test`: the bundled scenes mutated by
//! byte flips, truncation, deleted fields, duplicated lines and extreme numbers, each loaded,
//! built and (when that succeeds) run for a few simulated milliseconds. Nothing may panic; every
//! rejection must be a `SceneError` with a message. The cargo-fuzz target in `fuzz/` does the same
//! without bounds, on nightly.

mod support {
    pub mod fuzz;
    pub mod scratch;
}

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;
use support::fuzz::{Fate, exercise, mutate};

/// Mutations per scene.
const PER_SCENE: usize = 300;

fn scenes() -> Vec<(PathBuf, String)> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("scenes"))
        .expect("scenes/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("scene");
            (p, text)
        })
        .collect()
}

#[test]
fn mutated_scenes_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_f022);
    let mut failures = Vec::new();
    let mut cases = 0;
    let mut fates = std::collections::BTreeMap::new();
    let app = shiftlab::App::new();
    for (path, text) in scenes() {
        for _ in 0..PER_SCENE {
            let (kind, mutant) = mutate(&mut rng, &text);
            cases += 1;
            if std::env::var_os("SHIFTLAB_FUZZ_TRACE").is_some() {
                // For an abort (a stack overflow) that no catch_unwind can report: the mutant
                // being tried is always on disk.
                let _ = std::fs::write(
                    std::env::temp_dir().join("shiftlab-mutant-last.ron"),
                    &mutant,
                );
                eprintln!("case {cases}: {} ({kind})", path.display());
            }
            let fate = exercise(&app, &mutant);
            if let Ok(f) = fate {
                *fates.entry(f).or_insert(0usize) += 1;
            }
            if let Err(why) = fate {
                let dump = std::env::temp_dir().join(format!("shiftlab-mutant-{cases}.ron"));
                let _ = std::fs::write(&dump, &mutant);
                failures.push(format!(
                    "{} ({kind}, written to {}): {why}",
                    path.display(),
                    dump.display()
                ));
            }
        }
    }
    eprintln!("{cases} mutants: {fates:?}");
    // Every scene of scenes/ (six since the THM 440-T4 went to the band_brake plugin, whose own
    // mini-fuzz mutates it with the plugin's kinds).
    assert!(cases >= 6 * PER_SCENE);
    // The mutations reach past the parser: some mutants load and run.
    assert!(
        fates.get(&Fate::Ran).copied().unwrap_or(0) > cases / 20,
        "{fates:?}"
    );
    assert!(
        fates.get(&Fate::Rejected).copied().unwrap_or(0) > cases / 4,
        "{fates:?}"
    );
    assert!(
        failures.is_empty(),
        "{} of {cases} mutants panicked:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// A scratch folder of this test process.
fn scratch(name: &str) -> support::scratch::Scratch {
    support::scratch::scratch("shiftlab_fuzz", name)
}

/// `depth` open brackets of each kind RON has, in turn, after `prefix`.
fn nested(prefix: &str, depth: usize) -> String {
    let mut s = String::from(prefix);
    for i in 0..depth {
        s.push(['(', '[', '{'][i % 3]);
    }
    s
}

/// Nesting 50 000 deep (ron stops at 128, but the error's position was looked up by a recursive
/// reading of the text) in a scene, a sweep spec and a gain table: each is an error with its
/// file, not an overflow of the stack (which aborts the process and cannot be caught).
#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    const DEPTH: usize = 50_000;
    let scene = nested("Scene(name: \"deep\", solver: ", DEPTH);
    let e = shiftlab::App::new()
        .load_str("deep.ron", &scene)
        .expect_err("too deep to load");
    assert!(e.line == 1 && e.column > 1, "positioned: {e}");
    let _ = e.render(&scene, false);
    // Deep nesting inside a kind's body (one no composition registers): the error is placed
    // and drawn over the deep text.
    let lists = format!(
        "Scene(name: \"deep\", controllers: [NotRegistered(params: {}",
        "[".repeat(DEPTH)
    );
    let e = shiftlab::App::new()
        .load_str("deep.ron", &lists)
        .expect_err("too deep to load");
    assert!(e.line == 1 && e.column > 1, "positioned: {e}");
    let _ = e.render(&lists, false);

    let dir = scratch("deep");
    let spec = dir.join("spec.ron");
    std::fs::write(&spec, nested("(parameters: ", DEPTH)).unwrap();
    let e = shiftlab::batch::load_spec(&spec).expect_err("too deep to load");
    assert!(e.file.ends_with("spec.ron"), "{e}");

    // A gain table named by an otherwise good scene.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let good = std::fs::read_to_string(root.join("scenes/jeep_wj_45rfe_1_2_scheduled.ron"))
        .expect("scheduled scene");
    let text = good.replace("../calibration/gain_table.ron", "table.ron");
    assert_ne!(text, good, "the scene names its table");
    std::fs::write(dir.join("scene.ron"), text).unwrap();
    std::fs::write(dir.join("table.ron"), nested("(entries: ", DEPTH)).unwrap();
    let e = shiftlab::App::new()
        .load_file(&dir.join("scene.ron"))
        .expect_err("bad table");
    assert!(e.message.contains("table.ron"), "{e}");
}

/// Sweep specs whose case counts overflow or would not fit in memory (a Latin hypercube of 5e9,
/// a random sample of 1e12, a grid of 2^64 that wraps to 0 cases): each is an error when the spec
/// is loaded, and `run_sweep` refuses one built in memory, before allocating anything per case.
#[test]
fn huge_case_counts_are_errors_not_aborts() {
    let dir = scratch("huge");
    let range = |steps: &str| {
        format!(
            "(path: \"bodies[vehicle].mass_kg\", values: Range(from: 1000.0, to: 2000.0, steps: {steps}))"
        )
    };
    let specs = [
        (
            "lhs",
            format!(
                "(sampling: LatinHypercube(count: 5000000000, seed: 1), parameters: [{}])",
                range("0")
            ),
            "more than",
        ),
        (
            "random",
            format!(
                "(sampling: Random(count: 1000000000000, seed: 1), parameters: [{}])",
                range("0")
            ),
            "more than",
        ),
        (
            "grid",
            format!(
                "(sampling: Grid, parameters: [{}, {}])",
                range("4294967296"),
                range("4294967296")
            ),
            "overflows",
        ),
        (
            "load_cases",
            format!(
                "(sampling: LatinHypercube(count: 9000000, seed: 1), load_cases: [{}], parameters: [{}])",
                range("2"),
                range("0")
            ),
            "more than",
        ),
    ];
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let app = shiftlab::App::new();
    let scene = app
        .load_file(&root.join("scenes/jeep_wj_45rfe_1_2.ron"))
        .expect("default scene")
        .scene;
    for (name, text, says) in specs {
        let path = dir.join(format!("{name}.ron"));
        std::fs::write(&path, &text).unwrap();
        let e = shiftlab::batch::load_spec(&path).expect_err(name);
        assert!(e.message.contains(says), "{name}: {e}");
        let spec: shiftlab::batch::SweepSpec =
            shiftlab::scene::parse_ron(name, &text).expect("parses");
        let opts = shiftlab::batch::SweepOptions {
            out: dir.join(name),
            jobs: 1,
            shard: (0, 1),
            resume: false,
            progress: false,
            stop: None,
        };
        let e = shiftlab::batch::run_sweep(&app, &scene, &spec, &opts).expect_err(name);
        assert!(e.to_string().contains(says), "{name}: {e}");
    }
}

/// Runs whose recording would not fit in memory (1e8 ticks held 24 GB of trace; the kernel
/// killed the process) stop before they allocate anything for it, with the limit named.
#[test]
fn huge_runs_are_refused_before_they_allocate() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let jeep = std::fs::read_to_string(root.join("scenes/jeep_wj_45rfe_1_2.ron")).unwrap();
    // 1e8 ticks (the quality samples alone are too many) and 1e7 (a 5 GB trace).
    for duration in ["100000.0", "10000.0"] {
        let to = format!("duration_s: {duration}, max_steps: 1000000000000");
        let text = jeep.replacen("duration_s: 6.0", &to, 1);
        let loaded = shiftlab::App::new()
            .load_str("huge.ron", &text)
            .unwrap_or_else(|e| panic!("{to}: {e}"));
        let sim = shiftlab::sim::Simulation::new(loaded.resolved);
        assert!(sim.check_memory(false).is_err(), "{to}");
        let r = sim.run();
        let e = r.error.unwrap_or_else(|| panic!("{to}: ran"));
        assert!(e.starts_with("at t = 0 s, before the run"), "{e}");
        assert!(e.contains("solver.max_memory_MB"), "{e}");
    }
}
