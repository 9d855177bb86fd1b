//! What a 3D view (Foxglove, RViz) draws of a run, as
//! `visualization_msgs/MarkerArray`: the track once, latched, in `map`
//! ([`track_markers`]: the car's lane centre, road edges, checkpoints and
//! finish line; the UAV's gates as the boxes the physics collides with,
//! their numbers, the racing line and the cones), and per frame a set of
//! waypoints in their own heading frame ([`waypoint_markers`]: the
//! simulator's ground truth, and the perception network's beside it).
//!
//! Every marker has a namespace and an id that stay the same from frame to
//! frame, so a viewer replaces the old one; a smaller set of waypoints
//! deletes what is left over.

use nalgebra::{UnitQuaternion, Vector3};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3 as MsgVector3};
use oil_msgs::nav_msgs::Path;
use oil_msgs::std_msgs::{ColorRGBA, Header};
use oil_msgs::visualization_msgs::{marker_action, marker_type, Marker, MarkerArray};
use oil_ros::convert::frames;
use oil_sim::track::{CarTrack, ConeColour, UavTrack};
use oil_sim::Track;

/// The ground-truth waypoints' colour (green).
pub const GROUND_TRUTH: ColorRGBA = ColorRGBA::rgb(0.1, 0.85, 0.25);
/// The perception network's waypoints' colour (magenta).
pub const PREDICTED: ColorRGBA = ColorRGBA::rgb(0.95, 0.2, 0.85);

const ROAD_EDGE: ColorRGBA = ColorRGBA::rgb(0.95, 0.95, 0.95);
const CENTRE_LINE: ColorRGBA = ColorRGBA::rgb(0.95, 0.8, 0.1);
const CHECKPOINT: ColorRGBA = ColorRGBA { r: 0.2, g: 0.6, b: 1.0, a: 0.8 };
const FINISH: ColorRGBA = ColorRGBA::rgb(0.9, 0.1, 0.1);
const GATE: ColorRGBA = ColorRGBA::rgb(0.95, 0.35, 0.05);
const RACING_LINE: ColorRGBA = ColorRGBA { r: 0.2, g: 0.9, b: 0.9, a: 0.7 };
const LABEL: ColorRGBA = ColorRGBA::rgb(1.0, 1.0, 1.0);

/// Line points are taken every this many metres of the track (its samples are 0.5 m apart).
const LINE_SPACING_M: f32 = 2.0;
/// Lines lie this far above the ground, so the ground does not hide them.
const LIFT_M: f64 = 0.03;
/// Cones as the renderer draws them.
const CONE_HEIGHT_M: f64 = 1.0;
const CONE_DIAMETER_M: f64 = 0.6;

fn point(v: Vector3<f32>, z: f64) -> Point {
    Point { x: v.x as f64, y: v.y as f64, z }
}

fn quaternion(q: UnitQuaternion<f64>) -> Quaternion {
    Quaternion { x: q.i, y: q.j, z: q.k, w: q.w }
}

/// A marker of `kind` in `ns`/`id`, drawn at the frame's origin.
fn marker(header: &Header, ns: &str, id: i32, kind: i32, color: ColorRGBA, scale: [f64; 3]) -> Marker {
    Marker {
        header: header.clone(),
        ns: ns.into(),
        id,
        kind,
        action: marker_action::ADD,
        scale: MsgVector3 { x: scale[0], y: scale[1], z: scale[2] },
        color,
        ..Marker::default()
    }
}

fn line(header: &Header, ns: &str, id: i32, color: ColorRGBA, width: f64, points: Vec<Point>) -> Marker {
    Marker { points, ..marker(header, ns, id, marker_type::LINE_STRIP, color, [width, 0.0, 0.0]) }
}

fn label(header: &Header, ns: &str, id: i32, text: String, at: Point, height: f64) -> Marker {
    let mut m = marker(header, ns, id, marker_type::TEXT_VIEW_FACING, LABEL, [0.0, 0.0, height]);
    m.pose.position = at;
    m.text = text;
    m
}

