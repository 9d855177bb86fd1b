//! The CPU ray caster behind the camera. Car scenes: road with edge lines and
//! a dashed centre line, kerbs, grass, sky. UAV scenes: checkered ground, sky,
//! racing gates on poles and cones. Deterministic: a pose gives one image.

#[cfg(target_arch = "x86_64")]
mod avx2;
mod car_scene;
mod image;
mod kernels;
mod uav_scene;

pub use car_scene::CarScene;
pub use image::RgbImage;
pub use kernels::Kernels;
pub use uav_scene::UavScene;

/// Sky colour for a ray with vertical component `dz` (horizon to zenith).
#[inline(always)]
pub(crate) fn sky(dz: f32) -> [u8; 3] {
    let t = dz.clamp(0.0, 1.0).sqrt();
    [(200.0 - 80.0 * t) as u8, (222.0 - 50.0 * t) as u8, (245.0 - 10.0 * t) as u8]
}

/// The horizon haze's colour (the sky's at the horizon).
pub(crate) const HORIZON: [f32; 3] = [200.0, 222.0, 245.0];

/// Blends `c` toward the horizon haze with weight `f` in [0, 1].
#[inline(always)]
pub(crate) fn haze(c: [u8; 3], f: f32) -> [u8; 3] {
    Haze::at(f).apply(c)
}

/// The horizon haze of one weight, ready to blend colours with: `at` once
/// for a pixel whose distance does not change, `apply` for each colour.
#[derive(Clone, Copy)]
pub(crate) struct Haze {
    pub(crate) keep: f32,
    pub(crate) add: [f32; 3],
}

impl Haze {
    /// The haze of weight `f` (clamped to [0, 1]).
    #[inline(always)]
    pub(crate) fn at(f: f32) -> Haze {
        let f = f.clamp(0.0, 1.0);
        Haze { keep: 1.0 - f, add: [HORIZON[0] * f, HORIZON[1] * f, HORIZON[2] * f] }
    }

    /// `c` blended toward the horizon.
    #[inline(always)]
    pub(crate) fn apply(&self, c: [u8; 3]) -> [u8; 3] {
        [
            (c[0] as f32 * self.keep + self.add[0]) as u8,
            (c[1] as f32 * self.keep + self.add[1]) as u8,
            (c[2] as f32 * self.keep + self.add[2]) as u8,
        ]
    }
}

/// Rays (or any vectors) as three planes of components, which eight-wide
/// kernels load eight at a time.
#[derive(Clone, Default)]
pub(crate) struct RayPlanes {
    pub(crate) x: Vec<f32>,
    pub(crate) y: Vec<f32>,
    pub(crate) z: Vec<f32>,
}

impl RayPlanes {
    pub(crate) fn of(v: &[nalgebra::Vector3<f32>]) -> RayPlanes {
        RayPlanes { x: v.iter().map(|v| v.x).collect(), y: v.iter().map(|v| v.y).collect(), z: v.iter().map(|v| v.z).collect() }
    }

    /// `n` vectors: the first kept, new ones zero.
    pub(crate) fn resize(&mut self, n: usize) {
        for v in [&mut self.x, &mut self.y, &mut self.z] {
            v.resize(n, 0.0);
        }
    }

    #[inline(always)]
    pub(crate) fn get(&self, i: usize) -> nalgebra::Vector3<f32> {
        nalgebra::Vector3::new(self.x[i], self.y[i], self.z[i])
    }

    #[inline(always)]
    pub(crate) fn set(&mut self, i: usize, v: &nalgebra::Vector3<f32>) {
        (self.x[i], self.y[i], self.z[i]) = (v.x, v.y, v.z);
    }
}

/// `m * v` summed as nalgebra sums a matrix times a vector (column by
/// column), written out so that the scalar kernels inline it and the AVX2
/// ones can follow it operation for operation.
#[inline(always)]
pub(crate) fn turn(m: &nalgebra::Matrix3<f32>, v: &nalgebra::Vector3<f32>) -> nalgebra::Vector3<f32> {
    nalgebra::Vector3::new(
        m[(0, 0)] * v.x + m[(0, 1)] * v.y + m[(0, 2)] * v.z,
        m[(1, 0)] * v.x + m[(1, 1)] * v.y + m[(1, 2)] * v.z,
        m[(2, 0)] * v.x + m[(2, 1)] * v.y + m[(2, 2)] * v.z,
    )
}

/// `x.floor() as i32`, without the call into libm that `floor` is on
/// x86-64 without SSE4.1: the same value for every input (NaN gives 0 and
/// values beyond i32's range saturate, as `as` does).
#[inline(always)]
pub(crate) fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    if (i as f32) > x {
        i.saturating_sub(1)
    } else {
        i
    }
}

