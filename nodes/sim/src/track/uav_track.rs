//! A UAV course: racing gates in flying order (3D pose and opening size), the
//! cones that mark the course on the ground (blue on the left of the racing
//! line, yellow on the right, as Formula Student marks a track) or stand as
//! scenery (orange), and the racing line through the gate centres.

use crate::geometry::{catmull_rom_closed, ClosedPath};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Spacing of the resampled racing line, metres.
pub const RACING_LINE_SPACING_M: f32 = 0.5;
/// Thickness of a gate's frame bars, metres.
pub const GATE_BAR_M: f32 = 0.15;

/// One racing gate: a square frame standing on a pole.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gate {
    /// Centre of the opening (x, y, z), metres.
    pub position: [f32; 3],
    /// Direction of flight through the gate, degrees (yaw, counter-clockwise from +x).
    pub yaw_deg: f32,
    /// Inner width of the opening, metres.
    pub width_m: f32,
    /// Inner height of the opening, metres.
    pub height_m: f32,
}

/// What a cone marks, and so its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ConeColour {
    /// The left edge of the course (seen along the direction of flight).
    Blue,
    /// The right edge of the course.
    Yellow,
    /// Scenery: marks nothing.
    #[default]
    Orange,
}

/// A traffic cone on the ground.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cone {
    /// Ground position (x, y), metres.
    pub position: [f32; 2],
    /// Blue or yellow: a course edge; orange (the default): scenery.
    #[serde(default)]
    pub colour: ConeColour,
}

impl ConeColour {
    /// The name a track file uses.
    pub fn as_str(self) -> &'static str {
        match self {
            ConeColour::Blue => "blue",
            ConeColour::Yellow => "yellow",
            ConeColour::Orange => "orange",
        }
    }
}

/// A closed gate course.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UavTrack {
    /// Its name in tables and topics (`uav_test_1`).
    pub name: String,
    /// The generator seed it came from, as its file records it.
    pub seed: u64,
    /// The gates, in the order they are flown.
    pub gates: Vec<Gate>,
    /// Cones on the ground: course edges and scenery.
    pub cones: Vec<Cone>,
    #[serde(skip)]
    racing_line: ClosedPath,
    #[serde(skip)]
    gate_s: Vec<f32>,
}

impl Gate {
    /// Centre of the opening.
    pub fn center(&self) -> Vector3<f32> {
        Vector3::from(self.position)
    }

    /// Unit direction of flight through the gate (horizontal).
    pub fn normal(&self) -> Vector3<f32> {
        let y = self.yaw_deg.to_radians();
        Vector3::new(y.cos(), y.sin(), 0.0)
    }

    /// Unit vector along the gate's width, to the left of the flight direction.
    pub fn lateral_axis(&self) -> Vector3<f32> {
        let y = self.yaw_deg.to_radians();
        Vector3::new(-y.sin(), y.cos(), 0.0)
    }

    /// Is `p` (a point in the gate's plane) inside the opening, `margin` metres from the frame?
    pub fn opening_contains(&self, p: &Vector3<f32>, margin: f32) -> bool {
        self.clearance(p, margin) >= 0.0
    }

    /// How far a body of `radius` metres centred at `p` (a point in the gate's
    /// plane) stays clear of the frame, metres: the least of its distances to
    /// the opening's four edges; negative when it touches or is outside.
    pub fn clearance(&self, p: &Vector3<f32>, radius: f32) -> f32 {
        let [side, up] = self.offset_of(p);
        (self.width_m * 0.5 - radius - side.abs()).min(self.height_m * 0.5 - radius - up.abs())
    }

    /// Where `p` (a point in the gate's plane) lies from the centre of the
    /// opening: metres along [`Gate::lateral_axis`] (left positive) and up.
    pub fn offset_of(&self, p: &Vector3<f32>) -> [f32; 2] {
        let rel = p - self.center();
        [rel.dot(&self.lateral_axis()), rel.z]
    }

    /// Where the segment `a -> b` crosses the gate's plane in the direction of
    /// flight, if it does so within `capture_sizes` gate sizes of the centre
    /// (a crossing further away is not an attempt at this gate: the protocol's
    /// rule for a gate flown through or missed).
    pub fn crossing(&self, a: &Vector3<f32>, b: &Vector3<f32>, capture_sizes: f32) -> Option<Vector3<f32>> {
        let (c, normal) = (self.center(), self.normal());
        let (d0, d1) = ((a - c).dot(&normal), (b - c).dot(&normal));
        if d0 < 0.0 && d1 >= 0.0 {
            let x = a + (b - a) * (d0 / (d0 - d1));
            if (x - c).norm() <= capture_sizes * self.width_m.max(self.height_m) {
                return Some(x);
            }
        }
        None
    }
}

impl UavTrack {
    /// Builds the course and its racing line.
    pub fn new(name: String, seed: u64, gates: Vec<Gate>, cones: Vec<Cone>) -> UavTrack {
        let ctrl: Vec<Vector3<f32>> = gates.iter().map(Gate::center).collect();
        let dense = catmull_rom_closed(&ctrl, 64);
        let racing_line = ClosedPath::resample(&dense, RACING_LINE_SPACING_M);
        let gate_s = gates.iter().map(|g| racing_line.project(&g.center(), None).s).collect();
        UavTrack { name, seed, gates, cones, racing_line, gate_s }
    }

    /// The racing line: a smooth closed curve through every gate centre.
    pub fn racing_line(&self) -> &ClosedPath {
        &self.racing_line
    }

    /// Arc length of each gate along the racing line.
    pub fn gate_arc_lengths(&self) -> &[f32] {
        &self.gate_s
    }

    /// Lap length along the racing line, metres.
    pub fn length(&self) -> f32 {
        self.racing_line.length()
    }
}
