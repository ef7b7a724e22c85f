//! Case ids to parameter values: a pure function of the spec and the id, so that shards,
//! reruns and resumed sweeps agree on every case.

use super::spec::{Sampling, SweepSpec};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Most cases one sweep may have. A sweep holds a few words per case while it runs (the ids still
/// to run, whether each finished, and a Latin hypercube's stratum per case and parameter), so ten
/// million cases take some hundreds of MB; ten million cases of 5 ms are also some 14 hours on one
/// core. A larger study is several sweeps over parts of the ranges.
pub const MAX_CASES: usize = 10_000_000;

/// Number of cases of the sweep: load cases × sampled cases. Saturates at `usize::MAX` where the
/// product overflows (a spec that [`checked_case_count`] rejects).
pub fn case_count(spec: &SweepSpec) -> usize {
    load_case_count(spec).saturating_mul(sampled_count(spec))
}

/// Number of load cases (the grid of `load_cases`; 1 without them), saturating like
/// [`case_count`].
pub fn load_case_count(spec: &SweepSpec) -> usize {
    grid_count(&spec.load_cases).unwrap_or(usize::MAX)
}

/// Most strata a Latin hypercube may draw: count × parameters, one `u32` each in memory (400 MB).
pub const MAX_STRATA: usize = 100_000_000;

/// Number of cases of the sweep, or why it cannot be run: a count that overflows, more than
/// [`MAX_CASES`], or a Latin hypercube of more than [`MAX_STRATA`] strata.
pub fn checked_case_count(spec: &SweepSpec) -> Result<usize, String> {
    if let Sampling::LatinHypercube { count, .. } = spec.sampling {
        let strata = count.saturating_mul(spec.parameters.len());
        if strata > MAX_STRATA {
            return Err(format!(
                "a Latin hypercube of {count} samples over {} parameters draws {strata} strata, \
                 more than the {MAX_STRATA} a sweep may hold: sample fewer cases or vary fewer \
                 parameters at once",
                spec.parameters.len()
            ));
        }
    }
    let sampled = match spec.sampling {
        Sampling::Grid => grid_count(&spec.parameters),
        Sampling::Random { count, .. } | Sampling::LatinHypercube { count, .. } => Some(count),
    }
    .and_then(|n| n.checked_add(spec.candidates.len()));
    let total = grid_count(&spec.load_cases).and_then(|loads| loads.checked_mul(sampled?));
    match total {
        Some(n) if n <= MAX_CASES => Ok(n),
        Some(n) => Err(format!(
            "the sweep has {n} cases, more than the {MAX_CASES} one sweep may run: use fewer \
             values, steps or samples, or split it into several sweeps over parts of the ranges"
        )),
        None => Err(format!(
            "the sweep's case count ({}) overflows: use fewer values, steps or samples \
             (one sweep may run at most {MAX_CASES} cases)",
            count_formula(spec)
        )),
    }
}

/// The product of the grid sizes of `params`; `None` where it overflows.
fn grid_count(params: &[super::spec::ParameterSpec]) -> Option<usize> {
    params
        .iter()
        .try_fold(1usize, |n, p| n.checked_mul(p.values.grid_len()))
}

/// How the case count is made up, for a message: `3 × 4294967296 × 4294967296`.
fn count_formula(spec: &SweepSpec) -> String {
    let mut factors: Vec<String> = spec
        .load_cases
        .iter()
        .map(|p| p.values.grid_len().to_string())
        .collect();
    match spec.sampling {
        Sampling::Grid => factors.extend(
            spec.parameters
                .iter()
                .map(|p| p.values.grid_len().to_string()),
        ),
        Sampling::Random { count, .. } | Sampling::LatinHypercube { count, .. } => {
            factors.push(count.to_string())
        }
    }
    let formula = factors.join(" × ");
    match spec.candidates.len() {
        0 => formula,
        n => format!("{formula}, plus {n} given candidates per load case"),
    }
}

/// Candidates per load case: the given ones, then the sampled ones.
fn sampled_count(spec: &SweepSpec) -> usize {
    let drawn = match spec.sampling {
        Sampling::Grid => grid_count(&spec.parameters).unwrap_or(usize::MAX),
        Sampling::Random { count, .. } | Sampling::LatinHypercube { count, .. } => count,
    };
    drawn.saturating_add(spec.candidates.len())
}

/// Grid values of `params` at flat index `id` (the last parameter varies fastest).
fn grid_values(params: &[super::spec::ParameterSpec], id: usize) -> Vec<f64> {
    let mut rest = id;
    let mut values = vec![0.0; params.len()];
    for (i, p) in params.iter().enumerate().rev() {
        let n = p.values.grid_len();
        values[i] = p.values.grid_value(rest % n);
        rest /= n;
    }
    values
}

/// A generator for one (seed, stream, index) triple: independent of every other case.
fn rng(seed: u64, stream: u64, index: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r.set_word_pos(u128::from(index) * 16);
    r
}

/// The parameter values of case `id`: its load case's values (in `load_cases` order), then the
/// sampled parameters' values. Every load case gets the same sampled candidates.
pub fn case_values(spec: &SweepSpec, id: usize) -> Vec<f64> {
    Sampler::new(spec).values(id)
}

/// [`case_values`] for many ids: the Latin hypercube's permutations are drawn once, not per case
/// (drawing them is O(count), which made a 10 000-case sweep quadratic). The values are the same.
#[derive(Debug, Clone)]
pub struct Sampler<'s> {
    spec: &'s SweepSpec,
    inner: usize,
    /// Per sampled parameter, the stratum of each case (Latin hypercube only).
    strata: Vec<Vec<u32>>,
}

