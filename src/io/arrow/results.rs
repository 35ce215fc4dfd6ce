//! A triangulation result as an Arrow IPC stream: one record batch per method, all of one
//! schema.
//!
//! Columns, in order: `method` and `status` (dictionary-encoded strings: int32 and int8
//! keys), `point` (uint32, the point's index in the request), `id` (string, null for a
//! point without one; only when some point has one), `x`, `y`, `z` (float64, null without
//! a position), then the optional columns [`ResultColumns`] selects: `reprojection_errors_px`,
//! `angular_errors_deg`, `depths` (list of float64, one per observation),
//! `parallax_deg` (float64), `covariance` (fixed-size list of 9 float64, row-major),
//! `optimality_certificate` (string), `optimality_cost`, `optimality_gap` (float64),
//! `optimality_starts` (uint64), `optimality_moved` (bool). The dictionary of `method`
//! lists every batch's method, batch `k` being entry `k`; the dictionary of `status` is the
//! caller's list of statuses.

use std::collections::HashMap;
use std::sync::Arc;

use arrow_array::builder::{FixedSizeListBuilder, Float64Builder, ListBuilder};
use arrow_array::types::{Int8Type, Int32Type};
use arrow_array::{
    ArrayRef, BooleanArray, DictionaryArray, Float64Array, Int8Array, Int32Array, RecordBatch,
    StringArray, UInt32Array, UInt64Array,
};
use arrow_ipc::writer::StreamWriter;
use arrow_schema::{DataType, Field, Schema};

/// How a point is known to minimise its method's cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalityRow<'a> {
    pub certificate: &'a str,
    pub cost: f64,
    pub gap: Option<f64>,
    pub starts: Option<u64>,
    pub moved: Option<bool>,
}

/// One point's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointRow<'a> {
    /// The point's index in the request.
    pub point: u32,
    pub id: Option<&'a str>,
    pub position: Option<[f64; 3]>,
    /// Index into the statuses given to [`write_results`].
    pub status: i8,
    pub reprojection_errors_px: &'a [Option<f64>],
    pub angular_errors_deg: &'a [f64],
    pub depths: &'a [f64],
    pub parallax_deg: Option<f64>,
    pub covariance: Option<[[f64; 3]; 3]>,
    pub optimality: Option<OptimalityRow<'a>>,
}

/// The points of one method.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodBatch<'a> {
    pub method: &'a str,
    pub rows: Vec<PointRow<'a>>,
}

/// The optional columns written (`id` is written when some point has one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ResultColumns {
    pub reprojection_errors_px: bool,
    pub angular_errors_deg: bool,
    pub depths: bool,
    pub parallax_deg: bool,
    pub covariance: bool,
    pub optimality: bool,
}

/// The stream of `batches`: `statuses` is the dictionary of the `status` column, `metadata`
/// the schema's.
///
/// # Errors
/// Arrow's own (a status index outside `statuses`, more methods than int32 keys).
pub fn write_results(
    batches: &[MethodBatch],
    statuses: &[&str],
    columns: ResultColumns,
    metadata: HashMap<String, String>,
) -> Result<Vec<u8>, String> {
    let ids = batches
        .iter()
        .any(|b| b.rows.iter().any(|row| row.id.is_some()));
    let schema = Arc::new(Schema::new_with_metadata(
        schema_fields(ids, columns),
        metadata,
    ));
    let methods: ArrayRef = Arc::new(StringArray::from_iter_values(
        batches.iter().map(|b| b.method),
    ));
    let statuses: ArrayRef = Arc::new(StringArray::from_iter_values(statuses.iter().copied()));
    let mut writer = StreamWriter::try_new(Vec::with_capacity(capacity(batches, columns)), &schema)
        .map_err(|e| e.to_string())?;
    for (k, batch) in batches.iter().enumerate() {
        let key = i32::try_from(k).map_err(|e| e.to_string())?;
        let arrays = batch_columns(batch, key, &methods, &statuses, ids, columns)?;
        let batch = RecordBatch::try_new(Arc::clone(&schema), arrays).map_err(|e| e.to_string())?;
        writer.write(&batch).map_err(|e| e.to_string())?;
    }
    writer.into_inner().map_err(|e| e.to_string())
}

/// A little more than the stream's size, so that its buffer is not copied as it grows.
fn capacity(batches: &[MethodBatch], columns: ResultColumns) -> usize {
    let lists = [
        columns.reprojection_errors_px,
        columns.angular_errors_deg,
        columns.depths,
    ];
    let lists = lists.iter().filter(|on| **on).count();
    let per_row = 4 + 1 + 4 + 3 * 9 + 9 + lists * 6 + 80 * usize::from(columns.covariance);
    let items: usize = batches
        .iter()
        .flat_map(|b| &b.rows)
        .map(|r| r.depths.len())
        .sum();
    let rows: usize = batches.iter().map(|b| b.rows.len()).sum();
    rows * per_row + items * lists * 9 + 4096 * (batches.len() + 1)
}

fn dictionary(key: DataType) -> DataType {
    DataType::Dictionary(Box::new(key), Box::new(DataType::Utf8))
}

fn list() -> DataType {
    DataType::List(Arc::new(Field::new_list_field(DataType::Float64, true)))
}

