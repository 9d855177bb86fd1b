//! CDR bytes by hand, round trips of every message, definition texts in
//! rosbag2's layout, DDS names, and clear errors for bad data and bad images.

use oil_msgs::builtin_interfaces::Time;
use oil_msgs::cdr::{decode, encode, encode_body};
use oil_msgs::covariance::Covariance;
use oil_msgs::geometry_msgs::*;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::oil_msgs::{CarControl, ControlModel, ModelStatus, OilStatus, SimControl, SimControlResult, SimStep, TrackInfo, UavControl};
use oil_msgs::rosgraph_msgs::Clock;
use oil_msgs::sensor_msgs::{CameraInfo, Image};
use oil_msgs::std_msgs::Header;
use oil_msgs::{Message, MsgError};

fn header() -> Header {
    Header::new(Time { sec: 12, nanosec: 345 }, "base_link")
}

#[test]
fn header_bytes_by_hand() {
    let h = Header::new(Time { sec: 1, nanosec: 2 }, "ab");
    let bytes = encode(&h).unwrap();
    // encapsulation CDR_LE | sec | nanosec | string length incl. NUL | "ab\0"
    assert_eq!(bytes, vec![0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, b'a', b'b', 0]);
}

#[test]
fn doubles_align_to_eight_after_a_string() {
    // Header (4 + 4 + 4 + 10 bytes: "base_link\0") ends at 22; the child frame
    // string starts at 24 (4-aligned) and the first double at a multiple of 8.
    let o = Odometry { header: header(), child_frame_id: "x".into(), ..Odometry::default() };
    let body = encode_body(&o).unwrap();
    let first_double: usize = 24 + 4 + 2;
    let aligned = first_double.div_ceil(8) * 8;
    assert_eq!(body.len(), aligned + 8 * (7 + 36 + 6 + 36));
}

fn round_trip<M: Message + PartialEq + std::fmt::Debug>(m: M) {
    let bytes = encode(&m).unwrap();
    let back: M = decode(&bytes).unwrap();
    assert_eq!(back, m, "{}", M::SCHEMA.name);
}

#[test]
fn every_message_round_trips() {
    round_trip(Clock { clock: Time::from_secs_f64(3.25) });
    round_trip(Image::rgb8(header(), 4, 2, (0..24).collect()));
    round_trip(CameraInfo::pinhole(header(), 320, 180, 160.0));
    let pose = Pose { position: Point { x: 1.0, y: -2.0, z: 0.5 }, orientation: Quaternion::from_euler(0.1, -0.2, 1.3) };
    round_trip(PoseStamped { header: header(), pose });
    round_trip(Odometry {
        header: header(),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance { pose, covariance: Covariance::diagonal([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]) },
        twist: TwistWithCovariance {
            twist: Twist { linear: Vector3 { x: 10.0, y: 0.5, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: 0.3 } },
            covariance: Covariance::default(),
        },
    });
    round_trip(Path { header: header(), poses: vec![PoseStamped { header: header(), pose }; 5] });
    round_trip(CarControl { header: header(), throttle: 0.5, steering: -0.25 });
    round_trip(UavControl { header: header(), throttle: 0.6, aileron: 0.1, elevator: -0.2, rudder: 0.3 });
    round_trip(ControlModel {
        header: header(),
        format: "onnx".into(),
        version: 7,
        vehicle: "car".into(),
        feature_version: 1,
        data: vec![1, 2, 3],
    });
    round_trip(OilStatus {
        header: header(),
        round: 3,
        phase: "rehearse".into(),
        teacher_names: vec!["teacher1".into(), "teacher2".into()],
        teacher_values: vec![1.5, -2.0],
        selected_teacher: 0,
        learner_value: 1.0,
        advantage: -0.5,
        env_steps: 123_456,
    });
    round_trip(TrackInfo { header: header(), name: "test_1".into(), vehicle: "car".into(), lap_length_m: 812.5, width_m: 9.0, gates: 0 });
    round_trip(SimControl {
        header: header(),
        request_id: 4,
        op: "reset".into(),
        snapshot_id: 0,
        track: "car_train_2".into(),
        progress_m: 12.5,
    });
    round_trip(SimControlResult {
        header: header(),
        request_id: 4,
        op: "restore".into(),
        snapshot_id: 1,
        ok: true,
        message: String::new(),
        track: "car_train_2".into(),
        progress_m: 101.25,
        lap_length_m: 950.0,
    });
    round_trip(SimStep {
        header: header(),
        progress_m: 0.4,
        error_m: 0.2,
        forward_speed: 12.0,
        terminal: true,
        reason: "off road".into(),
        rejected: false,
    });
    round_trip(ModelStatus { header: header(), version: 9, active: false, message: "a uav model, this node drives a car".into() });
}