impl<'s> Sampler<'s> {
    /// The sampler of `spec`.
    pub fn new(spec: &'s SweepSpec) -> Self {
        let strata = match spec.sampling {
            Sampling::LatinHypercube { count, seed } => (0..spec.parameters.len())
                .map(|d| {
                    permutation(count, seed, d as u64)
                        .into_iter()
                        .map(|k| k as u32)
                        .collect()
                })
                .collect(),
            _ => Vec::new(),
        };
        Sampler {
            spec,
            inner: sampled_count(spec),
            strata,
        }
    }

    /// The parameter values of case `id`.
    pub fn values(&self, id: usize) -> Vec<f64> {
        let mut values = grid_values(&self.spec.load_cases, id / self.inner);
        values.extend(self.sampled_values(id % self.inner));
        values
    }

    fn sampled_values(&self, id: usize) -> Vec<f64> {
        let spec = self.spec;
        // The given candidates come first; the sampled ones are numbered after them.
        if let Some(given) = spec.candidates.get(id) {
            return given.clone();
        }
        let id = id - spec.candidates.len();
        match spec.sampling {
            Sampling::Grid => grid_values(&spec.parameters, id),
            Sampling::Random { seed, .. } => spec
                .parameters
                .iter()
                .enumerate()
                .map(|(d, p)| {
                    p.values
                        .at_fraction(rng(seed, d as u64, id as u64).random::<f64>())
                })
                .collect(),
            Sampling::LatinHypercube { count, seed } => spec
                .parameters
                .iter()
                .enumerate()
                .map(|(d, p)| {
                    let stratum = self.strata[d][id];
                    let jitter: f64 = rng(seed, 1000 + d as u64, id as u64).random();
                    p.values
                        .at_fraction((f64::from(stratum) + jitter) / count as f64)
                })
                .collect(),
        }
    }
}

/// A seeded Fisher–Yates permutation of `0..n` for dimension `d`.
fn permutation(n: usize, seed: u64, d: u64) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    let mut r = rng(seed, 2000 + d, 0);
    for i in (1..n).rev() {
        let j = r.random_range(0..=i);
        p.swap(i, j);
    }
    p
}

