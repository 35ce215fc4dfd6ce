//! The observations of a request as an Arrow IPC stream: columns `point`, `camera` (uint32),
//! `u`, `v` (float64), rows grouped by point, and the request's other JSON in the schema
//! metadata.

use std::collections::{HashMap, HashSet};
use std::io::Cursor;
use std::ops::Range;
use std::sync::Arc;

use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, UInt32Array};
use arrow_ipc::reader::StreamReader;
use arrow_ipc::writer::StreamWriter;
use arrow_schema::{DataType, Field, Schema};

use super::REQUEST_KEY;
use super::error::ArrowReadError;

/// The columns of a request, in order, and their types.
const COLUMNS: [(&str, DataType); 4] = [
    ("point", DataType::UInt32),
    ("camera", DataType::UInt32),
    ("u", DataType::Float64),
    ("v", DataType::Float64),
];

/// The observations of a request, one entry per row, and its JSON metadata.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObservationTable {
    /// The value of [`REQUEST_KEY`] in the schema metadata, if there is one.
    pub request: Option<String>,
    pub point: Vec<u32>,
    pub camera: Vec<u32>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
}

impl ObservationTable {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.point.len()
    }

    pub fn is_empty(&self) -> bool {
        self.point.is_empty()
    }

    /// The runs of rows of one point: `(point, rows)` in row order.
    ///
    /// # Errors
    /// A point whose rows are not contiguous, naming the row where it appears again.
    pub fn groups(&self) -> Result<Vec<(u32, Range<usize>)>, ArrowReadError> {
        let mut groups: Vec<(u32, Range<usize>)> = Vec::new();
        // Points met so far, kept only once a point comes after a larger one: while the
        // points increase, a new one cannot have been met.
        let mut seen: Option<HashSet<u32>> = None;
        for (row, &point) in self.point.iter().enumerate() {
            let last = groups.last().map(|(last, _)| *last);
            if last == Some(point) {
                if let Some((_, rows)) = groups.last_mut() {
                    rows.end = row + 1;
                }
                continue;
            }
            if last.is_some_and(|last| point < last) || seen.is_some() {
                let seen = seen.get_or_insert_with(|| groups.iter().map(|(p, _)| *p).collect());
                if !seen.insert(point) {
                    return Err(ArrowReadError::Value {
                        column: "point",
                        row,
                        reason: format!(
                            "point {point} appears again after other points: group the rows by point"
                        ),
                    });
                }
            }
            groups.push((point, row..row + 1));
        }
        Ok(groups)
    }
}

/// Reads an Arrow IPC stream of observations (any number of record batches, their rows
/// in order).
///
/// # Errors
/// A stream that does not parse, a missing, unknown or mistyped column, a null or a
/// value that is not finite.
pub fn read_observations(bytes: &[u8]) -> Result<ObservationTable, ArrowReadError> {
    // The reader checks what it reads; should a corrupt stream still make it panic, that is
    // a malformed stream too.
    std::panic::catch_unwind(|| read(bytes)).unwrap_or_else(|_| {
        Err(ArrowReadError::Malformed(
            "the stream could not be decoded".to_owned(),
        ))
    })
}

fn read(bytes: &[u8]) -> Result<ObservationTable, ArrowReadError> {
    let malformed = |e: arrow_schema::ArrowError| ArrowReadError::Malformed(e.to_string());
    let reader = StreamReader::try_new(Cursor::new(bytes), None).map_err(malformed)?;
    let schema = reader.schema();
    check_schema(&schema)?;
    let mut table = ObservationTable {
        request: schema.metadata().get(REQUEST_KEY).cloned(),
        ..ObservationTable::default()
    };
    for batch in reader {
        let batch = batch.map_err(malformed)?;
        let first = table.len();
        let column = |name: &str| batch.column_by_name(name).cloned();
        let uint = |name: &'static str| -> Result<Vec<u32>, ArrowReadError> {
            let array = column(name).ok_or_else(|| missing(name))?;
            let values = array
                .as_any()
                .downcast_ref::<UInt32Array>()
                .ok_or_else(|| mistyped(name, array.data_type()))?;
            no_nulls(name, first, &array)?;
            Ok(values.values().to_vec())
        };
        let float = |name: &'static str| -> Result<Vec<f64>, ArrowReadError> {
            let array = column(name).ok_or_else(|| missing(name))?;
            let values = array
                .as_any()
                .downcast_ref::<Float64Array>()
                .ok_or_else(|| mistyped(name, array.data_type()))?;
            no_nulls(name, first, &array)?;
            if let Some(row) = values.values().iter().position(|x| !x.is_finite()) {
                return Err(ArrowReadError::Value {
                    column: name,
                    row: first + row,
                    reason: format!("must be finite, got {}", values.value(row)),
                });
            }
            Ok(values.values().to_vec())
        };
        table.point.extend(uint("point")?);
        table.camera.extend(uint("camera")?);
        table.u.extend(float("u")?);
        table.v.extend(float("v")?);
    }
    Ok(table)
}

fn missing(name: &str) -> ArrowReadError {
    ArrowReadError::Column {
        column: name.to_owned(),
        reason: "missing: give point and camera (uint32), u and v (float64)".to_owned(),
    }
}

fn mistyped(name: &str, got: &DataType) -> ArrowReadError {
    let expected = COLUMNS
        .iter()
        .find(|(column, _)| *column == name)
        .map_or(DataType::Null, |(_, t)| t.clone());
    ArrowReadError::Column {
        column: name.to_owned(),
        reason: format!("must be {}, got {}", type_name(&expected), type_name(got)),
    }
}

/// A type as pyarrow spells it (`uint32`, `float64`).
fn type_name(data_type: &DataType) -> String {
    match data_type {
        DataType::UInt32 => "uint32".to_owned(),
        DataType::Float64 => "float64".to_owned(),
        other => other.to_string().to_lowercase(),
    }
}