/// A cheap deterministic hash of a grid cell, in [0, 1).
#[inline(always)]
pub(crate) fn cell_noise(x: i32, y: i32) -> f32 {
    let mut h = (x as u32).wrapping_mul(0x9E37_79B1) ^ (y as u32).wrapping_mul(0x85EB_CA77);
    h ^= h >> 15;
    h = h.wrapping_mul(0xC2B2_AE3D);
    h ^= h >> 13;
    (h & 0xFFFF) as f32 / 65536.0
}

use crate::camera::CameraConfig;
use crate::simulator::Simulator;

/// The camera renderer of a simulator's track, either vehicle.
#[derive(Clone)]
pub enum SceneRenderer {
    /// Road, lane marks and scenery.
    Car(Box<CarScene>),
    /// Gates, cones and scenery.
    Uav(UavScene),
}

impl SceneRenderer {
    /// A renderer for the track `sim` runs on, with `camera`.
    pub fn for_simulator(sim: &Simulator, camera: CameraConfig) -> SceneRenderer {
        match sim {
            Simulator::Car { track, .. } => SceneRenderer::Car(Box::new(CarScene::new(track.clone(), camera))),
            Simulator::Uav { track, .. } => SceneRenderer::Uav(UavScene::new(track.clone(), camera)),
        }
    }

    /// The same renderer drawing with `kernels` (the same pixels with
    /// either; `Kernels::Avx2` falls back to the portable ones on a CPU
    /// without AVX2).
    pub fn with_kernels(self, kernels: Kernels) -> SceneRenderer {
        match self {
            SceneRenderer::Car(s) => SceneRenderer::Car(Box::new(s.with_kernels(kernels))),
            SceneRenderer::Uav(s) => SceneRenderer::Uav(s.with_kernels(kernels)),
        }
    }

    /// The camera's configuration.
    pub fn camera(&self) -> &CameraConfig {
        match self {
            SceneRenderer::Car(s) => s.camera(),
            SceneRenderer::Uav(s) => s.camera(),
        }
    }

    /// The image the vehicle of `sim` sees now.
    pub fn render(&self, sim: &Simulator) -> RgbImage {
        let mut img = RgbImage::new(self.camera().width, self.camera().height);
        self.render_into(sim, &mut img);
        img
    }

    /// Renders into `img`, which must have the camera's size (an image of
    /// another size, or a simulator of the other vehicle, leaves it unchanged).
    pub fn render_into(&self, sim: &Simulator, img: &mut RgbImage) {
        self.render_into_parallel(sim, img, 1);
    }

    /// [`SceneRenderer::render_into`] split into `bands` bands of rows,
    /// rendered on rayon's threads side by side: the same image (each pixel
    /// is computed as it is for the whole), in less time where cores are
    /// free. 1: on the calling thread.
    pub fn render_into_parallel(&self, sim: &Simulator, img: &mut RgbImage, bands: usize) {
        let (w, h) = (img.width as usize, img.height as usize);
        if (w, h) != (self.camera().width as usize, self.camera().height as usize) {
            return;
        }
        // The frame's own work once (the UAV's objects in view), then the bands.
        let uav = match (self, sim.uav_pose()) {
            (SceneRenderer::Uav(s), Some(p)) => Some(s.frame(&p)),
            _ => None,
        };
        let car = sim.car_pose();
        let band = |first: usize, data: &mut [u8]| match (self, &car, &uav) {
            (SceneRenderer::Car(s), Some(p), _) => s.render_rows(p, first, data),
            (SceneRenderer::Uav(s), _, Some(frame)) => s.draw_band(frame, first, data),
            _ => {}
        };
        if bands <= 1 {
            band(0, &mut img.data);
            return;
        }
        use rayon::prelude::*;
        let rows = h.div_ceil(bands).max(1);
        img.data.par_chunks_mut(rows * w * 3).enumerate().for_each(|(b, data)| band(b * rows, data));
    }
}

#[cfg(test)]
mod tests {
    use super::floor_i32;

    #[test]
    fn floor_i32_is_floor_as_i32_for_every_kind_of_input() {
        let mut xs = vec![0.0f32, -0.0, 0.5, -0.5, 1.0, -1.0, 2.999_999_8, -2.999_999_8, 8_388_607.5, -8_388_607.5];
        xs.extend([f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, f32::MIN, 2_147_483_648.0, -2_147_483_648.0, -2_147_483_904.0]);
        xs.extend([f32::MIN_POSITIVE, -f32::MIN_POSITIVE, 1e-45, -1e-45]);
        // Every float with a fractional part around the cells the scenes use, and a sweep over magnitudes.
        let mut bits = 0x3000_0000u32;
        while bits < 0x4f80_0000 {
            xs.extend([f32::from_bits(bits), -f32::from_bits(bits)]);
            bits += 0x1357;
        }
        for x in xs {
            assert_eq!(floor_i32(x), x.floor() as i32, "{x:e}");
        }
    }
}
