//! A triangulation result's Arrow IPC stream ([`super::arrow_response`]) read back into the
//! [`TriangulateResponse`] it was written from: each batch a method's points, in order, each
//! summary the metadata's.
//!
//! A point field whose column the stream lacks (left out by the `fields` it was written
//! with) is left empty; the JSON written with those `fields` holds none of them. Without a
//! `covariance` column no point has one; with it, a null row is a covariance that does
//! not exist.

use std::io::Cursor;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int8Type};
use arrow_array::{
    Array, BooleanArray, FixedSizeListArray, Float64Array, ListArray, RecordBatch, StringArray,
    UInt64Array,
};
use arrow_ipc::reader::StreamReader;
use rayon::prelude::*;
use serde::Deserialize;

use super::method::{MethodId, StatusDto};
use super::triangulate::{
    CertificateDto, MethodResultDto, OptimalityDto, PointResultDto, SummaryDto, TriangulateResponse,
};
use crate::io::arrow::RESULTS_KEY;
use crate::triangulation::PARALLEL_THRESHOLD;

/// The per-method entry of the metadata.
#[derive(Debug, Deserialize)]
struct MethodEntry {
    method: MethodId,
    summary: SummaryDto,
}

/// The response of a result stream.
///
/// # Errors
/// A stream that does not decode, or is not a result stream (a column missing or
/// mistyped, a status or certificate it does not name, no metadata entry for a batch).
pub fn response_from_arrow(bytes: &[u8]) -> Result<TriangulateResponse, String> {
    let reader = StreamReader::try_new(Cursor::new(bytes), None).map_err(|e| e.to_string())?;
    let metadata = reader
        .schema()
        .metadata()
        .get(RESULTS_KEY)
        .cloned()
        .ok_or_else(|| format!("the schema metadata has no '{RESULTS_KEY}'"))?;
    let entries: Vec<MethodEntry> =
        serde_json::from_str(&metadata).map_err(|e| format!("{RESULTS_KEY}: {e}"))?;
    let batches = reader
        .collect::<Result<Vec<RecordBatch>, _>>()
        .map_err(|e| e.to_string())?;
    if batches.len() != entries.len() {
        return Err(format!(
            "{} batches and {} entries in '{RESULTS_KEY}'",
            batches.len(),
            entries.len()
        ));
    }
    let results = entries
        .into_iter()
        .zip(&batches)
        .map(|(entry, batch)| {
            Ok(MethodResultDto {
                method: entry.method,
                points: Columns::of(batch)?.points()?,
                summary: entry.summary,
            })
        })
        .collect::<Result<_, String>>()?;
    Ok(TriangulateResponse { results })
}

/// The columns of one batch, the optional ones when it has them.
struct Columns<'a> {
    rows: usize,
    status: Vec<StatusDto>,
    status_keys: &'a [i8],
    id: Option<&'a StringArray>,
    xyz: [&'a Float64Array; 3],
    reprojection_errors_px: Option<&'a ListArray>,
    angular_errors_deg: Option<&'a ListArray>,
    depths: Option<&'a ListArray>,
    parallax_deg: Option<&'a Float64Array>,
    covariance: Option<&'a FixedSizeListArray>,
    optimality: Option<Optimality<'a>>,
}

struct Optimality<'a> {
    certificate: &'a StringArray,
    cost: &'a Float64Array,
    gap: &'a Float64Array,
    starts: &'a UInt64Array,
    moved: &'a BooleanArray,
}

