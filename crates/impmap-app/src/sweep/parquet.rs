//! `sweep.parquet` (cargo feature `parquet`): the rows of `sweep.csv`, same columns in the
//! same order, with typed values — `cell` and `pose` as unsigned 64-bit integers,
//! `*_equilibrium` as booleans, `*_reason` as nullable UTF-8, every other column as a
//! nullable 64-bit float (null where the CSV cell is empty: no failure). Built from the very
//! rows [`super::table::render`] writes, so the two files agree cell for cell; written whole
//! or not at all beside `sweep.csv`.

use super::Job;
use crate::error::{AppError, AppResult};
use arrow_array::{ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use std::sync::Arc;

/// File name of the Parquet table in the output folder.
pub const PARQUET_FILE: &str = "sweep.parquet";

/// The type of a column of `sweep.csv`, from its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `cell`, `pose`: an index.
    Index,
    /// `<model>_equilibrium`: `yes` / `no`.
    Flag,
    /// `*_reason`: free text, empty for none.
    Text,
    /// Every other column: a number, empty for none.
    Number,
}

/// The type of the column named `name`.
#[must_use]
pub fn kind(name: &str) -> Kind {
    if name == "cell" || name == "pose" {
        Kind::Index
    } else if name.ends_with("_equilibrium") {
        Kind::Flag
    } else if name.ends_with("_reason") {
        Kind::Text
    } else {
        Kind::Number
    }
}

fn bad(column: &str, value: &str) -> AppError {
    AppError::Usage(format!(
        "{PARQUET_FILE}: column `{column}` holds `{value}`, not of its type (a defect)"
    ))
}

