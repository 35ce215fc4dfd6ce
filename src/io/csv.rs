//! CSV tables of triangulated points, one row per point and method (RFC 4180: comma
//! separated, `\n` line ends, a field quoted when it holds a comma, a quote or a
//! line break). A missing value (no position, no parallax) is an empty field; numbers are
//! shortest round-trip.

/// The header row.
pub const CSV_HEADER: &str = "id,method,x,y,z,status,parallax_deg,mean_reprojection_error_px";

/// One row: a point's id (if it has one), the method and what it gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CsvRow<'a> {
    pub id: Option<&'a str>,
    pub method: &'a str,
    pub position: Option<[f64; 3]>,
    pub status: &'a str,
    pub parallax_deg: Option<f64>,
    pub mean_reprojection_error_px: Option<f64>,
}

fn push_text(out: &mut String, field: &str) {
    if field.contains([',', '"', '\n', '\r']) {
        out.push('"');
        out.push_str(&field.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(field);
    }
}

fn push_number(out: &mut String, buffer: &mut ryu::Buffer, value: Option<f64>) {
    if let Some(v) = value {
        out.push_str(buffer.format(v));
    }
}

/// The CSV of `rows`: [`CSV_HEADER`], then one line per row.
pub fn write_csv<'a>(rows: impl IntoIterator<Item = CsvRow<'a>>) -> String {
    let rows = rows.into_iter();
    let mut out = String::with_capacity(CSV_HEADER.len() + 1 + rows.size_hint().0 * 96);
    out.push_str(CSV_HEADER);
    out.push('\n');
    let mut buffer = ryu::Buffer::new();
    for row in rows {
        push_text(&mut out, row.id.unwrap_or_default());
        out.push(',');
        push_text(&mut out, row.method);
        for i in 0..3 {
            out.push(',');
            push_number(&mut out, &mut buffer, row.position.map(|p| p[i]));
        }
        out.push(',');
        push_text(&mut out, row.status);
        out.push(',');
        push_number(&mut out, &mut buffer, row.parallax_deg);
        out.push(',');
        push_number(&mut out, &mut buffer, row.mean_reprojection_error_px);
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_values_are_empty_fields_and_ids_are_quoted_when_needed() {
        let rows = [
            CsvRow {
                id: Some("p,\"0\""),
                method: "l2",
                position: Some([1.0, -2.5, 3e-9]),
                status: "ok",
                parallax_deg: Some(11.31),
                mean_reprojection_error_px: Some(0.0),
            },
            CsvRow {
                id: None,
                method: "midpoint",
                position: None,
                status: "low_parallax",
                parallax_deg: None,
                mean_reprojection_error_px: None,
            },
        ];
        assert_eq!(
            write_csv(rows),
            format!(
                "{CSV_HEADER}\n\"p,\"\"0\"\"\",l2,1.0,-2.5,3e-9,ok,11.31,0.0\n,midpoint,,,,low_parallax,,\n"
            )
        );
    }
}
