//! Golden images: the camera's frames at fixed poses on generated tracks
//! hash to the values recorded when the renderer last changed on purpose, so
//! a faster renderer has to draw the same pixels; and rendering split into
//! bands of rows across threads gives the same image as in one piece.

use oil_core::{Orientation, VehicleKind};
use oil_sim::camera::CameraConfig;
use oil_sim::car::CarPose;
use oil_sim::render::{CarScene, Kernels, RgbImage, SceneRenderer, UavScene};
use oil_sim::track::generate;
use oil_sim::uav::UavPose;
use oil_sim::{SimConfig, Simulator, Track};
use rand::{Rng, SeedableRng};
use std::sync::Arc;

/// FNV-1a, 64 bits: a change of any byte changes it.
fn fnv1a(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// Three views of a generated car track: along it, a little off the centre and turned.
fn car_frames() -> Vec<RgbImage> {
    let track = Arc::new(generate::car_track("golden", 11).expect("track"));
    let scene = CarScene::new(track.clone(), CameraConfig::car());
    let cl = track.centerline();
    [0.0f32, 0.3, 0.6]
        .iter()
        .map(|f| {
            let s = f * cl.length();
            let p = cl.point_at(s);
            scene.render(&CarPose { x: p.x + 0.7, y: p.y, yaw: cl.heading_at(s) + 0.05 })
        })
        .collect()
}

/// Three views of a generated UAV track: 8 m before each of its first gates, rolled and pitched a little.
fn uav_frames() -> Vec<RgbImage> {
    let track = Arc::new(generate::uav_track("golden", 3).expect("track"));
    let scene = UavScene::new(track.clone(), CameraConfig::uav());
    track
        .gates
        .iter()
        .take(3)
        .map(|g| {
            let yaw = g.yaw_deg.to_radians();
            let position = [g.position[0] - 8.0 * yaw.cos(), g.position[1] - 8.0 * yaw.sin(), g.position[2] + 0.5];
            scene.render(&UavPose { position, orientation: Orientation { roll: 0.05, pitch: -0.05, yaw } })
        })
        .collect()
}

/// Recorded from the renderer of 5c8f227.
const CAR: [u64; 3] = [0x7569_bf48_d853_e652, 0xdacb_36e3_0833_686e, 0x36eb_06a3_5232_b0c5];
const UAV: [u64; 3] = [0x4c3f_303e_454d_51c5, 0xfcf0_365b_11be_f290, 0x0f72_9521_95f7_7e8b];

/// Sixty car views around a generated track: on the road, on the kerbs and
/// off it (up to 9 m from the centre), turned up to 0.6 rad either way.
fn car_lap(kernels: Kernels) -> Vec<RgbImage> {
    let track = Arc::new(generate::car_track("golden lap", 17).expect("track"));
    let scene = CarScene::new(track.clone(), CameraConfig::car()).with_kernels(kernels);
    let cl = track.centerline();
    (0..60)
        .map(|k| {
            let s = k as f32 / 60.0 * cl.length();
            let (p, heading) = (cl.point_at(s), cl.heading_at(s));
            let lateral = 9.0 * ((k as f32) * 0.7).sin();
            let (x, y) = (p.x - lateral * heading.sin(), p.y + lateral * heading.cos());
            scene.render(&CarPose { x, y, yaw: heading + 0.6 * ((k as f32) * 1.3).cos() })
        })
        .collect()
}

/// Sixty UAV views along a generated course: from each gate to the next
/// (through the openings, where gates fill the frame), rolled, pitched and
/// turned, low over the cones and high above the course.
fn uav_course(kernels: Kernels) -> Vec<RgbImage> {
    let track = Arc::new(generate::uav_track("golden course", 8).expect("track"));
    let scene = UavScene::new(track.clone(), CameraConfig::uav()).with_kernels(kernels);
    let n = track.gates.len();
    (0..60)
        .map(|k| {
            let (a, b) = (&track.gates[k / 5 % n], &track.gates[(k / 5 + 1) % n]);
            let f = (k % 5) as f32 / 5.0;
            let mut position = [0.0f32; 3];
            for (i, p) in position.iter_mut().enumerate() {
                *p = a.position[i] + f * (b.position[i] - a.position[i]);
            }
            position[2] = match k % 6 {
                0 => 0.4,
                5 => 25.0,
                _ => position[2] + 0.3 * (k as f32).sin(),
            };
            let yaw = (b.position[1] - a.position[1]).atan2(b.position[0] - a.position[0]) + 0.5 * ((k as f32) * 0.9).sin();
            let pitch = if k % 6 == 5 { 0.9 } else { 0.3 * ((k as f32) * 1.7).cos() };
            scene.render(&UavPose { position, orientation: Orientation { roll: 0.4 * ((k as f32) * 0.5).sin(), pitch, yaw } })
        })
        .collect()
}

/// One hash of a sequence of frames.
fn hash_all(frames: &[RgbImage]) -> u64 {
    fnv1a(&frames.iter().flat_map(|f| fnv1a(&f.data).to_le_bytes()).collect::<Vec<u8>>())
}

/// Colours in `img`: a view of a scene has many, a blank or broken frame few.
fn colours(img: &RgbImage) -> usize {
    img.data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect::<std::collections::HashSet<_>>().len()
}

#[test]
fn the_cameras_frames_are_the_recorded_golden_images() {
    let (car_frames, uav_frames) = (car_frames(), uav_frames());
    for f in car_frames.iter().chain(&uav_frames) {
        assert!(colours(f) > 100, "a frame of {} colours is no view of the scene", colours(f));
    }
    let car: Vec<u64> = car_frames.iter().map(|i| fnv1a(&i.data)).collect();
    let uav: Vec<u64> = uav_frames.iter().map(|i| fnv1a(&i.data)).collect();
    assert_eq!(car, CAR, "the car's frames changed: {car:#x?}");
    assert_eq!(uav, UAV, "the UAV's frames changed: {uav:#x?}");
}

/// Recorded from the renderer of b02a22e (the last before it was made faster).
const CAR_LAP: u64 = 0x2a03a774912b31d8;
const UAV_COURSE: u64 = 0x72eef19bfa21c8f7;

#[test]
fn a_lap_of_car_views_and_a_course_of_uav_views_are_the_recorded_golden_images() {
    // This CPU's best kernels, then the portable ones any CPU runs.
    for kernels in [Kernels::detect(), Kernels::Portable] {
        let (lap, course) = (car_lap(kernels), uav_course(kernels));
        for f in lap.iter().chain(&course) {
            assert!(colours(f) > 20, "a frame of {} colours is no view of the scene", colours(f));
        }
        assert_eq!((hash_all(&lap), hash_all(&course)), (CAR_LAP, UAV_COURSE), "the frames changed ({kernels:?} kernels)");
    }
}

/// Renders `pose` with the portable kernels and with AVX2 and checks they
/// drew the same bytes.
fn same_with_both_kernels<P: std::fmt::Debug>(what: &str, pose: &P, portable: RgbImage, avx2: RgbImage) {
    if portable != avx2 {
        let first = portable.data.iter().zip(&avx2.data).position(|(a, b)| a != b).unwrap_or(0) / 3;
        panic!(
            "{what} at {pose:?}: the kernels differ first at pixel ({}, {})",
            first as u32 % portable.width,
            first as u32 / portable.width
        );
    }
}

#[test]
fn the_avx2_kernels_draw_what_the_portable_ones_draw_from_anywhere() {
    if !Kernels::Avx2.available() {
        eprintln!("no AVX2 on this CPU: only the portable kernels run here (the golden images test them)");
        return;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    // The car: anywhere near the track and far off it, any heading; lanes
    // beyond the vector conversions' range; a heading that is not finite.
    let track = Arc::new(generate::car_track("kernels", 29).expect("track"));
    let (portable, avx2) = (
        CarScene::new(track.clone(), CameraConfig::car()).with_kernels(Kernels::Portable),
        CarScene::new(track.clone(), CameraConfig::car()),
    );
    let cl = track.centerline();
    let mut poses: Vec<CarPose> = (0..150)
        .map(|_| {
            let p = cl.point_at(rng.random_range(0.0..cl.length()));
            let off = rng.random_range(0.0..1.0f32).powi(3) * 80.0;
            let a = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
            CarPose { x: p.x + off * a.cos(), y: p.y + off * a.sin(), yaw: rng.random_range(-4.0..4.0) }
        })
        .collect();
    poses.extend([
        CarPose { x: 3e9, y: -2e9, yaw: 0.3 },
        CarPose { x: 1.2e6, y: 5.0, yaw: 2.0 },
        CarPose { x: 10.0, y: 10.0, yaw: f32::NAN },
    ]);
    for pose in &poses {
        same_with_both_kernels("the car", pose, portable.render(pose), avx2.render(pose));
    }
    // The UAV: over the course at any height and attitude, inside gates,
    // below the ground, far above it.
    let track = Arc::new(generate::uav_track("kernels", 31).expect("track"));
    let (portable, avx2) = (
        UavScene::new(track.clone(), CameraConfig::uav()).with_kernels(Kernels::Portable),
        UavScene::new(track.clone(), CameraConfig::uav()),
    );
    let mut poses: Vec<UavPose> = (0..150)
        .map(|k| {
            let g = &track.gates[k % track.gates.len()];
            let reach = if k % 3 == 0 { 0.8 } else { 30.0 };
            let position = [
                g.position[0] + rng.random_range(-reach..reach),
                g.position[1] + rng.random_range(-reach..reach),
                if k % 3 == 0 { g.position[2] } else { rng.random_range(-1.0..40.0) },
            ];
            let orientation =
                Orientation { roll: rng.random_range(-1.5..1.5), pitch: rng.random_range(-1.5..1.5), yaw: rng.random_range(-4.0..4.0) };
            UavPose { position, orientation }
        })
        .collect();
    poses.push(UavPose { position: [2e9, 1e9, 5.0], orientation: Orientation { roll: 0.1, pitch: 0.2, yaw: 0.3 } });
    poses.push(UavPose { position: [0.0, 0.0, 1e7], orientation: Orientation { roll: 0.0, pitch: 1.4, yaw: 0.0 } });
    for pose in &poses {
        same_with_both_kernels("the UAV", pose, portable.render(pose), avx2.render(pose));
    }
}

#[test]
fn frames_rendered_in_bands_across_threads_are_the_frame_rendered_whole() {
    for (vehicle, track) in [
        (VehicleKind::Car, Track::Car(generate::car_track("bands", 5).expect("track"))),
        (VehicleKind::Uav, Track::Uav(generate::uav_track("bands", 5).expect("track"))),
    ] {
        let sim = Simulator::new(&track, SimConfig::for_vehicle(vehicle));
        let renderer = SceneRenderer::for_simulator(&sim, SimConfig::for_vehicle(vehicle).camera);
        let whole = renderer.render(&sim);
        assert!(colours(&whole) > 100, "{vehicle}: a blank frame proves nothing");
        // Bands of every size: one row, uneven, more bands than threads.
        for bands in [2, 3, 7, 64, whole.height as usize] {
            let mut img = RgbImage::new(whole.width, whole.height);
            renderer.render_into_parallel(&sim, &mut img, bands);
            assert!(img == whole, "{vehicle}: {bands} bands drew another image");
        }
        // A wrong-sized image is left as it is.
        let mut small = RgbImage::new(whole.width / 2, whole.height);
        renderer.render_into_parallel(&sim, &mut small, 2);
        assert!(small.data.iter().all(|b| *b == 0));
    }
}
