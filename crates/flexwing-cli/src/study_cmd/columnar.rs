//! `results.parquet`: the rows of a study as one Parquet file (one row group, uncompressed),
//! written with the `parquet` crate's column writers (no Arrow, no compression codecs: see
//! docs/study.md for the build-time cost that decided it).
//!
//! Columns: `index` (INT64), one DOUBLE per varied path, `status` (UTF-8), one optional
//! DOUBLE per output (null where the CSV is empty), `message` (UTF-8).

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result};
use flexwing::param_study::StudyRow;
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

use crate::table::write_output;

/// Write `rows` (in index order) with these parameter and output column names.
pub fn write_parquet(
    path: &Path,
    params: &[String],
    outputs: &[String],
    rows: &[StudyRow],
) -> Result<()> {
    write_output(path, |tmp| {
        write_file(tmp, params, outputs, rows)
            .with_context(|| format!("cannot write the Parquet file {}", path.display()))
    })
}

fn column(name: &str, physical: Physical, required: bool, text: bool) -> Result<Arc<Type>> {
    let repetition = if required {
        Repetition::REQUIRED
    } else {
        Repetition::OPTIONAL
    };
    Ok(Arc::new(
        Type::primitive_type_builder(name, physical)
            .with_repetition(repetition)
            .with_logical_type(text.then_some(LogicalType::String))
            .build()?,
    ))
}

fn write_file(path: &Path, params: &[String], outputs: &[String], rows: &[StudyRow]) -> Result<()> {
    let mut fields = vec![column("index", Physical::INT64, true, false)?];
    for p in params {
        fields.push(column(p, Physical::DOUBLE, true, false)?);
    }
    fields.push(column("status", Physical::BYTE_ARRAY, true, true)?);
    for o in outputs {
        fields.push(column(o, Physical::DOUBLE, false, false)?);
    }
    fields.push(column("message", Physical::BYTE_ARRAY, true, true)?);
    let schema = Arc::new(
        Type::group_type_builder("study")
            .with_fields(fields)
            .build()?,
    );
    let props = Arc::new(
        WriterProperties::builder()
            .set_compression(Compression::UNCOMPRESSED)
            .build(),
    );
    let file = File::create(path)?;
    let mut writer = SerializedFileWriter::new(file, schema, props)?;
    let mut group = writer.next_row_group()?;
    let text = |f: &dyn Fn(&StudyRow) -> &str| -> Vec<ByteArray> {
        rows.iter().map(|r| ByteArray::from(f(r))).collect()
    };
    // The columns in schema order.
    let mut k = 0;
    while let Some(mut col) = group.next_column()? {
        let n_params = params.len();
        match k {
            0 => {
                let v: Vec<i64> = rows.iter().map(|r| r.index as i64).collect();
                col.typed::<Int64Type>().write_batch(&v, None, None)?;
            }
            k if k <= n_params => {
                let v: Vec<f64> = rows.iter().map(|r| r.params[k - 1]).collect();
                col.typed::<DoubleType>().write_batch(&v, None, None)?;
            }
            k if k == n_params + 1 => {
                let v = text(&|r| r.status.as_str());
                col.typed::<ByteArrayType>().write_batch(&v, None, None)?;
            }
            k if k <= n_params + 1 + outputs.len() => {
                let j = k - n_params - 2;
                let values: Vec<f64> = rows.iter().filter_map(|r| r.outputs[j]).collect();
                let defined: Vec<i16> = rows
                    .iter()
                    .map(|r| i16::from(r.outputs[j].is_some()))
                    .collect();
                col.typed::<DoubleType>()
                    .write_batch(&values, Some(&defined), None)?;
            }
            _ => {
                let v = text(&|r| r.message.as_str());
                col.typed::<ByteArrayType>().write_batch(&v, None, None)?;
            }
        }
        col.close()?;
        k += 1;
    }
    group.close()?;
    writer.close()?;
    // write_output syncs the file before it takes its name.
    Ok(())
}
