//! The car's world as the camera sees it: the ground plane textured from the
//! exact signed distance to the lane centre, looked up through a grid that
//! stores each cell's nearest centre-line segment.

use super::{cell_noise, floor_i32, haze, sky, turn, Haze, Kernels, RayPlanes, RgbImage};
use crate::camera::CameraConfig;
use crate::car::CarPose;
use crate::track::CarTrack;
use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};
use std::sync::Arc;

pub(super) const CELL_M: f32 = 0.5;
pub(super) const NONE: u32 = u32::MAX;
const FOG_M: f32 = 350.0;

/// A centre-line segment with what every ground pixel near it needs,
/// computed once: its start `a`, the vector to its end (`ab`, in the plane),
/// its squared length, its length (at least 1e-6) and the arc length where
/// it starts. `road_coords` reads these instead of the path's points and
/// gives the same numbers. Eight floats in this order (`repr(C)`), so the
/// eight-wide kernels load a lane's segment whole.
#[derive(Clone, Copy, Default)]
#[repr(C)]
pub(super) struct Segment {
    pub(super) ax: f32,
    pub(super) ay: f32,
    pub(super) abx: f32,
    pub(super) aby: f32,
    pub(super) len2: f32,
    pub(super) len: f32,
    pub(super) s0: f32,
    pad: f32,
}

const _: () = assert!(std::mem::size_of::<Segment>() == 8 * std::mem::size_of::<f32>());

/// The segments before and after segment `seg` of a closed line of `n`.
#[inline]
pub(super) fn neighbours(seg: u32, n: u32) -> (u32, u32) {
    (if seg == 0 { n - 1 } else { seg - 1 }, if seg + 1 == n { 0 } else { seg + 1 })
}

/// What each pixel sees while the car only turns about the vertical (every
/// ray keeps its height, and so does the camera): the distance `t` along
/// the ray to the ground (NaN for the sky), the haze there as the factor
/// that keeps a colour and the horizon's share added to each channel, and
/// the sky's colour.
#[derive(Clone, Default)]
pub(super) struct GroundView {
    pub(super) t: Vec<f32>,
    pub(super) keep: Vec<f32>,
    pub(super) add: [Vec<f32>; 3],
    pub(super) sky: Vec<[u8; 3]>,
}

impl GroundView {
    /// The view of rays `rays` (vehicle frame) from `height` above the road.
    fn new(rays: &[Vector3<f32>], height: f32) -> GroundView {
        let mut view = GroundView::default();
        for ray in rays {
            let (t, fog, sky) = if ray.z < -1e-4 {
                let t = -height / ray.z;
                (t, Haze::at(t / FOG_M), [0; 3])
            } else {
                (f32::NAN, Haze::at(0.0), sky(ray.z))
            };
            view.t.push(t);
            view.keep.push(fog.keep);
            for (plane, add) in view.add.iter_mut().zip(fog.add) {
                plane.push(add);
            }
            view.sky.push(sky);
        }
        view
    }

    /// Pixel `i`'s haze.
    #[inline]
    fn haze(&self, i: usize) -> Haze {
        Haze { keep: self.keep[i], add: [self.add[0][i], self.add[1][i], self.add[2][i]] }
    }
}

