//! `Accept` negotiation (RFC 9110, section 12.5.1) among the media types a route offers.

use axum::http::{HeaderMap, header};

use super::error::ApiError;

/// The media type of `offered` the request's `Accept` prefers: the highest quality, the
/// earlier offer on a tie; the first offer without an `Accept`.
///
/// # Errors
/// 406 listing the offers when `Accept` excludes all of them.
pub fn negotiate(headers: &HeaderMap, offered: &[&'static str]) -> Result<&'static str, ApiError> {
    let ranges: Vec<&str> = headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|value| value.to_str().ok())
        .flat_map(|value| value.split(','))
        .map(str::trim)
        .filter(|range| !range.is_empty())
        .collect();
    if ranges.is_empty() {
        return Ok(offered[0]);
    }
    let mut best: Option<(&'static str, f32)> = None;
    for &media in offered {
        let q = quality(&ranges, media);
        if q > 0.0 && best.is_none_or(|(_, b)| q > b) {
            best = Some((media, q));
        }
    }
    best.map(|(media, _)| media)
        .ok_or_else(|| ApiError::NotAcceptable(offered.join(", ")))
}

/// The quality `ranges` give `media`: that of the most specific range matching it
/// (`type/subtype`, then `type/*`, then `*/*`), 0 when none does.
fn quality(ranges: &[&str], media: &str) -> f32 {
    let (kind, _) = media.split_once('/').unwrap_or((media, ""));
    let mut best: Option<(u8, f32)> = None;
    for range in ranges {
        let mut parts = range.split(';');
        let name = parts.next().unwrap_or("").trim().to_ascii_lowercase();
        let q = parts
            .filter_map(|p| p.trim().strip_prefix("q="))
            .find_map(|q| q.trim().parse::<f32>().ok())
            .unwrap_or(1.0);
        let specificity = if name == media {
            3
        } else if name.strip_suffix("/*") == Some(kind) {
            2
        } else if name == "*/*" {
            1
        } else {
            continue;
        };
        if best.is_none_or(|(s, _)| specificity > s) {
            best = Some((specificity, q));
        }
    }
    best.map_or(0.0, |(_, q)| q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    const JSON: &str = "application/json";
    const ARROW: &str = "application/vnd.apache.arrow.stream";

    fn accept(value: &str) -> Result<&'static str, ApiError> {
        let mut headers = HeaderMap::new();
        headers.insert(header::ACCEPT, HeaderValue::from_str(value).unwrap());
        negotiate(&headers, &[JSON, ARROW])
    }

    #[test]
    fn the_preferred_offer_wins_and_json_breaks_ties() {
        assert_eq!(negotiate(&HeaderMap::new(), &[JSON, ARROW]).unwrap(), JSON);
        assert_eq!(accept("*/*").unwrap(), JSON);
        assert_eq!(accept(ARROW).unwrap(), ARROW);
        assert_eq!(accept("application/*").unwrap(), JSON);
        assert_eq!(
            accept("application/json;q=0.5, application/vnd.apache.arrow.stream").unwrap(),
            ARROW
        );
        assert_eq!(accept("text/html, */*;q=0.8").unwrap(), JSON);
        assert_eq!(accept("application/json;q=0, */*").unwrap(), ARROW);
    }

    #[test]
    fn an_accept_without_an_offer_is_406_listing_them() {
        for value in [
            "text/csv",
            "application/json;q=0, application/vnd.apache.arrow.stream;q=0",
        ] {
            let error = accept(value).unwrap_err();
            assert_eq!(error.status(), 406);
            assert!(error.to_string().contains(ARROW), "{error}");
        }
    }
}
