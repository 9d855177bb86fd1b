//! A closed polyline resampled at a fixed spacing, with cumulative arc length,
//! point/tangent lookup by arc length and projection of a position onto it.

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// A closed path of points at (nearly) uniform spacing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClosedPath {
    points: Vec<Vector3<f32>>,
    /// `cum[i]` is the arc length at `points[i]`; `cum[n]` is the total length.
    cum: Vec<f32>,
}

/// Where a position lies relative to a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathProjection {
    /// Arc length of the nearest point, in [0, length).
    pub s: f32,
    /// Index of the segment the nearest point lies on.
    pub segment: usize,
    /// The nearest point on the path.
    pub point: Vector3<f32>,
    /// Signed horizontal offset from the path: positive to the left of its direction.
    pub lateral: f32,
    /// Vertical offset of the position above the path point.
    pub vertical: f32,
}

impl ClosedPath {
    /// Resamples the closed polyline `raw` (dense, e.g. spline samples) at `spacing` metres.
    pub fn resample(raw: &[Vector3<f32>], spacing: f32) -> ClosedPath {
        let dense = ClosedPath::from_points(raw.to_vec());
        let n = (dense.length() / spacing).round().max(3.0) as usize;
        let step = dense.length() / n as f32;
        let points = (0..n).map(|i| dense.point_at(i as f32 * step)).collect();
        ClosedPath::from_points(points)
    }

    /// Uses `points` as they are (the loop closes from the last back to the first).
    pub fn from_points(points: Vec<Vector3<f32>>) -> ClosedPath {
        let n = points.len();
        let mut cum = Vec::with_capacity(n + 1);
        let mut acc = 0.0f32;
        cum.push(0.0);
        for i in 0..n {
            acc += (points[(i + 1) % n] - points[i]).norm();
            cum.push(acc);
        }
        ClosedPath { points, cum }
    }

    /// Total length, metres.
    pub fn length(&self) -> f32 {
        *self.cum.last().unwrap_or(&0.0)
    }

    /// The sample points.
    pub fn points(&self) -> &[Vector3<f32>] {
        &self.points
    }

    /// Number of segments (= number of points).
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True for a path without points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Wraps any arc length into [0, length).
    pub fn wrap(&self, s: f32) -> f32 {
        let l = self.length();
        if l <= 0.0 {
            return 0.0;
        }
        let w = s.rem_euclid(l);
        if w >= l {
            0.0
        } else {
            w
        }
    }

    fn segment_at(&self, s: f32) -> (usize, f32) {
        let s = self.wrap(s);
        let i = match self.cum.binary_search_by(|c| c.total_cmp(&s)) {
            Ok(i) => i,
            Err(i) => i.saturating_sub(1),
        }
        .min(self.points.len() - 1);
        let len = self.cum[i + 1] - self.cum[i];
        let t = if len > 0.0 { (s - self.cum[i]) / len } else { 0.0 };
        (i, t)
    }

    /// The point at arc length `s` (wrapped).
    pub fn point_at(&self, s: f32) -> Vector3<f32> {
        let (i, t) = self.segment_at(s);
        let a = self.points[i];
        let b = self.points[(i + 1) % self.points.len()];
        a + (b - a) * t
    }

    /// Unit direction of the path at arc length `s`.
    pub fn tangent_at(&self, s: f32) -> Vector3<f32> {
        let (i, _) = self.segment_at(s);
        self.segment_dir(i)
    }

    /// Heading (yaw, radians) of the path at arc length `s`.
    pub fn heading_at(&self, s: f32) -> f32 {
        let t = self.tangent_at(s);
        t.y.atan2(t.x)
    }

    fn segment_dir(&self, i: usize) -> Vector3<f32> {
        let n = self.points.len();
        let d = self.points[(i + 1) % n] - self.points[i];
        let norm = d.norm();
        if norm > 0.0 {
            d / norm
        } else {
            Vector3::x()
        }
    }