/// A renderer for one car track and one camera.
#[derive(Clone)]
pub struct CarScene {
    camera: CameraConfig,
    /// The camera's rays, vehicle frame.
    pub(super) planes: RayPlanes,
    /// The grid: its corner, columns and rows of `CELL_M`, and each cell's
    /// nearest segment (`NONE` far from the road).
    pub(super) origin: [f32; 2],
    pub(super) cols: usize,
    pub(super) rows: usize,
    pub(super) nearest: Vec<u32>,
    pub(super) segments: Vec<Segment>,
    pub(super) view: GroundView,
    pub(super) half_width: f32,
    kernels: Kernels,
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
        let n = cl.len();
        let step = cl.length() / n as f32;
        let segments = (0..n)
            .map(|i| {
                let (a, b) = (cl.points()[i], cl.points()[(i + 1) % n]);
                let ab = Vector2::new(b.x - a.x, b.y - a.y);
                let (len2, len) = (ab.norm_squared(), (b - a).norm().max(1e-6));
                Segment { ax: a.x, ay: a.y, abx: ab.x, aby: ab.y, len2, len, s0: i as f32 * step, pad: 0.0 }
            })
            .collect();
        let rays = camera.pixel_rays();
        let view = GroundView::new(&rays, camera.mount_position[2]);
        let half_width = track.width_m * 0.5;
        CarScene {
            planes: RayPlanes::of(&rays),
            camera,
            origin,
            cols,
            rows,
            nearest,
            segments,
            view,
            half_width,
            kernels: Kernels::detect(),
        }
    }

    /// The camera this scene renders for.
    pub fn camera(&self) -> &CameraConfig {
        &self.camera
    }

    /// The same scene drawn with `kernels` (the portable ones on any CPU;
    /// AVX2 ones where the CPU has them, else the portable ones).
    pub fn with_kernels(mut self, kernels: Kernels) -> CarScene {
        self.kernels = kernels;
        self
    }

    /// Signed lateral offset and arc length of a ground point, if it is near the road.
    #[inline]
    fn road_coords(&self, x: f32, y: f32) -> Option<(f32, f32)> {
        let ci = floor_i32((x - self.origin[0]) / CELL_M);
        let cj = floor_i32((y - self.origin[1]) / CELL_M);
        if ci < 0 || cj < 0 || ci as usize >= self.cols || cj as usize >= self.rows {
            return None;
        }
        let seg = self.nearest[cj as usize * self.cols + ci as usize];
        if seg == NONE {
            return None;
        }
        // A point is within half a cell diagonal (0.35 m) of its cell's centre, so
        // its nearest segment is the cell's or one of its two neighbours.
        let (prev, next) = neighbours(seg, self.segments.len() as u32);
        let (prev, seg, next) = (prev as usize, seg as usize, next as usize);
        // ClosedPath::project_on_segment, on the stored segment: (t, squared distance).
        let project = |i: usize| {
            let g = &self.segments[i];
            let (apx, apy) = (x - g.ax, y - g.ay);
            let t = if g.len2 > 0.0 { ((apx * g.abx + apy * g.aby) / g.len2).clamp(0.0, 1.0) } else { 0.0 };
            let (ex, ey) = (apx - g.abx * t, apy - g.aby * t);
            (t, ex * ex + ey * ey)
        };
        let ((t0, d0), (t1, d1), (t2, d2)) = (project(prev), project(seg), project(next));
        // The first strictly nearest of the three, as a loop from an infinite
        // best would pick it, without a branch the data decide.
        let first = d0 < f32::INFINITY;
        let (mut i, mut t, mut best) = (if first { prev } else { 0 }, if first { t0 } else { 0.0 }, if first { d0 } else { f32::INFINITY });
        let second = d1 < best;
        (i, t, best) = (if second { seg } else { i }, if second { t1 } else { t }, if second { d1 } else { best });
        let third = d2 < best;
        let (i, t) = (if third { next } else { i }, if third { t2 } else { t });
        // The offset from the nearest point, across the segment's direction.
        let g = &self.segments[i];
        let (rx, ry) = (x - (g.ax + g.abx * t), y - (g.ay + g.aby * t));
        let lateral = (g.abx * ry - g.aby * rx) / g.len;
        Some((lateral, g.s0 + t * g.len))
    }

    /// The ground's colour at (x, y), before the haze.
    #[inline]
    pub(super) fn ground_colour(&self, x: f32, y: f32) -> [u8; 3] {
        let half = self.half_width;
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
        let n = cell_noise(floor_i32(x), floor_i32(y));
        // Wrapping, as a release build always did: far off the track the
        // cell's index saturates, and a debug build would panic on the add.
        let fine = cell_noise(((x * 4.0) as i32).wrapping_add(7), ((y * 4.0) as i32).wrapping_sub(3));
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
        let m = rot.matrix();
        if (m[(2, 0)], m[(2, 1)], m[(2, 2)]) != (0.0, 0.0, 1.0) || origin.z.to_bits() != self.camera.mount_position[2].to_bits() {
            // A yaw that is not finite: no pixel's ray keeps its height, so
            // the view's constants do not hold.
            for (k, px) in band.chunks_exact_mut(3).enumerate() {
                let d = rot * self.planes.get(start + k);
                let c = if d.z < -1e-4 {
                    let t = -origin.z / d.z;
                    haze(self.ground_colour(origin.x + d.x * t, origin.y + d.y * t), t / FOG_M)
                } else {
                    sky(d.z)
                };
                px.copy_from_slice(&c);
            }
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if self.kernels.avx2_here() {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { super::avx2::car_ground(self, m, &origin, start, band) };
            return;
        }
        self.turned_pixels(m, &origin, start, 0..band.len() / 3, band);
    }

    /// The band's pixels `pixels` of a car that has only turned about the
    /// vertical (rotation `m`, camera at `origin`): where each ray meets the
    /// ground, its haze and the sky are the frame's constants, in `view`.
    pub(super) fn turned_pixels(
        &self,
        m: &Matrix3<f32>,
        origin: &Vector3<f32>,
        start: usize,
        pixels: std::ops::Range<usize>,
        band: &mut [u8],
    ) {
        for k in pixels {
            let (i, px) = (start + k, &mut band[k * 3..k * 3 + 3]);
            let t = self.view.t[i];
            if t.is_nan() {
                px.copy_from_slice(&self.view.sky[i]);
                continue;
            }
            let d = turn(m, &self.planes.get(i));
            px.copy_from_slice(&self.view.haze(i).apply(self.ground_colour(origin.x + d.x * t, origin.y + d.y * t)));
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
    fn a_car_far_off_the_track_renders_without_an_integer_overflow() {
        // The grass's fine noise took `(x * 4.0) as i32 + 7`: saturated there,
        // and a debug build panicked on the add.
        let scene = CarScene::new(straight_track(), CameraConfig::car()).with_kernels(Kernels::Portable);
        for (x, y) in [(3e9, -2e9), (-3e9, 2e9), (f32::MAX, f32::MIN)] {
            let img = scene.render(&CarPose { x, y, yaw: 0.3 });
            assert!(img.pixel(0, 0)[2] > 200, "sky on top at ({x}, {y})");
        }
    }

    #[test]
    fn rendering_is_deterministic() {
        let track = straight_track();
        let scene = CarScene::new(track, CameraConfig::car());
        let pose = CarPose { x: 120.0, y: 1.0, yaw: 0.1 };
        assert_eq!(scene.render(&pose), scene.render(&pose));
    }
}
