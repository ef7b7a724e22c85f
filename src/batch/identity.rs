//! Which sweep a folder holds: hashes of the scene and of the spec, the shard and the case count,
//! written as `sweep.json` before any case runs. `--resume` and `merge` compare it with what they
//! are given and refuse a folder of another sweep (another scene, spec or shard set) instead of
//! mixing its rows into theirs; a journal without it is nobody's to continue.

use super::spec::SweepSpec;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The identity of a sweep (or of one shard of it).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepIdentity {
    /// The scene's name, for messages.
    pub scene: String,
    /// 64-bit FNV-1a hash of the scene as the cases start from it, in hex (see [`scene_hash`]).
    pub scene_hash: String,
    /// 64-bit FNV-1a hash of the spec's JSON form, in hex.
    pub spec_hash: String,
    /// This folder's shard as `--shard` writes it: index (1-based) and count.
    pub shard: [usize; 2],
    /// Cases of the whole sweep, all shards together.
    pub cases: usize,
}

/// The file of a sweep folder that holds its identity.
pub fn identity_path(dir: &Path) -> PathBuf {
    dir.join("sweep.json")
}

impl SweepIdentity {
    /// The identity of shard `(index, count)` (0-based index) of `spec` over `base`.
    pub fn new(base: &Scene, spec: &SweepSpec, shard: (usize, usize), cases: usize) -> Self {
        SweepIdentity {
            scene: base.name.clone(),
            scene_hash: scene_hash(base),
            spec_hash: hex(fnv1a(
                serde_json::to_string(spec).unwrap_or_default().as_bytes(),
            )),
            shard: [shard.0 + 1, shard.1],
            cases,
        }
    }

    /// The same sweep, whichever shard: scene, spec and shard count agree.
    pub fn same_sweep(&self, other: &SweepIdentity) -> bool {
        self.scene_hash == other.scene_hash
            && self.spec_hash == other.spec_hash
            && self.shard[1] == other.shard[1]
            && self.cases == other.cases
    }

    /// What differs from `other`, for a message (`the scene`, `the spec`, `the shard`).
    pub fn difference(&self, other: &SweepIdentity) -> String {
        let mut what = Vec::new();
        if self.scene_hash != other.scene_hash {
            what.push(format!(
                "the scene (`{}` there, `{}` here)",
                self.scene, other.scene
            ));
        }
        if self.spec_hash != other.spec_hash || self.cases != other.cases {
            what.push("the spec".to_string());
        }
        if self.shard != other.shard {
            what.push(format!(
                "the shard ({}/{} there, {}/{} here)",
                self.shard[0], self.shard[1], other.shard[0], other.shard[1]
            ));
        }
        what.join(" and ")
    }

    /// Reads the identity of a sweep folder; `Ok(None)` if it has none.
    pub fn read(dir: &Path) -> std::io::Result<Option<SweepIdentity>> {
        let path = identity_path(dir);
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text).map(Some).map_err(|e| {
                std::io::Error::other(format!("{}: not a sweep identity: {e}", path.display()))
            }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(std::io::Error::new(
                e.kind(),
                format!("{}: {e}", path.display()),
            )),
        }
    }

    /// Writes it into a sweep folder.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        use std::io::Write;
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        crate::output::write_atomically_synced(&identity_path(dir), |w| {
            w.write_all(text.as_bytes())
        })
    }
}

/// The hash of a scene as a sweep's cases start from it: its RON form, with a gain schedule's
/// table path replaced by the hash of the table's contents (the cases read the table again, and
/// the path changes with the folder the sweep is started from while the table does not).
pub fn scene_hash(scene: &Scene) -> String {
    let mut scene = scene.clone();
    if let Some(schedule) = &mut scene.gain_schedule {
        let table = std::fs::read(&schedule.table).unwrap_or_default();
        schedule.table = PathBuf::from(format!("<table {}>", hex(fnv1a(&table))));
    }
    hex(fnv1a(
        ron::ser::to_string(&scene).unwrap_or_default().as_bytes(),
    ))
}

/// 64-bit FNV-1a: a small, stable hash (std's hasher may change between Rust releases) that is
/// plenty to tell two sweeps apart; it is no defence against someone forging a folder.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn hex(h: u64) -> String {
    format!("{h:016x}")
}

