//! `results.parquet` (cargo feature `parquet`): the rows of `results.csv` as a Parquet file, one
//! column per CSV column: `id` INT64, one DOUBLE per parameter and per figure, `status` and
//! `error` as UTF-8 strings (`error` optional, null where a case has none). Written with the
//! parquet crate's column writers (no Arrow), a row group per `ROW_GROUP_ROWS` rows, so only
//! that many rows are held at once.

use super::results::{CaseResult, Figures, journal_rows, sorted_rows, status_name};
use ::parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use ::parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use ::parquet::file::properties::WriterProperties;
use ::parquet::file::writer::SerializedFileWriter;
use ::parquet::schema::types::Type;
use std::path::Path;
use std::sync::Arc;

/// Rows per row group.
pub const ROW_GROUP_ROWS: usize = 10_000;

fn io_err(e: ::parquet::errors::ParquetError) -> std::io::Error {
    std::io::Error::other(e)
}

/// The file's schema: `id`, the parameters, the figures, `status`, `error`.
fn schema(parameter_columns: &[String]) -> ::parquet::errors::Result<Type> {
    let double = |name: &str| {
        Type::primitive_type_builder(name, PhysicalType::DOUBLE)
            .with_repetition(Repetition::REQUIRED)
            .build()
            .map(Arc::new)
    };
    let string = |name: &str, repetition| {
        Type::primitive_type_builder(name, PhysicalType::BYTE_ARRAY)
            .with_repetition(repetition)
            .with_logical_type(Some(LogicalType::String))
            .build()
            .map(Arc::new)
    };
    let mut fields = vec![Arc::new(
        Type::primitive_type_builder("id", PhysicalType::INT64)
            .with_repetition(Repetition::REQUIRED)
            .build()?,
    )];
    for c in parameter_columns
        .iter()
        .map(String::as_str)
        .chain(Figures::COLUMNS)
    {
        fields.push(double(c)?);
    }
    fields.push(string("status", Repetition::REQUIRED)?);
    fields.push(string("error", Repetition::OPTIONAL)?);
    Type::group_type_builder("results")
        .with_fields(fields)
        .build()
}

/// One row group's worth of rows, by column.
struct Columns {
    ids: Vec<i64>,
    /// Parameters then figures, one vector per column.
    doubles: Vec<Vec<f64>>,
    status: Vec<ByteArray>,
    errors: Vec<ByteArray>,
    /// Definition levels of `error`: 1 where it is present, 0 where it is null.
    error_levels: Vec<i16>,
}

impl Columns {
    fn new(n_doubles: usize) -> Self {
        Columns {
            ids: Vec::new(),
            doubles: vec![Vec::new(); n_doubles],
            status: Vec::new(),
            errors: Vec::new(),
            error_levels: Vec::new(),
        }
    }

    fn len(&self) -> usize {
        self.ids.len()
    }

    fn push(&mut self, r: &CaseResult, n_params: usize) -> std::io::Result<()> {
        if r.params.len() != n_params {
            return Err(std::io::Error::other(format!(
                "case {} has {} parameters, the spec {}",
                r.id,
                r.params.len(),
                n_params
            )));
        }
        self.ids.push(r.id as i64);
        for (col, v) in self
            .doubles
            .iter_mut()
            .zip(r.params.iter().copied().chain(r.figures.values()))
        {
            col.push(v);
        }
        self.status.push(status_name(r.status).into_bytes().into());
        match &r.error {
            Some(e) => {
                self.errors.push(e.clone().into_bytes().into());
                self.error_levels.push(1);
            }
            None => self.error_levels.push(0),
        }
        Ok(())
    }

    /// Writes the rows as one row group and empties the buffers.
    fn flush<W: std::io::Write + Send>(
        &mut self,
        writer: &mut SerializedFileWriter<W>,
    ) -> ::parquet::errors::Result<()> {
        if self.len() == 0 {
            return Ok(());
        }
        let mut group = writer.next_row_group()?;
        let mut column = 0;
        while let Some(mut col) = group.next_column()? {
            let n_doubles = self.doubles.len();
            match column {
                0 => {
                    col.typed::<Int64Type>()
                        .write_batch(&self.ids, None, None)?;
                }
                c if c <= n_doubles => {
                    col.typed::<DoubleType>()
                        .write_batch(&self.doubles[c - 1], None, None)?;
                }
                c if c == n_doubles + 1 => {
                    col.typed::<ByteArrayType>()
                        .write_batch(&self.status, None, None)?;
                }
                _ => {
                    col.typed::<ByteArrayType>().write_batch(
                        &self.errors,
                        Some(&self.error_levels),
                        None,
                    )?;
                }
            }
            col.close()?;
            column += 1;
        }
        group.close()?;
        self.ids.clear();
        self.doubles.iter_mut().for_each(Vec::clear);
        self.status.clear();
        self.errors.clear();
        self.error_levels.clear();
        Ok(())
    }
}

/// Writes `path` (`results.parquet`) from rows already in id order, holding at most
/// `ROW_GROUP_ROWS` of them; written to a temporary file and renamed, so a reader never sees
/// half a file.
pub fn write_parquet_rows(
    path: &Path,
    parameter_columns: &[String],
    rows: impl Iterator<Item = std::io::Result<CaseResult>>,
) -> std::io::Result<()> {
    let mut tmp = crate::output::TempFile::create(path)?;
    {
        let schema = Arc::new(schema(parameter_columns).map_err(io_err)?);
        let props = Arc::new(WriterProperties::builder().build());
        // The writer buffers what it writes itself.
        let file = tmp.file();
        let mut writer = SerializedFileWriter::new(file, schema, props).map_err(io_err)?;
        let n_params = parameter_columns.len();
        let mut columns = Columns::new(n_params + Figures::COLUMNS.len());
        for r in rows {
            columns.push(&r?, n_params)?;
            if columns.len() >= ROW_GROUP_ROWS {
                columns.flush(&mut writer).map_err(io_err)?;
            }
        }
        columns.flush(&mut writer).map_err(io_err)?;
        writer.into_inner().map_err(io_err)?;
    }
    tmp.commit_synced()
}

/// Writes `results.parquet` from `rows`: sorted by id, the first row of each id, like
/// `write_csv`.
pub fn write_parquet(
    path: &Path,
    parameter_columns: &[String],
    rows: &[CaseResult],
) -> std::io::Result<()> {
    let sorted = sorted_rows(rows);
    write_parquet_rows(path, parameter_columns, sorted.into_iter().cloned().map(Ok))
}

/// Writes `results.parquet` from a journal without holding its rows, like
/// `write_csv_from_journal`.
pub fn write_parquet_from_journal(
    journal: &Path,
    keep: impl Fn(usize) -> bool,
    path: &Path,
    parameter_columns: &[String],
) -> std::io::Result<()> {
    write_parquet_rows(path, parameter_columns, journal_rows(journal, keep)?)
}