#[test]
fn quaternion_euler_round_trip() {
    let (r, p, y) = Quaternion::from_euler(0.3, -0.4, 2.5).to_euler();
    assert!((r - 0.3).abs() < 1e-12 && (p + 0.4).abs() < 1e-12 && (y - 2.5).abs() < 1e-12);
}

#[test]
fn definitions_follow_rosbag2() {
    let s = Image::SCHEMA;
    assert_eq!(s.dds_name(), "sensor_msgs::msg::dds_::Image_");
    let bar = "=".repeat(80);
    let want = format!(
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n\
         {bar}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
         {bar}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
    );
    assert_eq!(s.full_text(), want);
    // Each dependency once, even when reached twice (Header via Odometry and PoseStamped).
    let deps: Vec<&str> = Path::SCHEMA.all_dependencies().iter().map(|d| d.name).collect();
    assert_eq!(
        deps,
        [
            "std_msgs/msg/Header",
            "builtin_interfaces/msg/Time",
            "geometry_msgs/msg/PoseStamped",
            "geometry_msgs/msg/Pose",
            "geometry_msgs/msg/Point",
            "geometry_msgs/msg/Quaternion"
        ]
    );
    assert!(CarControl::SCHEMA.full_text().contains("float32 steering"));
    assert_eq!(CarControl::SCHEMA.dds_name(), "oil_msgs::msg::dds_::CarControl_");
}

#[test]
fn bad_data_is_an_error_not_a_panic() {
    assert!(matches!(decode::<Header>(&[0, 1]), Err(MsgError::TooShort(2))));
    assert!(matches!(decode::<Header>(&[9, 9, 0, 0, 1]), Err(MsgError::Encapsulation(9, 9))));
    let bytes = encode(&Image::rgb8(header(), 4, 2, vec![0; 24])).unwrap();
    for cut in [5, 20, bytes.len() - 1] {
        let e = decode::<Image>(&bytes[..cut]).unwrap_err();
        assert!(e.to_string().contains("sensor_msgs/msg/Image"), "{e}");
    }
    // A string length beyond the data.
    let mut evil = encode(&Header::new(Time::default(), "ab")).unwrap();
    evil[12] = 0xff;
    evil[13] = 0xff;
    assert!(decode::<Header>(&evil).is_err());
}

#[test]
fn image_check_names_the_problem() {
    let ok = Image::rgb8(header(), 4, 2, vec![0; 24]);
    ok.check(Some((4, 2, "rgb8"))).unwrap();
    let e = ok.check(Some((320, 180, "rgb8"))).unwrap_err().to_string();
    assert!(e.contains("4x2") && e.contains("320x180"), "{e}");
    let e = Image { encoding: "yuv422".into(), ..ok.clone() }.check(None).unwrap_err().to_string();
    assert!(e.contains("yuv422"), "{e}");
    let e = Image { data: vec![0; 23], ..ok.clone() }.check(None).unwrap_err().to_string();
    assert!(e.contains("23 data bytes"), "{e}");
    let e = Image { step: 8, ..ok.clone() }.check(None).unwrap_err().to_string();
    assert!(e.contains("step 8"), "{e}");
    let e = Image { encoding: "bgr8".into(), ..ok }.check(Some((4, 2, "rgb8"))).unwrap_err().to_string();
    assert!(e.contains("bgr8"), "{e}");
}
