//! Rules the server checks that the derived schemas cannot state, written into the OpenAPI
//! document: fixed array lengths, exclusive minimums, preset ids, and the "exactly one of"
//! choices of a camera and of an experiment request (each an `allOf` of one `oneOf`, so that
//! client generators keep the object's own model). A client generator or a fuzzer that
//! follows the document then builds requests the server accepts; what JSON Schema cannot say
//! (an orthonormal rotation, a camera index below the number of cameras) stays in the
//! descriptions and the 422 problems.

use serde_json::{Value, json};

use super::dto::export::Format;
use super::dto::method::MAX_ITERATIONS;
use super::dto::reconstruction::MAX_RANSAC_ITERATIONS;
use super::kinds::KIND_NAMES;
use crate::geometry::CameraModelId;

/// Applies every rule; `preset_ids` are the ids `GET /v1/experiments/presets` lists.
pub fn state_rules(document: &mut Value, preset_ids: &[String]) {
    if let Some(schemas) = document.pointer_mut("/components/schemas") {
        fixed_lengths(schemas);
        positive(schemas);
        experiment_request(schemas, preset_ids);
        camera_choices(schemas);
        enums_and_ranges(schemas);
    }
    export_query(document);
}

/// Array properties of a fixed shape: `(schema, property, [rows, columns])`, 0 for a
/// dimension of any length.
const SHAPES: [(&str, &str, &[usize]); 32] = [
    ("CameraDto", "center", &[3]),
    ("CameraDto", "translation", &[3]),
    ("CameraDto", "rotation_vector", &[3]),
    ("CameraDto", "quaternion", &[4]),
    ("CameraDto", "rotation", &[3, 3]),
    ("CameraDto", "projection", &[3, 4]),
    ("CameraDto", "pose_covariance", &[6, 6]),
    ("ObservationDto", "pixel", &[2]),
    ("ObservationDto", "pixel_covariance", &[2, 2]),
    ("PoseDto", "rotation", &[3, 3]),
    ("PoseDto", "translation", &[3]),
    ("PoseDto", "center", &[3]),
    ("GroundTruthDto", "points", &[0, 3]),
    ("CameraSpec", "center", &[3]),
    ("CameraSpec", "target", &[3]),
    ("CameraSpec", "rotation", &[3, 3]),
    ("CameraSpec", "image_size", &[2]),
    ("DatasetFileDto", "image_size", &[2]),
    ("DatasetViewDto", "rotation", &[3, 3]),
    ("DatasetViewDto", "translation", &[3]),
    ("DatasetViewDto", "center", &[3]),
    ("TrackRecordDto", "point", &[3]),
    ("DatasetSummaryDto", "image_size", &[2]),
    ("DatasetDto", "image_size", &[2]),
    ("PointResultDto", "position", &[3]),
    ("PointResultDto", "covariance", &[3, 3]),
    ("EstimatedCameraDto", "rotation", &[3, 3]),
    ("EstimatedCameraDto", "translation", &[3]),
    ("EstimatedCameraDto", "center", &[3]),
    ("PairDto", "rotation", &[3, 3]),
    ("PairDto", "translation", &[3]),
    ("AdjustedPointDto", "position", &[3]),
];

fn fixed_lengths(schemas: &mut Value) {
    for (schema, property, shape) in SHAPES {
        if let Some(array) = schemas.pointer_mut(&format!("/{schema}/properties/{property}")) {
            set_shape(array, shape);
        }
    }
    for camera in ["CameraDto", "ReconstructionCameraDto"] {
        if let Some(distortion) = schemas.pointer_mut(&format!("/{camera}/properties/distortion")) {
            distortion["minItems"] = json!(4);
            distortion["maxItems"] = json!(12);
        }
    }
}

/// Sets `minItems`/`maxItems` down nested `items` (a nullable array keeps its `null`).
fn set_shape(array: &mut Value, shape: &[usize]) {
    let Some((&length, inner)) = shape.split_first() else {
        return;
    };
    if array.get("items").is_none() {
        return;
    }
    if length > 0 {
        array["minItems"] = json!(length);
        array["maxItems"] = json!(length);
    }
    set_shape(&mut array["items"], inner);
}

/// Numbers the server requires to be above zero.
fn positive(schemas: &mut Value) {
    for pointer in [
        "/IntrinsicsDto/properties/fx",
        "/IntrinsicsDto/properties/fy",
        "/ObservationDto/properties/pixel_sigma",
    ] {
        if let Some(number) = schemas.pointer_mut(pointer) {
            number["exclusiveMinimum"] = json!(0);
        }
    }
}

