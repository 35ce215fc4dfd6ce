//! Differential fuzzing of [`parse_split`](super::split_json::parse_split) against
//! serde_json.
//!
//! Inputs are request bodies of the shape the splitter targets (an object whose `points`
//! array holds most of the body, beside `cameras`, `methods` and `options`), written with
//! arbitrary whitespace, escapes in strings, nested values, numbers in every JSON form,
//! keys in any order, duplicate keys and keys spelt with escapes; and then mutated
//! (truncated; bytes inserted, deleted or replaced anywhere or at the structural bytes;
//! empty elements and trailing commas; garbage appended). The runs are 1 to 4 elements
//! long so that short arrays cross run boundaries. On every input:
//!
//! - whenever the splitter gives a value, serde_json parses the same bytes whole to that
//!   value (for `serde_json::Value` elements and for the real [`TriangulateRequest`]);
//! - whenever serde_json accepts the body and its `points` key is spelt plainly, the
//!   splitter gives a value (the fast path is taken, not only fallen back from);
//! - the public parse path (`parse_large`, falling back to [`parse`]) gives what [`parse`]
//!   gives: the same value, or the same error (a 400 for syntax, a 422 with the same
//!   pointer for data);
//! - nothing panics.
//!
//! `PROPTEST_CASES` sets the number of cases (2000 by default, about 2 s in a debug build)
//! and `FUZZ_SEED` the seed of the generator (a fixed one by default, so that CI is
//! reproducible); `scripts/fuzz-split-json.sh` runs many more. The test prints the number of
//! inputs tried (shrinking included) and how many took the fast path.

use std::sync::atomic::{AtomicUsize, Ordering};

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use serde::Deserialize;
use serde_json::Value;

use super::split_json::parse_split_in_runs;
use crate::api::dto::point::PointDto;
use crate::api::dto::triangulate::TriangulateRequest;
use crate::api::extract::{JsonBody, parse};

/// Cases run when `PROPTEST_CASES` is not set: a few seconds in CI.
const DEFAULT_CASES: u32 = 2000;

/// The seed when `FUZZ_SEED` is not set.
const DEFAULT_SEED: u64 = 0x0005_eed0_f5b1_17e5;

/// The request's fields with the points as plain JSON values: the splitter on values of
/// any shape.
#[derive(Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct AnyBody {
    #[serde(default)]
    cameras: Value,
    points: Vec<Value>,
    #[serde(default)]
    methods: Value,
    #[serde(default)]
    options: Value,
}

/// A generated body and what is known of it before parsing.
#[derive(Clone)]
struct Input {
    bytes: Vec<u8>,
    /// The `points` key is spelt with an escape somewhere, which the splitter leaves to
    /// the whole parse.
    escaped_points_key: bool,
    per_run: usize,
}

impl std::fmt::Debug for Input {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.debug_struct("Input")
            .field("bytes", &String::from_utf8_lossy(&self.bytes))
            .field("escaped_points_key", &self.escaped_points_key)
            .field("per_run", &self.per_run)
            .finish()
    }
}

/// JSON's insignificant whitespace, zero to three bytes of it.
fn ws() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(vec![' ', '\t', '\n', '\r']), 0..3)
        .prop_map(|chars| chars.into_iter().collect())
}

/// A number in any JSON form (sign, zero or digits, fraction, exponent of either case and
/// sign), rarely out of f64's range or not a number at all (a body holds dozens of numbers;
/// the mutations make most of the invalid bodies).
fn number() -> impl Strategy<Value = String> {
    let valid = (
        any::<bool>(),
        prop_oneof!["0", "[1-9][0-9]{0,3}", "[1-9][0-9]{17,22}"],
        prop::option::of("[0-9]{1,20}"),
        prop::option::of((
            "[eE]",
            "[+-]?",
            prop_oneof![200 => "[0-9]{1,2}", 1 => "[0-9]{3}"],
        )),
    )
        .prop_map(|(negative, int, fraction, exponent)| {
            let mut number = String::new();
            if negative {
                number.push('-');
            }
            number.push_str(&int);
            if let Some(fraction) = fraction {
                number.push('.');
                number.push_str(&fraction);
            }
            if let Some((e, sign, digits)) = exponent {
                number.push_str(&(e + &sign + &digits));
            }
            number
        });
    prop_oneof![
        2000 => valid,
        1 => prop::sample::select(vec!["01", "1.", ".5", "+1", "1e", "-", "NaN", "Infinity", "0x1"])
            .prop_map(String::from),
    ]
}