/// The case ids of shard `index` of `count` (every `count`-th id), in order.
pub fn shard_ids(total: usize, index: usize, count: usize) -> Vec<usize> {
    (0..total).filter(|id| id % count == index).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::spec::{ParameterSpec, Values};

    fn spec(sampling: Sampling) -> SweepSpec {
        SweepSpec {
            name: "t".into(),
            sampling,
            parameters: vec![
                ParameterSpec {
                    path: "a".into(),
                    values: Values::Range {
                        from: 0.0,
                        to: 1.0,
                        steps: 3,
                    },
                    label: None,
                },
                ParameterSpec {
                    path: "b".into(),
                    values: Values::List(vec![10.0, 20.0]),
                    label: None,
                },
            ],
            ..SweepSpec::default()
        }
    }

    #[test]
    fn load_cases_cross_every_sampled_case() {
        let mut s = spec(Sampling::LatinHypercube { count: 4, seed: 1 });
        s.load_cases = vec![ParameterSpec {
            path: "load".into(),
            values: Values::List(vec![0.25, 0.5, 1.0]),
            label: None,
        }];
        assert_eq!(case_count(&s), 12);
        for id in 0..12 {
            let v = case_values(&s, id);
            assert_eq!(v.len(), 3);
            assert_eq!(v[0], [0.25, 0.5, 1.0][id / 4]);
            // The same candidates in every load case.
            assert_eq!(v[1..], case_values(&s, id % 4)[1..]);
        }
    }

    #[test]
    fn grid_enumerates_every_combination_last_fastest() {
        let s = spec(Sampling::Grid);
        assert_eq!(case_count(&s), 6);
        let all: Vec<Vec<f64>> = (0..6).map(|i| case_values(&s, i)).collect();
        assert_eq!(all[0], vec![0.0, 10.0]);
        assert_eq!(all[1], vec![0.0, 20.0]);
        assert_eq!(all[5], vec![1.0, 20.0]);
    }

    #[test]
    fn a_count_that_overflows_or_is_too_large_is_an_error() {
        let huge = |steps: usize| ParameterSpec {
            path: "x".into(),
            values: Values::Range {
                from: 0.0,
                to: 1.0,
                steps,
            },
            label: None,
        };
        // 2^32 · 2^32 = 2^64 wraps to 0 in usize arithmetic; 2^32 · (2^32 + 1) · ... to 2^32.
        let mut s = spec(Sampling::Grid);
        s.parameters = vec![huge(1 << 32), huge(1 << 32)];
        assert_eq!(case_count(&s), usize::MAX, "saturates, never wraps");
        let e = checked_case_count(&s).unwrap_err();
        assert!(
            e.contains("overflows") && e.contains("4294967296 × 4294967296"),
            "{e}"
        );
        s.parameters = vec![huge(3), huge((1 << 63) + 1)];
        assert!(checked_case_count(&s).unwrap_err().contains("overflows"));
        for sampling in [
            Sampling::LatinHypercube {
                count: 5_000_000_000,
                seed: 1,
            },
            Sampling::Random {
                count: 1_000_000_000_000,
                seed: 1,
            },
        ] {
            let e = checked_case_count(&spec(sampling)).unwrap_err();
            assert!(e.contains("more than the 10000000"), "{e}");
        }
        // Strata of a Latin hypercube: count × parameters.
        let mut s = spec(Sampling::LatinHypercube {
            count: MAX_CASES,
            seed: 1,
        });
        s.parameters = vec![huge(0); 11];
        assert!(checked_case_count(&s).unwrap_err().contains("strata"));
        // Load cases times samples.
        let mut s = spec(Sampling::LatinHypercube {
            count: MAX_CASES,
            seed: 1,
        });
        assert_eq!(checked_case_count(&s), Ok(MAX_CASES));
        s.load_cases = vec![huge(2)];
        assert!(checked_case_count(&s).is_err());
        assert_eq!(checked_case_count(&spec(Sampling::Grid)), Ok(6));
    }

    #[test]
    fn latin_hypercube_fills_every_stratum_once() {
        let s = spec(Sampling::LatinHypercube { count: 50, seed: 3 });
        let mut strata: Vec<usize> = (0..50)
            .map(|i| (case_values(&s, i)[0] * 50.0) as usize)
            .collect();
        strata.sort();
        assert_eq!(strata, (0..50).collect::<Vec<_>>());
    }

    #[test]
    fn random_cases_are_a_pure_function_of_seed_and_id() {
        let s = spec(Sampling::Random {
            count: 100,
            seed: 9,
        });
        assert_eq!(case_values(&s, 17), case_values(&s, 17));
        assert_ne!(case_values(&s, 17), case_values(&s, 18));
        let other = spec(Sampling::Random {
            count: 100,
            seed: 10,
        });
        assert_ne!(case_values(&s, 17), case_values(&other, 17));
    }
}