/// A column of `batch` as `T`; `None` when the batch has no such column.
fn optional<'a, T: 'static>(batch: &'a RecordBatch, name: &str) -> Result<Option<&'a T>, String> {
    batch
        .column_by_name(name)
        .map(|column| {
            column
                .as_any()
                .downcast_ref::<T>()
                .ok_or_else(|| format!("column '{name}' is {}", column.data_type()))
        })
        .transpose()
}

fn required<'a, T: 'static>(batch: &'a RecordBatch, name: &str) -> Result<&'a T, String> {
    optional(batch, name)?.ok_or_else(|| format!("no column '{name}'"))
}

impl<'a> Columns<'a> {
    fn of(batch: &'a RecordBatch) -> Result<Self, String> {
        let status = batch
            .column_by_name("status")
            .and_then(|c| c.as_dictionary_opt::<Int8Type>())
            .ok_or("no column 'status' of int8 keys")?;
        let names = status
            .values()
            .as_string_opt::<i32>()
            .ok_or("the dictionary of 'status' is not strings")?;
        let statuses = names
            .iter()
            .map(|name| {
                StatusDto::ALL
                    .into_iter()
                    .find(|s| Some(s.name()) == name)
                    .ok_or_else(|| format!("unknown status {name:?}"))
            })
            .collect::<Result<_, String>>()?;
        let optimality = match optional::<StringArray>(batch, "optimality_certificate")? {
            None => None,
            Some(certificate) => Some(Optimality {
                certificate,
                cost: required(batch, "optimality_cost")?,
                gap: required(batch, "optimality_gap")?,
                starts: required(batch, "optimality_starts")?,
                moved: required(batch, "optimality_moved")?,
            }),
        };
        Ok(Self {
            rows: batch.num_rows(),
            status: statuses,
            status_keys: status.keys().values(),
            id: optional(batch, "id")?,
            xyz: [
                required(batch, "x")?,
                required(batch, "y")?,
                required(batch, "z")?,
            ],
            reprojection_errors_px: optional(batch, "reprojection_errors_px")?,
            angular_errors_deg: optional(batch, "angular_errors_deg")?,
            depths: optional(batch, "depths")?,
            parallax_deg: optional(batch, "parallax_deg")?,
            covariance: optional(batch, "covariance")?,
            optimality,
        })
    }

    /// Every row's point, in row order.
    fn points(&self) -> Result<Vec<PointResultDto>, String> {
        if self.rows < PARALLEL_THRESHOLD {
            (0..self.rows).map(|row| self.point(row)).collect()
        } else {
            (0..self.rows)
                .into_par_iter()
                .map(|row| self.point(row))
                .collect()
        }
    }

    fn point(&self, row: usize) -> Result<PointResultDto, String> {
        let status = usize::try_from(self.status_keys[row])
            .ok()
            .and_then(|key| self.status.get(key))
            .copied()
            .ok_or_else(|| format!("row {row}: a status key outside the dictionary"))?;
        let [x, y, z] = self.xyz;
        Ok(PointResultDto {
            id: self
                .id
                .filter(|ids| ids.is_valid(row))
                .map(|ids| ids.value(row).to_owned()),
            position: x
                .is_valid(row)
                .then(|| [x.value(row), y.value(row), z.value(row)]),
            status,
            reprojection_errors_px: self
                .reprojection_errors_px
                .map(|list| {
                    let values = list.values().as_primitive::<Float64Type>();
                    list_rows(list, row)
                        .map(|k| values.is_valid(k).then(|| values.value(k)))
                        .collect()
                })
                .unwrap_or_default(),
            angular_errors_deg: floats(self.angular_errors_deg, row),
            depths: floats(self.depths, row),
            parallax_deg: self
                .parallax_deg
                .filter(|p| p.is_valid(row))
                .map(|p| p.value(row)),
            covariance: self.covariance.map(|c| {
                c.is_valid(row).then(|| {
                    let values = c.values().as_primitive::<Float64Type>().values();
                    let first = c.value_offset_at(row);
                    let m = &values[first..first + 9];
                    std::array::from_fn(|r| std::array::from_fn(|k| m[3 * r + k]))
                })
            }),
            optimality: self
                .optimality
                .as_ref()
                .map(|o| o.at(row))
                .transpose()?
                .flatten(),
        })
    }
}

/// The indices into a list column's values of its row's items.
fn list_rows(list: &ListArray, row: usize) -> std::ops::Range<usize> {
    let offsets = list.value_offsets();
    let at = |k: usize| usize::try_from(offsets[k]).unwrap_or(0);
    at(row)..at(row + 1)
}

/// The values of a list column's row (empty without the column).
fn floats(list: Option<&ListArray>, row: usize) -> Vec<f64> {
    list.map(|list| {
        let values = list.values().as_primitive::<Float64Type>().values();
        values[list_rows(list, row)].to_vec()
    })
    .unwrap_or_default()
}

impl Optimality<'_> {
    fn at(&self, row: usize) -> Result<Option<OptimalityDto>, String> {
        if !self.certificate.is_valid(row) {
            return Ok(None);
        }
        let certificate = match self.certificate.value(row) {
            "certified" => CertificateDto::Certified,
            "exact" => CertificateDto::Exact,
            "bisection" => CertificateDto::Bisection,
            "not_certified" => CertificateDto::NotCertified,
            other => return Err(format!("row {row}: unknown certificate '{other}'")),
        };
        let option = |valid: bool, value: f64| valid.then_some(value);
        Ok(Some(OptimalityDto {
            certificate,
            cost: self.cost.value(row),
            gap: option(self.gap.is_valid(row), self.gap.value(row)),
            starts: self
                .starts
                .is_valid(row)
                .then(|| self.starts.value(row) as usize),
            moved: self.moved.is_valid(row).then(|| self.moved.value(row)),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::dto::arrow_response::response_to_arrow;
    use crate::api::dto::fields::{FieldName, Fields};
    use crate::api::dto::triangulate_json::to_json;
    use crate::triangulation::Method;

    fn point(i: usize) -> PointResultDto {
        let x = i as f64 * 0.1 + 1.0 / 3.0;
        PointResultDto {
            id: i.is_multiple_of(3).then(|| format!("p{i}")),
            position: (!i.is_multiple_of(7)).then_some([x, -0.0, 1e-300 * x]),
            status: StatusDto::ALL[i % StatusDto::ALL.len()],
            reprojection_errors_px: vec![Some(x), (!i.is_multiple_of(5)).then_some(x * x)],
            angular_errors_deg: vec![x, 2.0 * x, 3.0],
            depths: vec![-x, 1e17 * x],
            parallax_deg: (!i.is_multiple_of(7)).then_some(x / 7.0),
            covariance: Some((!i.is_multiple_of(4)).then_some([
                [x, 0.0, 1.0],
                [0.0, x, 2.0],
                [1.0, 2.0, x],
            ])),
            optimality: (!i.is_multiple_of(2)).then_some(OptimalityDto {
                certificate: [
                    CertificateDto::Certified,
                    CertificateDto::Exact,
                    CertificateDto::Bisection,
                    CertificateDto::NotCertified,
                ][i % 4],
                cost: x,
                gap: i.is_multiple_of(3).then_some(x / 2.0),
                starts: i.is_multiple_of(5).then_some(i),
                moved: i.is_multiple_of(5).then_some(i.is_multiple_of(10)),
            }),
        }
    }

    fn response(points: usize, covariance: bool) -> TriangulateResponse {
        let methods = [Method::Midpoint, Method::L2];
        let results = methods
            .into_iter()
            .map(|method| {
                let points: Vec<PointResultDto> = (0..points)
                    .map(|i| PointResultDto {
                        covariance: if covariance {
                            point(i).covariance
                        } else {
                            None
                        },
                        ..point(i)
                    })
                    .collect();
                MethodResultDto::new(MethodId(method), points)
            })
            .collect();
        TriangulateResponse { results }
    }

    #[test]
    fn a_response_reads_back_from_its_stream() {
        for (points, covariance) in [(40, true), (PARALLEL_THRESHOLD + 5, false), (0, true)] {
            let response = response(points, covariance);
            let bytes = response_to_arrow(&response, Fields::ALL).unwrap();
            assert_eq!(response_from_arrow(&bytes).unwrap(), response);
        }
    }

    #[test]
    fn the_json_of_fields_is_that_of_the_stream_written_with_them() {
        let response = response(30, true);
        let fields = Fields::of([FieldName::Depths, FieldName::Covariance]);
        let bytes = response_to_arrow(&response, fields).unwrap();
        let read = response_from_arrow(&bytes).unwrap();
        assert_eq!(
            to_json(&read, fields).unwrap(),
            to_json(&response, fields).unwrap()
        );
    }

    #[test]
    fn a_stream_of_another_kind_is_refused() {
        let observations = crate::io::arrow::write_observations(&Default::default()).unwrap();
        assert_eq!(
            response_from_arrow(&observations).unwrap_err(),
            "the schema metadata has no 'trilab.results'"
        );
        assert!(response_from_arrow(b"not arrow").is_err());
    }
}
