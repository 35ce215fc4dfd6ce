//! Parallel parsing of a JSON object whose one array field holds most of the body (the
//! `points` of a large `POST /v1/triangulate`).
//!
//! A structural scan (strings and nesting only) finds the array and the commas between its
//! elements; the object with that array emptied and runs of its elements are then parsed by
//! serde_json, the runs on rayon's pool. The pieces are parsed by the same deserialisers as
//! the whole body, and a document whose pieces all parse is one the whole parse accepts
//! with the same value, so a success here is the sequential result. Anything else (a syntax
//! or data error anywhere, a field spelt with escapes, a duplicate field) gives `None`, and
//! the caller parses the body whole to report the error exactly as it would have.

use rayon::prelude::*;
use serde::de::DeserializeOwned;

/// Elements of the array parsed by one rayon task.
const RUN: usize = 4096;

/// Parses `bytes` as a `T` whose field `field` is an array of `E`, that array's elements in
/// parallel; `put` stores them in the `T` parsed with an empty array.
pub fn parse_split<T, E>(bytes: &[u8], field: &str, put: impl FnOnce(&mut T, Vec<E>)) -> Option<T>
where
    T: DeserializeOwned,
    E: DeserializeOwned + Send,
{
    parse_split_in_runs(bytes, field, RUN, put)
}

/// [`parse_split`] with `per_run` elements to a rayon task (small in tests, so that short
/// bodies cross run boundaries).
pub fn parse_split_in_runs<T, E>(
    bytes: &[u8],
    field: &str,
    per_run: usize,
    put: impl FnOnce(&mut T, Vec<E>),
) -> Option<T>
where
    T: DeserializeOwned,
    E: DeserializeOwned + Send,
{
    let array = find_array(bytes, field.as_bytes())?;
    let mut rest = Vec::with_capacity(bytes.len() - (array.end - array.start) + 2);
    rest.extend_from_slice(&bytes[..array.start]);
    rest.extend_from_slice(b"[]");
    rest.extend_from_slice(&bytes[array.end..]);
    let mut value: T = serde_json::from_slice(&rest).ok()?;
    let runs: Vec<Vec<E>> = array
        .runs(per_run)
        .par_iter()
        .map(|run| {
            let mut json = Vec::with_capacity(run.len() + 2);
            json.push(b'[');
            json.extend_from_slice(&bytes[run.clone()]);
            json.push(b']');
            serde_json::from_slice(&json).ok()
        })
        .collect::<Option<_>>()?;
    put(&mut value, runs.into_iter().flatten().collect());
    Some(value)
}

/// An array value in the body: its brackets at `start` and `end - 1`, and the commas
/// between its elements.
#[derive(Debug, PartialEq)]
struct ArraySpan {
    start: usize,
    end: usize,
    commas: Vec<usize>,
}

impl ArraySpan {
    /// The byte ranges of runs of `per_run` elements (without the brackets and the commas
    /// between runs); one empty run for an empty array.
    fn runs(&self, per_run: usize) -> Vec<std::ops::Range<usize>> {
        let inner = self.start + 1..self.end - 1;
        if self.commas.is_empty() {
            return vec![inner];
        }
        let mut runs = Vec::with_capacity(self.commas.len() / per_run + 1);
        let mut from = inner.start;
        for &comma in self.commas.iter().skip(per_run - 1).step_by(per_run) {
            runs.push(from..comma);
            from = comma + 1;
        }
        runs.push(from..inner.end);
        runs
    }
}

/// The array that is the value of the top-level key spelt exactly `field`, if the body is
/// an object with one.
fn find_array(bytes: &[u8], field: &[u8]) -> Option<ArraySpan> {
    let mut scan = Scanner { bytes, at: 0 };
    scan.expect(b'{')?;
    loop {
        let key = scan.string()?;
        scan.expect(b':')?;
        scan.whitespace();
        if key == field {
            return scan.array();
        }
        scan.value()?;
        scan.expect(b',')?;
    }
}

/// The bytes a table marks.
const fn stops(bytes: &[u8]) -> [bool; 256] {
    let mut table = [false; 256];
    let mut i = 0;
    while i < bytes.len() {
        table[bytes[i] as usize] = true;
        i += 1;
    }
    table
}

/// Where a string's contents stop: its closing quote or an escape.
const STRING_STOPS: [bool; 256] = stops(b"\"\\");

/// What matters inside an array or object: strings and nesting.
const VALUE_STOPS: [bool; 256] = stops(b"\"[]{}");