/// Arc lengths every [`LINE_SPACING_M`] around a closed path of `length`, the start repeated at the end.
fn stations(length: f32) -> impl Iterator<Item = f32> {
    let n = (length / LINE_SPACING_M).ceil().max(3.0) as usize;
    (0..=n).map(move |k| length * k as f32 / n as f32)
}

/// The track, latched, in `map`.
pub fn track_markers(track: &Track, stamp: Time) -> MarkerArray {
    let header = Header::new(stamp, frames::MAP);
    let mut markers = match track {
        Track::Car(t) => car_track(t, &header),
        Track::Uav(t) => uav_track(t, &header),
    };
    // A marker set replaces the last one whole: a track with fewer gates leaves none of the old behind.
    markers.insert(0, Marker { action: marker_action::DELETEALL, ..marker(&header, "", 0, 0, LABEL, [0.0; 3]) });
    MarkerArray { markers }
}

fn car_track(t: &CarTrack, header: &Header) -> Vec<Marker> {
    let c = t.centerline();
    let half = t.width_m * 0.5;
    let left = |s: f32| {
        let d = c.tangent_at(s);
        Vector3::new(-d.y, d.x, 0.0)
    };
    let edge = |side: f32| stations(c.length()).map(|s| point(c.point_at(s) + left(s) * half * side, LIFT_M)).collect();
    let mut out = vec![
        line(header, "centre_line", 0, CENTRE_LINE, 0.15, stations(c.length()).map(|s| point(c.point_at(s), LIFT_M)).collect()),
        line(header, "road_edges", 0, ROAD_EDGE, 0.25, edge(1.0)),
        line(header, "road_edges", 1, ROAD_EDGE, 0.25, edge(-1.0)),
    ];
    let checkpoints = t.checkpoints();
    let mut across = marker(header, "checkpoints", 0, marker_type::LINE_LIST, CHECKPOINT, [0.3, 0.0, 0.0]);
    for &s in &checkpoints[..checkpoints.len() - 1] {
        across.points.push(point(c.point_at(s) + left(s) * half, LIFT_M * 2.0));
        across.points.push(point(c.point_at(s) - left(s) * half, LIFT_M * 2.0));
    }
    out.push(across);
    // The last checkpoint is the finish line, at the start.
    out.push(Marker {
        points: vec![point(c.point_at(0.0) + left(0.0) * half, LIFT_M * 2.0), point(c.point_at(0.0) - left(0.0) * half, LIFT_M * 2.0)],
        ..marker(header, "finish_line", 0, marker_type::LINE_LIST, FINISH, [0.6, 0.0, 0.0])
    });
    out.push(label(header, "track_name", 0, t.name.clone(), point(c.point_at(0.0), 4.0), 2.0));
    out
}

