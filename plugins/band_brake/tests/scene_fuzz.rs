//! The core's mini-fuzz (`tests/support/fuzz.rs`) over this crate's scenes, read with this
//! plugin's kinds: mutants of the THM 440-T4 scene (its `BandBrake` parts included) are loaded,
//! built and briefly run, and nothing may panic; every rejection is a `SceneError` with a
//! message.

#[path = "../../../tests/support/fuzz.rs"]
mod fuzz;

use fuzz::{Fate, exercise, mutate};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::Path;

/// Mutations per scene.
const PER_SCENE: usize = 300;

#[test]
fn mutated_band_scenes_never_panic() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("scenes/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no scenes in {}", dir.display());
    let app = shiftlab_band_brake::app();
    let mut rng = ChaCha8Rng::seed_from_u64(0xba4d_f022);
    let mut fates = BTreeMap::new();
    let mut failures = Vec::new();
    let mut cases = 0;
    for path in &files {
        let text = std::fs::read_to_string(path).expect("scene");
        for _ in 0..PER_SCENE {
            let (kind, mutant) = mutate(&mut rng, &text);
            cases += 1;
            match exercise(&app, &mutant) {
                Ok(fate) => *fates.entry(fate).or_insert(0usize) += 1,
                Err(why) => {
                    let dump =
                        std::env::temp_dir().join(format!("shiftlab-band-mutant-{cases}.ron"));
                    let _ = std::fs::write(&dump, &mutant);
                    failures.push(format!(
                        "{} ({kind}, written to {}): {why}",
                        path.display(),
                        dump.display()
                    ));
                }
            }
        }
    }
    eprintln!("{cases} mutants: {fates:?}");
    // The mutations reach past the parser (some mutants run) and are caught by it (many do not).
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
