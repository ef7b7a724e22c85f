//! Feeds arbitrary bytes to the scene loader; what loads is built into a simulation and run for
//! at most 50 ms of simulated time. Any panic, hang or abort is a bug: bad input must end in a
//! `SceneError` or a run that stops with an error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shiftlab::sim::Simulation;

/// Simulated time each loaded scene runs for at most, s.
const MAX_DURATION_S: f64 = 0.05;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok((scene, mut built)) = shiftlab::scene::load_str("fuzz.ron", text) else {
        return;
    };
    built.duration_s = built.duration_s.min(MAX_DURATION_S);
    if let Ok(sim) = Simulation::new(&scene, built) {
        let _ = sim.without_trace().run();
    }
});