/// A string literal whose contents mix plain text (structural bytes included), every
/// escape, surrogate pairs and lone surrogates, raw non-ASCII and, rarely, a raw control
/// character.
fn string() -> impl Strategy<Value = String> {
    let part = prop_oneof![
        80 => "[a-z0-9 ,:\\[\\]{}]{1,4}",
        20 => prop::sample::select(vec![
            r#"\""#, r"\\", r"\/", r"\b", r"\f", r"\n", r"\r", r"\t", r"\ud83d\ude00"
        ])
        .prop_map(String::from),
        10 => prop_oneof![
            "[0-9a-c][0-9a-f]{3}|d[0-7][0-9a-f]{2}|[ef][0-9a-f]{3}",
            "[dD][8-9a-bA-B][0-9a-f]{2}\\\\u[dD][c-fC-F][0-9a-f]{2}",
        ]
        .prop_map(|hex| format!("\\u{hex}")),
        1 => any::<u16>().prop_map(|unit| format!("\\u{unit:04x}")),
        10 => any::<char>()
            .prop_filter("quote, backslash or control", |c| {
                !matches!(c, '"' | '\\') && !c.is_control()
            })
            .prop_map(String::from),
        1 => Just('\u{1}'.to_string()),
    ];
    prop::collection::vec(part, 0..5).prop_map(|parts| format!("\"{}\"", parts.concat()))
}

/// An arbitrary JSON value, nested up to three levels.
fn value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        prop::sample::select(vec!["null", "true", "false"]).prop_map(String::from),
        number(),
        string(),
    ];
    leaf.prop_recursive(3, 24, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_flat_map(|items| {
                spaced(items).prop_map(|items| format!("[{}]", items.join(",")))
            }),
            prop::collection::vec((string(), inner), 0..4).prop_flat_map(object),
        ]
    })
}

/// `items` each with whitespace around it.
fn spaced(items: Vec<String>) -> impl Strategy<Value = Vec<String>> {
    let n = items.len();
    prop::collection::vec((ws(), ws()), n).prop_map(move |spaces| {
        items
            .iter()
            .zip(spaces)
            .map(|(item, (before, after))| before + item + &after)
            .collect()
    })
}

/// An object of `members` (key literal, value text) in a shuffled order with whitespace
/// everywhere JSON allows it.
fn object(members: Vec<(String, String)>) -> impl Strategy<Value = String> {
    let n = members.len();
    (
        Just(members).prop_shuffle(),
        prop::collection::vec((ws(), ws(), ws()), n),
        ws(),
    )
        .prop_map(|(members, spaces, empty)| {
            if members.is_empty() {
                return format!("{{{empty}}}");
            }
            let members: Vec<String> = members
                .into_iter()
                .zip(spaces)
                .map(|((key, value), (a, b, c))| format!("{a}{key}{b}:{c}{value}{a}"))
                .collect();
            format!("{{{}}}", members.join(","))
        })
}

/// A key literal for `name`, rarely spelt with an escape (`"\u0070oints"` for `points`).
fn key(name: &'static str) -> impl Strategy<Value = (String, bool)> {
    prop_oneof![
        12 => Just((format!("\"{name}\""), false)),
        1 => Just((format!("\"\\u{:04x}{}\"", u32::from(name.as_bytes()[0]), &name[1..]), true)),
    ]
}

/// An observation of the request's shape: a camera index or id, a pixel, at times a
/// pixel sigma.
fn observation() -> impl Strategy<Value = String> {
    (
        prop_oneof![
            40 => (0u64..3).prop_map(|i| i.to_string()),
            1 => string(),
            1 => number(),
        ],
        number(),
        number(),
        prop::option::of(number()),
    )
        .prop_flat_map(|(camera, x, y, sigma)| {
            let mut members = vec![
                ("\"camera\"".to_owned(), camera),
                ("\"pixel\"".to_owned(), format!("[{x}, {y}]")),
            ];
            if let Some(sigma) = sigma {
                members.push(("\"pixel_sigma\"".to_owned(), sigma));
            }
            object(members)
        })
}

/// A point of the request's shape (an id at times, observations), or now and then any
/// value at all.
fn point() -> impl Strategy<Value = String> {
    let typed = (
        prop::option::of(string()),
        prop::collection::vec(observation(), 0..4),
    )
        .prop_flat_map(|(id, observations)| {
            spaced(observations).prop_flat_map(move |observations| {
                let mut members = vec![(
                    "\"observations\"".to_owned(),
                    format!("[{}]", observations.join(",")),
                )];
                if let Some(id) = id.clone() {
                    members.push(("\"id\"".to_owned(), id));
                }
                object(members)
            })
        });
    prop_oneof![40 => typed, 1 => value()]
}