/// A cursor over the body that knows JSON strings and nesting, nothing more (serde_json
/// validates the pieces).
struct Scanner<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Scanner<'a> {
    fn whitespace(&mut self) {
        while matches!(self.bytes.get(self.at), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            self.at += 1;
        }
    }

    fn expect(&mut self, byte: u8) -> Option<()> {
        self.whitespace();
        (self.bytes.get(self.at) == Some(&byte)).then(|| self.at += 1)
    }

    /// Moves to the next byte in `stops`.
    fn skip_to(&mut self, stops: &[bool; 256]) -> Option<u8> {
        let offset = self
            .bytes
            .get(self.at..)?
            .iter()
            .position(|&b| stops[usize::from(b)])?;
        self.at += offset;
        Some(self.bytes[self.at])
    }

    /// A string's raw contents (escapes left as they are).
    fn string(&mut self) -> Option<&'a [u8]> {
        self.expect(b'"')?;
        let start = self.at;
        while self.skip_to(&STRING_STOPS)? == b'\\' {
            self.at += 2;
        }
        self.at += 1;
        self.bytes.get(start..self.at - 1)
    }

    /// Skips one value.
    fn value(&mut self) -> Option<()> {
        self.whitespace();
        match self.bytes.get(self.at)? {
            b'"' => self.string().map(drop),
            b'[' | b'{' => {
                let mut depth = 0usize;
                loop {
                    match self.skip_to(&VALUE_STOPS)? {
                        b'"' => {
                            self.string()?;
                            continue;
                        }
                        b'[' | b'{' => depth += 1,
                        _ => {
                            depth -= 1;
                            if depth == 0 {
                                self.at += 1;
                                return Some(());
                            }
                        }
                    }
                    self.at += 1;
                }
            }
            _ => {
                let start = self.at;
                while !matches!(
                    self.bytes.get(self.at),
                    None | Some(b',' | b']' | b'}' | b' ' | b'\t' | b'\n' | b'\r')
                ) {
                    self.at += 1;
                }
                // A value has at least one byte. An empty element (`[1,]`, `[1,,2]`) that
                // ends up a run of its own would otherwise parse as `[]` and vanish.
                (self.at > start).then_some(())
            }
        }
    }

    /// An array at the cursor, with the commas between its elements.
    fn array(&mut self) -> Option<ArraySpan> {
        let start = self.at;
        self.expect(b'[')?;
        let mut commas = Vec::new();
        self.whitespace();
        if self.bytes.get(self.at) != Some(&b']') {
            loop {
                self.value()?;
                self.whitespace();
                match self.bytes.get(self.at)? {
                    b',' => commas.push(self.at),
                    b']' => break,
                    _ => return None,
                }
                self.at += 1;
            }
        }
        self.at += 1;
        Some(ArraySpan {
            start,
            end: self.at,
            commas,
        })
    }
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;
    use serde_json::Value;

    use super::*;

    #[derive(Debug, PartialEq, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Body {
        #[serde(default)]
        name: String,
        items: Vec<Value>,
        #[serde(default)]
        extra: Value,
    }

    fn split(json: &str) -> Option<Body> {
        parse_split(json.as_bytes(), "items", |b: &mut Body, items| {
            b.items = items
        })
    }

    #[test]
    fn large_arrays_parse_as_a_whole_parse_does() {
        let items: Vec<String> = (0..3 * RUN + 5)
            .map(|i| format!(r#"{{"s": "a,]}}\"[{i}", "v": [{i}, [], {{}}], "n": -{i}.5e-3}}"#))
            .collect();
        for json in [
            format!(
                r#"{{"name": "x", "items": [{}], "extra": {{"items": 1}}}}"#,
                items.join(",")
            ),
            format!(
                " {{ \"extra\" : [\"items\", 2] ,\n \"items\" :\t[ {} ] }} ",
                items.join(" ,\n ")
            ),
            format!(r#"{{"items": [{}]}}"#, items[..RUN].join(",")),
            r#"{"items": [1]}"#.to_owned(),
            r#"{"items": [ 1 , "two" , null ]}"#.to_owned(),
            r#"{"items": [ ]}"#.to_owned(),
        ] {
            let whole: Body = serde_json::from_str(&json).unwrap();
            assert_eq!(split(&json), Some(whole), "{json}");
        }
    }

    #[test]
    fn anything_but_a_valid_body_is_left_to_the_whole_parse() {
        let items = r#"[1, {"a": [2, 3]}, "4"]"#;
        for json in [
            format!(r#"{{"items": {items}, "items": []}}"#),
            format!(r#"{{"\u0069tems": {items}}}"#),
            format!(r#"{{"items": {items}, "other": 1}}"#),
            format!(r#"{{"items": {items}"#),
            r#"{"items": [1, 2,]}"#.to_owned(),
            r#"{"items": [1 2]}"#.to_owned(),
            r#"{"items": [1, {"a": }]}"#.to_owned(),
            r#"{"items": "[1, 2]"}"#.to_owned(),
            r#"{"name": "items", "extra": [1]}"#.to_owned(),
            r#"[{"items": [1]}]"#.to_owned(),
            r#"{"items": [1]} trailing"#.to_owned(),
        ] {
            assert_eq!(split(&json), None, "{json}");
        }
    }

    #[test]
    fn an_empty_element_at_a_run_boundary_is_left_to_the_whole_parse() {
        let full_run = vec!["1"; RUN].join(",");
        for json in [
            format!(r#"{{"items": [{full_run},]}}"#),
            format!(r#"{{"items": [{full_run}, ]}}"#),
            format!(r#"{{"items": [{full_run},,2]}}"#),
        ] {
            assert!(serde_json::from_str::<Body>(&json).is_err());
            assert_eq!(split(&json), None, "{json}");
        }
        for json in [
            r#"{"items": [1,]}"#,
            r#"{"items": [1,,2]}"#,
            r#"{"items": [,]}"#,
        ] {
            for per_run in 1..=3 {
                let split: Option<Body> = parse_split_in_runs(
                    json.as_bytes(),
                    "items",
                    per_run,
                    |b: &mut Body, items| b.items = items,
                );
                assert_eq!(split, None, "{json} in runs of {per_run}");
            }
        }
    }

    #[test]
    fn runs_cover_every_element_once() {
        let json = b"[1,22,333,4444,55555]";
        let mut scan = Scanner { bytes: json, at: 0 };
        let array = scan.array().unwrap();
        let runs: Vec<&str> = array
            .runs(2)
            .into_iter()
            .map(|r| std::str::from_utf8(&json[r]).unwrap())
            .collect();
        assert_eq!(runs, ["1,22", "333,4444", "55555"]);
        assert_eq!(array.runs(5).len(), 1);
        assert_eq!(array.runs(4).len(), 2);
    }
}
