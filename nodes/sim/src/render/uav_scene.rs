//! The UAV's world as the camera sees it: a checkered ground plane and sky,
//! then every gate box and cone ray-cast inside its own screen rectangle with a
//! depth buffer, so a frame costs pixels plus visible objects, not their product.
//! Cones are coloured by what they mark (blue left edge, yellow right edge,
//! orange scenery) with a contrasting band.

use super::{cell_noise, floor_i32, haze, sky, turn, Kernels, RayPlanes, RgbImage};
use crate::camera::CameraConfig;
use crate::track::{ConeColour, UavTrack};
use crate::uav::UavPose;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use std::sync::Arc;

pub(super) const FOG_M: f32 = 250.0;
/// The ground's two checker colours.
pub(super) const GROUND: [[u8; 3]; 2] = [[70, 140, 60], [58, 122, 50]];
const VIEW_M: f32 = 160.0;
/// Course-marker cones: tall enough to be seen from racing height.
pub(super) const CONE_HEIGHT_M: f32 = 1.0;
pub(super) const CONE_RADIUS_M: f32 = 0.3;

thread_local! {
    /// Each thread's depth buffer and world rays, kept from frame to frame.
    static SCRATCH: std::cell::RefCell<(Vec<f32>, RayPlanes)> = std::cell::RefCell::default();
}

/// One part of a gate: a bar or its pole.
#[derive(Clone)]
pub(super) struct SceneBox {
    center: Vector3<f32>,
    pub(super) half: Vector3<f32>,
    /// The part's colour lit from a face whose outward normal is +axis
    /// (`[axis][0]`) or -axis (`[axis][1]`).
    pub(super) lit: [[[u8; 3]; 2]; 3],
}

/// A gate's parts, which share its rotation: a pixel's ray is turned into
/// the gate's frame once for all of them.
#[derive(Clone)]
struct SceneGate {
    /// World -> gate rotation (the parts' axes are its local x, y, z).
    inv_rot: Rotation3<f32>,
    parts: Vec<SceneBox>,
}

