//! Golden images: the camera's frames at fixed poses on generated tracks
//! hash to the values recorded when the renderer last changed on purpose, so
//! a faster renderer has to draw the same pixels; and rendering split into
//! bands of rows across threads gives the same image as in one piece.

use oil_core::{Orientation, VehicleKind};
use oil_sim::camera::CameraConfig;
use oil_sim::car::CarPose;
use oil_sim::render::{CarScene, RgbImage, SceneRenderer, UavScene};
use oil_sim::track::generate;
use oil_sim::uav::UavPose;
use oil_sim::{SimConfig, Simulator, Track};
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