fn uav_track(t: &UavTrack, header: &Header) -> Vec<Marker> {
    let mut out = Vec::new();
    for (k, gate) in t.gates.iter().enumerate() {
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), (gate.yaw_deg as f64).to_radians());
        let centre = Vector3::new(gate.position[0] as f64, gate.position[1] as f64, gate.position[2] as f64);
        for (b, (at, half)) in oil_sim::uav::gate_boxes(gate.width_m, gate.height_m, gate.position[2]).into_iter().enumerate() {
            let p = centre + yaw * Vector3::new(at[0] as f64, at[1] as f64, at[2] as f64);
            let size = [2.0 * half[0] as f64, 2.0 * half[1] as f64, 2.0 * half[2] as f64];
            let mut m = marker(header, "gates", (k * 8 + b) as i32, marker_type::CUBE, GATE, size);
            m.pose = Pose { position: Point { x: p.x, y: p.y, z: p.z }, orientation: quaternion(yaw) };
            out.push(m);
        }
        let above = Point { z: centre.z + gate.height_m as f64 * 0.5 + 1.0, ..point(gate.center(), 0.0) };
        out.push(label(header, "gate_numbers", k as i32, format!("{}", k + 1), above, 1.0));
    }
    let line_of_flight = t.racing_line();
    let racing = stations(line_of_flight.length()).map(|s| {
        let p = line_of_flight.point_at(s);
        point(p, p.z as f64)
    });
    out.push(line(header, "racing_line", 0, RACING_LINE, 0.08, racing.collect()));
    for (k, cone) in t.cones.iter().enumerate() {
        let color = match cone.colour {
            ConeColour::Blue => ColorRGBA::rgb(0.1, 0.3, 0.95),
            ConeColour::Yellow => ColorRGBA::rgb(0.98, 0.85, 0.1),
            ConeColour::Orange => ColorRGBA::rgb(1.0, 0.45, 0.0),
        };
        let mut m = marker(header, "cones", k as i32, marker_type::CYLINDER, color, [CONE_DIAMETER_M, CONE_DIAMETER_M, CONE_HEIGHT_M]);
        m.pose.position = Point { x: cone.position[0] as f64, y: cone.position[1] as f64, z: CONE_HEIGHT_M * 0.5 };
        out.push(m);
    }
    out.push(label(header, "track_name", 0, t.name.clone(), Point { z: 8.0, ..point(t.gates[0].center(), 0.0) }, 2.0));
    out
}