/// A renderer for one UAV course and one camera.
#[derive(Clone)]
pub struct UavScene {
    camera: CameraConfig,
    rays: RayPlanes,
    gates: Vec<SceneGate>,
    cones: Vec<(Vector3<f32>, ConeColour)>,
    kernels: Kernels,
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
        let sun = Vector3::new(0.4, 0.3, 0.87).normalize();
        let mut gates = Vec::with_capacity(track.gates.len());
        for g in &track.gates {
            let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), g.yaw_deg.to_radians());
            let inv_rot = rot.inverse();
            let parts = crate::uav::gate_boxes(g.width_m, g.height_m, g.position[2]);
            let parts = parts
                .iter()
                .enumerate()
                .map(|(k, (offset, half))| {
                    let colour: [u8; 3] = if k < 4 { [255, 110, 20] } else { [150, 150, 155] };
                    let lit = std::array::from_fn(|axis| {
                        [1.0f32, -1.0].map(|sign| {
                            let mut n = Vector3::zeros();
                            n[axis] = sign;
                            let lit = 0.7 + 0.3 * (rot * n).dot(&sun).abs();
                            colour.map(|c| (c as f32 * lit) as u8)
                        })
                    });
                    SceneBox { center: g.center() + rot * Vector3::from(*offset), half: Vector3::from(*half), lit }
                })
                .collect();
            gates.push(SceneGate { inv_rot, parts });
        }
        let cones = track.cones.iter().map(|c| (Vector3::new(c.position[0], c.position[1], 0.0), c.colour)).collect();
        UavScene { rays: RayPlanes::of(&camera.pixel_rays()), camera, gates, cones, kernels: Kernels::detect() }
    }

    /// The camera this scene renders for.
    pub fn camera(&self) -> &CameraConfig {
        &self.camera
    }

    /// The same scene drawn with `kernels` (the portable ones on any CPU;
    /// AVX2 ones where the CPU has them, else the portable ones).
    pub fn with_kernels(mut self, kernels: Kernels) -> UavScene {
        self.kernels = kernels;
        self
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
        self.draw_band(&self.frame(pose), first_row, band);
    }

    /// What a frame from `pose` needs before any pixel: the camera, and the
    /// gates' parts and the cones in view with the pixels they may cover
    /// (once a frame, however many bands draw it).
    pub(crate) fn frame(&self, pose: &UavPose) -> UavFrame<'_> {
        let rot = attitude(pose);
        let origin = Vector3::from(pose.position) + rot * Vector3::from(self.camera.mount_position);
        let world_to_cam = rot.inverse();
        let mut gates = Vec::new();
        for g in &self.gates {
            let mut parts = Vec::new();
            let box_to_world = g.inv_rot.inverse();
            for b in &g.parts {
                let corners = CORNERS.map(|s| b.center + box_to_world * b.half.component_mul(&Vector3::from(s)));
                if let Some(rect) = self.object_rect(&origin, &world_to_cam, &b.center, b.half.norm(), &corners) {
                    parts.push(PartInView {
                        part: b,
                        rect,
                        origin: g.inv_rot * (origin - b.center),
                        hidden: hidden_beyond(&origin, &b.center, b.half.norm()),
                    });
                }
            }
            if let Some(all) = parts.iter().map(|p| p.rect).reduce(|a, b| (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3))) {
                gates.push((g, parts, all));
            }
        }
        let mut cones = Vec::new();
        for (c, colour) in &self.cones {
            let (body, stripe) = cone_colours(*colour);
            let centre = c + Vector3::new(0.0, 0.0, CONE_HEIGHT_M * 0.5);
            let corners = CORNERS.map(|s| c + Vector3::new(s[0] * CONE_RADIUS_M, s[1] * CONE_RADIUS_M, (s[2] + 1.0) * 0.5 * CONE_HEIGHT_M));
            if let Some(rect) = self.object_rect(&origin, &world_to_cam, &centre, CONE_HEIGHT_M, &corners) {
                cones.push((ConeInView { origin: origin - c, hidden: hidden_beyond(&origin, &centre, CONE_HEIGHT_M), body, stripe }, rect));
            }
        }
        UavFrame { rot, origin, gates, cones }
    }

    /// Draws rows `first_row..` of `frame` into `band` (whole rows of
    /// rgb8), with the thread's buffers: the depth of every pixel, and its
    /// ray in the world, for the ground and then each object.
    pub(crate) fn draw_band(&self, frame: &UavFrame, first_row: usize, band: &mut [u8]) {
        let w = self.camera.width as usize;
        let (start, len) = (first_row * w, band.len() / 3);
        let rows = first_row..first_row + len / w.max(1);
        SCRATCH.with_borrow_mut(|(depth, dirs)| {
            depth.resize(len, 0.0);
            dirs.resize(len);
            let mut px = Pixels { w, start, band, depth, dirs };
            ground_pass(self.kernels, frame.rot.matrix(), &frame.origin, &self.rays, &mut px);
            for (g, parts, all) in &frame.gates {
                for v in all.1.max(rows.start)..all.3.min(rows.end) {
                    gate_row(self.kernels, g.inv_rot.matrix(), parts, v, all.0..all.2, &mut px);
                }
            }
            for (cone, rect) in &frame.cones {
                for v in rect.1.max(rows.start)..rect.3.min(rows.end) {
                    cone_row(self.kernels, cone, v, rect.0..rect.2, &mut px);
                }
            }
        });
    }

    /// The pixels whose rays can meet an object inside a sphere of `radius`
    /// at `center` with these bounding-box `corners`: the sphere's rectangle,
    /// cut to the corners' where they are all in front of the camera.
    fn object_rect(
        &self,
        origin: &Vector3<f32>,
        world_to_cam: &Rotation3<f32>,
        center: &Vector3<f32>,
        radius: f32,
        corners: &[Vector3<f32>; 8],
    ) -> Option<Rect> {
        let rect = self.screen_rect(origin, world_to_cam, center, radius)?;
        match self.corners_rect(origin, world_to_cam, corners) {
            Some(tight) => intersect(rect, tight),
            None => Some(rect),
        }
    }

    /// Pixel rectangle [u0, v0, u1, v1) covering a sphere of `radius` at `center`.
    fn screen_rect(&self, origin: &Vector3<f32>, world_to_cam: &Rotation3<f32>, center: &Vector3<f32>, radius: f32) -> Option<Rect> {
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

    /// Pixel rectangle [u0, v0, u1, v1) of every pixel whose ray can meet a
    /// convex object with these `corners`: their projections' bounds and two
    /// pixels more on each side (the rays go through pixel centres; the margin
    /// covers rounding). None when a corner is not well in front of the
    /// camera, where the bounds of the projections do not bound the object.
    fn corners_rect(&self, origin: &Vector3<f32>, world_to_cam: &Rotation3<f32>, corners: &[Vector3<f32>; 8]) -> Option<Rect> {
        let mount = self.camera.mount_rotation().inverse();
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        for p in corners {
            let cam = mount * (world_to_cam * (p - origin));
            if cam.x.is_nan() || cam.x <= 0.05 {
                return None;
            }
            let (u, v) = (self.camera.cx - self.camera.fx * cam.y / cam.x, self.camera.cy - self.camera.fy * cam.z / cam.x);
            lo = [lo[0].min(u), lo[1].min(v)];
            hi = [hi[0].max(u), hi[1].max(v)];
        }
        let (w, h) = (self.camera.width as f32, self.camera.height as f32);
        let u0 = (lo[0].floor() - 2.0).clamp(0.0, w) as usize;
        let v0 = (lo[1].floor() - 2.0).clamp(0.0, h) as usize;
        let u1 = (hi[0].ceil() + 2.0).clamp(0.0, w) as usize;
        let v1 = (hi[1].ceil() + 2.0).clamp(0.0, h) as usize;
        Some((u0, v0, u1, v1))
    }
}

