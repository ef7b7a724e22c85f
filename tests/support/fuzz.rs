//! The mini-fuzz's machinery, shared by the core's `tests/scene_fuzz.rs` and the plugin crates'
//! (`plugins/band_brake/tests/scene_fuzz.rs` includes this file by path): random mutations of a
//! scene's text (byte flips, truncation, deleted fields, extreme numbers, duplicated lines,
//! inserted punctuation), and the load, build and short run of a mutant with a given [`App`],
//! where nothing may panic.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use shiftlab::App;
use shiftlab::sim::Simulation;

/// Simulated time each loaded mutant runs for at most, s.
pub const MAX_DURATION_S: f64 = 0.02;

/// Byte offsets of the char boundaries of `s`, for cuts that keep it UTF-8.
fn boundaries(s: &str) -> Vec<usize> {
    s.char_indices().map(|(i, _)| i).chain([s.len()]).collect()
}

/// One random mutation of `text`: its kind and the mutant.
pub fn mutate(rng: &mut ChaCha8Rng, text: &str) -> (&'static str, String) {
    let cuts = boundaries(text);
    let at = cuts[rng.random_range(0..cuts.len())];
    match rng.random_range(0..6) {
        0 => {
            // Flip one ASCII character into another printable one (or a control character).
            let ascii: Vec<usize> = text
                .char_indices()
                .filter(|(_, c)| c.is_ascii())
                .map(|(i, _)| i)
                .collect();
            let i = ascii[rng.random_range(0..ascii.len())];
            let c = if rng.random_range(0..10) == 0 {
                rng.random_range(0u8..32)
            } else {
                rng.random_range(32u8..127)
            };
            let mut s = text.to_string();
            s.replace_range(i..i + 1, &(c as char).to_string());
            ("flip", s)
        }
        1 => ("truncate", text[..at].to_string()),
        2 => {
            // Delete a `key: value` field up to the next comma or closing bracket.
            let keys: Vec<usize> = text.match_indices(": ").map(|(i, _)| i).collect();
            let k = keys[rng.random_range(0..keys.len())];
            let start = text[..k]
                .rfind(|c: char| !(c.is_alphanumeric() || c == '_'))
                .map_or(0, |i| i + 1);
            let end = text[k..]
                .find([',', ')', ']'])
                .map_or(text.len(), |i| k + i + 1);
            let mut s = text.to_string();
            s.replace_range(start..end, "");
            ("delete field", s)
        }
        3 => {
            // Replace a number by an extreme or absurd one.
            let numbers: Vec<(usize, usize)> = {
                let b = text.as_bytes();
                let mut v = Vec::new();
                let mut i = 0;
                while i < b.len() {
                    if b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
                        let j = (i..b.len())
                            .find(|&j| !(b[j].is_ascii_digit() || b[j] == b'.' || b[j] == b'e'))
                            .unwrap_or(b.len());
                        v.push((i, j));
                        i = j;
                    } else {
                        i += 1;
                    }
                }
                v
            };
            let (i, j) = numbers[rng.random_range(0..numbers.len())];
            let by = [
                "0", "-1", "1e308", "-1e308", "NaN", "inf", "-inf", "1e-320", "0.0", "99999999",
            ];
            let mut s = text.to_string();
            s.replace_range(i..j, by[rng.random_range(0..by.len())]);
            ("extreme number", s)
        }
        4 => {
            // Duplicate a line.
            let lines: Vec<&str> = text.lines().collect();
            let k = rng.random_range(0..lines.len());
            let mut out: Vec<&str> = lines.clone();
            out.insert(k, lines[k]);
            ("duplicate line", out.join("\n"))
        }
        _ => {
            // Insert a random piece of RON punctuation or a word.
            let bits = [
                "(", ")", "[", "]", ",", ":", "\"", "//", "/*", "Some(", "x: 1,", "ω",
            ];
            let mut s = text.to_string();
            s.insert_str(at, bits[rng.random_range(0..bits.len())]);
            ("insert", s)
        }
    }
}

/// What became of a mutant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Fate {
    /// The loader refused it with an error.
    Rejected,
    /// It loaded, and the run stopped with an error of the plant.
    RunStopped,
    /// It loaded and ran.
    Ran,
}

/// Loads `text` with `app`'s kinds, builds it and runs it for at most [`MAX_DURATION_S`]; `Err`
/// with a description if anything panicked.
pub fn exercise(app: &App, text: &str) -> Result<Fate, String> {
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        match app.load_str("mutant.ron", text) {
            Ok(loaded) => {
                let mut resolved = loaded.resolved;
                resolved.duration_s = resolved.duration_s.min(MAX_DURATION_S);
                let r = Simulation::new(resolved).without_trace().run();
                if let Some(e) = r.error {
                    assert!(e.starts_with("at t = "), "plant error without a time: {e}");
                    return Fate::RunStopped;
                }
                Fate::Ran
            }
            Err(e) => {
                assert!(!e.message.is_empty(), "empty error: {e:?}");
                // The code frame renders for every error, whatever the text.
                let _ = e.render(text, false);
                Fate::Rejected
            }
        }
    }));
    outcome.map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "a panic".into())
    })
}