/// A frame's waypoints (`path`, in its own frame and with its stamp) as
/// spheres of `color` joined by a line from the vehicle, in namespace `ns`.
pub fn waypoint_markers(path: &Path, ns: &str, color: ColorRGBA) -> MarkerArray {
    let header = &path.header;
    let points: Vec<Point> = path.poses.iter().map(|p| p.pose.position).collect();
    let spheres = Marker { points: points.clone(), ..marker(header, ns, 0, marker_type::SPHERE_LIST, color, [0.6, 0.6, 0.6]) };
    let mut through = vec![Point::default()];
    through.extend(points);
    let joined = line(header, ns, 1, ColorRGBA { a: 0.6, ..color }, 0.08, through);
    MarkerArray { markers: vec![spheres, joined] }
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_core::VehicleKind;
    use oil_sim::{SimConfig, Simulator};

    fn committed(vehicle: VehicleKind) -> Track {
        crate::tracks::committed_tracks(vehicle).unwrap().remove(0)
    }

    #[test]
    fn the_car_tracks_edges_are_half_a_road_from_its_centre_line() {
        let Track::Car(t) = committed(VehicleKind::Car) else { unreachable!() };
        let m = track_markers(&Track::Car(t.clone()), Time::from_secs_f64(1.0));
        assert_eq!(m.markers[0].action, marker_action::DELETEALL, "the old set goes first");
        let find = |ns: &str, id: i32| m.markers.iter().find(|k| k.ns == ns && k.id == id).unwrap();
        let centre = find("centre_line", 0);
        let (left, right) = (find("road_edges", 0), find("road_edges", 1));
        assert_eq!(centre.points.len(), left.points.len());
        assert!(centre.points.len() as f32 >= t.length() / LINE_SPACING_M, "{} points", centre.points.len());
        for ((c, l), r) in centre.points.iter().zip(&left.points).zip(&right.points) {
            let d = |a: &Point, b: &Point| ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sqrt();
            assert!((d(c, l) - t.width_m as f64 / 2.0).abs() < 1e-3 && (d(c, r) - t.width_m as f64 / 2.0).abs() < 1e-3);
            // Left is left: the cross product of the direction of travel and the offset points up.
        }
        let (c0, c1, l0) = (centre.points[0], centre.points[1], left.points[0]);
        assert!((c1.x - c0.x) * (l0.y - c0.y) - (c1.y - c0.y) * (l0.x - c0.x) > 0.0, "edge 0 is on the left");
        assert_eq!(find("checkpoints", 0).points.len(), 2 * (t.checkpoints().len() - 1), "a line across the road per checkpoint");
        assert_eq!(find("track_name", 0).text, t.name);
        assert!(m.markers.iter().all(|k| k.header.frame_id == "map" && k.header.stamp == Time::from_secs_f64(1.0)));
    }

    #[test]
    fn a_uav_gates_boxes_frame_its_opening_and_its_cones_keep_their_colours() {
        let Track::Uav(t) = committed(VehicleKind::Uav) else { unreachable!() };
        let m = track_markers(&Track::Uav(t.clone()), Time::default());
        let gate = &t.gates[0];
        let boxes: Vec<&Marker> = m.markers.iter().filter(|k| k.ns == "gates" && k.id < 8).collect();
        assert!(boxes.len() >= 4, "two posts and two bars at least");
        // The centre of the opening is free, and each post is half a width plus half a bar to the side of it.
        let c = gate.center();
        for b in &boxes {
            let p = Vector3::new(b.pose.position.x as f32, b.pose.position.y as f32, b.pose.position.z as f32);
            let half = Vector3::new(b.scale.x as f32, b.scale.y as f32, b.scale.z as f32) * 0.5;
            let q = &b.pose.orientation;
            let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)).cast::<f32>();
            let local = r.inverse() * (c - p);
            assert!((0..3).any(|i| local[i].abs() > half[i]), "the opening's centre is outside every box");
        }
        let posts: Vec<f32> = boxes[..2]
            .iter()
            .map(|b| (Vector3::new(b.pose.position.x as f32, b.pose.position.y as f32, 0.0) - Vector3::new(c.x, c.y, 0.0)).norm())
            .collect();
        for d in posts {
            assert!((d - (gate.width_m + oil_sim::track::GATE_BAR_M) / 2.0).abs() < 1e-3, "{d}");
        }
        let cones: Vec<&Marker> = m.markers.iter().filter(|k| k.ns == "cones").collect();
        assert_eq!(cones.len(), t.cones.len());
        for (marker, cone) in cones.iter().zip(&t.cones) {
            assert_eq!([marker.pose.position.x as f32, marker.pose.position.y as f32], cone.position);
            assert_eq!(marker.color.b > 0.5 && marker.color.r < 0.5, cone.colour == ConeColour::Blue);
        }
        assert_eq!(m.markers.iter().filter(|k| k.ns == "gate_numbers").count(), t.gates.len());
    }

    #[test]
    fn waypoint_markers_are_the_paths_points_in_its_frame() {
        let track = committed(VehicleKind::Uav);
        let sim = Simulator::new(&track, SimConfig::for_vehicle(VehicleKind::Uav));
        let path = oil_ros::convert::path(&sim.observe().waypoints, VehicleKind::Uav, Time::from_secs_f64(2.5));
        let m = waypoint_markers(&path, "waypoints", GROUND_TRUTH);
        assert_eq!(m.markers[0].header, path.header, "base_stabilized, the frame's stamp");
        assert_eq!(m.markers[0].points, path.poses.iter().map(|p| p.pose.position).collect::<Vec<_>>());
        assert_eq!(m.markers[1].points.len(), path.poses.len() + 1, "from the vehicle through each waypoint");
        assert_eq!((m.markers[0].id, m.markers[1].id), (0, 1), "ids stay, so each frame replaces the last");
    }

    #[test]
    fn markers_decode_as_they_were_encoded() {
        for vehicle in [VehicleKind::Car, VehicleKind::Uav] {
            let m = track_markers(&committed(vehicle), Time::from_secs_f64(3.0));
            let back: MarkerArray = oil_msgs::decode(&oil_msgs::encode(&m).unwrap()).unwrap();
            assert_eq!(back, m);
        }
    }
}
