//! The forward camera: pinhole intrinsics, its mount on the vehicle, pixel
//! rays in the vehicle frame and projection of points into the image.
//!
//! Pixel (u, v) has its centre at (u + 0.5, v + 0.5); the optical axis hits
//! (cx, cy). With the default cx = width / 2 a point straight ahead of the
//! camera lands on the boundary of the two centre columns.

use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// Camera intrinsics and mount; every field can be set in params/*.yaml.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    /// Image width, pixels (paper: 320).
    pub width: u32,
    /// Image height, pixels (paper: 180).
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f32,
    /// Focal length along y, pixels.
    pub fy: f32,
    /// Principal point, pixels.
    pub cx: f32,
    /// Principal point row, pixels.
    pub cy: f32,
    /// Camera position in the vehicle frame (forward, left, up), metres.
    pub mount_position: [f32; 3],
    /// Camera tilt above the vehicle's forward axis, degrees (negative looks down).
    pub mount_pitch_deg: f32,
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig::car()
    }
}

impl CameraConfig {
    /// The car's camera: 320x180, 90 degree horizontal field of view, at 1.3 m
    /// above the road, tilted 6 degrees down.
    pub fn car() -> CameraConfig {
        CameraConfig {
            width: 320,
            height: 180,
            fx: 160.0,
            fy: 160.0,
            cx: 160.0,
            cy: 90.0,
            mount_position: [0.5, 0.0, 1.3],
            mount_pitch_deg: -6.0,
        }
    }

    /// The UAV's camera: same intrinsics, on the airframe, tilted 8 degrees up as
    /// racing quads carry it.
    pub fn uav() -> CameraConfig {
        CameraConfig { mount_position: [0.1, 0.0, 0.05], mount_pitch_deg: 8.0, ..CameraConfig::car() }
    }

    /// Checks sizes and intrinsics.
    pub fn validate(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 || self.width > 4096 || self.height > 4096 {
            return Err(format!("camera size {}x{} must be between 1 and 4096", self.width, self.height));
        }
        if !(self.fx > 0.0 && self.fy > 0.0 && self.cx.is_finite() && self.cy.is_finite()) {
            return Err("camera fx and fy must be positive and cx, cy finite".into());
        }
        Ok(())
    }

    /// Rotation from the camera's forward-left-up frame to the vehicle frame.
    pub fn mount_rotation(&self) -> Rotation3<f32> {
        // A positive rotation about +y pitches the nose down, so tilting up is negative.
        Rotation3::from_axis_angle(&Vector3::y_axis(), -self.mount_pitch_deg.to_radians())
    }

    /// Unit ray through the centre of every pixel, row by row, in the vehicle frame.
    pub fn pixel_rays(&self) -> Vec<Vector3<f32>> {
        let r = self.mount_rotation();
        let mut rays = Vec::with_capacity((self.width * self.height) as usize);
        for v in 0..self.height {
            for u in 0..self.width {
                let d = Vector3::new(1.0, -(u as f32 + 0.5 - self.cx) / self.fx, -(v as f32 + 0.5 - self.cy) / self.fy);
                rays.push(r * d.normalize());
            }
        }
        rays
    }

    /// Projects a point given in the vehicle frame to pixel coordinates (u, v),
    /// or None when it is behind the camera.
    pub fn project_vehicle_point(&self, p: &Vector3<f32>) -> Option<(f32, f32)> {
        let rel = self.mount_rotation().inverse() * (p - Vector3::from(self.mount_position));
        if rel.x <= 1e-3 {
            return None;
        }
        Some((self.cx - self.fx * rel.y / rel.x, self.cy - self.fy * rel.z / rel.x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_ahead_hits_the_centre_column() {
        for cam in [CameraConfig::car(), CameraConfig::uav()] {
            let m = Vector3::from(cam.mount_position);
            let (u, _) = cam.project_vehicle_point(&(m + Vector3::new(25.0, 0.0, -3.0))).unwrap();
            assert!((u - cam.width as f32 / 2.0).abs() < 1e-4, "u = {u}");
            // On the optical axis: the principal point.
            let axis = cam.mount_rotation() * Vector3::x();
            let (u, v) = cam.project_vehicle_point(&(m + axis * 10.0)).unwrap();
            assert!((u - cam.cx).abs() < 1e-3 && (v - cam.cy).abs() < 1e-3);
            // Left of the vehicle appears left in the image.
            let (u, _) = cam.project_vehicle_point(&(m + Vector3::new(10.0, 2.0, 0.0))).unwrap();
            assert!(u < cam.cx);
            assert!(cam.project_vehicle_point(&(m - Vector3::new(1.0, 0.0, 0.0))).is_none());
        }
    }

    #[test]
    fn pixel_rays_invert_projection() {
        let cam = CameraConfig::car();
        let rays = cam.pixel_rays();
        let idx = (50 * cam.width + 200) as usize;
        let p = Vector3::from(cam.mount_position) + rays[idx] * 7.0;
        let (u, v) = cam.project_vehicle_point(&p).unwrap();
        assert!((u - 200.5).abs() < 1e-2 && (v - 50.5).abs() < 1e-2, "{u} {v}");
    }
}