/// The Parquet bytes of the finished cells `results` (by cell index) of `job`.
///
/// # Errors
/// [`AppError::Usage`] if a rendered value does not fit its column's type; [`AppError::Output`] if the writer fails
/// (it writes to memory).
pub fn render<J: Job>(job: &J, cells: &[J::Cell], results: &[Option<J::Result>]) -> AppResult<Vec<u8>> {
    let header = job.header();
    let rows: Vec<Vec<String>> = cells
        .iter()
        .zip(results)
        .filter_map(|(c, r)| r.as_ref().map(|r| job.row(c, r)))
        .collect();
    let mut fields = Vec::with_capacity(header.len());
    let mut columns: Vec<ArrayRef> = Vec::with_capacity(header.len());
    for (i, name) in header.iter().enumerate() {
        let text = |r: &Vec<String>| r.get(i).cloned().unwrap_or_default();
        match kind(name) {
            Kind::Index => {
                let v = rows
                    .iter()
                    .map(|r| text(r).parse::<u64>().map_err(|_| bad(name, &text(r))))
                    .collect::<AppResult<Vec<u64>>>()?;
                fields.push(Field::new(name, DataType::UInt64, false));
                columns.push(Arc::new(UInt64Array::from(v)));
            }
            Kind::Flag => {
                let v = rows
                    .iter()
                    .map(|r| match text(r).as_str() {
                        "yes" => Ok(true),
                        "no" => Ok(false),
                        other => Err(bad(name, other)),
                    })
                    .collect::<AppResult<Vec<bool>>>()?;
                fields.push(Field::new(name, DataType::Boolean, false));
                columns.push(Arc::new(BooleanArray::from(v)));
            }
            Kind::Text => {
                let v: Vec<Option<String>> = rows
                    .iter()
                    .map(|r| Some(text(r)).filter(|s| !s.is_empty()))
                    .collect();
                fields.push(Field::new(name, DataType::Utf8, true));
                columns.push(Arc::new(StringArray::from(v)));
            }
            Kind::Number => {
                let v = rows
                    .iter()
                    .map(|r| {
                        let s = text(r);
                        if s.is_empty() {
                            Ok(None)
                        } else {
                            s.parse::<f64>().map(Some).map_err(|_| bad(name, &s))
                        }
                    })
                    .collect::<AppResult<Vec<Option<f64>>>>()?;
                fields.push(Field::new(name, DataType::Float64, true));
                columns.push(Arc::new(Float64Array::from(v)));
            }
        }
    }
    let err = |e: &dyn std::fmt::Display| AppError::Output(format!("{PARQUET_FILE}: {e}"));
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), columns).map_err(|e| err(&e))?;
    let mut buf = Vec::new();
    let mut w = ArrowWriter::try_new(&mut buf, schema, None).map_err(|e| err(&e))?;
    w.write(&batch).map_err(|e| err(&e))?;
    w.close().map_err(|e| err(&e))?;
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::Array;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

    /// A planar sweep with failing models (empty and non-empty failure columns): the Parquet
    /// file read back equals `sweep.csv` cell for cell, with the column types of [`kind`].
    #[test]
    fn parquet_is_guarded_like_the_other_outputs() {
        // The output folder may not hold an input of this name (`refuse_overwriting_inputs`).
        assert!(crate::sweep::OUTPUTS.contains(&PARQUET_FILE));
    }

    #[test]
    fn parquet_equals_the_csv_cell_for_cell() {
        let src = r#"
[robot]
kind = "fum-scara"
[equilibrium]
unit = "deg"
joints = [20.0, 75.0]
[gains]
mass = [10.0, 10.0]
damping = [100.0, 100.0]
stiffness = [100.0, 100.0]
[force]
[[force.segments]]
shape = "sin2"
start = 0.0
duration = 0.8
amplitude = 1.0
direction = [1.0, 0.0]
[simulation]
step = 1e-3
end_time = 1.0
[sweep]
pose = "joints"
unit = "rad"
q1 = [-0.5, 0.5, 3]
q2 = [0.6, 1.5, 2]
amplitudes = [7.0, 35.0]
directions = [30.0, 200.0]
"#;
        let sweep = crate::sweep::spec::Sweep::parse(src, "t.toml", None).unwrap();
        let (cells, _) = sweep.cells();
        let stop = std::sync::atomic::AtomicBool::new(false);
        let results = sweep.run_cells(&cells, &stop, &|_| {}).unwrap();
        assert!(results
            .iter()
            .flatten()
            .any(|r| r.models.iter().any(|m| m.failure.is_some())));
        let csv_bytes = crate::sweep::table::render(&sweep, &cells, &results, None).unwrap();
        let pq = render(&sweep, &cells, &results).unwrap();

        let mut rdr = csv::Reader::from_reader(csv_bytes.as_slice());
        let header: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
        let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
        let mut file = tempfile::tempfile().unwrap();
        std::io::Write::write_all(&mut file, &pq).unwrap();
        let reader = ParquetRecordBatchReaderBuilder::try_new(file)
            .unwrap()
            .build()
            .unwrap();
        let batches: Vec<RecordBatch> = reader.map(Result::unwrap).collect();
        let names: Vec<String> = batches[0]
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        assert_eq!(names, header);
        let mut n = 0;
        for b in &batches {
            for r in 0..b.num_rows() {
                let row = &rows[n];
                for (i, name) in header.iter().enumerate() {
                    let csv = row.get(i).unwrap();
                    let col = b.column(i);
                    match kind(name) {
                        Kind::Index => {
                            let a = col.as_any().downcast_ref::<UInt64Array>().unwrap();
                            assert_eq!(a.value(r).to_string(), csv, "{name} row {n}");
                        }
                        Kind::Flag => {
                            let a = col.as_any().downcast_ref::<BooleanArray>().unwrap();
                            assert_eq!(if a.value(r) { "yes" } else { "no" }, csv, "{name} row {n}");
                        }
                        Kind::Text => {
                            let a = col.as_any().downcast_ref::<StringArray>().unwrap();
                            let got = if a.is_null(r) { "" } else { a.value(r) };
                            assert_eq!(got, csv, "{name} row {n}");
                        }
                        Kind::Number => {
                            let a = col.as_any().downcast_ref::<Float64Array>().unwrap();
                            if csv.is_empty() {
                                assert!(a.is_null(r), "{name} row {n}");
                            } else {
                                let want: f64 = csv.parse().unwrap();
                                assert_eq!(a.value(r).to_bits(), want.to_bits(), "{name} row {n}");
                            }
                        }
                    }
                }
                n += 1;
            }
        }
        assert_eq!(n, rows.len());
        assert!(n > 0);
    }
}