fn schema_fields(ids: bool, columns: ResultColumns) -> Vec<Field> {
    let mut fields = vec![
        Field::new("method", dictionary(DataType::Int32), false),
        Field::new("status", dictionary(DataType::Int8), false),
        Field::new("point", DataType::UInt32, false),
    ];
    if ids {
        fields.push(Field::new("id", DataType::Utf8, true));
    }
    for axis in ["x", "y", "z"] {
        fields.push(Field::new(axis, DataType::Float64, true));
    }
    let lists = [
        (columns.reprojection_errors_px, "reprojection_errors_px"),
        (columns.angular_errors_deg, "angular_errors_deg"),
        (columns.depths, "depths"),
    ];
    for (_, name) in lists.into_iter().filter(|(on, _)| *on) {
        fields.push(Field::new(name, list(), false));
    }
    if columns.parallax_deg {
        fields.push(Field::new("parallax_deg", DataType::Float64, true));
    }
    if columns.covariance {
        let item = Arc::new(Field::new_list_field(DataType::Float64, true));
        fields.push(Field::new(
            "covariance",
            DataType::FixedSizeList(item, 9),
            true,
        ));
    }
    if columns.optimality {
        fields.extend([
            Field::new("optimality_certificate", DataType::Utf8, true),
            Field::new("optimality_cost", DataType::Float64, true),
            Field::new("optimality_gap", DataType::Float64, true),
            Field::new("optimality_starts", DataType::UInt64, true),
            Field::new("optimality_moved", DataType::Boolean, true),
        ]);
    }
    fields
}

fn batch_columns<'a>(
    batch: &MethodBatch<'a>,
    key: i32,
    methods: &ArrayRef,
    statuses: &ArrayRef,
    ids: bool,
    columns: ResultColumns,
) -> Result<Vec<ArrayRef>, String> {
    let rows = &batch.rows;
    let method = DictionaryArray::<Int32Type>::try_new(
        Int32Array::from(vec![key; rows.len()]),
        Arc::clone(methods),
    )
    .map_err(|e| e.to_string())?;
    let status = DictionaryArray::<Int8Type>::try_new(
        Int8Array::from_iter_values(rows.iter().map(|r| r.status)),
        Arc::clone(statuses),
    )
    .map_err(|e| e.to_string())?;
    let mut out: Vec<ArrayRef> = vec![
        Arc::new(method),
        Arc::new(status),
        Arc::new(UInt32Array::from_iter_values(rows.iter().map(|r| r.point))),
    ];
    if ids {
        out.push(Arc::new(StringArray::from_iter(rows.iter().map(|r| r.id))));
    }
    for axis in 0..3 {
        out.push(floats(rows.iter().map(|r| r.position.map(|p| p[axis]))));
    }
    if columns.reprojection_errors_px {
        out.push(lists(rows, |r| r.reprojection_errors_px, |e| e));
    }
    if columns.angular_errors_deg {
        out.push(lists(rows, |r| r.angular_errors_deg, Some));
    }
    if columns.depths {
        out.push(lists(rows, |r| r.depths, Some));
    }
    if columns.parallax_deg {
        out.push(floats(rows.iter().map(|r| r.parallax_deg)));
    }
    if columns.covariance {
        out.push(covariances(rows));
    }
    if columns.optimality {
        let o = |r: &PointRow<'a>| r.optimality;
        out.push(Arc::new(StringArray::from_iter(
            rows.iter().map(|r| o(r).map(|o| o.certificate)),
        )));
        out.push(floats(rows.iter().map(|r| o(r).map(|o| o.cost))));
        out.push(floats(rows.iter().map(|r| o(r).and_then(|o| o.gap))));
        out.push(Arc::new(UInt64Array::from_iter(
            rows.iter().map(|r| o(r).and_then(|o| o.starts)),
        )));
        out.push(Arc::new(BooleanArray::from_iter(
            rows.iter().map(|r| o(r).and_then(|o| o.moved)),
        )));
    }
    Ok(out)
}

fn floats(values: impl Iterator<Item = Option<f64>>) -> ArrayRef {
    Arc::new(Float64Array::from_iter(values))
}

/// A list column: `values` of each row, each item through `item`.
fn lists<'a, T: Copy + 'a>(
    rows: &[PointRow<'a>],
    values: impl Fn(&PointRow<'a>) -> &'a [T],
    item: fn(T) -> Option<f64>,
) -> ArrayRef {
    let items: usize = rows.iter().map(|r| values(r).len()).sum();
    let mut builder = ListBuilder::with_capacity(Float64Builder::with_capacity(items), rows.len());
    for row in rows {
        for value in values(row) {
            builder.values().append_option(item(*value));
        }
        builder.append(true);
    }
    Arc::new(builder.finish())
}

fn covariances(rows: &[PointRow]) -> ArrayRef {
    let mut builder = FixedSizeListBuilder::with_capacity(
        Float64Builder::with_capacity(9 * rows.len()),
        9,
        rows.len(),
    );
    for row in rows {
        match row.covariance {
            Some(c) => {
                for value in c.iter().flatten() {
                    builder.values().append_value(*value);
                }
                builder.append(true);
            }
            None => {
                builder.values().append_nulls(9);
                builder.append(false);
            }
        }
    }
    Arc::new(builder.finish())
}
