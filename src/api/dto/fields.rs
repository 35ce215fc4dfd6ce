//! `options.fields` and `?fields=`: which per-point fields a triangulation result holds.

use serde::{Deserialize, Serialize};
use utoipa::openapi::RefOr;
use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, Schema, Type};
use utoipa::{PartialSchema, ToSchema};

use crate::api::error::ApiError;

/// A per-point field of a triangulation result (`id` is no choice: a point that has one
/// keeps it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FieldName {
    Position,
    Status,
    ReprojectionErrorsPx,
    AngularErrorsDeg,
    Depths,
    ParallaxDeg,
    Covariance,
    Optimality,
}

impl FieldName {
    /// Every field, in the order of the result document.
    pub const ALL: [Self; 8] = [
        Self::Position,
        Self::Status,
        Self::ReprojectionErrorsPx,
        Self::AngularErrorsDeg,
        Self::Depths,
        Self::ParallaxDeg,
        Self::Covariance,
        Self::Optimality,
    ];

    /// The name in the JSON result (and in `fields`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Position => "position",
            Self::Status => "status",
            Self::ReprojectionErrorsPx => "reprojection_errors_px",
            Self::AngularErrorsDeg => "angular_errors_deg",
            Self::Depths => "depths",
            Self::ParallaxDeg => "parallax_deg",
            Self::Covariance => "covariance",
            Self::Optimality => "optimality",
        }
    }

    /// The field of a name.
    ///
    /// # Errors
    /// An unknown name: the message names it and lists the fields.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|f| f.name() == name)
            .ok_or_else(|| {
                format!(
                    "unknown field '{}': give one of {}",
                    name.escape_debug(),
                    Self::ALL.map(Self::name).join(", ")
                )
            })
    }

    const fn bit(self) -> u16 {
        1 << self as u16
    }
}

impl TryFrom<String> for FieldName {
    type Error = String;

    fn try_from(name: String) -> Result<Self, Self::Error> {
        Self::parse(&name)
    }
}

impl<'de> Deserialize<'de> for FieldName {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        Self::parse(&name).map_err(serde::de::Error::custom)
    }
}

impl Serialize for FieldName {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// A set of [`FieldName`]s; serialised as the list of its names in document order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Fields(u16);

impl Fields {
    /// Every field: the whole document.
    pub const ALL: Self = Self((1 << FieldName::ALL.len()) - 1);

    /// The set of `names` (repeats are one).
    pub fn of(names: impl IntoIterator<Item = FieldName>) -> Self {
        Self(names.into_iter().fold(0, |bits, f| bits | f.bit()))
    }

    pub const fn contains(self, field: FieldName) -> bool {
        self.0 & field.bit() != 0
    }

    pub const fn is_all(self) -> bool {
        self.0 == Self::ALL.0
    }

    /// The fields in document order.
    pub fn names(self) -> impl Iterator<Item = FieldName> {
        FieldName::ALL
            .into_iter()
            .filter(move |f| self.contains(*f))
    }

    /// The fields of a `?fields=` query: names separated by commas.
    ///
    /// # Errors
    /// 400 naming `fields` and the unknown name.
    pub fn parse_query(query: &str) -> Result<Self, ApiError> {
        query
            .split(',')
            .map(|name| FieldName::parse(name.trim()))
            .collect::<Result<Vec<_>, _>>()
            .map(Self::of)
            .map_err(|e| ApiError::InvalidQuery(format!("fields: {e}")))
    }
}

impl Default for Fields {
    fn default() -> Self {
        Self::ALL
    }
}

impl Serialize for Fields {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.names())
    }
}

impl<'de> Deserialize<'de> for Fields {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Vec::<FieldName>::deserialize(deserializer).map(Self::of)
    }
}

impl PartialSchema for Fields {
    fn schema() -> RefOr<Schema> {
        ArrayBuilder::new()
            .items(
                ObjectBuilder::new()
                    .schema_type(Type::String)
                    .enum_values(Some(FieldName::ALL.map(FieldName::name))),
            )
            .description(Some(
                "per-point fields of the result (`id` is kept when the point has one); \
                 default every field",
            ))
            .into()
    }
}

impl ToSchema for Fields {}

/// The query of `POST /v1/triangulations`: `?fields=position,status`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct FieldsQuery {
    /// The per-point fields of the result, comma separated (`position,status`); the same
    /// as `options.fields` of the request (400 when both give them), kept in the job's
    /// input.
    #[param(example = "position,status")]
    pub fields: Option<String>,
}

/// The fields of a request: those of its body, or of the `fields` query parameter.
///
/// # Errors
/// 400 when both give them.
pub fn resolve(body: Option<Fields>, query: Option<&str>) -> Result<Option<Fields>, ApiError> {
    match (body, query) {
        (Some(_), Some(_)) => Err(ApiError::InvalidQuery(
            "fields: give either the fields query parameter or options.fields, not both".to_owned(),
        )),
        (body, None) => Ok(body),
        (None, Some(query)) => Fields::parse_query(query).map(Some),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_round_trip_through_their_names_in_document_order() {
        let fields: Fields = serde_json::from_str(r#"["status", "position", "status"]"#).unwrap();
        assert_eq!(
            serde_json::to_string(&fields).unwrap(),
            r#"["position","status"]"#
        );
        assert!(fields.contains(FieldName::Status) && !fields.contains(FieldName::Depths));
        let all: Vec<&str> = FieldName::ALL.map(FieldName::name).to_vec();
        let parsed: Fields = serde_json::from_value(serde_json::json!(all)).unwrap();
        assert!(parsed.is_all());
    }

    #[test]
    fn an_unknown_field_is_named_with_the_list() {
        let error = serde_json::from_str::<Fields>(r#"["position", "colour"]"#).unwrap_err();
        assert!(
            error
                .to_string()
                .starts_with("unknown field 'colour': give one of position, status,"),
            "{error}"
        );
        let query = Fields::parse_query("position,colour").unwrap_err();
        assert!(query.to_string().contains("fields: unknown field 'colour'"));
    }

    #[test]
    fn fields_in_the_body_and_the_query_are_refused() {
        let body = Some(Fields::of([FieldName::Status]));
        assert!(resolve(body, Some("position")).is_err());
        assert_eq!(
            resolve(None, Some("depths")).unwrap(),
            Some(Fields::of([FieldName::Depths]))
        );
        assert_eq!(resolve(body, None).unwrap(), body);
    }
}
