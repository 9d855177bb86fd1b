//! The CPU ray caster behind the camera. Car scenes: road with edge lines and
//! a dashed centre line, kerbs, grass, sky. UAV scenes: checkered ground, sky,
//! racing gates on poles and cones. Deterministic: a pose gives one image.

mod car_scene;
mod image;
mod uav_scene;

pub use car_scene::CarScene;
pub use image::RgbImage;
pub use uav_scene::UavScene;

/// Sky colour for a ray with vertical component `dz` (horizon to zenith).
pub(crate) fn sky(dz: f32) -> [u8; 3] {
    let t = dz.clamp(0.0, 1.0).sqrt();
    [(200.0 - 80.0 * t) as u8, (222.0 - 50.0 * t) as u8, (245.0 - 10.0 * t) as u8]
}

/// Blends `c` toward the horizon haze with weight `f` in [0, 1].
pub(crate) fn haze(c: [u8; 3], f: f32) -> [u8; 3] {
    let h = [200.0, 222.0, 245.0];
    let f = f.clamp(0.0, 1.0);
    [(c[0] as f32 * (1.0 - f) + h[0] * f) as u8, (c[1] as f32 * (1.0 - f) + h[1] * f) as u8, (c[2] as f32 * (1.0 - f) + h[2] * f) as u8]
}

/// A cheap deterministic hash of a grid cell, in [0, 1).
#[inline]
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
    Car(CarScene),
    /// Gates, cones and scenery.
    Uav(UavScene),
}

impl SceneRenderer {
    /// A renderer for the track `sim` runs on, with `camera`.
    pub fn for_simulator(sim: &Simulator, camera: CameraConfig) -> SceneRenderer {
        match sim {
            Simulator::Car { track, .. } => SceneRenderer::Car(CarScene::new(track.clone(), camera)),
            Simulator::Uav { track, .. } => SceneRenderer::Uav(UavScene::new(track.clone(), camera)),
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
        let (car, uav) = (sim.car_pose(), sim.uav_pose());
        let band = |first: usize, data: &mut [u8]| match (self, &car, &uav) {
            (SceneRenderer::Car(s), Some(p), _) => s.render_rows(p, first, data),
            (SceneRenderer::Uav(s), _, Some(p)) => s.render_rows(p, first, data),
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
