//! Reading a scene: RON parse with positions, then building and validating.

use super::build::{BuiltScene, build};
use super::error::{SceneError, SourceMap};
use super::schema::Scene;
use std::path::Path;

/// Parses a scene from RON text; `file` names it in errors.
pub fn parse(file: &str, source: &str) -> Result<Scene, SceneError> {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str::<Scene>(source)
        .map_err(|e| {
            let field = match &e.code {
                ron::Error::NoSuchStructField { found, .. } => found.to_string(),
                ron::Error::MissingStructField { field, .. } => field.to_string(),
                ron::Error::DuplicateStructField { field, .. } => field.to_string(),
                ron::Error::NoSuchEnumVariant { found, .. } => found.to_string(),
                _ => String::new(),
            };
            SceneError {
                file: file.to_string(),
                line: e.span.start.line,
                column: e.span.start.col,
                field,
                message: e.code.to_string(),
            }
        })
}

/// Parses and builds a scene from RON text.
pub fn load_str(file: &str, source: &str) -> Result<(Scene, BuiltScene), SceneError> {
    let scene = parse(file, source)?;
    let built = build(&scene, &SourceMap::new(file, source))?;
    Ok((scene, built))
}

/// Reads, parses and builds a scene file.
pub fn load_file(path: &Path) -> Result<(Scene, BuiltScene), SceneError> {
    let file = path.display().to_string();
    let source = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: file.clone(),
        line: 0,
        column: 0,
        field: String::new(),
        message: format!("cannot read the scene file: {e}"),
    })?;
    load_str(&file, &source)
}

/// Rebuilds a scene that was changed in memory (a sweep's case); errors carry the scene's name.
pub fn rebuild(scene: &Scene) -> Result<BuiltScene, SceneError> {
    let text =
        ron::ser::to_string_pretty(scene, ron::ser::PrettyConfig::default()).unwrap_or_default();
    let label = format!("<{}>", scene.name);
    build(scene, &SourceMap::new(&label, &text))
}
