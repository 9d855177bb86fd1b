//! The UAV's world as the camera sees it: a checkered ground plane and sky,
//! then every gate box and cone ray-cast inside its own screen rectangle with a
//! depth buffer, so a frame costs pixels plus visible objects, not their product.
//! Cones are coloured by what they mark (blue left edge, yellow right edge,
//! orange scenery) with a contrasting band.

use super::{cell_noise, haze, sky, RgbImage};
use crate::camera::CameraConfig;
use crate::track::{ConeColour, UavTrack};
use crate::uav::UavPose;
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use std::sync::Arc;

const FOG_M: f32 = 250.0;
const VIEW_M: f32 = 160.0;
/// Course-marker cones: tall enough to be seen from racing height.
const CONE_HEIGHT_M: f32 = 1.0;
const CONE_RADIUS_M: f32 = 0.3;

#[derive(Clone)]
struct SceneBox {
    center: Vector3<f32>,
    /// World -> box rotation (the box's axes are its local x, y, z).
    inv_rot: Rotation3<f32>,
    half: Vector3<f32>,
    colour: [u8; 3],
}

/// A renderer for one UAV course and one camera.
#[derive(Clone)]
pub struct UavScene {
    camera: CameraConfig,
    rays: Vec<Vector3<f32>>,
    boxes: Vec<SceneBox>,
    cones: Vec<(Vector3<f32>, ConeColour)>,
}

/// Body and band colour of a cone.
fn cone_colours(c: ConeColour) -> ([u8; 3], [u8; 3]) {
    match c {
        ConeColour::Blue => ([30, 80, 220], [245, 245, 245]),
        ConeColour::Yellow => ([240, 205, 20], [30, 30, 30]),
        ConeColour::Orange => ([250, 100, 20], [245, 245, 245]),
    }
}

fn attitude(pose: &UavPose) -> Rotation3<f32> {
    let o = pose.orientation;
    UnitQuaternion::from_euler_angles(o.roll, o.pitch, o.yaw).to_rotation_matrix()
}

