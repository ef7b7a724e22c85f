//! An item of a scene (a member, a part, a shift's actuator, a controller) as errors see it: its
//! place in the text and its name, so that a message points at the field it is about.

use super::error::{SceneError, SourceMap, Step};
use crate::math::Table1;
use crate::math::table::TableError;

/// Where an item is written: the path to it from the top of the scene, and the name it goes by
/// in messages (`turbine`, `transmission.shifts[1].actuator`).
#[derive(Clone)]
pub struct Item<'a> {
    map: &'a SourceMap<'a>,
    path: Vec<Step<'a>>,
    name: String,
}

impl<'a> Item<'a> {
    /// The item at `path`, named `name` in messages.
    pub fn new(map: &'a SourceMap<'a>, path: Vec<Step<'a>>, name: impl Into<String>) -> Self {
        Item {
            map,
            path,
            name: name.into(),
        }
    }

    /// The item's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The scene text's map.
    pub fn map(&self) -> &'a SourceMap<'a> {
        self.map
    }

    /// An error in field `field` of the item.
    pub fn err(&self, field: &str, message: String) -> SceneError {
        self.err_in(&[Step::Field(field)], field, message)
    }

    /// An error at `path` inside the item, reported as `item.label` (`item` alone when `label`
    /// is empty).
    pub fn err_in(&self, path: &[Step], label: &str, message: String) -> SceneError {
        let mut full = self.path.clone();
        full.extend_from_slice(path);
        let label = if label.is_empty() {
            self.name.clone()
        } else {
            format!("{}.{label}", self.name)
        };
        self.map.error_path(&full, &label, message)
    }

    /// An error about the item as a whole, at its first character.
    pub fn err_item(&self, message: String) -> SceneError {
        self.err_in(&[], "", message)
    }

    /// The table of `points` (x scaled by `x_scale`) in field `field` (at `sub` inside it, for a
    /// table within a table); a bad breakpoint is reported where it is written, counted from 1.
    pub fn table(
        &self,
        field: &str,
        sub: &[Step],
        points: &[(f64, f64)],
        x_scale: f64,
    ) -> Result<Table1, SceneError> {
        let scaled: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x * x_scale, y)).collect();
        Table1::new(&scaled).map_err(|e| {
            let (e, index) = match e {
                TableError::NotIncreasing { index, x_before, x } => (
                    TableError::NotIncreasing {
                        index,
                        x_before: x_before / x_scale,
                        x: x / x_scale,
                    },
                    Some(index),
                ),
                other => {
                    let index = table_index(&other);
                    (other, index)
                }
            };
            let mut path = vec![Step::Field(field)];
            path.extend_from_slice(sub);
            path.extend(index.map(Step::Index));
            self.err_in(&path, field, table_message(&e))
        })
    }
}

/// The breakpoint a table error is about.
pub fn table_index(e: &TableError) -> Option<usize> {
    match *e {
        TableError::NotIncreasing { index, .. } | TableError::NotFinite { index } => Some(index),
        TableError::Empty => None,
    }
}

/// A table error that counts breakpoints from 1, as people do.
pub fn table_message(e: &TableError) -> String {
    match *e {
        TableError::NotIncreasing { index, x_before, x } => format!(
            "the breakpoints' x must increase strictly, but breakpoint {} has x = {x}, not greater \
             than the x = {x_before} before it",
            index + 1
        ),
        TableError::NotFinite { index } => {
            format!("breakpoint {} is not a finite number", index + 1)
        }
        TableError::Empty => e.to_string(),
    }
}