/// The sky, or the checkered ground where a ray meets it, for every pixel
/// of a band: its colour, its depth (infinite for the sky) and its ray in the
/// world (`dirs`, three planes), from the camera rays `rays` turned by `m`.
/// `Kernels::Avx2` does eight pixels at a time with the same operations on
/// each, so it draws the same image.
fn ground_pass(kernels: Kernels, m: &Matrix3<f32>, origin: &Vector3<f32>, rays: &RayPlanes, px: &mut Pixels) {
    #[cfg(target_arch = "x86_64")]
    if kernels.avx2_here() {
        // SAFETY: the CPU has AVX2 (checked just above).
        unsafe { super::avx2::uav_ground(m, origin, rays, px) };
        return;
    }
    let _ = kernels;
    ground_pixels(m, origin, rays, 0..px.depth.len(), px);
}

/// [`ground_pass`] one pixel at a time, on the band's pixels `pixels`.
pub(super) fn ground_pixels(m: &Matrix3<f32>, origin: &Vector3<f32>, rays: &RayPlanes, pixels: std::ops::Range<usize>, px: &mut Pixels) {
    let Pixels { start, band, depth, dirs, .. } = px;
    for k in pixels {
        let d = turn(m, &rays.get(*start + k));
        dirs.set(k, &d);
        let c = if d.z < -1e-4 && origin.z > 0.0 {
            let t = -origin.z / d.z;
            depth[k] = t;
            let x = origin.x + d.x * t;
            let y = origin.y + d.y * t;
            let checker = (floor_i32(x / 4.0).wrapping_add(floor_i32(y / 4.0))) & 1;
            let n = cell_noise(floor_i32(x), floor_i32(y));
            let c = if checker == 0 { GROUND[0] } else { GROUND[1] };
            let c = [c[0] + (8.0 * n) as u8, c[1] + (10.0 * n) as u8, c[2] + (6.0 * n) as u8];
            haze(c, t / FOG_M)
        } else {
            depth[k] = f32::INFINITY;
            sky(d.z)
        };
        band[k * 3..k * 3 + 3].copy_from_slice(&c);
    }
}

