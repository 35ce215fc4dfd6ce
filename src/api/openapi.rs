//! The OpenAPI document: paths from the handlers, plus the problem responses every
//! operation can give, each with an example.

use serde_json::json;
use utoipa::OpenApi;
use utoipa::openapi::content::ContentBuilder;
use utoipa::openapi::header::HeaderBuilder;
use utoipa::openapi::path::{HttpMethod, Operation};
use utoipa::openapi::response::ResponseBuilder;
use utoipa::openapi::schema::{ObjectBuilder, Type};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme};
use utoipa::openapi::{Ref, RefOr};

use super::error::{PROBLEM_JSON, Problem};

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
        (name = "datasets", description = "the bundled real datasets"),
        (name = "jobs", description = "asynchronous jobs: status, results, figures, events"),
    )
)]
pub struct ApiDoc;

fn problem_response(
    status: u16,
    description: &str,
    detail: &str,
    pointer: Option<&str>,
) -> RefOr<utoipa::openapi::Response> {
    let (slug, title) = match status {
        400 => ("malformed-json", "malformed json"),
        401 => ("unauthorized", "unauthorized"),
        404 => ("not-found", "not found"),
        409 => ("conflict", "conflict"),
        413 => ("payload-too-large", "payload too large"),
        415 => ("unsupported-media-type", "unsupported media type"),
        422 => ("invalid-camera", "invalid camera"),
        429 => ("queue-full", "too many requests"),
        503 => ("unavailable", "service unavailable"),
        _ => ("internal", "internal server error"),
    };
    let mut example = json!({
        "type": format!("/problems/{slug}"), "title": title, "status": status, "detail": detail,
    });
    if let Some(pointer) = pointer {
        example["pointer"] = json!(pointer);
    }
    let content = ContentBuilder::new()
        .schema(Some(Ref::from_schema_name("Problem")))
        .example(Some(example))
        .build();
    let mut response = ResponseBuilder::new()
        .description(description)
        .content(PROBLEM_JSON, content);
    if status == 429 {
        response = response.header(
            "Retry-After",
            HeaderBuilder::new()
                .schema(Some(ObjectBuilder::new().schema_type(Type::Integer)))
                .description(Some("seconds to wait before retrying"))
                .example(Some(json!(5)))
                .build(),
        );
    }
    if status == 401 {
        response = response.header(
            "WWW-Authenticate",
            HeaderBuilder::new()
                .schema(Some(ObjectBuilder::new().schema_type(Type::String)))
                .example(Some(json!("Bearer")))
                .build(),
        );
    }
    RefOr::T(response.build())
}

fn add(
    operation: &mut Operation,
    status: u16,
    description: &str,
    detail: &str,
    pointer: Option<&str>,
) {
    operation
        .responses
        .responses
        .entry(status.to_string())
        .or_insert_with(|| problem_response(status, description, detail, pointer));
}

/// Adds to every operation the problem responses it can give, and the optional bearer
/// token to every POST and DELETE.
pub fn add_problem_responses(openapi: &mut utoipa::openapi::OpenApi) {
    for (path, item) in openapi.paths.paths.iter_mut() {
        let operations = [
            (HttpMethod::Get, item.get.as_mut()),
            (HttpMethod::Post, item.post.as_mut()),
            (HttpMethod::Delete, item.delete.as_mut()),
        ];
        for (method, operation) in operations {
            let Some(operation) = operation else { continue };
            add(
                operation,
                500,
                "internal error (details are logged, not shown)",
                "internal server error",
                None,
            );
            if operation.request_body.is_some() {
                add(
                    operation,
                    400,
                    "the body is not JSON",
                    "malformed json: EOF while parsing an object at line 1 column 12",
                    None,
                );
                add(
                    operation,
                    413,
                    "the body exceeds the size limit",
                    "request body exceeds the limit of 67108864 bytes",
                    None,
                );
                add(
                    operation,
                    415,
                    "the content type is not application/json",
                    "content type must be application/json",
                    None,
                );
                add(
                    operation,
                    422,
                    "a field is invalid; `pointer` names it",
                    "not a rotation: det = -1.000",
                    Some("/cameras/1/rotation"),
                );
            }
            if path.starts_with("/v1/datasets/") {
                add(
                    operation,
                    404,
                    "no such dataset",
                    "no dataset with id 'fountain-p12' (see GET /v1/datasets)",
                    None,
                );
            } else if path.contains("{id}") {
                add(
                    operation,
                    404,
                    "no such job",
                    "no job with id 3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11",
                    None,
                );
            }
            if path == "/v1/jobs" {
                add(
                    operation,
                    400,
                    "a query parameter is invalid",
                    "invalid query: limit must be between 1 and 500, got 0",
                    None,
                );
            }
            if path.ends_with("/result")
                || path.ends_with("/cancel")
                || method == HttpMethod::Delete
            {
                add(
                    operation,
                    409,
                    "the job is not in a state that allows this",
                    "job 3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11 is running, it has no result",
                    None,
                );
            }
            if matches!(method, HttpMethod::Post)
                && operation.responses.responses.contains_key("202")
                && !path.contains("{id}")
            {
                add(
                    operation,
                    429,
                    "the job queue is full; retry after `Retry-After` seconds",
                    "the job queue is full (64 jobs waiting), retry in 5 s",
                    None,
                );
            }
            if matches!(method, HttpMethod::Post | HttpMethod::Delete) {
                add(
                    operation,
                    401,
                    "a bearer token is configured and this request lacks it",
                    "missing or wrong bearer token",
                    None,
                );
                operation.security = Some(vec![
                    SecurityRequirement::default(),
                    SecurityRequirement::new("bearer", Vec::<String>::new()),
                ]);
            }
        }
    }
    openapi
        .components
        .get_or_insert_with(Default::default)
        .add_security_scheme(
            "bearer",
            SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
        );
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
