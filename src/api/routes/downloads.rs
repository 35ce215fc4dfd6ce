//! The examples of the result downloads (`format=csv|ply|colmap|arrow`) and of an Arrow
//! request body in the spec.

/// A CSV download.
pub fn csv_example() -> serde_json::Value {
    "id,method,x,y,z,status,parallax_deg,mean_reprojection_error_px\n\
     p0,midpoint,0.0,0.0,0.0,ok,11.31,0.0\n"
        .into()
}

/// A binary PLY download (its header; the vertices are binary).
pub fn ply_example() -> serde_json::Value {
    "ply\nformat binary_little_endian 1.0\n\
     comment trilab: 0 points excluded (status other than ok)\n\
     comment error: mean reprojection error in px\nelement vertex 1\nproperty double x\n\
     property double y\nproperty double z\nproperty double error\nend_header\n<32 bytes>"
        .into()
}

/// A COLMAP download.
pub fn zip_example() -> serde_json::Value {
    "<zip of cameras.txt, images.txt and points3D.txt>".into()
}

/// An Arrow IPC stream of a result (binary; docs/api.md, Arrow IPC streams).
pub fn arrow_example() -> serde_json::Value {
    "<arrow ipc stream: one record batch per method; columns method, status, point, id, x, y, \
     z and the chosen fields; metadata trilab.results>"
        .into()
}

/// An Arrow IPC stream of a request (binary; docs/api.md, Arrow IPC streams).
pub fn arrow_request_example() -> serde_json::Value {
    "<arrow ipc stream: columns point, camera (uint32), u, v (float64), rows grouped by point; \
     metadata trilab.request: the request's JSON without points>"
        .into()
}