/// Pixel rectangle [u0, v0, u1, v1).
type Rect = (usize, usize, usize, usize);

/// A frame of a UAV scene, ready to draw in bands ([`UavScene::frame`]).
pub(crate) struct UavFrame<'a> {
    rot: Rotation3<f32>,
    origin: Vector3<f32>,
    gates: Vec<(&'a SceneGate, Vec<PartInView<'a>>, Rect)>,
    cones: Vec<(ConeInView, Rect)>,
}

/// A band's pixels as the object passes draw on them: colours, depths and
/// world rays, indexed by pixel within the band (`v * w + u - start`).
pub(super) struct Pixels<'a> {
    pub(super) w: usize,
    pub(super) start: usize,
    pub(super) band: &'a mut [u8],
    pub(super) depth: &'a mut [f32],
    pub(super) dirs: &'a mut RayPlanes,
}

impl Pixels<'_> {
    /// Draws `colour` at band pixel `k`, at depth `t`, hazed for its distance.
    #[inline]
    pub(super) fn draw(&mut self, k: usize, t: f32, colour: [u8; 3]) {
        self.depth[k] = t;
        self.band[k * 3..k * 3 + 3].copy_from_slice(&haze(colour, t / FOG_M));
    }
}

/// A gate's part in this frame: its pixels, the camera in its frame, and
/// the depth beyond which nothing of it can be seen.
pub(super) struct PartInView<'a> {
    pub(super) part: &'a SceneBox,
    pub(super) rect: Rect,
    pub(super) origin: Vector3<f32>,
    pub(super) hidden: f32,
}

/// A cone in this frame: the camera from its base, the depth beyond which
/// nothing of it can be seen, its colours.
pub(super) struct ConeInView {
    pub(super) origin: Vector3<f32>,
    pub(super) hidden: f32,
    pub(super) body: [u8; 3],
    pub(super) stripe: [u8; 3],
}

/// One row's pixels `us` of a gate's `parts` (in order: a pixel's ray is
/// tested against each part whose rectangle holds it, nearer hits drawn over
/// farther ones); `m` turns world rays into the gate's frame.
fn gate_row(kernels: Kernels, m: &Matrix3<f32>, parts: &[PartInView], v: usize, us: std::ops::Range<usize>, px: &mut Pixels) {
    #[cfg(target_arch = "x86_64")]
    if kernels.avx2_here() {
        // SAFETY: the CPU has AVX2 (checked just above).
        unsafe { super::avx2::gate_row(m, parts, v, us, px) };
        return;
    }
    let _ = kernels;
    gate_pixels(m, parts, v, us, px);
}

/// [`gate_row`] one pixel at a time.
pub(super) fn gate_pixels(m: &Matrix3<f32>, parts: &[PartInView], v: usize, us: std::ops::Range<usize>, px: &mut Pixels) {
    for u in us {
        let k = v * px.w + u - px.start;
        let mut ray = None;
        for p in parts {
            let r = p.rect;
            if u < r.0 || u >= r.2 || v < r.1 || v >= r.3 || px.depth[k] <= p.hidden {
                continue;
            }
            let (d, inv) = ray.get_or_insert_with(|| {
                let d = turn(m, &px.dirs.get(k));
                (d, d.map(|x| 1.0 / x))
            });
            if let Some((t, axis)) = ray_box(&p.origin, d, inv, &p.part.half) {
                if t < px.depth[k] {
                    // The face's outward normal is against the ray.
                    px.draw(k, t, p.part.lit[axis][usize::from(!d[axis].is_sign_negative())]);
                }
            }
        }
    }
}

/// One row's pixels `us` of a cone.
fn cone_row(kernels: Kernels, cone: &ConeInView, v: usize, us: std::ops::Range<usize>, px: &mut Pixels) {
    #[cfg(target_arch = "x86_64")]
    if kernels.avx2_here() {
        // SAFETY: the CPU has AVX2 (checked just above).
        unsafe { super::avx2::cone_row(cone, v, us, px) };
        return;
    }
    let _ = kernels;
    cone_pixels(cone, v, us, px);
}