/// A pinhole camera with a rotation and a centre.
fn camera() -> impl Strategy<Value = String> {
    (
        prop::collection::vec(number(), 4),
        prop::collection::vec(number(), 9),
        prop::collection::vec(number(), 3),
    )
        .prop_flat_map(|(k, r, c)| {
            object(vec![
                (
                    "\"intrinsics\"".to_owned(),
                    format!(
                        r#"{{"fx": {}, "fy": {}, "cx": {}, "cy": {}}}"#,
                        k[0], k[1], k[2], k[3]
                    ),
                ),
                (
                    "\"rotation\"".to_owned(),
                    format!(
                        "[[{}, {}, {}], [{}, {}, {}], [{}, {}, {}]]",
                        r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8]
                    ),
                ),
                (
                    "\"center\"".to_owned(),
                    format!("[{}, {}, {}]", c[0], c[1], c[2]),
                ),
            ])
        })
}

/// A request body: cameras, points (0 to 11 of them, so that runs of 1 to 4 end inside
/// and at the end of the array), optional methods and options, at times a duplicate or an
/// unknown member.
fn body() -> impl Strategy<Value = (String, bool)> {
    (
        prop::collection::vec(camera(), 0..3),
        prop::collection::vec(point(), 0..12),
        key("points"),
        prop::option::of(Just(r#"["midpoint"]"#.to_owned())),
        prop::option::of(Just(r#"{"covariance": true}"#.to_owned())),
        prop_oneof![
            12 => Just(None),
            1 => Just(Some(("\"points\"".to_owned(), "[]".to_owned()))),
            1 => Just(Some(("\"cameras\"".to_owned(), "[]".to_owned()))),
            1 => Just(Some(("\"other\"".to_owned(), "1".to_owned()))),
            1 => key("points").prop_map(|(key, _)| Some((key, "[1]".to_owned()))),
        ],
    )
        .prop_flat_map(
            |(cameras, points, (points_key, escaped), methods, options, extra)| {
                let escaped = escaped || extra.as_ref().is_some_and(|(key, _)| key.contains('\\'));
                (spaced(cameras), spaced(points)).prop_flat_map(move |(cameras, points)| {
                    let mut members = vec![
                        ("\"cameras\"".to_owned(), format!("[{}]", cameras.join(","))),
                        (points_key.clone(), format!("[{}]", points.join(","))),
                    ];
                    if let Some(methods) = methods.clone() {
                        members.push(("\"methods\"".to_owned(), methods));
                    }
                    if let Some(options) = options.clone() {
                        members.push(("\"options\"".to_owned(), options));
                    }
                    members.extend(extra.clone());
                    (object(members), ws(), ws()).prop_map(move |(object, before, after)| {
                        (before + &object + &after, escaped)
                    })
                })
            },
        )
}

/// A change to a body's bytes.
#[derive(Debug, Clone)]
enum Mutation {
    Truncate(Index),
    Insert(Index, u8),
    Delete(Index),
    Replace(Index, u8),
    /// A byte inserted just before one of the body's structural bytes (`,:[]{}"`), where
    /// the splitter's scan decides where elements and runs end.
    InsertAtStructure(Index, u8),
    /// A comma inserted before one of the body's `]` or `,`: an empty element, or a
    /// trailing comma.
    EmptyElement(Index),
    /// One of the body's structural bytes removed.
    DeleteStructure(Index),
    Append(Vec<u8>),
}

/// A byte to insert: mostly one JSON gives meaning to, else any.
fn byte() -> impl Strategy<Value = u8> {
    prop_oneof![
        3 => prop::sample::select(b",:[]{}\"\\ 0-.e".to_vec()),
        1 => any::<u8>(),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<Index>().prop_map(Mutation::Truncate),
        (any::<Index>(), byte()).prop_map(|(at, b)| Mutation::Insert(at, b)),
        any::<Index>().prop_map(Mutation::Delete),
        (any::<Index>(), byte()).prop_map(|(at, b)| Mutation::Replace(at, b)),
        (any::<Index>(), byte()).prop_map(|(at, b)| Mutation::InsertAtStructure(at, b)),
        any::<Index>().prop_map(Mutation::DeleteStructure),
        any::<Index>().prop_map(Mutation::EmptyElement),
        prop_oneof![
            Just(b",".to_vec()),
            Just(b"}".to_vec()),
            Just(b" x".to_vec()),
            Just(b"{}".to_vec()),
            prop::collection::vec(any::<u8>(), 1..4),
        ]
        .prop_map(Mutation::Append),
    ]
}

impl Mutation {
    fn apply(&self, bytes: &mut Vec<u8>) {
        match self {
            Self::Truncate(at) => bytes.truncate(at.index(bytes.len() + 1)),
            Self::Insert(at, b) => bytes.insert(at.index(bytes.len() + 1), *b),
            Self::Delete(at) if !bytes.is_empty() => {
                bytes.remove(at.index(bytes.len()));
            }
            Self::Replace(at, b) if !bytes.is_empty() => {
                let at = at.index(bytes.len());
                bytes[at] = *b;
            }
            Self::InsertAtStructure(at, b) => {
                if let Some(at) = among(bytes, b",:[]{}\"", at) {
                    bytes.insert(at, *b);
                }
            }
            Self::EmptyElement(at) => {
                if let Some(at) = among(bytes, b",]", at) {
                    bytes.insert(at, b',');
                }
            }
            Self::DeleteStructure(at) => {
                if let Some(at) = among(bytes, b",:[]{}\"", at) {
                    bytes.remove(at);
                }
            }
            Self::Append(tail) => bytes.extend_from_slice(tail),
            Self::Delete(_) | Self::Replace(..) => {}
        }
    }
}

/// The position of one of the bytes of `bytes` that are in `set`, chosen by `at`.
fn among(bytes: &[u8], set: &[u8], at: &Index) -> Option<usize> {
    let positions: Vec<usize> = (0..bytes.len())
        .filter(|&i| set.contains(&bytes[i]))
        .collect();
    (!positions.is_empty()).then(|| positions[at.index(positions.len())])
}

/// A body, unchanged a quarter of the time, else with one to three mutations.
fn input() -> impl Strategy<Value = Input> {
    (
        body(),
        prop_oneof![
            1 => Just(Vec::new()),
            3 => prop::collection::vec(mutation(), 1..4),
        ],
        1usize..=4,
    )
        .prop_map(|((text, escaped_points_key), mutations, per_run)| {
            let mut bytes = text.into_bytes();
            for mutation in &mutations {
                mutation.apply(&mut bytes);
            }
            Input {
                bytes,
                escaped_points_key,
                per_run,
            }
        })
}

/// Checks one input; `Err` names the property that fails.
fn check(input: &Input, fast: &AtomicUsize) -> Result<(), TestCaseError> {
    let bytes = &input.bytes[..];
    let split_any: Option<AnyBody> = parse_split_in_runs(
        bytes,
        "points",
        input.per_run,
        |body: &mut AnyBody, points| {
            body.points = points;
        },
    );
    let whole_any = serde_json::from_slice::<AnyBody>(bytes);
    match (&split_any, &whole_any) {
        (Some(split), Ok(whole)) => prop_assert_eq!(split, whole),
        (Some(split), Err(error)) => {
            return Err(TestCaseError::fail(format!(
                "the splitter accepts what serde_json rejects ({error}): {split:?}"
            )));
        }
        (None, Ok(_)) => prop_assert!(
            input.escaped_points_key,
            "a valid body with a plain `points` key is left to the whole parse"
        ),
        (None, Err(_)) => {}
    }

    let split_typed: Option<TriangulateRequest> = parse_split_in_runs(
        bytes,
        "points",
        input.per_run,
        |request: &mut TriangulateRequest, points: Vec<PointDto>| {
            request.points = points;
        },
    );
    let whole_typed = serde_json::from_slice::<TriangulateRequest>(bytes);
    match (&split_typed, &whole_typed) {
        (Some(split), Ok(whole)) => {
            fast.fetch_add(1, Ordering::Relaxed);
            prop_assert_eq!(split, whole);
        }
        (Some(split), Err(error)) => {
            return Err(TestCaseError::fail(format!(
                "the splitter accepts a request serde_json rejects ({error}): {split:?}"
            )));
        }
        (None, Ok(_)) => prop_assert!(
            input.escaped_points_key,
            "a valid request with a plain `points` key is left to the whole parse"
        ),
        (None, Err(_)) => {}
    }

    let public = TriangulateRequest::parse_large(bytes).map_or_else(|| parse(bytes), Ok);
    prop_assert_eq!(public, parse::<TriangulateRequest>(bytes));
    Ok(())
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|value| value.parse().ok())
        .unwrap_or(default)
}

#[test]
fn the_splitter_agrees_with_serde_json_on_valid_and_mutated_bodies() {
    let cases = env_or("PROPTEST_CASES", DEFAULT_CASES);
    let seed = env_or("FUZZ_SEED", DEFAULT_SEED);
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let mut seed_bytes = [0u8; 32];
    for (i, chunk) in seed_bytes.chunks_mut(8).enumerate() {
        chunk.copy_from_slice(&(seed ^ i as u64).to_le_bytes());
    }
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &seed_bytes);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let tried = AtomicUsize::new(0);
    let fast = AtomicUsize::new(0);
    let result = runner.run(&input(), |input| {
        tried.fetch_add(1, Ordering::Relaxed);
        check(&input, &fast)
    });
    println!(
        "split_json fuzz: {} inputs tried ({cases} cases, seed {seed}), {} requests parsed by \
         the splitter",
        tried.load(Ordering::Relaxed),
        fast.load(Ordering::Relaxed),
    );
    if let Err(error) = result {
        panic!("{error}");
    }
}
