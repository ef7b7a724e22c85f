//! `trace.parquet` (cargo feature `parquet`; `shiftlab run --format parquet`): the trace as a
//! Parquet file with the columns of `trace.csv` in its order: `time_s` DOUBLE, `phase` UTF-8
//! string, then one DOUBLE per recorded column, all required (a value never written is NaN, as
//! in the CSV). Written with the parquet crate's column writers (no Arrow), a row group per
//! [`ROW_GROUP_ROWS`] rows. The doubles are the recorded values themselves, so they round-trip
//! by construction.

use crate::record::Trace;
use ::parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use ::parquet::data_type::{ByteArray, ByteArrayType, DoubleType};
use ::parquet::file::properties::WriterProperties;
use ::parquet::file::writer::SerializedFileWriter;
use ::parquet::schema::types::Type;
use std::sync::Arc;

/// Rows per row group.
pub const ROW_GROUP_ROWS: usize = 65_536;

fn io_err(e: ::parquet::errors::ParquetError) -> std::io::Error {
    std::io::Error::other(e)
}

/// The file's schema: `time_s`, `phase`, then the trace's other columns.
fn schema(names: &[String]) -> ::parquet::errors::Result<Type> {
    let double = |name: &str| {
        Type::primitive_type_builder(name, PhysicalType::DOUBLE)
            .with_repetition(Repetition::REQUIRED)
            .build()
            .map(Arc::new)
    };
    let mut fields = vec![double(&names[0])?];
    fields.push(Arc::new(
        Type::primitive_type_builder("phase", PhysicalType::BYTE_ARRAY)
            .with_repetition(Repetition::REQUIRED)
            .with_logical_type(Some(LogicalType::String))
            .build()?,
    ));
    for name in &names[1..] {
        fields.push(double(name)?);
    }
    Type::group_type_builder("trace")
        .with_fields(fields)
        .build()
}

/// Writes `trace` as Parquet into `out`.
pub fn write_trace_parquet<W: std::io::Write + Send>(trace: &Trace, out: W) -> std::io::Result<()> {
    let names = trace.names();
    let schema = Arc::new(schema(names).map_err(io_err)?);
    let props = Arc::new(WriterProperties::builder().build());
    let mut writer = SerializedFileWriter::new(out, schema, props).map_err(io_err)?;
    let mut values = Vec::with_capacity(ROW_GROUP_ROWS);
    let mut phases = Vec::with_capacity(ROW_GROUP_ROWS);
    let mut start = 0;
    while start < trace.len() {
        let end = (start + ROW_GROUP_ROWS).min(trace.len());
        let mut group = writer.next_row_group().map_err(io_err)?;
        let mut index = 0;
        while let Some(mut column) = group.next_column().map_err(io_err)? {
            if index == 1 {
                phases.clear();
                phases.extend((start..end).map(|r| ByteArray::from(trace.phase(r))));
                column
                    .typed::<ByteArrayType>()
                    .write_batch(&phases, None, None)
                    .map_err(io_err)?;
            } else {
                // The file's column `index` is the trace's `index - 1` after the phase.
                let c = if index == 0 { 0 } else { index - 1 };
                values.clear();
                values.extend((start..end).map(|r| trace.row(r)[c]));
                column
                    .typed::<DoubleType>()
                    .write_batch(&values, None, None)
                    .map_err(io_err)?;
            }
            column.close().map_err(io_err)?;
            index += 1;
        }
        group.close().map_err(io_err)?;
        start = end;
    }
    writer.into_inner().map_err(io_err)?;
    Ok(())
}
