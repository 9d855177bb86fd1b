//! The car's world as the camera sees it: the ground plane textured from the
//! exact signed distance to the lane centre, looked up through a grid that
//! stores each cell's nearest centre-line segment.

use super::{cell_noise, haze, sky, RgbImage};
use crate::camera::CameraConfig;
use crate::car::CarPose;
use crate::track::CarTrack;
use nalgebra::{Rotation3, Vector3};
use std::sync::Arc;

const CELL_M: f32 = 0.5;
const NONE: u32 = u32::MAX;
const FOG_M: f32 = 350.0;

/// A renderer for one car track and one camera.
#[derive(Clone)]
pub struct CarScene {
    track: Arc<CarTrack>,
    camera: CameraConfig,
    rays: Vec<Vector3<f32>>,
    origin: [f32; 2],
    cols: usize,
    rows: usize,
    nearest: Vec<u32>,
}

impl CarScene {
    /// Precomputes the segment grid and the camera's rays.
    pub fn new(track: Arc<CarTrack>, camera: CameraConfig) -> CarScene {
        let cl = track.centerline();
        let reach = track.width_m * 0.5 + 3.0;
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        for p in cl.points() {
            lo = [lo[0].min(p.x), lo[1].min(p.y)];
            hi = [hi[0].max(p.x), hi[1].max(p.y)];
        }
        let origin = [lo[0] - reach - 2.0, lo[1] - reach - 2.0];
        let cols = ((hi[0] - origin[0] + reach + 2.0) / CELL_M).ceil() as usize + 1;
        let rows = ((hi[1] - origin[1] + reach + 2.0) / CELL_M).ceil() as usize + 1;
        let mut nearest = vec![NONE; cols * rows];
        let mut dist = vec![f32::INFINITY; cols * rows];
        let r_cells = (reach / CELL_M).ceil() as i64 + 1;
        for i in 0..cl.len() {
            let p = cl.points()[i];
            let ci = ((p.x - origin[0]) / CELL_M) as i64;
            let cj = ((p.y - origin[1]) / CELL_M) as i64;
            for dj in -r_cells..=r_cells {
                for di in -r_cells..=r_cells {
                    let (x, y) = (ci + di, cj + dj);
                    if x < 0 || y < 0 || x as usize >= cols || y as usize >= rows {
                        continue;
                    }
                    let centre = Vector3::new(origin[0] + (x as f32 + 0.5) * CELL_M, origin[1] + (y as f32 + 0.5) * CELL_M, 0.0);
                    let (_, d2) = cl.project_on_segment(i, &centre);
                    let k = y as usize * cols + x as usize;
                    if d2 < dist[k] && d2 < reach * reach {
                        dist[k] = d2;
                        nearest[k] = i as u32;
                    }
                }
            }
        }
        let rays = camera.pixel_rays();
        CarScene { track, camera, rays, origin, cols, rows, nearest }
    }

    /// The camera this scene renders for.
    pub fn camera(&self) -> &CameraConfig {
        &self.camera
    }

    /// Signed lateral offset and arc length of a ground point, if it is near the road.
    fn road_coords(&self, x: f32, y: f32) -> Option<(f32, f32)> {
        let ci = ((x - self.origin[0]) / CELL_M).floor();
        let cj = ((y - self.origin[1]) / CELL_M).floor();
        if ci < 0.0 || cj < 0.0 || ci as usize >= self.cols || cj as usize >= self.rows {
            return None;
        }
        let seg = self.nearest[cj as usize * self.cols + ci as usize];
        if seg == NONE {
            return None;
        }
        let cl = self.track.centerline();
        let n = cl.len();
        let p = Vector3::new(x, y, 0.0);
        let mut best = (0usize, 0.0f32, f32::INFINITY);
        // A point is within half a cell diagonal (0.35 m) of its cell's centre, so
        // its nearest segment is the cell's or one of its two neighbours.
        for k in 0..3 {
            let i = (seg as usize + n + k - 1) % n;
            let (t, d2) = cl.project_on_segment(i, &p);
            if d2 < best.2 {
                best = (i, t, d2);
            }
        }
        let (i, t, _) = best;
        let a = cl.points()[i];
        let b = cl.points()[(i + 1) % n];
        let dir = b - a;
        let len = dir.norm().max(1e-6);
        let rel = p - (a + dir * t);
        let lateral = (dir.x * rel.y - dir.y * rel.x) / len;
        let s = i as f32 * (cl.length() / n as f32) + t * len;
        Some((lateral, s))
    }

