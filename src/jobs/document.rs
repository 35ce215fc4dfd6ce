//! A stored document: bytes and their media type. A job's input and its result are kept
//! this way, opaque to the stores and the queues: what the bytes say is the job kind's.

use serde::de::DeserializeOwned;

/// The media type of a JSON document.
pub const JSON: &str = "application/json";

/// Bytes and the media type they are in (`application/json`,
/// `application/vnd.apache.arrow.stream`, ...), stored and given back as they are.
#[derive(Clone, PartialEq, Eq)]
pub struct Document {
    pub media_type: String,
    pub bytes: Vec<u8>,
}

impl Document {
    pub fn new(media_type: impl Into<String>, bytes: Vec<u8>) -> Self {
        Self {
            media_type: media_type.into(),
            bytes,
        }
    }

    /// `bytes` as a JSON document.
    pub fn json(bytes: Vec<u8>) -> Self {
        Self::new(JSON, bytes)
    }

    /// `value` serialised as compact JSON.
    pub fn from_json(value: &serde_json::Value) -> Self {
        // A `Value` always serialises: its map keys are strings.
        Self::json(serde_json::to_vec(value).unwrap_or_default())
    }

    pub fn is_json(&self) -> bool {
        self.media_type == JSON
    }

    /// The document read as JSON into `T`.
    ///
    /// # Errors
    /// A document of another media type, or JSON that does not parse into `T`.
    pub fn parse_json<T: DeserializeOwned>(&self) -> Result<T, String> {
        if !self.is_json() {
            return Err(format!("the document is {}, not json", self.media_type));
        }
        serde_json::from_slice(&self.bytes).map_err(|e| e.to_string())
    }
}

/// The media type and the size: a document may be hundreds of megabytes.
impl std::fmt::Debug for Document {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Document")
            .field("media_type", &self.media_type)
            .field("bytes", &self.bytes.len())
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_documents_parse_and_others_are_refused() {
        let document = Document::from_json(&serde_json::json!({"b": 1, "a": [-0.0]}));
        assert_eq!(document.bytes, br#"{"a":[-0.0],"b":1}"#);
        let value: serde_json::Value = document.parse_json().unwrap();
        assert_eq!(value["b"], 1);
        let arrow = Document::new("application/vnd.apache.arrow.stream", vec![0xff; 8]);
        assert_eq!(
            arrow.parse_json::<serde_json::Value>().unwrap_err(),
            "the document is application/vnd.apache.arrow.stream, not json"
        );
        assert_eq!(
            format!("{arrow:?}"),
            r#"Document { media_type: "application/vnd.apache.arrow.stream", bytes: 8 }"#
        );
    }
}
