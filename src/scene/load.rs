//! Reading a scene: RON parse with positions, then building and validating.

use super::Loaded;
use super::build::build;
use super::error::{SceneError, SourceMap, nearest};
use super::kinds::{BODY_ERROR, BodyError, KindRegistry, with_kinds, with_kinds_parsing};
use super::schema::Scene;
use std::path::Path;
use std::sync::Arc;

/// The RON dialect of scenes and specs: an optional field may be written bare (`u_max: 5.0`,
/// not `Some(5.0)`) and a newtype variant's struct without its extra parentheses.
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(
        ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
    )
}

/// Parses a scene from RON text with the registered `kinds`; `file` names it in errors (an error
/// inside a part's or any other kind's body is placed in the file as any other).
pub fn parse(kinds: &Arc<KindRegistry>, file: &str, source: &str) -> Result<Scene, SceneError> {
    parse_with_kinds(kinds, file, source)
}

/// Parses any document of the scene dialect that holds kinds (a scene, a single controller given
/// on the command line), with the registered `kinds`; errors are placed in `source` as for a
/// scene.
pub fn parse_with_kinds<T: serde::de::DeserializeOwned>(
    kinds: &Arc<KindRegistry>,
    file: &str,
    source: &str,
) -> Result<T, SceneError> {
    // One pass; only a failed one is read again, bodies from their raw text, to place its error.
    let first = with_kinds(kinds, || ron_options().from_str::<T>(source));
    let Err(first_error) = first else {
        return first.map_err(|e| parse_error(file, source, &e));
    };
    let (result, body_error) =
        with_kinds_parsing(kinds, source, || ron_options().from_str::<T>(source));
    let Err(e) = result else {
        return Err(parse_error(file, source, &first_error));
    };
    Err(match body_error {
        Some(b)
            if matches!(&e.code, ron::Error::Message(m) if m == BODY_ERROR)
                || matches!(e.code, ron::Error::ExpectedRawValue) =>
        {
            body_parse_error(file, source, b)
        }
        _ => parse_error(file, source, &e),
    })
}

/// Parses any RON document of the scene dialect (a scene, a sweep spec, a gain table); errors
/// carry the file, line, column and the field's path.
pub fn parse_ron<T: serde::de::DeserializeOwned>(
    file: &str,
    source: &str,
) -> Result<T, SceneError> {
    ron_options()
        .from_str::<T>(source)
        .map_err(|e| parse_error(file, source, &e))
}

/// Reads a file of the scene dialect; a file that cannot be read is an error naming it.
pub fn read_ron<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T, SceneError> {
    let (file, source) = read_source(path, what)?;
    parse_ron(&file, &source)
}

/// A file's name for errors and its text; `what` names it in the error if it cannot be read.
fn read_source(path: &Path, what: &str) -> Result<(String, String), SceneError> {
    let file = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(source) => Ok((file, source)),
        Err(e) => Err(SceneError {
            file,
            line: 0,
            column: 0,
            field: String::new(),
            message: format!("cannot read the {what}: {e}"),
        }),
    }
}

/// A ron error as a scene error: at the first character of the offending text (ron's span may
/// start at the blank before it), naming the field it is in.
fn parse_error(file: &str, source: &str, e: &ron::error::SpannedError) -> SceneError {
    let map = SourceMap::new(file, source);
    let start = map.offset(e.span.start.line, e.span.start.col);
    error_at(file, source, &map, start, &e.code)
}

/// An error inside a kind's body, placed in the whole file.
fn body_parse_error(file: &str, source: &str, e: BodyError) -> SceneError {
    let map = SourceMap::new(file, source);
    error_at(file, source, &map, e.offset, &e.code)
}

/// A ron error `code` whose span starts at byte `start` of `source`.
fn error_at(
    file: &str,
    _source: &str,
    map: &SourceMap,
    start: usize,
    code: &ron::Error,
) -> SceneError {
    use ron::Error as E;
    // ron's span of an early end starts right after the last thing written: keep that.
    let offset = if *code == E::Eof {
        start
    } else {
        map.skip_blank(start)
    };
    let (line, column) = map.position(offset);
    let here = map.field_at(offset);
    let field = match code {
        E::MissingStructField { field, .. } => match here {
            Some(item) => format!("{item}.{field}"),
            None => field.to_string(),
        },
        E::NoSuchStructField { found, .. } | E::NoSuchEnumVariant { found, .. } => {
            here.unwrap_or_else(|| found.to_string())
        }
        _ => here.unwrap_or_default(),
    };
    let mut message = code.to_string();
    let says_what_was_found = matches!(
        code,
        E::ExpectedArray
            | E::ExpectedArrayEnd
            | E::ExpectedBoolean
            | E::ExpectedComma
            | E::ExpectedChar
            | E::ExpectedFloat
            | E::ExpectedInteger
            | E::ExpectedOption
            | E::ExpectedOptionEnd
            | E::ExpectedMap
            | E::ExpectedMapColon
            | E::ExpectedMapEnd
            | E::ExpectedStructLike
            | E::ExpectedStructLikeEnd
            | E::ExpectedNamedStructLike(_)
            | E::ExpectedUnit
            | E::ExpectedString
            | E::ExpectedIdentifier
            | E::TrailingCharacters
    );
    // A misspelt field or kind: the nearest of the allowed names.
    if let E::NoSuchStructField {
        expected, found, ..
    }
    | E::NoSuchEnumVariant {
        expected, found, ..
    } = code
        && let Some(near) = nearest(found, expected.iter().copied())
    {
        message.push_str(&format!("; did you mean `{near}`?"));
    }
    if says_what_was_found {
        match map.token_at(offset) {
            Some(token) => message.push_str(&format!(", found `{token}`")),
            None => message.push_str(", found the end of the file"),
        }
    }
    SceneError {
        file: file.to_string(),
        line,
        column,
        field,
        message,
    }
}

