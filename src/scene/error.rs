//! Scene errors: where (file, line, column), which field, what was expected.

/// An error in a scene file.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// File the scene came from (or `<string>`).
    pub file: String,
    /// Line, 1-based (0 when unknown).
    pub line: usize,
    /// Column, 1-based (0 when unknown).
    pub column: usize,
    /// The field or item the error is about.
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}: ", self.file, self.line, self.column)?;
        if !self.field.is_empty() {
            write!(f, "in `{}`: ", self.field)?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for SceneError {}

/// Maps an item of a parsed scene back to the place it was written, by searching the source for
/// its quoted name (serde keeps no positions; names are unique within a scene).
#[derive(Debug, Clone)]
pub struct SourceMap<'a> {
    file: &'a str,
    source: &'a str,
}

impl<'a> SourceMap<'a> {
    /// A map over `source`, read from `file`.
    pub fn new(file: &'a str, source: &'a str) -> Self {
        SourceMap { file, source }
    }

    /// Line and column (1-based) of byte offset `offset`.
    pub fn position(&self, offset: usize) -> (usize, usize) {
        let before = &self.source[..offset.min(self.source.len())];
        let line = before.matches('\n').count() + 1;
        let column = before
            .rfind('\n')
            .map_or(before.len(), |nl| before.len() - nl - 1)
            + 1;
        (line, column)
    }

    /// The error at the first place where `needle` is written after the first `anchor` (an
    /// item's quoted name, then a field inside it); the file start if neither is found.
    pub fn error_at(
        &self,
        anchor: Option<&str>,
        needle: Option<&str>,
        field: &str,
        message: String,
    ) -> SceneError {
        let mut offset = 0;
        if let Some(a) = anchor {
            if let Some(i) = self.source.find(&format!("\"{a}\"")) {
                offset = i;
                if let Some(n) = needle {
                    if let Some(j) = self.source[i..].find(n) {
                        offset = i + j;
                    }
                }
            }
        } else if let Some(n) = needle {
            if let Some(i) = self.source.find(n) {
                offset = i;
            }
        }
        let (line, column) = self.position(offset);
        SceneError {
            file: self.file.to_string(),
            line,
            column,
            field: field.to_string(),
            message,
        }
    }
}
