//! Pinhole cameras: what each reports of a 3-D point and of a 3-D line.

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A pinhole camera: focal length and principal point in pixels, an image of
/// `width × height` pixels, and its pose (camera frame: z forward, x right, y down).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Focal length, px.
    pub focal: f64,
    /// Principal point, px.
    pub centre: [f64; 2],
    /// Image width and height, px.
    pub size: [f64; 2],
    /// Camera → world.
    pub pose: Isometry3<f64>,
}

impl Camera {
    /// A camera at `eye` looking at `target`, image up along world `+z`.
    pub fn look_at(eye: [f64; 3], target: [f64; 3], focal: f64, size: [f64; 2]) -> Camera {
        let (e, t) = (Vector3::from(eye), Vector3::from(target));
        let z = (t - e).normalize();
        let x = z.cross(&Vector3::z()).normalize();
        let y = z.cross(&x);
        let rot = Rotation3::from_basis_unchecked(&[x, y, z]);
        Camera {
            focal,
            centre: [size[0] / 2.0, size[1] / 2.0],
            size,
            pose: Isometry3::from_parts(
                Translation3::from(e),
                UnitQuaternion::from_rotation_matrix(&rot),
            ),
        }
    }

    /// The camera's position in the world.
    pub fn eye(&self) -> Vector3<f64> {
        self.pose.translation.vector
    }

    /// Pixel coordinates of world point `p`; `None` behind the camera or outside the image.
    pub fn project(&self, p: &Vector3<f64>) -> Option<[f64; 2]> {
        let c = self.pose.inverse_transform_point(&Point3::from(*p));
        if c.z <= 1e-6 {
            return None;
        }
        let px = [self.centre[0] + self.focal * c.x / c.z, self.centre[1] + self.focal * c.y / c.z];
        (px[0] >= 0.0 && px[0] <= self.size[0] && px[1] >= 0.0 && px[1] <= self.size[1])
            .then_some(px)
    }

    /// ∂(pixel)/∂(world point) at `p` (2 × 3, row-major), for error propagation.
    pub fn projection_jacobian(&self, p: &Vector3<f64>) -> [[f64; 3]; 2] {
        let c = self.pose.inverse_transform_point(&Point3::from(*p));
        let r = self.pose.rotation.to_rotation_matrix();
        let m = r.matrix().transpose();
        let (f, z) = (self.focal, c.z);
        let mut out = [[0.0; 3]; 2];
        for j in 0..3 {
            out[0][j] = f * (m[(0, j)] / z - c.x * m[(2, j)] / (z * z));
            out[1][j] = f * (m[(1, j)] / z - c.y * m[(2, j)] / (z * z));
        }
        out
    }
}

/// The image angle of the line through image points `a` and `b`, measured from the image's
/// upward direction, in (−π/2, π/2] (a line has no sign).
pub fn line_angle(a: [f64; 2], b: [f64; 2]) -> f64 {
    // Image y points down: "up" is −y.
    wrap_line((b[0] - a[0]).atan2(-(b[1] - a[1])))
}

/// An angle between lines, wrapped into (−π/2, π/2].
pub fn wrap_line(mut x: f64) -> f64 {
    use std::f64::consts::PI;
    x = x.rem_euclid(PI);
    if x > PI / 2.0 {
        x - PI
    } else {
        x
    }
}
