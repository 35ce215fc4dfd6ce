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

use arrow_array::builder::{FixedSizeListBuilder, Float64Builder};
use arrow_array::types::{Int8Type, Int32Type};
use arrow_array::{
    ArrayRef, BooleanArray, DictionaryArray, Float64Array, Int8Array, Int32Array, ListArray,
    RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_buffer::{OffsetBuffer, ScalarBuffer};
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

/// The points of one method, column by column: row `i` is the request's point `i`.
///
/// A column not written may be left empty.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MethodBatch<'a> {
    pub method: &'a str,
    /// One per point, or empty when no point has an id.
    pub ids: Vec<Option<&'a str>>,
    pub positions: Vec<Option<[f64; 3]>>,
    /// Indices into the statuses given to [`write_results`].
    pub statuses: Vec<i8>,
    pub reprojection_errors_px: ListColumn<Option<f64>>,
    pub angular_errors_deg: ListColumn<f64>,
    pub depths: ListColumn<f64>,
    pub parallax_deg: Vec<Option<f64>>,
    pub covariances: Vec<Option<[[f64; 3]; 3]>>,
    pub optimality: Vec<Option<OptimalityRow<'a>>>,
}

/// A list per point: the values of every point one after the other, those of point `i`
/// being `values[offsets[i]..offsets[i + 1]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ListColumn<T> {
    /// One more than the points, starting at 0.
    pub offsets: Vec<i32>,
    pub values: Vec<T>,
}

impl<T> Default for ListColumn<T> {
    fn default() -> Self {
        Self {
            offsets: vec![0],
            values: Vec::new(),
        }
    }
}

impl<T: Clone> ListColumn<T> {
    /// Appends the next point's list.
    ///
    /// # Errors
    /// More values than int32 offsets address.
    pub fn push(&mut self, values: &[T]) -> Result<(), String> {
        self.values.extend_from_slice(values);
        let end = i32::try_from(self.values.len())
            .map_err(|_| "more list values than int32 offsets address".to_owned())?;
        self.offsets.push(end);
        Ok(())
    }
}

