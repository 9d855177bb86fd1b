//! A car track: a closed lane centre (spline through control points), a road
//! width and checkpoints along it.

use crate::geometry::{catmull_rom_closed, ClosedPath};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Spacing of the resampled lane centre, metres.
pub const CENTERLINE_SPACING_M: f32 = 0.5;

/// A closed road. The lane centre is the closed centripetal Catmull-Rom spline
/// through `control_points`, resampled every [`CENTERLINE_SPACING_M`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CarTrack {
    /// Its name in tables and topics (`car_test_1`).
    pub name: String,
    /// The generator seed it came from, as its file records it.
    pub seed: u64,
    /// Full road width, metres; the road ends `width_m / 2` from the lane centre.
    pub width_m: f32,
    /// Distance between the protocol's invisible checkpoints, metres (paper: 50).
    pub checkpoint_spacing_m: f32,
    /// Control points of the lane centre (x, y), metres, in driving order.
    pub control_points: Vec<[f32; 2]>,
    #[serde(skip)]
    centerline: ClosedPath,
}

impl Default for ClosedPath {
    fn default() -> Self {
        ClosedPath::from_points(Vec::new())
    }
}

impl CarTrack {
    /// Builds the track and its lane centre.
    pub fn new(name: String, seed: u64, width_m: f32, checkpoint_spacing_m: f32, control_points: Vec<[f32; 2]>) -> CarTrack {
        let ctrl: Vec<Vector3<f32>> = control_points.iter().map(|p| Vector3::new(p[0], p[1], 0.0)).collect();
        let dense = catmull_rom_closed(&ctrl, 64);
        let centerline = ClosedPath::resample(&dense, CENTERLINE_SPACING_M);
        CarTrack { name, seed, width_m, checkpoint_spacing_m, control_points, centerline }
    }

    /// The lane centre.
    pub fn centerline(&self) -> &ClosedPath {
        &self.centerline
    }

    /// Lap length along the lane centre, metres.
    pub fn length(&self) -> f32 {
        self.centerline.length()
    }

    /// Arc lengths of the checkpoints, the last one being the finish line at the lap length.
    pub fn checkpoints(&self) -> Vec<f32> {
        let l = self.length();
        let spacing = self.checkpoint_spacing_m.max(1.0);
        let mut cps: Vec<f32> = (1..).map(|k| k as f32 * spacing).take_while(|s| *s < l - 1.0).collect();
        cps.push(l);
        cps
    }

    /// The smallest radius of curvature of the lane centre, metres.
    pub fn min_radius(&self) -> f32 {
        let l = self.length();
        let n = (l / 2.0) as usize;
        (0..n).map(|i| 1.0 / self.centerline.curvature_at(i as f32 * 2.0, 6.0).abs().max(1e-6)).fold(f32::INFINITY, f32::min)
    }
}