impl UavScene {
    /// Collects the course's boxes and cones and the camera's rays.
    pub fn new(track: Arc<UavTrack>, camera: CameraConfig) -> UavScene {
        let mut boxes = Vec::new();
        for g in &track.gates {
            let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), g.yaw_deg.to_radians());
            let parts = crate::uav::gate_boxes(g.width_m, g.height_m, g.position[2]);
            for (k, (offset, half)) in parts.iter().enumerate() {
                let colour = if k < 4 { [255, 110, 20] } else { [150, 150, 155] };
                boxes.push(SceneBox {
                    center: g.center() + rot * Vector3::from(*offset),
                    inv_rot: rot.inverse(),
                    half: Vector3::from(*half),
                    colour,
                });
            }
        }
        let cones = track.cones.iter().map(|c| (Vector3::new(c.position[0], c.position[1], 0.0), c.colour)).collect();
        UavScene { rays: camera.pixel_rays(), camera, boxes, cones }
    }

    /// The camera this scene renders for.
    pub fn camera(&self) -> &CameraConfig {
        &self.camera
    }

    /// Renders the view from a UAV at `pose`.
    pub fn render(&self, pose: &UavPose) -> RgbImage {
        let mut img = RgbImage::new(self.camera.width, self.camera.height);
        self.render_into(pose, &mut img);
        img
    }

    /// Renders into an existing image of the camera's size.
    pub fn render_into(&self, pose: &UavPose, img: &mut RgbImage) {
        self.render_rows(pose, 0, &mut img.data);
    }

    /// Renders rows `first_row..` into `band` (whole rows of rgb8): every
    /// pixel is computed as for the whole image, so bands rendered apart
    /// make the same image.
    pub(crate) fn render_rows(&self, pose: &UavPose, first_row: usize, band: &mut [u8]) {
        let rot = attitude(pose);
        let origin = Vector3::from(pose.position) + rot * Vector3::from(self.camera.mount_position);
        let w = self.camera.width as usize;
        let (start, len) = (first_row * w, band.len() / 3);
        let rows = first_row..first_row + len / w.max(1);
        let mut depth = vec![f32::INFINITY; len];
        let mut set = |i: usize, c: [u8; 3]| band[(i - start) * 3..(i - start) * 3 + 3].copy_from_slice(&c);
        for (k, ray) in self.rays[start..start + len].iter().enumerate() {
            let d = rot * ray;
            let c = if d.z < -1e-4 && origin.z > 0.0 {
                let t = -origin.z / d.z;
                depth[k] = t;
                let x = origin.x + d.x * t;
                let y = origin.y + d.y * t;
                let checker = ((x / 4.0).floor() as i32 + (y / 4.0).floor() as i32) & 1;
                let n = cell_noise(x.floor() as i32, y.floor() as i32);
                let c = if checker == 0 { [70, 140, 60] } else { [58, 122, 50] };
                let c = [c[0] + (8.0 * n) as u8, c[1] + (10.0 * n) as u8, c[2] + (6.0 * n) as u8];
                haze(c, t / FOG_M)
            } else {
                sky(d.z)
            };
            set(start + k, c);
        }
        let world_to_cam = rot.inverse();
        let sun = Vector3::new(0.4, 0.3, 0.87).normalize();
        for b in &self.boxes {
            let Some(rect) = self.screen_rect(&origin, &world_to_cam, &b.center, b.half.norm()) else { continue };
            let o_local = b.inv_rot * (origin - b.center);
            for v in rect.1.max(rows.start)..rect.3.min(rows.end) {
                for u in rect.0..rect.2 {
                    let i = v * w + u;
                    let d_local = b.inv_rot * (rot * self.rays[i]);
                    if let Some((t, axis)) = ray_box(&o_local, &d_local, &b.half) {
                        if t < depth[i - start] {
                            depth[i - start] = t;
                            let mut n = Vector3::zeros();
                            n[axis] = -d_local[axis].signum();
                            let lit = 0.7 + 0.3 * (b.inv_rot.inverse() * n).dot(&sun).abs();
                            let c = [(b.colour[0] as f32 * lit) as u8, (b.colour[1] as f32 * lit) as u8, (b.colour[2] as f32 * lit) as u8];
                            set(i, haze(c, t / FOG_M));
                        }
                    }
                }
            }
        }
        for (c, colour) in &self.cones {
            let (body, band_colour) = cone_colours(*colour);
            let centre = c + Vector3::new(0.0, 0.0, CONE_HEIGHT_M * 0.5);
            let Some(rect) = self.screen_rect(&origin, &world_to_cam, &centre, CONE_HEIGHT_M) else { continue };
            for v in rect.1.max(rows.start)..rect.3.min(rows.end) {
                for u in rect.0..rect.2 {
                    let i = v * w + u;
                    let d = rot * self.rays[i];
                    if let Some((t, z)) = ray_cone(&(origin - c), &d) {
                        if t < depth[i - start] {
                            depth[i - start] = t;
                            let stripe = z > 0.45 * CONE_HEIGHT_M && z < 0.65 * CONE_HEIGHT_M;
                            let col = if stripe { band_colour } else { body };
                            set(i, haze(col, t / FOG_M));
                        }
                    }
                }
            }
        }
    }

    /// Pixel rectangle [u0, v0, u1, v1) covering a sphere of `radius` at `center`.
    fn screen_rect(
        &self,
        origin: &Vector3<f32>,
        world_to_cam: &Rotation3<f32>,
        center: &Vector3<f32>,
        radius: f32,
    ) -> Option<(usize, usize, usize, usize)> {
        let rel = center - origin;
        let dist = rel.norm();
        if dist > VIEW_M {
            return None;
        }
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        if dist <= radius * 1.05 {
            return Some((0, 0, w, h));
        }
        let local = world_to_cam * rel - Vector3::from(self.camera.mount_position);
        let cam = self.camera.mount_rotation().inverse() * local;
        if cam.x < -radius {
            return None;
        }
        if cam.x <= radius {
            return Some((0, 0, w, h));
        }
        // Bound the sphere's projection by its angular radius.
        let ang = (radius / dist).asin() * 1.1;
        let fwd = cam.x;
        let (uc, vc) = (self.camera.cx - self.camera.fx * cam.y / fwd, self.camera.cy - self.camera.fy * cam.z / fwd);
        let lat = (cam.y * cam.y + cam.z * cam.z).sqrt();
        let theta = lat.atan2(fwd);
        let spread = ((theta + ang).min(1.5).tan() - (theta - ang).max(-1.5).tan()).abs().max(2.0 * ang.tan());
        let du = self.camera.fx * spread;
        let dv = self.camera.fy * spread;
        let u0 = (uc - du).floor().max(0.0) as usize;
        let v0 = (vc - dv).floor().max(0.0) as usize;
        let u1 = ((uc + du).ceil().max(0.0) as usize).min(w);
        let v1 = ((vc + dv).ceil().max(0.0) as usize).min(h);
        (u0 < u1 && v0 < v1).then_some((u0, v0, u1, v1))
    }
}

