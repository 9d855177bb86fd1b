//! The flight recorder of `oil eval --trace DIR`: for every run, one CSV row
//! per control step (where the vehicle was, its state, the ground-truth
//! waypoints beside the ones the driver saw, its command) and, for the UAV,
//! one per gate (passed or missed, where its plane was crossed, how fast,
//! and how far off the first waypoint the driver saw was over the approach:
//! bias, spread and jitter, [`oil_perception::approach`]).
//! Plain CSV with a header, for a spreadsheet, pandas or plotjuggler.

use anyhow::{Context, Result};
use oil_core::{Command, Waypoints, NUM_WAYPOINTS};
use oil_perception::{ApproachError, TraceStep};
use oil_sim::protocol::GateOutcome;
use std::fmt::Write as _;
use std::path::Path;

/// The header of a steps file.
fn steps_header() -> String {
    let mut h = String::from("t,x,y,z,roll,pitch,yaw,speed,vx,vy,vz,wx,wy,wz,altitude");
    for source in ["truth", "seen"] {
        for k in 1..=NUM_WAYPOINTS {
            for axis in ["x", "y", "z"] {
                let _ = write!(h, ",{source}{k}_{axis}");
            }
        }
    }
    h.push_str(",throttle,steering,aileron,elevator,rudder\n");
    h
}

fn push_waypoints(row: &mut String, w: &Waypoints) {
    for p in &w.0 {
        let _ = write!(row, ",{},{},{}", p.x, p.y, p.z);
    }
}

/// The steps of one traced flight as CSV text (the car's commands fill
/// throttle and steering, the UAV's throttle, aileron, elevator and rudder;
/// the other columns stay empty).
pub fn steps_csv(steps: &[TraceStep]) -> String {
    let mut out = steps_header();
    for s in steps {
        let (st, o) = (&s.state, &s.state.orientation);
        let [x, y, z] = s.position;
        let [vx, vy, vz] = st.velocity;
        let [wx, wy, wz] = st.angular_rate;
        let _ =
            write!(out, "{},{x},{y},{z},{},{},{},{},{vx},{vy},{vz},{wx},{wy},{wz},{}", s.t, o.roll, o.pitch, o.yaw, st.speed, st.altitude);
        push_waypoints(&mut out, &s.truth);
        push_waypoints(&mut out, &s.seen);
        let _ = match s.command {
            Command::Car(c) => writeln!(out, ",{},{},,,", c.throttle, c.steering),
            Command::Uav(c) => writeln!(out, ",{},,{},{},{}", c.throttle, c.aileron, c.elevator, c.rudder),
        };
    }
    out
}

/// The gates of one UAV run as CSV text, in the order they were due; a gate
/// reset past without being crossed has empty offsets and clearance, one
/// with too few traced steps before it an empty approach error.
pub fn gates_csv(gates: &[GateOutcome], approaches: &[Option<ApproachError>]) -> String {
    let mut out =
        String::from("lap,gate,t,passed,offset_side_m,offset_up_m,clearance_m,speed,approach_bias_m,approach_spread_m,approach_jitter_m\n");
    for (k, g) in gates.iter().enumerate() {
        let (side, up) = g.offset_m.map(|[s, u]| (s.to_string(), u.to_string())).unwrap_or_default();
        let clearance = g.clearance_m.map(|c| c.to_string()).unwrap_or_default();
        let approach = match approaches.get(k).copied().flatten() {
            Some(e) => format!("{},{},{}", e.bias_m, e.spread_m, e.jitter_m),
            None => ",,".to_string(),
        };
        let _ = writeln!(out, "{},{},{},{},{side},{up},{clearance},{},{approach}", g.lap, g.gate, g.t, g.passed as u8, g.speed);
    }
    out
}

/// Writes `<stem>_steps.csv` (and, with gates, `<stem>_gates.csv` with each
/// gate's approach error, [`oil_perception::approach_errors`]) into `dir`.
pub fn write(dir: &Path, stem: &str, steps: &[TraceStep], gates: &[GateOutcome], approaches: &[Option<ApproachError>]) -> Result<()> {
    let put = |name: String, text: String| -> Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
    };
    put(format!("{stem}_steps.csv"), steps_csv(steps))?;
    if !gates.is_empty() {
        put(format!("{stem}_gates.csv"), gates_csv(gates, approaches))?;
    }
    Ok(())
}
