//! Feeds arbitrary bytes to the scene loader of the core composition (`App::new()`); what loads
//! is spawned into a simulation and run for at most 50 ms of simulated time. Any panic, hang or
//! abort is a bug: bad input must end in a `SceneError` or a run that stops with an error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shiftlab::sim::Simulation;

/// Simulated time each loaded scene runs for at most, s.
const MAX_DURATION_S: f64 = 0.05;

thread_local! {
    static APP: shiftlab::App = shiftlab::App::new();
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(mut loaded) = APP.with(|app| app.load_str("fuzz.ron", text)) else {
        return;
    };
    loaded.resolved.duration_s = loaded.resolved.duration_s.min(MAX_DURATION_S);
    let _ = Simulation::new(loaded.resolved).without_trace().run();
});