/// Names and ranges the server checks against constants of the code.
fn enums_and_ranges(schemas: &mut Value) {
    let mut names: Vec<Value> = CameraModelId::COLMAP
        .iter()
        .map(|m| json!(m.name()))
        .collect();
    names.push(Value::Null);
    for camera in ["CameraDto", "ReconstructionCameraDto"] {
        if let Some(model) = schemas.pointer_mut(&format!("/{camera}/properties/model")) {
            model["enum"] = Value::Array(names.clone());
        }
    }
    if let Some(name) = schemas.pointer_mut("/CustomRig/properties/name") {
        name["minLength"] = json!(1);
    }
    if let Some(cameras) = schemas.pointer_mut("/CustomRig/properties/cameras") {
        cameras["minItems"] = json!(2);
    }
    let ranges = [
        ("max_iterations", "minimum", json!(1)),
        ("max_iterations", "maximum", json!(MAX_ITERATIONS)),
        ("tolerance", "exclusiveMinimum", json!(0)),
        ("tolerance", "exclusiveMaximum", json!(1)),
        ("min_parallax_deg", "minimum", json!(0)),
        ("min_parallax_deg", "maximum", json!(180)),
    ];
    for (field, keyword, bound) in ranges {
        if let Some(option) = schemas.pointer_mut(&format!("/OptionsDto/properties/{field}")) {
            option[keyword] = bound;
        }
    }
    let reconstruction = [
        (
            "ReconstructionOptionsDto",
            "threshold_px",
            "exclusiveMinimum",
            json!(0),
        ),
        (
            "RansacOptionsDto",
            "confidence",
            "exclusiveMinimum",
            json!(0),
        ),
        (
            "RansacOptionsDto",
            "confidence",
            "exclusiveMaximum",
            json!(1),
        ),
        (
            "BundleAdjustmentOptionsDto",
            "loss_scale_px",
            "exclusiveMinimum",
            json!(0),
        ),
        ("RansacOptionsDto", "max_iterations", "minimum", json!(1)),
        (
            "RansacOptionsDto",
            "max_iterations",
            "maximum",
            json!(MAX_RANSAC_ITERATIONS),
        ),
    ];
    for (schema, field, keyword, bound) in reconstruction {
        if let Some(option) = schemas.pointer_mut(&format!("/{schema}/properties/{field}")) {
            option[keyword] = bound;
        }
    }
}

/// The export formats, the method and the job kind of every operation that takes them in
/// its query.
fn export_query(document: &mut Value) {
    let parameters = document
        .get_mut("paths")
        .and_then(Value::as_object_mut)
        .into_iter()
        .flat_map(|paths| paths.values_mut())
        .filter_map(Value::as_object_mut)
        .flat_map(|item| item.values_mut())
        .filter_map(|operation| operation.get_mut("parameters"))
        .filter_map(Value::as_array_mut)
        .flatten()
        .filter(|parameter| parameter["in"] == "query");
    for parameter in parameters {
        match parameter["name"].as_str() {
            Some("format") => {
                let ids: Vec<Value> = Format::ALL.iter().map(|f| json!(f.id())).collect();
                parameter["schema"] = json!({"type": "string", "enum": ids});
            }
            Some("method") => {
                parameter["schema"] = json!({"$ref": "#/components/schemas/MethodId"});
            }
            Some("kind") => {
                parameter["schema"] = json!({"type": "string", "enum": KIND_NAMES});
            }
            _ => {}
        }
    }
}

fn experiment_request(schemas: &mut Value, preset_ids: &[String]) {
    let Some(request) = schemas.get_mut("ExperimentRequest") else {
        return;
    };
    if let Some(preset) = request.pointer_mut("/properties/preset") {
        let mut ids: Vec<Value> = preset_ids.iter().map(|id| json!(id)).collect();
        ids.push(Value::Null);
        preset["enum"] = Value::Array(ids);
    }
    if let Some(methods) = request.pointer_mut("/properties/methods") {
        methods["items"] = json!({"$ref": "#/components/schemas/MethodId"});
    }
    request["allOf"] = json!([{"oneOf": exactly_one(&[&["preset"], &["spec"]], &[])}]);
}

/// A camera is a projection matrix, or a lens, a rotation and a position, each given one way.
fn camera_choices(schemas: &mut Value) {
    let Some(camera) = schemas.get_mut("CameraDto") else {
        return;
    };
    let lens: &[&[&str]] = &[
        &["intrinsics", "distortion"],
        &["model", "params", "width", "height"],
    ];
    let rotation: &[&[&str]] = &[&["rotation"], &["quaternion"], &["rotation_vector"]];
    let position: &[&[&str]] = &[&["translation"], &["center"]];
    let pose_fields: Vec<&str> = [lens, rotation, position]
        .iter()
        .flat_map(|groups| groups.iter().flat_map(|g| g.iter().copied()))
        .collect();
    let projection = json!({
        "required": ["projection"],
        "properties": absent_except(&pose_fields, &["projection"]),
    });
    let pose = json!({
        "properties": {"projection": {"type": "null"}},
        "allOf": [
            {"oneOf": exactly_one(lens, &["model", "params", "width", "height"])},
            {"oneOf": exactly_one(rotation, &[])},
            {"oneOf": exactly_one(position, &[])},
        ],
    });
    camera["allOf"] = json!([{"oneOf": [projection, pose]}]);
    if let Some(lens_only) = schemas.get_mut("ReconstructionCameraDto") {
        let choice = exactly_one(lens, &["model", "params", "width", "height"]);
        lens_only["allOf"] = json!([{ "oneOf": choice }]);
    }
}

/// `oneOf` branches, one per group: the group's first field (or every field of
/// `all_required` that the group holds) present and not null, the other groups' fields
/// absent or null.
fn exactly_one(groups: &[&[&str]], all_required: &[&str]) -> Value {
    let branches = groups.iter().map(|group| {
        let required: Vec<&str> = if group.iter().any(|f| all_required.contains(f)) {
            group
                .iter()
                .copied()
                .filter(|f| all_required.contains(f))
                .collect()
        } else {
            vec![group[0]]
        };
        let others: Vec<&str> = groups
            .iter()
            .filter(|g| *g != group)
            .flat_map(|g| g.iter().copied())
            .collect();
        let mut properties = absent_except(&others, &[]);
        for field in &required {
            properties[*field] = json!({"not": {"type": "null"}});
        }
        json!({"required": required, "properties": properties})
    });
    Value::Array(branches.collect())
}

/// `{field: {"type": "null"}}` for every field not in `keep`.
fn absent_except(fields: &[&str], keep: &[&str]) -> Value {
    let mut properties = serde_json::Map::new();
    for field in fields.iter().filter(|f| !keep.contains(f)) {
        properties.insert((*field).to_owned(), json!({"type": "null"}));
    }
    Value::Object(properties)
}
