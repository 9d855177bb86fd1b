//! The perception pipeline on real renders: labels agree with the camera's
//! geometry, datasets are deterministic and read back, a tiny network
//! overfits a tiny dataset, the ONNX export run by tract equals burn's
//! forward pass (on wide images also with its first layer split per colour
//! channel), a wrong image is a clear error, and views kept from flights
//! (ground truth or perception in the loop) are the frames flown.

use nalgebra::Vector3;
use oil_core::{CarCommand, Command, Observation, Policy, VehicleKind};
use oil_perception::architecture::outputs;
use oil_perception::dataset::{camera_for, generate, track_poses, track_samples};
use oil_perception::direct_conv::Isa;
use oil_perception::{
    announced_samples, dataset_headers, fly, fly_traced, DatasetConfig, DatasetHeader, DatasetReader, DatasetWriter, InputSize, KeepViews,
    Kernels, LabelScale, PerceptionModel, PerceptionTrainConfig, PerceptionTrainer, Sample, ViewStorage,
};
use oil_sim::protocol::{evaluate, ProtocolConfig};
use oil_sim::render::SceneRenderer;
use oil_sim::{SimConfig, Simulator, Track};

/// The smallest input the five convolutions take, near it: quick to train.
const TINY: InputSize = InputSize { height: 64, width: 96 };

fn car_track() -> Track {
    Track::Car(oil_sim::track::generate::car_track("perception_test", 11).expect("track"))
}

/// A fresh scratch folder, removed again when dropped.
fn dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("oil-perception-{name}-")).tempdir().expect("scratch folder")
}

#[test]
fn centre_line_waypoints_project_onto_the_road_in_the_rendered_image() {
    let cfg = DatasetConfig { input: InputSize::PAPER, samples_per_track: 12, centre_share: 1.0, ..DatasetConfig::default() };
    let sim = SimConfig::for_vehicle(VehicleKind::Car);
    let cam = camera_for(&sim.camera, cfg.input);
    let mut checked = 0;
    for s in track_samples(&car_track(), &sim, &cfg, 0) {
        for w in s.waypoints.0 {
            let Some((u, v)) = cam.project_vehicle_point(&Vector3::new(w.x, w.y, 0.0)) else { continue };
            let (u, v) = (u.round() as i64, v.round() as i64);
            if u < 0 || v < 0 || u >= cam.width as i64 || v >= cam.height as i64 {
                continue;
            }
            let i = (v as usize * cam.width as usize + u as usize) * 3;
            let (r, g, b) = (s.rgb[i] as i32, s.rgb[i + 1] as i32, s.rgb[i + 2] as i32);
            let asphalt = (r - g).abs() < 25 && (g - b).abs() < 25 && r < 140;
            let centre_dash = r > 200 && g > 170 && b < 100;
            assert!(asphalt || centre_dash, "waypoint ({:.1}, {:.1}) falls on pixel ({u}, {v}) = ({r}, {g}, {b}), not road", w.x, w.y);
            checked += 1;
        }
    }
    assert!(checked >= 30, "only {checked} waypoints in view");
}

#[test]
fn a_dataset_is_deterministic_and_reads_back_with_its_labels() {
    let d = dir("dataset");
    let cfg = DatasetConfig { input: TINY, samples_per_track: 6, seed: 3, ..DatasetConfig::default() };
    let sim = SimConfig::for_vehicle(VehicleKind::Car);
    let tracks = [car_track()];
    let (a, b) = (d.path().join("a.mcap"), d.path().join("b.mcap"));
    assert_eq!(generate(VehicleKind::Car, &tracks, &sim, &cfg, &a, &mut |_| {}).unwrap(), 6);
    generate(VehicleKind::Car, &tracks, &sim, &cfg, &b, &mut |_| {}).unwrap();
    // Every message and the dataset record are the same (the files differ only in their own names).
    let content = |p: &std::path::Path| {
        let r = oil_bag::BagReader::open(p).unwrap();
        (r.read_all().unwrap(), r.metadata("oil_dataset").unwrap())
    };
    assert!(content(&a) == content(&b), "the same seed gives the same dataset");
    // Byte for byte, even when writing pauses (a slow renderer): chunks close by size only.
    std::fs::create_dir_all(d.path().join("slow")).unwrap();
    let slow = d.path().join("slow").join("a.mcap");
    generate(VehicleKind::Car, &tracks, &sim, &cfg, &slow, &mut |k| {
        if k == 3 {
            std::thread::sleep(std::time::Duration::from_millis(1100));
        }
    })
    .unwrap();
    assert!(std::fs::read(&a).unwrap() == std::fs::read(&slow).unwrap(), "the same dataset, the same bytes");
    let other = d.path().join("c.mcap");
    generate(VehicleKind::Car, &tracks, &sim, &DatasetConfig { seed: 4, ..cfg.clone() }, &other, &mut |_| {}).unwrap();
    assert!(content(&a).0 != content(&other).0, "another seed, other samples");

    let data = DatasetReader::open(&a).unwrap();
    assert_eq!((data.len(), data.input, data.vehicle, data.label_len()), (6, TINY, VehicleKind::Car, 10));
    let samples = track_samples(&tracks[0], &sim, &cfg, 0);
    for (i, s) in samples.iter().enumerate() {
        let (rgb, label) = data.sample(i).unwrap();
        assert_eq!(rgb, &s.rgb[..]);
        assert_eq!(label, &oil_perception::labels::label(VehicleKind::Car, &s.waypoints)[..]);
    }
    // A UAV track in a car dataset is refused; so is a file that is no dataset.
    let uav = Track::Uav(oil_sim::track::generate::uav_track("perception_uav", 2).unwrap());
    assert!(generate(VehicleKind::Car, &[uav], &sim, &cfg, &d.path().join("bad.mcap"), &mut |_| {}).is_err());
    let plain = d.path().join("plain.mcap");
    let w = oil_bag::BagWriter::create(&plain, &oil_bag::BagOptions::default()).unwrap();
    w.finish().unwrap();
    let err = DatasetReader::open(&plain).err().expect("no metadata");
    assert!(err.to_string().contains("oil_dataset"), "{err}");
}

