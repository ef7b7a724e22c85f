//! Feeds arbitrary bytes to the sweep-spec reader: what parses is validated (case counts,
//! non-finite values), and a valid spec with few enough cases draws the values of its first
//! and last case. Any panic, hang, abort or allocation past the RSS limit is a bug: a bad spec
//! must end in an error message.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shiftlab::batch::SweepSpec;
use shiftlab::batch::cases::{Sampler, case_count};

/// Cases × parameters up to which the sampler is built (drawing a Latin hypercube's strata is
/// linear in it; a larger spec is valid but slow to fuzz).
const MAX_DRAWN: usize = 100_000;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(spec) = shiftlab::scene::parse_ron::<SweepSpec>("fuzz.ron", text) else {
        return;
    };
    if spec.validate().is_err() {
        return;
    }
    let total = case_count(&spec);
    let width = spec.all_parameters().count().max(1);
    if total == 0 || total.saturating_mul(width) > MAX_DRAWN {
        return;
    }
    let sampler = Sampler::new(&spec);
    for id in [0, total - 1] {
        let values = sampler.values(id);
        assert_eq!(values.len(), spec.all_parameters().count());
        assert!(values.iter().all(|v| v.is_finite()), "case {id}: {values:?}");
    }
});