    fn ground_colour(&self, x: f32, y: f32) -> [u8; 3] {
        let half = self.track.width_m * 0.5;
        if let Some((e, s)) = self.road_coords(x, y) {
            let a = e.abs();
            if a <= half {
                if a >= half - 0.45 && a <= half - 0.2 {
                    return [235, 235, 235];
                }
                if a <= 0.12 && s.rem_euclid(9.0) < 4.5 {
                    return [235, 205, 50];
                }
                let n = (cell_noise((x * 3.0) as i32, (y * 3.0) as i32) * 14.0) as u8;
                return [84 + n, 86 + n, 90 + n];
            }
            if a <= half + 0.8 {
                return if s.rem_euclid(2.0) < 1.0 { [200, 30, 30] } else { [240, 240, 240] };
            }
        }
        let n = cell_noise(x.floor() as i32, y.floor() as i32);
        let fine = cell_noise((x * 4.0) as i32 + 7, (y * 4.0) as i32 - 3);
        [(52.0 + 18.0 * n) as u8, (118.0 + 30.0 * n + 10.0 * fine) as u8, (44.0 + 10.0 * fine) as u8]
    }

    /// Renders the view from a car at `pose`.
    pub fn render(&self, pose: &CarPose) -> RgbImage {
        let mut img = RgbImage::new(self.camera.width, self.camera.height);
        self.render_into(pose, &mut img);
        img
    }

    /// Renders into an existing image of the camera's size (no allocation).
    pub fn render_into(&self, pose: &CarPose, img: &mut RgbImage) {
        self.render_rows(pose, 0, &mut img.data);
    }

    /// Renders rows `first_row..` into `band` (whole rows of rgb8): every
    /// pixel is computed as for the whole image, so bands rendered apart
    /// make the same image.
    pub(crate) fn render_rows(&self, pose: &CarPose, first_row: usize, band: &mut [u8]) {
        let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), pose.yaw);
        let origin = Vector3::new(pose.x, pose.y, 0.0) + rot * Vector3::from(self.camera.mount_position);
        let start = first_row * self.camera.width as usize;
        for (px, ray) in band.chunks_exact_mut(3).zip(&self.rays[start..]) {
            let d = rot * ray;
            let c = if d.z < -1e-4 {
                let t = -origin.z / d.z;
                let x = origin.x + d.x * t;
                let y = origin.y + d.y * t;
                haze(self.ground_colour(x, y), t / FOG_M)
            } else {
                sky(d.z)
            };
            px.copy_from_slice(&c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn straight_track() -> Arc<CarTrack> {
        // A long rounded rectangle whose bottom edge runs along +x.
        Arc::new(CarTrack::new(
            "rect".into(),
            0,
            10.0,
            50.0,
            vec![[0.0, 0.0], [200.0, 0.0], [400.0, 0.0], [400.0, 200.0], [200.0, 200.0], [0.0, 200.0]],
        ))
    }

    #[test]
    fn centre_line_is_on_the_centre_column_and_road_is_symmetric() {
        let track = straight_track();
        let scene = CarScene::new(track.clone(), CameraConfig::car());
        let s = 200.0;
        let p = track.centerline().point_at(s);
        let pose = CarPose { x: p.x, y: p.y, yaw: track.centerline().heading_at(s) };
        let img = scene.render(&pose);
        let w = img.width;
        // Bottom rows see the road; both halves mirror each other around the centre.
        let cam = scene.camera();
        let (_, v) = cam.project_vehicle_point(&Vector3::new(12.0, 0.0, 0.0)).unwrap();
        let v = v as u32;
        let mut asym = 0u32;
        for u in 0..w / 2 {
            let (l, r) = (img.pixel(u, v), img.pixel(w - 1 - u, v));
            asym += (0..3).map(|k| (l[k] as i32 - r[k] as i32).unsigned_abs()).sum::<u32>();
        }
        assert!(asym < 40 * w, "asymmetry {asym}");
        // The road edge lines are white, left and right of the centre.
        let row: Vec<[u8; 3]> = (0..w).map(|u| img.pixel(u, v)).collect();
        let whites: Vec<u32> = (0..w).filter(|u| row[*u as usize].iter().all(|c| *c > 215)).collect();
        assert!(whites.iter().any(|u| *u < w / 2) && whites.iter().any(|u| *u >= w / 2), "{whites:?}");
        // Sky on top.
        assert!(img.pixel(0, 0)[2] > 200);
    }

    #[test]
    fn rendering_is_deterministic() {
        let track = straight_track();
        let scene = CarScene::new(track, CameraConfig::car());
        let pose = CarPose { x: 120.0, y: 1.0, yaw: 0.1 };
        assert_eq!(scene.render(&pose), scene.render(&pose));
    }
}