/// The schema has the four columns with their types and nothing else.
fn check_schema(schema: &Schema) -> Result<(), ArrowReadError> {
    for field in schema.fields() {
        match COLUMNS
            .iter()
            .find(|(name, _)| *name == field.name().as_str())
        {
            None => {
                return Err(ArrowReadError::Column {
                    column: field.name().clone(),
                    reason: "unknown: the columns are point, camera, u and v".to_owned(),
                });
            }
            Some((name, expected)) if field.data_type() != expected => {
                return Err(mistyped(name, field.data_type()));
            }
            Some(_) => {}
        }
    }
    for (name, _) in COLUMNS {
        if schema.field_with_name(name).is_err() {
            return Err(missing(name));
        }
    }
    Ok(())
}

fn no_nulls(name: &'static str, first: usize, array: &ArrayRef) -> Result<(), ArrowReadError> {
    if array.null_count() == 0 {
        return Ok(());
    }
    let row = (0..array.len()).find(|&i| array.is_null(i)).unwrap_or(0);
    Err(ArrowReadError::Value {
        column: name,
        row: first + row,
        reason: "must not be null".to_owned(),
    })
}

/// The stream of `table`: one record batch, `table.request` in the metadata when given.
///
/// # Errors
/// Columns of different lengths, or arrow's own errors.
pub fn write_observations(table: &ObservationTable) -> Result<Vec<u8>, String> {
    let metadata: HashMap<String, String> = table
        .request
        .iter()
        .map(|json| (REQUEST_KEY.to_owned(), json.clone()))
        .collect();
    let fields: Vec<Field> = COLUMNS
        .iter()
        .map(|(name, data_type)| Field::new(*name, data_type.clone(), false))
        .collect();
    let schema = Arc::new(Schema::new_with_metadata(fields, metadata));
    let columns: Vec<ArrayRef> = vec![
        Arc::new(UInt32Array::from(table.point.clone())),
        Arc::new(UInt32Array::from(table.camera.clone())),
        Arc::new(Float64Array::from(table.u.clone())),
        Arc::new(Float64Array::from(table.v.clone())),
    ];
    let batch = RecordBatch::try_new(Arc::clone(&schema), columns).map_err(|e| e.to_string())?;
    let mut writer = StreamWriter::try_new(Vec::new(), &schema).map_err(|e| e.to_string())?;
    writer.write(&batch).map_err(|e| e.to_string())?;
    writer.into_inner().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> ObservationTable {
        ObservationTable {
            request: Some(r#"{"cameras": []}"#.to_owned()),
            point: vec![0, 0, 2, 2, 2, 1, 1],
            camera: vec![0, 1, 0, 1, 2, 1, 0],
            u: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.5],
            v: vec![-1.0, -2.0, -3.0, -4.0, -5.0, -6.0, -7.5],
        }
    }

    #[test]
    fn observations_round_trip_and_group_by_point() {
        let bytes = write_observations(&table()).unwrap();
        assert!(super::super::looks_like_stream(&bytes));
        let read = read_observations(&bytes).unwrap();
        assert_eq!(read, table());
        assert_eq!(
            read.groups().unwrap(),
            vec![(0, 0..2), (2, 2..5), (1, 5..7)]
        );
    }

    #[test]
    fn a_point_whose_rows_are_apart_is_named_with_its_row() {
        let mut table = table();
        table.point[6] = 0;
        assert_eq!(
            table.groups().unwrap_err().to_string(),
            "column 'point', row 6: point 0 appears again after other points: group the rows by point"
        );
    }

    #[test]
    fn groups_find_the_first_repeat_in_any_order_of_points() {
        // Every sequence of 7 rows over points 0..4: the first row whose point started an
        // earlier run (a naive search) is the error's row.
        for code in 0..4u32.pow(7) {
            let point: Vec<u32> = (0..7).map(|k| code / 4u32.pow(k) % 4).collect();
            let first_repeat = (1..point.len()).find(|&row| {
                point[row] != point[row - 1] && point[..row - 1].contains(&point[row])
            });
            let table = ObservationTable {
                camera: vec![0; 7],
                u: vec![0.0; 7],
                v: vec![0.0; 7],
                point: point.clone(),
                ..ObservationTable::default()
            };
            match (table.groups(), first_repeat) {
                (Ok(groups), None) => {
                    let rows: usize = groups.iter().map(|(_, rows)| rows.len()).sum();
                    assert_eq!(rows, 7, "{point:?}");
                }
                (Err(ArrowReadError::Value { row, .. }), Some(expected)) => {
                    assert_eq!(row, expected, "{point:?}");
                }
                (got, expected) => panic!("{point:?}: {got:?}, expected {expected:?}"),
            }
        }
    }

    #[test]
    fn truncated_or_foreign_bytes_are_malformed_streams() {
        let bytes = write_observations(&table()).unwrap();
        for cut in [0, 3, 8, 12, bytes.len() - 40, bytes.len() - 9] {
            let error = read_observations(&bytes[..cut]);
            assert!(
                matches!(error, Err(ArrowReadError::Malformed(_))),
                "{cut}: {error:?}"
            );
        }
        assert!(matches!(
            read_observations(br#"{"cameras": []}"#),
            Err(ArrowReadError::Malformed(_))
        ));
    }

    #[test]
    fn a_non_finite_pixel_is_named_with_its_row() {
        let mut table = table();
        table.v[3] = f64::NAN;
        let bytes = write_observations(&table).unwrap();
        assert_eq!(
            read_observations(&bytes).unwrap_err().to_string(),
            "column 'v', row 3: must be finite, got NaN"
        );
    }
}