/// Parses and resolves a scene from RON text with the registered `kinds`; a gain schedule's
/// table is found relative to the folder of `file`.
pub fn load_str(kinds: &Arc<KindRegistry>, file: &str, source: &str) -> Result<Loaded, SceneError> {
    let mut scene = parse(kinds, file, source)?;
    scene.origin = super::SceneOrigin::of(file, source);
    let map = SourceMap::new(file, source);
    no_nan(file, &map)?;
    if let Some(schedule) = &mut scene.gain_schedule {
        // From here on the table's path holds from the working folder, so that a scene changed
        // in memory (a sweep's case) finds it too.
        let folder = Path::new(file).parent().unwrap_or(Path::new(""));
        schedule.table = folder.join(&schedule.table);
    }
    let scene = scheduled(kinds, scene, &map)?;
    let resolved = build(&scene, &map)?;
    Ok(Loaded { scene, resolved })
}

/// An error at the first `NaN` of the text: RON reads it as a float, no field of a scene means
/// it, and it slips past every `v > 0` check.
fn no_nan(file: &str, map: &SourceMap) -> Result<(), SceneError> {
    match map.first_nan() {
        Some(at) => {
            let (line, column) = map.position(at);
            Err(SceneError {
                file: file.to_string(),
                line,
                column,
                field: map.field_at(at).unwrap_or_default(),
                message: "expected a number, found `NaN`".into(),
            })
        }
        None => Ok(()),
    }
}

/// The scene with its gain schedule applied (see [`super::schedule`]).
fn scheduled(
    kinds: &Arc<KindRegistry>,
    scene: Scene,
    map: &SourceMap,
) -> Result<Scene, SceneError> {
    use super::error::Step;
    match super::schedule::apply(kinds, &scene, Path::new("")) {
        Ok(Some(s)) => Ok(s),
        Ok(None) => Ok(scene),
        Err(message) => Err(map.error_path(
            &[Step::Field("gain_schedule"), Step::Field("table")],
            "gain_schedule.table",
            message,
        )),
    }
}

/// Reads, parses and resolves a scene file with the registered `kinds`.
pub fn load_file(kinds: &Arc<KindRegistry>, path: &Path) -> Result<Loaded, SceneError> {
    let (file, source) = read_source(path, "scene file")?;
    load_str(kinds, &file, &source)
}

/// Resolves a scene that was changed in memory (a sweep's case): the scene as it runs (its gain
/// schedule applied) and its resolution. Errors carry the scene's name and their place in the
/// scene's text as written back. The scene's numbers are taken as finite, as loading and
/// [`super::paths::set`] make them.
pub fn rebuild(kinds: &Arc<KindRegistry>, scene: &Scene) -> Result<Loaded, SceneError> {
    let label = format!("<{}>", scene.name);
    // Errors need the scene's text to be placed in, and nothing else does: resolve without it
    // first (a sweep's cases almost always resolve), and only for an error write the text and
    // resolve again, which meets the same error, now with its place.
    let unplaced = SourceMap::new(&label, "");
    let first = scheduled(kinds, scene.clone(), &unplaced)
        .and_then(|scene| build(&scene, &unplaced).map(|resolved| Loaded { scene, resolved }));
    if first.is_ok() {
        return first;
    }
    let text = ron_options()
        .to_string_pretty(scene, ron::ser::PrettyConfig::default())
        .unwrap_or_default();
    let map = SourceMap::new(&label, &text);
    // A scene changed in code can hold a NaN; the scene's text in RON shows it as `NaN`.
    no_nan(&label, &map)?;
    let scene = scheduled(kinds, scene.clone(), &map)?;
    let resolved = build(&scene, &map)?;
    Ok(Loaded { scene, resolved })
}
