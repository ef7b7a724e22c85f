//! Case ids to parameter values: a pure function of the spec and the id, so that shards,
//! reruns and resumed sweeps agree on every case.

use super::spec::{Sampling, SweepSpec};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Number of cases of the sweep: load cases × sampled cases.
pub fn case_count(spec: &SweepSpec) -> usize {
    load_case_count(spec) * sampled_count(spec)
}

/// Number of load cases (the grid of `load_cases`; 1 without them).
pub fn load_case_count(spec: &SweepSpec) -> usize {
    spec.load_cases
        .iter()
        .map(|p| p.values.grid_len())
        .product()
}

fn sampled_count(spec: &SweepSpec) -> usize {
    match spec.sampling {
        Sampling::Grid => spec
            .parameters
            .iter()
            .map(|p| p.values.grid_len())
            .product(),
        Sampling::Random { count, .. } | Sampling::LatinHypercube { count, .. } => count,
    }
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
