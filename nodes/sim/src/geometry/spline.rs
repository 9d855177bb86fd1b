//! Closed centripetal Catmull-Rom splines: smooth curves through every control
//! point, without the cusps and self-loops of the uniform parametrisation.

use nalgebra::Vector3;

/// Samples the closed centripetal Catmull-Rom spline through `ctrl` with
/// `per_segment` points per control-point interval. Returns the samples in order
/// (the loop is closed implicitly: the last sample connects to the first).
pub fn catmull_rom_closed(ctrl: &[Vector3<f32>], per_segment: usize) -> Vec<Vector3<f32>> {
    let n = ctrl.len();
    let mut out = Vec::with_capacity(n * per_segment);
    if n < 3 {
        out.extend_from_slice(ctrl);
        return out;
    }
    let knot = |a: &Vector3<f32>, b: &Vector3<f32>| (b - a).norm().sqrt().max(1e-4);
    for i in 0..n {
        let p0 = ctrl[(i + n - 1) % n];
        let p1 = ctrl[i];
        let p2 = ctrl[(i + 1) % n];
        let p3 = ctrl[(i + 2) % n];
        let t0 = 0.0;
        let t1 = t0 + knot(&p0, &p1);
        let t2 = t1 + knot(&p1, &p2);
        let t3 = t2 + knot(&p2, &p3);
        for k in 0..per_segment {
            let t = t1 + (t2 - t1) * k as f32 / per_segment as f32;
            let a1 = p0 * ((t1 - t) / (t1 - t0)) + p1 * ((t - t0) / (t1 - t0));
            let a2 = p1 * ((t2 - t) / (t2 - t1)) + p2 * ((t - t1) / (t2 - t1));
            let a3 = p2 * ((t3 - t) / (t3 - t2)) + p3 * ((t - t2) / (t3 - t2));
            let b1 = a1 * ((t2 - t) / (t2 - t0)) + a2 * ((t - t0) / (t2 - t0));
            let b2 = a2 * ((t3 - t) / (t3 - t1)) + a3 * ((t - t1) / (t3 - t1));
            out.push(b1 * ((t2 - t) / (t2 - t1)) + b2 * ((t - t1) / (t2 - t1)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_control_points() {
        let ctrl: Vec<_> = (0..6)
            .map(|i| {
                let a = i as f32 * std::f32::consts::TAU / 6.0;
                Vector3::new(10.0 * a.cos(), 10.0 * a.sin(), 0.0)
            })
            .collect();
        let s = catmull_rom_closed(&ctrl, 8);
        assert_eq!(s.len(), 48);
        for (i, c) in ctrl.iter().enumerate() {
            assert!((s[i * 8] - c).norm() < 1e-4);
        }
    }
}