    /// Signed curvature (1/m, positive turning left) of the horizontal projection
    /// at arc length `s`, measured over `window` metres.
    pub fn curvature_at(&self, s: f32, window: f32) -> f32 {
        let h0 = self.heading_at(s - window * 0.5);
        let h1 = self.heading_at(s + window * 0.5);
        wrap_angle(h1 - h0) / window
    }

    /// Projects `p` onto segment `i`: (parameter in [0,1], squared horizontal distance).
    #[inline]
    pub fn project_on_segment(&self, i: usize, p: &Vector3<f32>) -> (f32, f32) {
        let n = self.points.len();
        let a = self.points[i];
        let b = self.points[(i + 1) % n];
        let ab = Vector2::new(b.x - a.x, b.y - a.y);
        let ap = Vector2::new(p.x - a.x, p.y - a.y);
        let len2 = ab.norm_squared();
        let t = if len2 > 0.0 { (ap.dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
        let d = ap - ab * t;
        (t, d.norm_squared())
    }

    /// Nearest point of the path to `p`, by horizontal distance. With a `hint`
    /// (the segment of the previous projection) only segments within `window`
    /// of it are searched, which keeps a moving vehicle's projection O(1) and
    /// stops it from jumping to a nearby, unrelated part of the loop.
    pub fn project(&self, p: &Vector3<f32>, hint: Option<(usize, usize)>) -> PathProjection {
        let n = self.points.len();
        let mut best = (0usize, 0.0f32, f32::INFINITY);
        let mut consider = |i: usize| {
            let (t, d2) = self.project_on_segment(i, p);
            if d2 < best.2 {
                best = (i, t, d2);
            }
        };
        match hint {
            Some((center, window)) if 2 * window + 1 < n => {
                for k in 0..=2 * window {
                    consider((center + n + k - window) % n);
                }
            }
            _ => (0..n).for_each(&mut consider),
        }
        let (i, t, _) = best;
        let a = self.points[i];
        let b = self.points[(i + 1) % n];
        let point = a + (b - a) * t;
        let dir = self.segment_dir(i);
        let rel = p - point;
        let lateral = dir.x * rel.y - dir.y * rel.x;
        let s = self.wrap(self.cum[i] + t * (self.cum[i + 1] - self.cum[i]));
        PathProjection { s, segment: i, point, lateral, vertical: rel.z }
    }
}

/// Wraps an angle into (-pi, pi].
pub fn wrap_angle(a: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    let mut w = (a + std::f32::consts::PI).rem_euclid(tau) - std::f32::consts::PI;
    if w <= -std::f32::consts::PI {
        w += tau;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> ClosedPath {
        let raw = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(100.0, 0.0, 0.0),
            Vector3::new(100.0, 100.0, 0.0),
            Vector3::new(0.0, 100.0, 0.0),
        ];
        ClosedPath::resample(&raw, 1.0)
    }

    #[test]
    fn length_and_lookup() {
        let p = square();
        assert!((p.length() - 400.0).abs() < 1e-2);
        assert!((p.point_at(150.0) - Vector3::new(100.0, 50.0, 0.0)).norm() < 1e-3);
        assert!((p.point_at(550.0) - Vector3::new(100.0, 50.0, 0.0)).norm() < 1e-3);
        assert!((p.heading_at(150.0) - std::f32::consts::FRAC_PI_2).abs() < 1e-4);
    }

    #[test]
    fn projection_signs_left_positive() {
        let p = square();
        let pr = p.project(&Vector3::new(30.0, 2.0, 1.5), None);
        assert!((pr.s - 30.0).abs() < 1e-3);
        assert!((pr.lateral - 2.0).abs() < 1e-4, "{}", pr.lateral);
        assert!((pr.vertical - 1.5).abs() < 1e-5);
        let pr = p.project(&Vector3::new(30.0, -3.0, 0.0), Some((pr.segment, 10)));
        assert!((pr.lateral + 3.0).abs() < 1e-4);
    }

    #[test]
    fn wraps_angles() {
        assert!((wrap_angle(3.0 * std::f32::consts::PI) - std::f32::consts::PI).abs() < 1e-5);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-6);
    }
}
