//! What a submission may say about its job beside the work: a name, labels, and where to
//! announce the job's end (`notify`). Every job submission body takes these three fields;
//! they are kept on the job (not in its input) and shown by `GET /v1/jobs/{id}`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::error::{ApiError, InvalidKind};
use crate::api::webhooks::WebhookAllow;
use crate::jobs::{JobRecord, Notification};

/// Longest job name, characters.
pub const MAX_NAME_CHARS: usize = 200;
/// Most labels on a job.
pub const MAX_LABELS: usize = 32;
/// Longest label key and value, bytes.
pub const MAX_LABEL_LEN: usize = 63;
/// Longest notification URL, bytes.
pub const MAX_URL_LEN: usize = 2048;
/// Longest notification secret, bytes.
pub const MAX_SECRET_LEN: usize = 256;

/// Where to announce a job's end: `url` gets the job document (a `JobDto`) by `POST` once
/// the job has succeeded, failed or been cancelled; with `secret` the request carries
/// `Trilab-Signature: sha256=<hex HMAC-SHA256 of the body>`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"url": "https://hooks.example.com/trilab", "secret": "s3cret-shared-key"}))]
pub struct NotifyDto {
    /// An `http` or `https` URL whose host the server's `--webhook-allow` allows.
    #[schema(max_length = 2048)]
    pub url: String,
    /// The key of the body's signature (1 to 256 bytes); never shown back.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_length = 1, max_length = 256)]
    pub secret: Option<String>,
}

/// The job fields of a submission body, as taken out of it.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct JobMeta {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub labels: BTreeMap<String, String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub notify: Option<NotifyDto>,
}

/// A submission body carrying the job fields.
pub trait CarriesJobMeta {
    /// Takes the job fields out of the body, leaving the work.
    fn take_meta(&mut self) -> JobMeta;
}

impl JobMeta {
    /// True when the submission said nothing about its job.
    pub fn is_empty(&self) -> bool {
        self.name.is_none() && self.labels.is_empty() && self.notify.is_none()
    }

    /// The fields of an existing job, for a job made from it (a rerun).
    pub fn of_record(record: &JobRecord) -> Self {
        Self {
            name: record.name.clone(),
            labels: record.labels.clone(),
            notify: record.notify.as_ref().map(|n| NotifyDto {
                url: n.url.clone(),
                secret: n.secret.clone(),
            }),
        }
    }

    /// Checks every field (errors point at it), the URL against `allow`.
    pub fn check(&self, allow: &WebhookAllow) -> Result<(), ApiError> {
        let invalid = |pointer: String, reason: String| {
            ApiError::invalid(InvalidKind::Schema, pointer, reason)
        };
        if let Some(name) = &self.name {
            let chars = name.chars().count();
            if chars == 0 || chars > MAX_NAME_CHARS {
                return Err(invalid(
                    "/name".into(),
                    format!("must be 1 to {MAX_NAME_CHARS} characters, got {chars}"),
                ));
            }
            if name.chars().any(char::is_control) {
                return Err(invalid("/name".into(), "holds a control character".into()));
            }
        }
        if self.labels.len() > MAX_LABELS {
            return Err(invalid(
                "/labels".into(),
                format!(
                    "{} labels exceed the limit of {MAX_LABELS}",
                    self.labels.len()
                ),
            ));
        }
        for (key, value) in &self.labels {
            let at = format!("/labels/{}", key.replace('~', "~0").replace('/', "~1"));
            check_label_key(key).map_err(|reason| invalid(at.clone(), reason))?;
            check_label_value(value).map_err(|reason| invalid(at, reason))?;
        }
        if let Some(notify) = &self.notify {
            if notify.url.len() > MAX_URL_LEN {
                return Err(invalid(
                    "/notify/url".into(),
                    format!("is longer than {MAX_URL_LEN} bytes"),
                ));
            }
            let url = reqwest::Url::parse(&notify.url)
                .map_err(|e| invalid("/notify/url".into(), format!("not a URL: {e}")))?;
            allow
                .check(&url)
                .map_err(|reason| invalid("/notify/url".into(), reason))?;
            if let Some(secret) = &notify.secret
                && !(1..=MAX_SECRET_LEN).contains(&secret.len())
            {
                return Err(invalid(
                    "/notify/secret".into(),
                    format!("must be 1 to {MAX_SECRET_LEN} bytes, got {}", secret.len()),
                ));
            }
        }
        Ok(())
    }

    /// The notification of the new job.
    pub fn notification(&self) -> Option<Notification> {
        self.notify
            .as_ref()
            .map(|n| Notification::new(n.url.clone(), n.secret.clone()))
    }
}

/// A label key: 1 to 63 bytes of lowercase letters, digits, `-`, `_`, `.` and `/`,
/// starting with a letter or a digit.
pub fn check_label_key(key: &str) -> Result<(), String> {
    let valid = (1..=MAX_LABEL_LEN).contains(&key.len())
        && key
            .bytes()
            .next()
            .is_some_and(|b| b.is_ascii_lowercase() || b.is_ascii_digit())
        && key
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b"-_./".contains(&b));
    if valid {
        Ok(())
    } else {
        Err(format!(
            "label key '{}' must be 1 to {MAX_LABEL_LEN} of a-z, 0-9, '-', '_', '.', '/', \
             starting with a letter or a digit",
            key.escape_debug()
        ))
    }
}

/// A label value: up to 63 bytes of letters, digits, `-`, `_` and `.`.
pub fn check_label_value(value: &str) -> Result<(), String> {
    let valid = value.len() <= MAX_LABEL_LEN
        && value
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b));
    if valid {
        Ok(())
    } else {
        Err(format!(
            "label value '{}' must be up to {MAX_LABEL_LEN} of A-Z, a-z, 0-9, '-', '_', '.'",
            value.escape_debug()
        ))
    }
}