/// Slab test of a ray against an axis-aligned box at the origin: (distance, axis hit).
fn ray_box(o: &Vector3<f32>, d: &Vector3<f32>, half: &Vector3<f32>) -> Option<(f32, usize)> {
    let mut t_near = f32::NEG_INFINITY;
    let mut t_far = f32::INFINITY;
    let mut axis = 0;
    for k in 0..3 {
        if d[k].abs() < 1e-9 {
            if o[k].abs() > half[k] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[k];
        let (mut t0, mut t1) = ((-half[k] - o[k]) * inv, (half[k] - o[k]) * inv);
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if t0 > t_near {
            t_near = t0;
            axis = k;
        }
        t_far = t_far.min(t1);
        if t_near > t_far {
            return None;
        }
    }
    (t_near > 0.0).then_some((t_near, axis))
}

/// A ray against an upright cone standing at the origin: (distance, height of the hit).
fn ray_cone(o: &Vector3<f32>, d: &Vector3<f32>) -> Option<(f32, f32)> {
    let k = CONE_RADIUS_M / CONE_HEIGHT_M;
    let k2 = k * k;
    // x^2 + y^2 = k^2 (H - z)^2
    let oz = CONE_HEIGHT_M - o.z;
    let a = d.x * d.x + d.y * d.y - k2 * d.z * d.z;
    let b = 2.0 * (o.x * d.x + o.y * d.y + k2 * oz * d.z);
    let c = o.x * o.x + o.y * o.y - k2 * oz * oz;
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 || a.abs() < 1e-9 {
        return None;
    }
    let sq = disc.sqrt();
    let mut ts = [(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)];
    ts.sort_by(f32::total_cmp);
    ts.into_iter().filter(|t| *t > 0.0).find_map(|t| {
        let z = o.z + d.z * t;
        (0.0..=CONE_HEIGHT_M).contains(&z).then_some((t, z))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::Gate;
    use oil_core::Orientation;

    fn one_gate_ahead() -> Arc<UavTrack> {
        let gates = vec![
            Gate { position: [20.0, 0.0, 3.0], yaw_deg: 0.0, width_m: 2.5, height_m: 2.5 },
            Gate { position: [60.0, 40.0, 3.0], yaw_deg: 90.0, width_m: 2.5, height_m: 2.5 },
            Gate { position: [20.0, 80.0, 3.0], yaw_deg: 180.0, width_m: 2.5, height_m: 2.5 },
            Gate { position: [-20.0, 40.0, 3.0], yaw_deg: 270.0, width_m: 2.5, height_m: 2.5 },
        ];
        Arc::new(UavTrack::new("t".into(), 0, gates, vec![crate::track::Cone { position: [10.0, 3.0], colour: ConeColour::Orange }]))
    }

    #[test]
    fn gate_ahead_is_centred_and_orange() {
        let cam = CameraConfig { mount_pitch_deg: 0.0, mount_position: [0.0; 3], ..CameraConfig::uav() };
        let scene = UavScene::new(one_gate_ahead(), cam);
        let pose = UavPose { position: [0.0, 0.0, 3.0], orientation: Orientation::default() };
        let img = scene.render(&pose);
        let (w, h) = (img.width, img.height);
        let orange = |p: [u8; 3]| p[0] > 150 && p[1] < 120 && p[2] < 60;
        let cols: Vec<u32> = (0..w).filter(|u| orange(img.pixel(*u, h / 2))).collect();
        assert!(!cols.is_empty());
        let mid = (cols[0] + cols[cols.len() - 1]) as f32 / 2.0;
        assert!((mid - (w as f32 / 2.0 - 0.5)).abs() <= 1.0, "posts centred at {mid}");
        // Through the opening we see the scene behind, not the frame.
        assert!(!orange(img.pixel(w / 2, h / 2)));
        assert_eq!(scene.render(&pose), img);
    }

    #[test]
    fn course_cones_show_blue_on_the_left_and_yellow_on_the_right() {
        let gates = one_gate_ahead().gates.clone();
        let cones = vec![
            crate::track::Cone { position: [15.0, 3.5], colour: ConeColour::Blue },
            crate::track::Cone { position: [15.0, -3.5], colour: ConeColour::Yellow },
        ];
        let scene = UavScene::new(Arc::new(UavTrack::new("t".into(), 0, gates, cones)), CameraConfig::uav());
        let img = scene.render(&UavPose { position: [0.0, 0.0, 3.0], orientation: Orientation::default() });
        let columns = |want: [u8; 3]| -> Vec<u32> {
            let mut us = Vec::new();
            for v in 0..img.height {
                for u in 0..img.width {
                    let p = img.pixel(u, v);
                    if (0..3).all(|k| (p[k] as i32 - want[k] as i32).abs() < 60) {
                        us.push(u);
                    }
                }
            }
            us
        };
        let (blue, yellow) = (columns(cone_colours(ConeColour::Blue).0), columns(cone_colours(ConeColour::Yellow).0));
        assert!(blue.len() >= 10 && yellow.len() >= 10, "{} blue and {} yellow pixels", blue.len(), yellow.len());
        let half = img.width / 2;
        assert!(blue.iter().all(|u| *u < half), "blue cone left of the centre: {blue:?}");
        assert!(yellow.iter().all(|u| *u >= half), "yellow cone right of the centre: {yellow:?}");
    }

    #[test]
    fn ray_primitives() {
        let hit = ray_box(&Vector3::new(-5.0, 0.0, 0.0), &Vector3::new(1.0, 0.0, 0.0), &Vector3::new(1.0, 1.0, 1.0));
        assert_eq!(hit, Some((4.0, 0)));
        assert!(ray_box(&Vector3::new(-5.0, 3.0, 0.0), &Vector3::new(1.0, 0.0, 0.0), &Vector3::new(1.0, 1.0, 1.0)).is_none());
        let (t, z) = ray_cone(&Vector3::new(-5.0, 0.0, 0.2), &Vector3::new(1.0, 0.0, 0.0)).unwrap();
        let r = CONE_RADIUS_M * (1.0 - 0.2 / CONE_HEIGHT_M);
        assert!((t - (5.0 - r)).abs() < 1e-4 && (z - 0.2).abs() < 1e-5);
    }
}