impl MethodBatch<'_> {
    pub fn len(&self) -> usize {
        self.statuses.len()
    }

    pub fn is_empty(&self) -> bool {
        self.statuses.is_empty()
    }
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
/// Arrow's own (a status index outside `statuses`, more methods than int32 keys), and a
/// list column whose offsets are not one more than the points, increasing from 0.
pub fn write_results(
    batches: Vec<MethodBatch<'_>>,
    statuses: &[&str],
    columns: ResultColumns,
    metadata: HashMap<String, String>,
) -> Result<Vec<u8>, String> {
    let ids = batches.iter().any(|b| b.ids.iter().any(Option::is_some));
    let schema = Arc::new(Schema::new_with_metadata(
        schema_fields(ids, columns),
        metadata,
    ));
    let methods: ArrayRef = Arc::new(StringArray::from_iter_values(
        batches.iter().map(|b| b.method),
    ));
    let statuses: ArrayRef = Arc::new(StringArray::from_iter_values(statuses.iter().copied()));
    let mut writer =
        StreamWriter::try_new(Vec::with_capacity(capacity(&batches, columns)), &schema)
            .map_err(|e| e.to_string())?;
    for (k, batch) in batches.into_iter().enumerate() {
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
        .map(|b| {
            let lens = [
                b.reprojection_errors_px.values.len(),
                b.angular_errors_deg.values.len(),
                b.depths.values.len(),
            ];
            lens.into_iter().max().unwrap_or(0)
        })
        .sum();
    let rows: usize = batches.iter().map(MethodBatch::len).sum();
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

fn batch_columns(
    batch: MethodBatch<'_>,
    key: i32,
    methods: &ArrayRef,
    statuses: &ArrayRef,
    ids: bool,
    columns: ResultColumns,
) -> Result<Vec<ArrayRef>, String> {
    let len = batch.len();
    let method = DictionaryArray::<Int32Type>::try_new(
        Int32Array::from(vec![key; len]),
        Arc::clone(methods),
    )
    .map_err(|e| e.to_string())?;
    let status =
        DictionaryArray::<Int8Type>::try_new(Int8Array::from(batch.statuses), Arc::clone(statuses))
            .map_err(|e| e.to_string())?;
    let points = (0..len).map(|i| u32::try_from(i).unwrap_or(u32::MAX));
    let mut out: Vec<ArrayRef> = vec![
        Arc::new(method),
        Arc::new(status),
        Arc::new(UInt32Array::from_iter_values(points)),
    ];
    if ids {
        let id = |i: usize| batch.ids.get(i).copied().flatten();
        out.push(Arc::new(StringArray::from_iter((0..len).map(id))));
    }
    for axis in 0..3 {
        out.push(floats(batch.positions.iter().map(|p| p.map(|p| p[axis]))));
    }
    if columns.reprojection_errors_px {
        let column = batch.reprojection_errors_px;
        let values = Float64Array::from_iter(column.values.iter().copied());
        out.push(list_column(batch.method, len, column.offsets, values)?);
    }
    if columns.angular_errors_deg {
        let column = batch.angular_errors_deg;
        let values = Float64Array::from(column.values);
        out.push(list_column(batch.method, len, column.offsets, values)?);
    }
    if columns.depths {
        let column = batch.depths;
        let values = Float64Array::from(column.values);
        out.push(list_column(batch.method, len, column.offsets, values)?);
    }
    if columns.parallax_deg {
        out.push(floats(batch.parallax_deg.iter().copied()));
    }
    if columns.covariance {
        out.push(covariances(&batch.covariances, len));
    }
    if columns.optimality {
        let o = |i: usize| batch.optimality.get(i).copied().flatten();
        out.push(Arc::new(StringArray::from_iter(
            (0..len).map(|i| o(i).map(|o| o.certificate)),
        )));
        out.push(floats((0..len).map(|i| o(i).map(|o| o.cost))));
        out.push(floats((0..len).map(|i| o(i).and_then(|o| o.gap))));
        out.push(Arc::new(UInt64Array::from_iter(
            (0..len).map(|i| o(i).and_then(|o| o.starts)),
        )));
        out.push(Arc::new(BooleanArray::from_iter(
            (0..len).map(|i| o(i).and_then(|o| o.moved)),
        )));
    }
    Ok(out)
}

fn floats(values: impl Iterator<Item = Option<f64>>) -> ArrayRef {
    Arc::new(Float64Array::from_iter(values))
}

/// A list column of `len` rows, row `i` being `values[offsets[i]..offsets[i + 1]]`.
fn list_column(
    method: &str,
    len: usize,
    offsets: Vec<i32>,
    values: Float64Array,
) -> Result<ArrayRef, String> {
    let valid =
        offsets.len() == len + 1 && offsets[0] == 0 && offsets.windows(2).all(|w| w[0] <= w[1]);
    if !valid {
        return Err(format!(
            "the list offsets of method '{method}' are not {} increasing offsets from 0",
            len + 1
        ));
    }
    let offsets = OffsetBuffer::new(ScalarBuffer::from(offsets));
    let item = Arc::new(Field::new_list_field(DataType::Float64, true));
    ListArray::try_new(item, offsets, Arc::new(values), None)
        .map(|list| Arc::new(list) as ArrayRef)
        .map_err(|e| e.to_string())
}

/// The covariance column of `len` rows (`covariances` empty: every row null).
fn covariances(covariances: &[Option<[[f64; 3]; 3]>], len: usize) -> ArrayRef {
    let mut builder =
        FixedSizeListBuilder::with_capacity(Float64Builder::with_capacity(9 * len), 9, len);
    for i in 0..len {
        match covariances.get(i).copied().flatten() {
            Some(c) => {
                builder.values().append_slice(c.as_flattened());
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

#[cfg(test)]
mod tests {
    use super::*;

    fn batch(depths: ListColumn<f64>) -> MethodBatch<'static> {
        MethodBatch {
            method: "midpoint",
            positions: vec![Some([1.0, 2.0, 3.0]), None],
            statuses: vec![0, 1],
            depths,
            ..MethodBatch::default()
        }
    }

    #[test]
    fn list_offsets_that_do_not_fit_the_points_are_an_error_not_a_panic() {
        let columns = ResultColumns {
            depths: true,
            ..ResultColumns::default()
        };
        let write = |depths| {
            write_results(
                vec![batch(depths)],
                &["ok", "degenerate"],
                columns,
                HashMap::new(),
            )
        };
        let mut fitting = ListColumn::default();
        fitting.push(&[4.0, 5.0]).unwrap();
        fitting.push(&[]).unwrap();
        assert!(write(fitting).is_ok());
        for (offsets, values) in [
            (vec![0, 2], vec![4.0, 5.0]),
            (vec![1, 2, 2], vec![4.0, 5.0]),
            (vec![0, 2, 1], vec![4.0, 5.0]),
            (vec![0, 2, 3], vec![4.0, 5.0]),
        ] {
            let error = write(ListColumn { offsets, values }).unwrap_err();
            assert!(!error.is_empty());
        }
    }
}