/// Number of case lines in a journal (lines that read back as a case; none if there is no
/// journal).
pub fn journal_cases(journal: &Path) -> std::io::Result<usize> {
    use std::io::BufRead;
    let file = match std::fs::File::open(journal) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    let mut n = 0;
    for line in std::io::BufReader::new(file).lines() {
        if serde_json::from_str::<super::CaseResult>(&line?).is_ok() {
            n += 1;
        }
    }
    Ok(n)
}

/// Checks that the sweep `identity` may write into `dir` and writes the identity there. A fresh
/// sweep may not start over a journal that holds cases (it would wipe them); a resumed one
/// continues only a journal of the same scene, spec and shard.
pub fn claim(dir: &Path, identity: &SweepIdentity, resume: bool) -> std::io::Result<()> {
    let journal = super::runner::journal_path(dir);
    let cases = journal_cases(&journal)?;
    if cases > 0 {
        let refuse = |m: String| Err(std::io::Error::new(std::io::ErrorKind::AlreadyExists, m));
        if !resume {
            return refuse(format!(
                "{} holds the journal of an earlier sweep ({cases} cases): continue it with \
                 --resume, write elsewhere with --out, or delete the folder",
                dir.display()
            ));
        }
        match SweepIdentity::read(dir)? {
            None => {
                return refuse(format!(
                    "{} holds {cases} cases, but not {}, which says which scene, spec and shard \
                     they belong to, so they cannot be continued: start the sweep afresh in \
                     another folder",
                    journal.display(),
                    identity_path(dir).display()
                ));
            }
            Some(found) if found != *identity => {
                return refuse(format!(
                    "{} holds another sweep: {} differ; --resume needs the same scene, spec \
                     and --shard",
                    dir.display(),
                    found.difference(identity)
                ));
            }
            Some(_) => {}
        }
    }
    identity.write(dir)
}

/// Number of case ids of shard `index` (0-based) of `count` among `total` cases.
pub fn shard_len(total: usize, index: usize, count: usize) -> usize {
    if index >= total {
        0
    } else {
        (total - index).div_ceil(count)
    }
}

/// Checks that `shards` are the complete shard set of one sweep, each shard once, and returns
/// their common identity (as of one unsharded folder). An error names the folder or the shard
/// that is missing, repeated, unfinished or of another sweep.
pub fn check_shard_set(shards: &[PathBuf]) -> std::io::Result<SweepIdentity> {
    let bad = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, m);
    let mut found: Vec<(SweepIdentity, &PathBuf)> = Vec::new();
    for dir in shards {
        let identity = SweepIdentity::read(dir)?.ok_or_else(|| {
            bad(format!(
                "{} has no sweep.json: it is not a sweep folder, or one written before sweeps \
                 kept their identity",
                dir.display()
            ))
        })?;
        if let Some((first, first_dir)) = found.first()
            && !first.same_sweep(&identity)
        {
            return Err(bad(format!(
                "{} holds another sweep than {}: {} differ",
                dir.display(),
                first_dir.display(),
                first.difference(&identity)
            )));
        }
        if let Some((_, other)) = found.iter().find(|(i, _)| i.shard == identity.shard) {
            return Err(bad(format!(
                "{} and {} are both shard {}/{}",
                other.display(),
                dir.display(),
                identity.shard[0],
                identity.shard[1]
            )));
        }
        found.push((identity, dir));
    }
    let Some((first, _)) = found.first() else {
        return Err(bad("merge needs at least one shard folder".into()));
    };
    let count = first.shard[1];
    let missing: Vec<String> = (1..=count)
        .filter(|i| !found.iter().any(|(f, _)| f.shard[0] == *i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!(
            "the shard set is incomplete: shard {} of {count} missing; merge every shard's \
             folder",
            missing.join(", ")
        )));
    }
    for (identity, dir) in &found {
        let [index, count] = identity.shard;
        let expected = shard_len(identity.cases, index - 1, count);
        let journal = super::runner::journal_path(dir);
        let kept = super::results::read_journal(&journal)
            .into_iter()
            .filter(|r| r.id % count == index - 1)
            .map(|r| r.id)
            .collect::<std::collections::HashSet<_>>()
            .len();
        if kept < expected {
            return Err(bad(format!(
                "shard {index}/{count} in {} is unfinished: {kept} of its {expected} cases; \
                 finish it with `shiftlab sweep ... --shard {index}/{count} --resume`",
                dir.display()
            )));
        }
    }
    let mut whole = first.clone();
    whole.shard = [1, 1];
    Ok(whole)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_its_reference_values() {
        // From the FNV reference (http://www.isthe.com/chongo/tech/comp/fnv/).
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
