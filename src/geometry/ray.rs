use nalgebra::Vector3;

/// A ray in world coordinates: `origin + s * direction`, `s >= 0`, `|direction| = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: Vector3<f64>,
    pub direction: Vector3<f64>,
}

impl Ray {
    /// The point at signed distance `s` along the ray.
    pub fn at(&self, s: f64) -> Vector3<f64> {
        self.origin + self.direction * s
    }

    /// Euclidean distance from `point` to the ray's supporting line.
    pub fn distance_to_line(&self, point: &Vector3<f64>) -> f64 {
        (point - self.origin).cross(&self.direction).norm()
    }
}