/// [`cone_row`] one pixel at a time.
pub(super) fn cone_pixels(cone: &ConeInView, v: usize, us: std::ops::Range<usize>, px: &mut Pixels) {
    for u in us {
        let k = v * px.w + u - px.start;
        if px.depth[k] <= cone.hidden {
            continue;
        }
        if let Some((t, z)) = ray_cone(&cone.origin, &px.dirs.get(k)) {
            if t < px.depth[k] {
                let stripe = z > 0.45 * CONE_HEIGHT_M && z < 0.65 * CONE_HEIGHT_M;
                px.draw(k, t, if stripe { cone.stripe } else { cone.body });
            }
        }
    }
}

/// The corners of a box as signs of its half extents.
const CORNERS: [[f32; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [-1.0, 1.0, 1.0],
    [1.0, 1.0, 1.0],
];

/// The pixels two rectangles share, if any.
fn intersect(a: Rect, b: Rect) -> Option<Rect> {
    let r = (a.0.max(b.0), a.1.max(b.1), a.2.min(b.2), a.3.min(b.3));
    (r.0 < r.2 && r.1 < r.3).then_some(r)
}

/// Slab test of a ray (direction `d`, `inv` its components' reciprocals)
/// against an axis-aligned box at the origin: (distance, axis hit).
///
/// Without a branch the data decide: the entry distance only grows and the
/// exit only shrinks from axis to axis, so a ray that has missed at one axis
/// has missed at the end, and one check there answers as a check after each
/// axis would.
#[inline]
fn ray_box(o: &Vector3<f32>, d: &Vector3<f32>, inv: &Vector3<f32>, half: &Vector3<f32>) -> Option<(f32, usize)> {
    let mut t_near = f32::NEG_INFINITY;
    let mut t_far = f32::INFINITY;
    let mut axis = 0;
    let mut outside = false;
    for k in 0..3 {
        // A ray parallel to the slab misses unless it starts inside it.
        let parallel = d[k].abs() < 1e-9;
        outside |= parallel & (o[k].abs() > half[k]);
        let (t0, t1) = ((-half[k] - o[k]) * inv[k], (half[k] - o[k]) * inv[k]);
        let swap = t0 > t1;
        let (t0, t1) = (if swap { t1 } else { t0 }, if swap { t0 } else { t1 });
        let nearer = !parallel & (t0 > t_near);
        t_near = if nearer { t0 } else { t_near };
        axis = if nearer { k } else { axis };
        t_far = if parallel { t_far } else { t_far.min(t1) };
    }
    (!outside & (t_near <= t_far) & (t_near > 0.0)).then_some((t_near, axis))
}

/// A depth from the camera at `origin` beyond which no point within
/// `radius` of `center` lies, less a margin for rounding: a pixel already
/// showing something nearer cannot show the object.
fn hidden_beyond(origin: &Vector3<f32>, center: &Vector3<f32>, radius: f32) -> f32 {
    let dist = (center - origin).norm();
    dist - radius - 1e-3 - 1e-5 * dist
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
        let (x, inv_x) = (Vector3::new(1.0, 0.0, 0.0), Vector3::new(1.0, f32::INFINITY, f32::INFINITY));
        let hit = ray_box(&Vector3::new(-5.0, 0.0, 0.0), &x, &inv_x, &Vector3::new(1.0, 1.0, 1.0));
        assert_eq!(hit, Some((4.0, 0)));
        assert!(ray_box(&Vector3::new(-5.0, 3.0, 0.0), &x, &inv_x, &Vector3::new(1.0, 1.0, 1.0)).is_none());
        let (t, z) = ray_cone(&Vector3::new(-5.0, 0.0, 0.2), &Vector3::new(1.0, 0.0, 0.0)).unwrap();
        let r = CONE_RADIUS_M * (1.0 - 0.2 / CONE_HEIGHT_M);
        assert!((t - (5.0 - r)).abs() < 1e-4 && (z - 0.2).abs() < 1e-5);
    }
}
