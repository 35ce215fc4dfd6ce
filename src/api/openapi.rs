//! The OpenAPI document's own parts: title, tags, shared components and the bearer scheme;
//! the paths, with the problem responses each declares (see [`super::problems`]), come from
//! the handlers.

use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{Ref, RefOr};
use utoipa::{Modify, OpenApi};

use super::error::Problem;

/// Title, version, tags and shared components.
#[derive(Debug, OpenApi)]
#[openapi(
    info(
        title = "trilab",
        description = "Multi-view triangulation and calibrated structure-from-motion evaluation. \
Conventions: `x_cam = R X + t` with `R` the cam_from_world rotation, centre `c = -R^T t`; \
pixel (0, 0) is the centre of the top-left pixel, u right, v down. Every error is an RFC 9457 \
problem document (`application/problem+json`).",
        license(name = "MIT OR Apache-2.0")
    ),
    components(schemas(
        Problem,
        crate::experiments::ExperimentResult,
        crate::api::dto::reconstruction_result::ReconstructionResultDto
    )),
    tags(
        (name = "system", description = "liveness, readiness, metrics"),
        (name = "triangulation", description = "triangulation methods and requests"),
        (name = "reconstruction", description = "calibrated structure from motion, as jobs"),
        (name = "experiments", description = "the paper's sweeps and custom ones, as jobs"),
        (name = "datasets", description = "real datasets: bundled, or uploaded for real_reconstruction sweeps"),
        (name = "imports", description = "models of other tools as trilab requests"),
        (name = "jobs", description = "asynchronous jobs: status, results, figures, events"),
    ),
    modifiers(&BearerScheme)
)]
pub struct ApiDoc;

/// Declares the optional bearer token the POST and DELETE operations name in `security`.
#[derive(Debug)]
struct BearerScheme;

impl Modify for BearerScheme {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        openapi
            .components
            .get_or_insert_with(Default::default)
            .add_security_scheme(
                "bearer",
                SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
            );
    }
}

/// Gives each variant of the internally tagged `ExperimentSpec` a name of its own
/// (`SensitivityExperiment`, ...) and makes the `oneOf` a list of references. utoipa inlines
/// each variant as `allOf: [Variant, {kind}]`, which client generators such as
/// openapi-python-client cannot turn into types (they drop every operation that uses it).
pub fn name_experiment_variants(openapi: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::schema::Schema;
    let Some(components) = openapi.components.as_mut() else {
        return;
    };
    let Some(RefOr::T(Schema::OneOf(one_of))) = components.schemas.get_mut("ExperimentSpec") else {
        return;
    };
    let mut named = Vec::new();
    for item in &mut one_of.items {
        let RefOr::T(Schema::AllOf(all_of)) = item else {
            continue;
        };
        let Some(kind) = all_of.items.iter().find_map(kind_tag) else {
            continue;
        };
        let name = format!("{}Experiment", pascal_case(&kind));
        let variant = std::mem::replace(item, RefOr::Ref(Ref::from_schema_name(&name)));
        named.push((name, variant));
    }
    components.schemas.extend(named);
}

/// The `kind` value an `allOf` member pins (`{"properties": {"kind": {"enum": [k]}}}`).
fn kind_tag(schema: &RefOr<utoipa::openapi::schema::Schema>) -> Option<String> {
    use utoipa::openapi::schema::Schema;
    let RefOr::T(Schema::Object(object)) = schema else {
        return None;
    };
    let RefOr::T(Schema::Object(kind)) = object.properties.get("kind")? else {
        return None;
    };
    match kind.enum_values.as_deref() {
        Some([serde_json::Value::String(kind)]) => Some(kind.clone()),
        _ => None,
    }
}

/// `synthetic_reconstruction` -> `SyntheticReconstruction`.
fn pascal_case(snake: &str) -> String {
    snake
        .split('_')
        .map(|word| {
            let mut chars = word.chars();
            chars.next().map_or_else(String::new, |first| {
                first.to_ascii_uppercase().to_string() + chars.as_str()
            })
        })
        .collect()
}
