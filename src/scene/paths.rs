//! Setting a scene parameter by path. The scene goes through its JSON form (serde keeps every
//! struct and enum name there), the value at the path is replaced, and the scene is read back, so
//! every field of every part can be swept without code per field.

use crate::scene::Scene;
use crate::scene::kinds::{KindRegistry, with_kinds};
use serde_json::Value;
use std::sync::Arc;

/// Sets each `path` in `scene` to its value; the error says which step of a path did not match.
/// The scene is read back with `kinds` (its parts, actuators and controllers are kinds).
pub fn set(
    kinds: &Arc<KindRegistry>,
    scene: &Scene,
    assignments: &[(&str, f64)],
) -> Result<Scene, String> {
    let mut json = serde_json::to_value(scene).map_err(|e| format!("scene to JSON: {e}"))?;
    for (path, value) in assignments {
        let target = walk(&mut json, path)?;
        // An integer field (a noise seed, a window length) takes a whole value as an integer:
        // JSON's float 2.0 does not read back as one.
        let integer =
            (target.is_u64() || target.is_i64()) && value.fract() == 0.0 && value.abs() < 9.0e15;
        *target = if integer && *value >= 0.0 {
            Value::Number((*value as u64).into())
        } else if integer {
            Value::Number((*value as i64).into())
        } else {
            serde_json::Number::from_f64(*value)
                .map(Value::Number)
                .ok_or_else(|| format!("{path}: {value} is not a finite number"))?
        };
    }
    with_kinds(kinds, || serde_json::from_value(json))
        .map_err(|e| format!("after setting parameters: {e}"))
}

/// The numbers at `paths` in `scene`.
pub fn get(scene: &Scene, paths: &[String]) -> Result<Vec<f64>, String> {
    let mut json = serde_json::to_value(scene).map_err(|e| format!("scene to JSON: {e}"))?;
    paths
        .iter()
        .map(|path| {
            walk(&mut json, path)?
                .as_f64()
                .ok_or_else(|| format!("{path}: not a number in this scene"))
        })
        .collect()
}

/// Checks that every path leads to a number (or an unset optional number) of `scene`, so that a
/// misspelt path stops a sweep before it starts instead of failing every case.
pub fn check_paths<'p>(
    scene: &Scene,
    paths: impl IntoIterator<Item = &'p str>,
) -> Result<(), String> {
    let mut json = serde_json::to_value(scene).map_err(|e| format!("scene to JSON: {e}"))?;
    for path in paths {
        match walk(&mut json, path)? {
            Value::Number(_) | Value::Null => {}
            other => {
                let kind = match other {
                    Value::Object(_) => "a structure",
                    Value::Array(_) => "a list",
                    Value::String(_) => "a name",
                    _ => "not a number",
                };
                return Err(format!("{path}: leads to {kind}, not a number"));
            }
        }
    }
    Ok(())
}

/// Splits `a.b[c].d[0]` into `a`, `b`, `[c]`, `d`, `[0]`.
fn steps(path: &str) -> Vec<String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        while let Some(open) = rest.find('[') {
            if open > 0 {
                out.push(rest[..open].to_string());
            }
            let close = rest[open..].find(']').map_or(rest.len(), |c| open + c);
            out.push(rest[open..=close.min(rest.len() - 1)].to_string());
            rest = &rest[(close + 1).min(rest.len())..];
        }
        if !rest.is_empty() {
            out.push(rest.to_string());
        }
    }
    out
}

/// An enum in JSON is `{"Variant": {...}}`: look through it when the step is not the variant.
fn through_variant<'v>(v: &'v mut Value, key: &str) -> &'v mut Value {
    let is_variant = matches!(v, Value::Object(m) if m.len() == 1
        && !m.contains_key(key)
        && m.keys().next().is_some_and(|k| k.starts_with(|c: char| c.is_ascii_uppercase())));
    if is_variant && let Value::Object(m) = v {
        return m.values_mut().next().expect("one entry");
    }
    v
}

fn walk<'v>(root: &'v mut Value, path: &str) -> Result<&'v mut Value, String> {
    let mut v = root;
    let mut done = String::new();
    for step in steps(path) {
        if let Some(inner) = step.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
            let Value::Array(items) = v else {
                return Err(format!(
                    "{path}: `{done}` is not a list, so `{step}` cannot select from it"
                ));
            };
            let index = match inner.parse::<usize>() {
                Ok(i) if i < items.len() => i,
                Ok(i) => {
                    return Err(format!(
                        "{path}: `{done}` has {} elements, no index {i}",
                        items.len()
                    ));
                }
                Err(_) => items
                    .iter_mut()
                    .position(|item| {
                        through_variant(item, "name")
                            .get("name")
                            .and_then(Value::as_str)
                            == Some(inner)
                    })
                    .ok_or_else(|| format!("{path}: no element of `{done}` is named `{inner}`"))?,
            };
            v = &mut items[index];
        } else {
            v = through_variant(v, &step);
            let Value::Object(map) = v else {
                return Err(format!("{path}: `{done}` has no field `{step}`"));
            };
            let known: Vec<String> = map.keys().cloned().collect();
            v = map.get_mut(&step).ok_or_else(|| {
                format!(
                    "{path}: `{}` has no field `{step}` (it has: {})",
                    if done.is_empty() { "scene" } else { &done },
                    known.join(", ")
                )
            })?;
        }
        done.push_str(if done.is_empty() || step.starts_with('[') {
            ""
        } else {
            "."
        });
        done.push_str(&step);
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_paths() {
        assert_eq!(steps("parts[clutch2].mu1"), ["parts", "[clutch2]", "mu1"]);
        assert_eq!(steps("a.b[0].c"), ["a", "b", "[0]", "c"]);
    }
}