#[test]
fn uav_views_are_shifted_up_and_down_and_tilted() {
    let track = Track::Uav(oil_sim::track::generate::uav_track("perception_uav", 5).unwrap());
    let sim = SimConfig::for_vehicle(VehicleKind::Uav);
    let cfg = DatasetConfig { input: TINY, samples_per_track: 20, centre_share: 0.0, ..DatasetConfig::default() };
    let samples = track_samples(&track, &sim, &cfg, 0);
    let labels: Vec<Vec<f32>> = samples.iter().map(|s| oil_perception::labels::label(VehicleKind::Uav, &s.waypoints)).collect();
    assert!(labels.iter().all(|l| l.len() == 15));
    // The first waypoint's height relative to the UAV spreads over the vertical shift.
    let z: Vec<f32> = labels.iter().map(|l| l[2]).collect();
    let (lo, hi) = z.iter().fold((f32::MAX, f32::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    assert!(hi - lo > 0.5, "heights {z:?}");
    let level = track_samples(&track, &sim, &DatasetConfig { uav_roll_deg: 0.0, uav_pitch_deg: [0.0, 0.0], ..cfg.clone() }, 0);
    assert!(samples.iter().zip(&level).any(|(a, b)| a.rgb != b.rgb), "tilting changes the views");
    // Flying attitudes (nose down) show more ground: the horizon sits higher in the image.
    let ground_rows = |cfg: &DatasetConfig| -> f32 {
        let views = track_samples(&track, &sim, cfg, 0);
        let w = TINY.width;
        let green = |p: &[u8]| p[1] as i32 > p[0] as i32 + 20 && p[1] as i32 > p[2] as i32 + 20;
        let rows = views.iter().map(|v| (0..TINY.height).filter(|r| green(&v.rgb[(r * w + w / 2) * 3..(r * w + w / 2) * 3 + 3])).count());
        rows.sum::<usize>() as f32 / views.len() as f32
    };
    let nose_down = ground_rows(&DatasetConfig { uav_pitch_deg: [20.0, 20.0], uav_roll_deg: 0.0, ..cfg.clone() });
    let flat = ground_rows(&DatasetConfig { uav_pitch_deg: [0.0, 0.0], uav_roll_deg: 0.0, ..cfg.clone() });
    assert!(nose_down > flat + 0.1 * TINY.height as f32, "ground rows: {nose_down} nose down vs {flat} level");
}

#[test]
fn a_share_of_the_uav_views_can_be_drawn_from_the_approaches_to_its_gates() {
    let track = Track::Uav(oil_sim::track::generate::uav_track("perception_uav", 5).unwrap());
    let Track::Uav(uav) = &track else { unreachable!() };
    let sim = SimConfig::for_vehicle(VehicleKind::Uav);
    let lap = track.length() as f64;
    assert_eq!(track.length(), Simulator::new(&track, sim.clone()).lap_length(), "the simulator's lap");
    let gates: Vec<f64> = uav.gate_arc_lengths().iter().map(|s| *s as f64).collect();
    let approach = 8.0;
    // Metres to the next gate along the racing line.
    let to_gate = |p: f64| gates.iter().map(|g| (g - p).rem_euclid(lap)).fold(f64::MAX, f64::min);
    let near_share = |cfg: &DatasetConfig| {
        let poses = track_poses(&track, cfg, 0);
        poses.iter().filter(|p| to_gate(p.progress) <= approach + 1e-3).count() as f64 / poses.len() as f64
    };
    let cfg = DatasetConfig { samples_per_track: 600, seed: 9, gate_approach_m: approach as f32, ..DatasetConfig::default() };
    let uniform = (gates.len() as f64 * approach / lap).min(1.0);
    assert!(uniform < 0.6, "the approaches cover {uniform} of the lap: too much for the test to tell");

    // All from the approaches: every pose within 8 m before a gate, and the
    // approaches covered from the gate back to 8 m out, off the line as anywhere.
    let all = DatasetConfig { gate_share: 1.0, ..cfg.clone() };
    let poses = track_poses(&track, &all, 0);
    assert!(poses.iter().all(|p| (0.0..lap).contains(&p.progress) && to_gate(p.progress) <= approach + 1e-3));
    let (near, far) = poses.iter().map(|p| to_gate(p.progress)).fold((f64::MAX, 0.0f64), |(a, b), d| (a.min(d), b.max(d)));
    assert!(near < 0.5 && far > approach - 0.5, "distances to the gate {near}..{far}");
    assert!(poses.iter().all(|p| p.lateral.abs() <= all.uav_lateral_m) && poses.iter().any(|p| p.lateral.abs() > 1.0));
    // Every gate's approach is drawn from.
    for g in &gates {
        assert!(poses.iter().any(|p| (g - p.progress).rem_euclid(lap) <= approach + 1e-3), "no view before the gate at {g} m");
    }

    // Half: half of them plus the uniform rest's share of the approaches.
    let half = near_share(&DatasetConfig { gate_share: 0.5, ..cfg.clone() });
    let expected = 0.5 + 0.5 * uniform;
    assert!((half - expected).abs() < 0.08, "{half} of the views before a gate, expected {expected}");
    // None: the lap uniformly, and the same poses whatever the approach length (nothing extra is drawn).
    let none = near_share(&cfg);
    assert!((none - uniform).abs() < 0.08, "{none} of the uniform views before a gate, expected {uniform}");
    assert_eq!(track_poses(&track, &cfg, 0), track_poses(&track, &DatasetConfig { gate_approach_m: 3.0, ..cfg.clone() }, 0));

    // The car has no gates: the share changes nothing.
    let car = car_track();
    assert_eq!(track_poses(&car, &cfg, 0), track_poses(&car, &all, 0));

    // A share outside 0-1 is refused, naming it, and writes nothing.
    let d = dir("gate-share");
    let out = d.path().join("bad.mcap");
    let bad = DatasetConfig { input: TINY, samples_per_track: 2, gate_share: 1.5, ..DatasetConfig::default() };
    let err = generate(VehicleKind::Uav, std::slice::from_ref(&track), &sim, &bad, &out, &mut |_| {}).expect_err("share 1.5");
    assert!(err.to_string().contains("gate_share 1.5"), "{err}");
    assert!(!out.exists());
}

/// A dataset of `samples` TINY car views in `d`, seeded.
fn tiny_car_dataset(d: &tempfile::TempDir, samples: usize, seed: u64) -> std::path::PathBuf {
    let cfg = DatasetConfig { input: TINY, samples_per_track: samples, seed, ..DatasetConfig::default() };
    let path = d.path().join("tiny.mcap");
    generate(VehicleKind::Car, &[car_track()], &SimConfig::for_vehicle(VehicleKind::Car), &cfg, &path, &mut |_| {}).unwrap();
    path
}

#[test]
fn training_on_compressed_views_is_training_on_raw_views() {
    let d = dir("compressed");
    let path = tiny_car_dataset(&d, 12, 2);
    let headers = dataset_headers(&[&path]).unwrap();
    let read = |storage| DatasetReader::read_all(&[&path], &headers, storage, |_| {}).unwrap();
    let (raw, packed) = (read(ViewStorage::Raw), read(ViewStorage::Compressed));
    let train = PerceptionTrainConfig { batch_size: 4, seed: 3, ..PerceptionTrainConfig::default() };
    let run = |data: &DatasetReader| {
        let mut t = PerceptionTrainer::new(TINY, outputs(VehicleKind::Car), train.clone()).unwrap();
        let mut epochs = oil_perception::epochs::EpochLoop::new(data, Some(data));
        let losses: Vec<_> = (0..2).map(|_| epochs.run_epoch(&mut t, &mut || {}).unwrap()).map(|r| (r.train_loss, r.test_loss)).collect();
        (losses, t.predict(data.batch(&[0, 5]).unwrap().0, 2))
    };
    assert_eq!(run(&packed), run(&raw), "the same losses and the same network, bit for bit");
}

#[test]
fn a_tiny_network_overfits_a_tiny_dataset_and_tract_runs_its_export_like_burn() {
    let d = dir("overfit");
    let path = tiny_car_dataset(&d, 8, 1);
    let data = DatasetReader::open(&path).unwrap();
    let all: Vec<usize> = (0..data.len()).collect();
    let (x, y) = data.batch(&all).unwrap();
    let train = PerceptionTrainConfig { learning_rate: 3e-4, batch_size: 8, dropout: 0.0, seed: 5, ..PerceptionTrainConfig::default() };
    // Each waypoint coordinate standardised (the default of `oil train-perception`).
    let scale = LabelScale::fit(data.labels(), 10).unwrap();
    let mut t = PerceptionTrainer::new(TINY, outputs(VehicleKind::Car), train.clone()).unwrap().with_label_scale(scale.clone()).unwrap();
    let first = t.step(x.clone(), y.clone(), data.len()).unwrap();
    let mut last = first;
    for _ in 0..150 {
        last = t.step(x.clone(), y.clone(), data.len()).unwrap();
    }
    assert!(last < 0.05 * first, "loss {first} -> {last}");
    // With the shape loss it overfits too, to other weights (the loss is wired in).
    let shaped = PerceptionTrainConfig { shape_weight: 1.0, ..train.clone() };
    let mut s = PerceptionTrainer::new(TINY, outputs(VehicleKind::Car), shaped).unwrap().with_label_scale(scale.clone()).unwrap();
    let shaped_first = s.step(x.clone(), y.clone(), data.len()).unwrap();
    assert_eq!(shaped_first, first, "the same network, the same position error before its first step");
    let mut shaped_last = shaped_first;
    for _ in 0..150 {
        shaped_last = s.step(x.clone(), y.clone(), data.len()).unwrap();
    }
    assert!(shaped_last < 0.05 * first && shaped_last != last, "with the shape loss: {first} -> {shaped_last} (without: {last})");

    let bytes = t.to_onnx(VehicleKind::Car, "test").unwrap();
    let model = PerceptionModel::from_bytes(&bytes).unwrap();
    assert_eq!((model.vehicle(), model.input()), (VehicleKind::Car, TINY));
    let burn = t.predict(x.clone(), data.len());
    for i in 0..data.len() {
        let px = TINY.pixels();
        let tract = model.run(&x[i * px..(i + 1) * px]).unwrap();
        for (a, b) in tract.iter().zip(&burn[i * 10..(i + 1) * 10]) {
            assert!((a - b).abs() < 1e-4 * (1.0 + b.abs()), "tract {a} vs burn {b}");
        }
        let (rgb, _) = data.sample(i).unwrap();
        let w = model.predict_rgb(&rgb, TINY.width as u32, TINY.height as u32).unwrap();
        assert!((w.0[2].x - tract[4]).abs() < 1e-6 && w.0[2].z == 0.0);
    }
    std::fs::write(d.path().join("tiny.onnx"), &bytes).unwrap();

    // Training goes on from the exported file: the same network (burn on the
    // read-back weights predicts what the original did), and it keeps learning.
    let mut resumed = PerceptionTrainer::from_onnx(&bytes, PerceptionTrainConfig { dropout: 0.0, ..train.clone() }).unwrap();
    assert_eq!((resumed.input(), resumed.outputs()), (TINY, 10));
    for (a, b) in resumed.predict(x.clone(), data.len()).iter().zip(&burn) {
        assert!((a - b).abs() < 1e-4 * (1.0 + b.abs()), "resumed {a} vs original {b}");
    }
    assert_eq!(resumed.label_scale(), &scale, "the label scale travels in the file's metadata");
    let again = resumed.step(x.clone(), y.clone(), data.len()).unwrap();
    assert!(again < 2.0 * last + 1e-3, "a resumed run starts where the first one ended: {again} vs {last}");
    use prost::Message;
    // A file without the scale (written before it was kept) learned in metres / 10.
    let mut proto = tract_onnx::pb::ModelProto::decode(bytes.as_slice()).unwrap();
    proto.metadata_props.clear();
    let old = PerceptionTrainer::from_onnx(&proto.encode_to_vec(), train.clone()).unwrap();
    assert_eq!(old.label_scale(), &LabelScale::uniform(10));
    for (a, b) in old.predict(x.clone(), data.len()).iter().zip(&burn) {
        assert!((a - b).abs() < 1e-4 * (1.0 + b.abs()), "read as uniform {a} vs original {b}");
    }
    // A malformed scale is refused, naming it.
    let mut proto = tract_onnx::pb::ModelProto::decode(bytes.as_slice()).unwrap();
    proto.metadata_props.iter_mut().filter(|p| p.key == "oil.label_std").for_each(|p| p.value = "1,2".into());
    let err = PerceptionTrainer::from_onnx(&proto.encode_to_vec(), train.clone()).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(err.contains("oil.label_std"), "{err}");
    // Not a network of ours: the error names the missing tensor.
    let mut proto = tract_onnx::pb::ModelProto::decode(bytes.as_slice()).unwrap();
    if let Some(g) = proto.graph.as_mut() {
        g.initializer.retain(|t| t.name != "fc1.bias");
    }
    let err = PerceptionTrainer::from_onnx(&proto.encode_to_vec(), train.clone()).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(err.contains("fc1.bias"), "{err}");
    assert!(PerceptionTrainer::from_onnx(b"not a model", train).is_err());
}

#[test]
fn hard_example_mining_learns_from_the_worst_read_views_only() {
    // Two images; the second's label is what the fresh network already
    // predicts (no loss), the first's is far from it.
    let n = 2;
    let x: Vec<f32> = (0..n * TINY.pixels()).map(|i| ((i * 7919) % 1000) as f32 / 1000.0).collect();
    let cfg = PerceptionTrainConfig { dropout: 0.0, seed: 9, ..PerceptionTrainConfig::default() };
    let fresh = |share: f64| PerceptionTrainer::new(TINY, 10, PerceptionTrainConfig { hard_share: share, ..cfg.clone() }).unwrap();
    let predicted = fresh(1.0).predict(x.clone(), n);
    let mut y = predicted.clone();
    y[..10].iter_mut().for_each(|v| *v += 3.0);
    // The same step with the easy image's label moved a little (still the
    // easier of the two): mining half the batch learns from the hard image
    // alone, so the step is the same; the whole batch learns from both.
    let mut y_moved = y.clone();
    y_moved[10..].iter_mut().for_each(|v| *v += 0.05);
    let after = |share: f64, y: &[f32]| {
        let mut t = fresh(share);
        t.step(x.clone(), y.to_vec(), n).unwrap();
        t.predict(x.clone(), n)
    };
    assert_eq!(after(0.5, &y), after(0.5, &y_moved), "mining: the easy image's label changes nothing");
    assert_ne!(after(1.0, &y), after(1.0, &y_moved), "the whole batch: it does");
    // And the step learns: the hard image's prediction moves towards its label.
    let err = |p: &[f32]| p[..10].iter().zip(&y[..10]).map(|(a, b)| (a - b).powi(2)).sum::<f32>();
    let (mined, before) = (err(&after(0.5, &y)), err(&predicted));
    assert!(mined < 0.5 * before, "the hard image's squared error: {before} before the step, {mined} after");
}

#[test]
fn a_fresh_network_passes_the_image_through_all_eight_layers() {
    // Regression: with burn's default +-1/sqrt(fan_in) initialisation the
    // signal shrank threefold per layer, the output was its bias whatever the
    // image, and training only ever learned the labels' mean.
    let t = PerceptionTrainer::new(InputSize::SMALL, 10, PerceptionTrainConfig::default()).unwrap();
    let n = 6;
    let x: Vec<f32> = (0..n * InputSize::SMALL.pixels()).map(|i| ((i * 7919) % 1000) as f32 / 1000.0).collect();
    let out = t.predict(x, n);
    let first: Vec<f32> = (0..n).map(|i| out[i * 10]).collect();
    let mean = first.iter().sum::<f32>() / n as f32;
    let sd = (first.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / n as f32).sqrt();
    eprintln!("output sd over images: {sd} m");
    assert!(sd > 0.05, "the output hardly depends on the image (sd {sd} m): the signal dies in the layers");
}

#[test]
fn tracts_time_is_told_layer_by_layer_under_the_files_layer_names() {
    let t = PerceptionTrainer::new(TINY, 10, PerceptionTrainConfig::default()).unwrap();
    let model = PerceptionModel::from_bytes(&t.to_onnx(VehicleKind::Car, "layers").unwrap()).unwrap();
    let x: Vec<f32> = (0..TINY.pixels()).map(|i| (i % 255) as f32 / 255.0).collect();
    let layers = model.layer_times(&x, 3).unwrap();
    let names: Vec<&str> = layers.iter().map(|(l, _)| l.as_str()).collect();
    // tract folds Flatten into fc0's input: nothing of its own is left to time
    assert_eq!(names, ["conv0", "conv1", "conv2", "conv3", "conv4", "fc0", "fc1", "fc2", "out"], "{layers:?}");
    assert!(layers.iter().all(|(_, ms)| ms.is_finite() && *ms > 0.0), "{layers:?}");
}

#[test]
fn a_wide_first_convolution_runs_per_colour_channel_with_the_files_outputs() {
    // 61x260: the first layer's output rows are 128 wide, the narrowest tract runs directly
    let wide = InputSize { height: 61, width: 260 };
    let t = PerceptionTrainer::new(wide, outputs(VehicleKind::Uav), PerceptionTrainConfig { seed: 3, ..Default::default() }).unwrap();
    let bytes = t.to_onnx(VehicleKind::Uav, "wide").unwrap();
    let split = PerceptionModel::from_bytes_with(&bytes, Kernels::Tract).unwrap();
    let whole = PerceptionModel::from_bytes_as_written(&bytes).unwrap();
    assert!(split.first_conv_per_channel() && !whole.first_conv_per_channel());
    assert!(split.direct_layers().is_empty() && whole.direct_layers().is_empty());
    // tract runs each part as its direct convolution (an upgrade that stops doing so fails here)
    let direct = |m: &PerceptionModel| m.layer_ops("conv0").iter().filter(|op| *op == "DirectSpatialConv").count();
    assert_eq!((direct(&split), direct(&whole)), (3, 0), "{:?} / {:?}", split.layer_ops("conv0"), whole.layer_ops("conv0"));
    for i in 0..3 {
        let x: Vec<f32> = (0..wide.pixels()).map(|k| ((k * 37 + i * 101) % 251) as f32 / 251.0).collect();
        let (a, b) = (split.run(&x).unwrap(), whole.run(&x).unwrap());
        let worst = a.iter().zip(&b).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "per channel {a:?}\nwhole {b:?}");
    }
    // its parts are still timed as the file's first layer
    let x = vec![0.5; wide.pixels()];
    let names: Vec<String> = split.layer_times(&x, 1).unwrap().into_iter().map(|(l, _)| l).collect();
    assert_eq!(names[..2], ["conv0", "conv1"], "{names:?}");
    // one pixel narrower rows (127) stay one convolution: three im2col ones would cost more
    let narrow = InputSize { height: 61, width: 258 };
    let t = PerceptionTrainer::new(narrow, outputs(VehicleKind::Car), PerceptionTrainConfig::default()).unwrap();
    let narrow = PerceptionModel::from_bytes_with(&t.to_onnx(VehicleKind::Car, "narrow").unwrap(), Kernels::Tract).unwrap();
    assert!(!narrow.first_conv_per_channel());
}

/// `bytes` with every bias set to small values of both signs (a fresh
/// network's are zero, which tract's optimiser removes).
fn with_biases(bytes: &[u8]) -> Vec<u8> {
    use prost::Message;
    let mut proto = tract_onnx::pb::ModelProto::decode(bytes).unwrap();
    for t in proto.graph.as_mut().unwrap().initializer.iter_mut().filter(|t| t.name.ends_with(".bias")) {
        let n = t.dims.iter().product::<i64>() as usize;
        t.raw_data.clear();
        t.float_data = (0..n).map(|i| ((i % 7) as f32 - 3.0) * 0.05).collect();
    }
    proto.encode_to_vec()
}

#[test]
fn layers_run_on_our_kernels_with_the_files_outputs() {
    let Some(isa) = Isa::detect() else {
        eprintln!("no AVX-512 or AVX2 here: the network runs on tract's kernels alone");
        return;
    };
    let every = ["conv0", "conv1", "conv2", "conv3", "conv4", "fc0", "fc1", "fc2", "out"];
    // AVX-512: every layer of both, the narrow rows of the later convolutions in filter tiles
    for input in [InputSize::SMALL, InputSize { height: 61, width: 260 }] {
        let t = PerceptionTrainer::new(input, outputs(VehicleKind::Uav), PerceptionTrainConfig { seed: 4, ..Default::default() }).unwrap();
        let bytes = with_biases(&t.to_onnx(VehicleKind::Uav, "direct").unwrap());
        let ours = PerceptionModel::from_bytes(&bytes).unwrap();
        let tracts = PerceptionModel::from_bytes_as_written(&bytes).unwrap();
        let direct: Vec<&str> = ours.direct_layers().iter().map(|l| l.as_str()).collect();
        match isa {
            Isa::Avx512 => assert_eq!(direct, every, "{input}"),
            Isa::Avx2 => assert!(["conv0", "conv1", "fc0", "fc1", "fc2", "out"].iter().all(|l| direct.contains(l)), "{input}: {direct:?}"),
        }
        assert!(!ours.first_conv_per_channel(), "no per-channel split beside our kernels");
        // one operator per layer: the bias and ReLU that follow are fused (a zero may stay, for other layers)
        for (layer, op) in [("conv0", "DirectConv"), ("fc0", "DirectDense"), ("fc1", "DirectDense"), ("out", "DirectDense")] {
            let ops: Vec<String> = ours.layer_ops(layer).into_iter().filter(|op| op != "Const").collect();
            assert_eq!(ops, [op], "{input} {layer}");
            assert!(!tracts.layer_ops(layer).iter().any(|o| o == op));
        }
        for i in 0..3 {
            let x: Vec<f32> = (0..input.pixels()).map(|k| ((k * 29 + i * 97) % 253) as f32 / 253.0).collect();
            let (a, b) = (ours.run(&x).unwrap(), tracts.run(&x).unwrap());
            let worst = a.iter().zip(&b).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
            assert!(worst < 1e-4, "{input}: ours {a:?}\ntract's {b:?}");
        }
        let names: Vec<String> = ours.layer_times(&vec![0.5; input.pixels()], 1).unwrap().into_iter().map(|(l, _)| l).collect();
        assert_eq!(names, every, "{names:?}");
    }
}

#[test]
fn wrong_images_and_models_are_clear_errors() {
    let err = Kernels::parse("gpu").unwrap_err().to_string();
    assert!(err.contains("`gpu`") && err.contains("fastest, avx2, tract, tract_as_written"), "{err}");
    assert_eq!(
        Kernels::NAMES.map(|n| Kernels::parse(n).unwrap()),
        [Kernels::Fastest, Kernels::Avx2, Kernels::Tract, Kernels::TractAsWritten]
    );
    let t = PerceptionTrainer::new(TINY, outputs(VehicleKind::Uav), PerceptionTrainConfig::default()).unwrap();
    let model = PerceptionModel::from_bytes(&t.to_onnx(VehicleKind::Uav, "uav").unwrap()).unwrap();
    assert_eq!(model.vehicle(), VehicleKind::Uav);
    let err = model.predict_rgb(&[0; 320 * 180 * 3], 320, 180).unwrap_err();
    assert!(err.to_string().contains("320x180 image, the model takes 96x64"), "{err}");
    let header = oil_msgs::std_msgs::Header::default();
    let mut img = oil_msgs::sensor_msgs::Image::rgb8(header, 96, 64, vec![0; 96 * 64 * 3]);
    assert!(model.predict_image(&img).is_ok());
    img.encoding = "mono8".into();
    assert!(model.predict_image(&img).unwrap_err().to_string().contains("encoding"));
    img.encoding = "rgb8".into();
    img.data.truncate(100);
    assert!(model.predict_image(&img).is_err());
    assert!(PerceptionModel::from_bytes(b"not a model").is_err());
    assert!(PerceptionTrainer::new(InputSize { height: 40, width: 40 }, 10, PerceptionTrainConfig::default()).is_err());
}

/// A car driver given by a function of the observation.
#[derive(Clone)]
struct Driver(&'static str, fn(&Observation) -> Command);

impl Policy for Driver {
    fn name(&self) -> &str {
        self.0
    }
    fn vehicle(&self) -> VehicleKind {
        VehicleKind::Car
    }
    fn act(&mut self, obs: &Observation, _dt: f32) -> Command {
        (self.1)(obs)
    }
    fn boxed_clone(&self) -> oil_core::BoxedPolicy {
        Box::new(self.clone())
    }
}

/// Steers at the second waypoint with a steady throttle; brakes when the
/// waypoints are not finite (a frame perception could not use).
fn pursuit() -> Driver {
    Driver("pursuit", |obs| {
        let w = obs.waypoints.0[1];
        if !obs.waypoints.is_finite() {
            return Command::Car(CarCommand::SAFE);
        }
        Command::Car(CarCommand { throttle: 0.4, steering: (1.5 * w.y.atan2(w.x)).clamp(-1.0, 1.0) })
    })
}

/// Half throttle, full left lock: circles, facing every way in turn.
fn circler() -> Driver {
    Driver("circler", |_| Command::Car(CarCommand { throttle: 0.5, steering: 1.0 }))
}

#[test]
fn a_flight_keeps_every_kth_frame_with_ground_truth_and_flies_as_without() {
    let (track, sim) = (car_track(), SimConfig::for_vehicle(VehicleKind::Car));
    let protocol = ProtocolConfig::default();
    let keep = KeepViews::every(TINY, 25);
    let flight = fly(&track, &sim, &protocol, &mut pursuit(), None, Some(keep));
    let plain = evaluate(&track, &sim, &protocol, &mut pursuit());
    assert_eq!((flight.result.score.clone(), flight.result.steps), (plain.score, plain.steps), "keeping views changes nothing");
    assert!(flight.result.steps > 100, "a real flight: {} steps", flight.result.steps);
    assert_eq!(flight.samples.len() as u64, flight.result.steps.div_ceil(25), "one view every 25 steps, the first included");
    assert_eq!(flight.perception_failures, 0);
    // The first view is the start: the rendered frame and the ground-truth waypoints there.
    let start = Simulator::new(&track, sim.clone());
    let frame = SceneRenderer::for_simulator(&start, camera_for(&sim.camera, TINY)).render(&start);
    assert_eq!((&flight.samples[0].rgb, flight.samples[0].waypoints), (&frame.data, start.observe().waypoints));
    let again = fly(&track, &sim, &protocol, &mut pursuit(), None, Some(keep));
    assert!(again.samples == flight.samples, "the same flight, the same views");

    // From perception (an untrained network): the views follow its flight,
    // labelled with ground truth, at the size asked for.
    let net = PerceptionTrainer::new(TINY, outputs(VehicleKind::Car), PerceptionTrainConfig::default()).unwrap();
    let model = PerceptionModel::from_bytes(&net.to_onnx(VehicleKind::Car, "untrained").unwrap()).unwrap();
    let seen = fly(&track, &sim, &protocol, &mut pursuit(), Some(&model), Some(keep));
    let unkept = fly(&track, &sim, &protocol, &mut pursuit(), Some(&model), None);
    assert_eq!((seen.result.score.clone(), seen.result.steps), (unkept.result.score, unkept.result.steps));
    assert!(unkept.samples.is_empty());
    assert!(seen.result.score != flight.result.score, "an untrained network drives otherwise than ground truth");
    assert_eq!((&seen.samples[0].rgb, seen.samples[0].waypoints), (&frame.data, start.observe().waypoints));
    let bigger = InputSize { height: 70, width: 112 };
    let other = fly(&track, &sim, &protocol, &mut pursuit(), Some(&model), Some(KeepViews::every(bigger, 25)));
    assert_eq!(other.result.score, seen.result.score, "a view of another size is rendered apart, the flight is the same");
    assert!(other.samples.iter().all(|s| s.rgb.len() == bigger.pixels()));
    assert_eq!(other.samples.len(), seen.samples.len());
}

#[test]
fn a_traced_flight_records_every_step_with_what_the_driver_saw_beside_the_truth() {
    let (track, sim) = (car_track(), SimConfig::for_vehicle(VehicleKind::Car));
    let protocol = ProtocolConfig::default();
    let plain = evaluate(&track, &sim, &protocol, &mut pursuit());
    let traced = fly_traced(&track, &sim, &protocol, &mut pursuit(), None);
    assert_eq!((traced.result.score.clone(), traced.result.steps), (plain.score, plain.steps), "tracing changes nothing");
    assert_eq!(traced.trace.len() as u64, traced.result.steps, "one row per control step");
    assert!(fly(&track, &sim, &protocol, &mut pursuit(), None, None).trace.is_empty());
    // From ground truth the driver saw the truth; the rows follow the trajectory.
    assert!(traced.trace.iter().all(|s| s.seen == s.truth));
    assert!(traced.trace.windows(2).all(|w| w[0].t < w[1].t));
    let start = Simulator::new(&track, sim.clone());
    assert_eq!((traced.trace[0].position, traced.trace[0].truth), (start.position(), start.observe().waypoints));
    // Each row's command is what the driver answers to what it saw.
    for s in traced.trace.iter().step_by(97) {
        let obs = Observation { waypoints: s.seen, state: s.state };
        assert_eq!(pursuit().act(&obs, sim.dt()), s.command);
    }
    // From perception (an untrained network) the seen waypoints are its predictions, not the truth.
    let net = PerceptionTrainer::new(TINY, outputs(VehicleKind::Car), PerceptionTrainConfig::default()).unwrap();
    let model = PerceptionModel::from_bytes(&net.to_onnx(VehicleKind::Car, "untrained").unwrap()).unwrap();
    let seen = fly_traced(&track, &sim, &protocol, &mut pursuit(), Some(&model));
    assert_eq!(seen.trace.len() as u64, seen.result.steps);
    let frame = SceneRenderer::for_simulator(&start, camera_for(&sim.camera, TINY)).render(&start);
    let first = model.predict_rgb(&frame.data, frame.width, frame.height).unwrap();
    assert_eq!((seen.trace[0].seen, seen.trace[0].truth), (first, start.observe().waypoints));
    assert!(seen.trace.iter().all(|s| s.seen != s.truth));
}

#[test]
fn flight_views_are_written_read_back_with_sampled_ones_and_mismatches_refused() {
    let d = dir("flights");
    let (track, sim) = (car_track(), SimConfig::for_vehicle(VehicleKind::Car));
    let flight = fly(&track, &sim, &ProtocolConfig::default(), &mut pursuit(), None, Some(KeepViews::every(TINY, 50)));
    let path = d.path().join("flights.mcap");
    let partial = d.path().join("flights.mcap.partial");
    let mut w = DatasetWriter::create(&path, VehicleKind::Car, TINY).unwrap();
    for s in &flight.samples {
        w.write(s).unwrap();
    }
    let wrong = Sample { rgb: vec![0; 10], waypoints: flight.samples[0].waypoints };
    let err = w.write(&wrong).unwrap_err().to_string();
    assert!(err.contains("10 bytes") && err.contains("64x96"), "{err}");
    // Until it is finished the bag is only the partial file, and a second writer is refused.
    assert!(partial.exists() && !path.exists());
    let err = DatasetWriter::create(&path, VehicleKind::Car, TINY).err().expect("a second writer").to_string();
    assert!(err.contains("flights.mcap.partial exists") && err.contains("stopped before it finished"), "{err}");
    assert_eq!(w.finish(Default::default()).unwrap(), flight.samples.len() as u64, "the refused sample is not written");
    assert!(path.exists() && !partial.exists());
    let rosbag2 = oil_bag::BagReader::open(&path).unwrap().metadata("rosbag2").unwrap().expect("rosbag2 metadata");
    let yaml = rosbag2.values().cloned().collect::<String>();
    assert!(yaml.contains("flights.mcap") && !yaml.contains("partial"), "the bag names its final file: {yaml}");
    // A writer given up on (an error on the way) takes its partial file with it.
    let gone = d.path().join("gone.mcap");
    let mut w = DatasetWriter::create(&gone, VehicleKind::Car, TINY).unwrap();
    w.write(&flight.samples[0]).unwrap();
    drop(w);
    assert!(!gone.exists() && !d.path().join("gone.mcap.partial").exists());
    let sampled = d.path().join("sampled.mcap");
    let cfg = DatasetConfig { input: TINY, samples_per_track: 4, ..DatasetConfig::default() };
    generate(VehicleKind::Car, std::slice::from_ref(&track), &sim, &cfg, &sampled, &mut |_| {}).unwrap();
    let both = DatasetReader::open_all(&[&sampled, &path]).unwrap();
    assert_eq!(both.len(), 4 + flight.samples.len());
    let (rgb, label) = both.sample(4).unwrap();
    assert_eq!(
        (&rgb[..], label),
        (&flight.samples[0].rgb[..], &oil_perception::labels::label(VehicleKind::Car, &flight.samples[0].waypoints)[..])
    );
    let small = d.path().join("small.mcap");
    generate(VehicleKind::Car, &[track], &sim, &DatasetConfig { input: InputSize { height: 61, width: 61 }, ..cfg }, &small, &mut |_| {})
        .unwrap();
    let err = DatasetReader::open_all(&[&sampled, &small]).err().expect("two input sizes").to_string();
    assert!(err.contains("small.mcap holds car 61x61 images") && err.contains("car 64x96"), "{err}");
    // What the bags hold, from their metadata alone: what training checks against the memory left.
    let h = DatasetHeader::read(&sampled).unwrap();
    assert_eq!(h, DatasetHeader { vehicle: VehicleKind::Car, input: TINY, samples: Some(4) });
    assert_eq!(h.bytes_for(4), 4 * (64 * 96 * 3 + 10 * 4));
    let headers = dataset_headers(&[&sampled, &path]).unwrap();
    assert_eq!(headers.iter().filter_map(|h| h.samples).sum::<u64>(), both.len() as u64);
    let mut seen = Vec::new();
    let again = DatasetReader::open_all_with(&[&sampled, &path], |n| seen.push(n)).unwrap();
    assert_eq!((again.len(), again.sample(4).unwrap()), (both.len(), both.sample(4).unwrap()));
    assert_eq!(seen.last(), Some(&(both.len() as u64)), "the progress ends at every sample read");
    assert_eq!(announced_samples(&headers), both.len() as u64);
    let read = DatasetReader::read_all(&[&sampled, &path], &headers, ViewStorage::Raw, |_| {}).unwrap();
    assert_eq!((read.len(), read.sample(4).unwrap()), (both.len(), both.sample(4).unwrap()), "the headers looked at first read the same");
    // Held compressed: every view and label the same, in a fraction of the memory.
    let packed = DatasetReader::read_all(&[&sampled, &path], &headers, ViewStorage::Compressed, |_| {}).unwrap();
    assert_eq!((packed.len(), packed.storage(), read.storage()), (both.len(), ViewStorage::Compressed, ViewStorage::Raw));
    for i in 0..both.len() {
        assert_eq!(packed.sample(i).unwrap(), both.sample(i).unwrap(), "sample {i}");
    }
    assert!(packed.view_bytes() * 2 < read.view_bytes(), "{} of {} bytes", packed.view_bytes(), read.view_bytes());
    let err = DatasetReader::read_all(&[&sampled], &headers, ViewStorage::Raw, |_| {}).err().expect("headers of other bags").to_string();
    assert!(err.contains("2 headers for 1 datasets"), "{err}");
}

#[test]
fn a_dataset_announcing_more_samples_than_memory_holds_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("huge.mcap");
    let file = std::fs::File::create(&path).unwrap();
    let mut bag = oil_bag::BagWriter::new(std::io::BufWriter::new(file), &oil_bag::BagOptions::default()).unwrap();
    let meta: std::collections::BTreeMap<String, String> =
        [("vehicle", "car"), ("height", "64"), ("width", "96"), ("samples", "18446744073709551615")]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
    bag.write_metadata("oil_dataset", meta).unwrap();
    bag.finish().unwrap();
    let err = DatasetReader::open(&path).err().expect("no memory for that").to_string();
    assert!(err.contains("18446744073709551615 samples of 64x96") && err.contains("do not fit in memory"), "{err}");
    assert!(err.contains("read fewer datasets"), "{err}");
}

#[test]
fn views_facing_away_from_the_line_are_dropped() {
    let (track, sim) = (car_track(), SimConfig::for_vehicle(VehicleKind::Car));
    let protocol = ProtocolConfig { car_checkpoint_timeout_s: 4.0, ..ProtocolConfig::default() };
    let strict = fly(&track, &sim, &protocol, &mut circler(), None, Some(KeepViews::every(TINY, 10)));
    assert!(strict.facing_away > 0, "a circling car faces away from the line");
    for s in &strict.samples {
        let w = s.waypoints.0[0];
        assert!(w.y.atan2(w.x).abs().to_degrees() <= KeepViews::DEFAULT_MAX_ANGLE_DEG, "kept a view facing {w:?}");
    }
    let all = fly(&track, &sim, &protocol, &mut circler(), None, Some(KeepViews { max_angle_deg: 180.0, ..KeepViews::every(TINY, 10) }));
    assert_eq!(all.facing_away, 0);
    assert_eq!(all.samples.len() as u64, strict.samples.len() as u64 + strict.facing_away, "the same flight, all its views");
    assert_eq!(all.result.steps.div_ceil(10), all.samples.len() as u64);
}

#[test]
fn corners_are_kept_more_densely_when_asked_and_the_rest_as_before() {
    let (track, sim) = (car_track(), SimConfig::for_vehicle(VehicleKind::Car));
    let protocol = ProtocolConfig::default();
    let angle = 10.0;
    let corner = |s: &Sample| {
        let w = s.waypoints.0[s.waypoints.0.len() - 1];
        w.y.atan2(w.x).abs().to_degrees() >= angle
    };
    let plain = KeepViews { turn_angle_deg: angle, ..KeepViews::every(TINY, 10) };
    let even = fly(&track, &sim, &protocol, &mut pursuit(), None, Some(plain));
    let dense = fly(&track, &sim, &protocol, &mut pursuit(), None, Some(KeepViews { turn_every: 1, ..plain }));
    assert_eq!(even.result.steps, dense.result.steps, "keeping views does not change the flight");
    let (even_corners, dense_corners) =
        (even.samples.iter().filter(|s| corner(s)).count(), dense.samples.iter().filter(|s| corner(s)).count());
    eprintln!("{} views, {even_corners} in corners; every corner frame: {dense_corners}", even.samples.len());
    assert!(even_corners > 0 && dense_corners >= 8 * even_corners, "{even_corners} -> {dense_corners} corner views");
    let straight = |f: &oil_perception::Flight| f.samples.iter().filter(|s| !corner(s)).map(|s| s.waypoints).collect::<Vec<_>>();
    assert_eq!(straight(&even), straight(&dense), "elsewhere the same frames");
}
