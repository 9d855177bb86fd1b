//! Auto-labelled perception data. Poses are sampled uniformly along each
//! track — a share on the centre line, the rest shifted sideways and turned
//! (the UAV also up or down, rolled and pitched) so that the views a
//! drifting vehicle sees are covered; for the UAV a share can be drawn from
//! the approaches to its gates instead, where a flight needs the line most
//! precisely ([`DatasetConfig::gate_share`]) — the camera image
//! is rendered at the network's input size and the simulator's ground-truth
//! waypoints are the label. Deterministic from the seed.
//!
//! Stored as a ROS 2 bag: per sample a sensor_msgs/Image on
//! `/camera/image_raw` and a nav_msgs/Path of the waypoints (heading frame)
//! on `/waypoints` with the same stamp (the sample's index in ms), and an
//! `oil_dataset` metadata record (vehicle, input size, seed, sample count).
//! Foxglove shows it; [`DatasetReader`] reads it back chunk by chunk. A bag
//! is written as `NAME.partial` and renamed to `NAME` once complete, so a
//! run that is stopped leaves no half dataset under the name training reads.

use crate::architecture::InputSize;
use crate::labels::{image_input, label};
use crate::view_store::{ViewStorage, ViewStore};
use crate::PerceptionError;
use oil_bag::{BagOptions, BagReader, BagWriter, QosDescription};
use oil_core::{VehicleKind, Waypoint, Waypoints, NUM_WAYPOINTS};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::geometry_msgs::{Point, Pose, PoseStamped};
use oil_msgs::nav_msgs::Path as PathMsg;
use oil_msgs::sensor_msgs::Image;
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_sim::camera::CameraConfig;
use oil_sim::render::SceneRenderer;
use oil_sim::{SimConfig, Simulator, Track};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How poses are sampled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DatasetConfig {
    /// The network input size the images are rendered at.
    pub input: InputSize,
    /// Poses drawn per track.
    pub samples_per_track: usize,
    /// Share of samples on the centre line, heading along the track.
    pub centre_share: f64,
    /// Largest sideways shift: a fraction of the car's half road width ...
    pub car_lateral_share: f32,
    /// ... or metres for the UAV.
    pub uav_lateral_m: f32,
    /// UAV: largest shift up or down from the racing line, metres.
    pub uav_vertical_m: f32,
    /// UAV: largest roll either way, degrees.
    pub uav_roll_deg: f32,
    /// UAV: the range pitch is drawn from, degrees, positive nose down: the
    /// attitudes it flies at (a quad pitches forward to fly forward; the
    /// committed teachers hold 8-30 degrees), since the camera on the
    /// airframe sees the world through them. Drawn for every UAV sample.
    pub uav_pitch_deg: [f32; 2],
    /// Largest turn away from the track direction, degrees.
    pub heading_deg: f32,
    /// UAV: share of samples drawn from the approach to a gate (a gate
    /// chosen uniformly, then a point up to [`Self::gate_approach_m`] before
    /// it along the racing line) instead of anywhere along the lap: the
    /// views where a decimetre of error decides between flying through and
    /// hitting the frame. 0 (the default) samples the lap uniformly and
    /// draws nothing extra, so older datasets regenerate bit for bit.
    pub gate_share: f64,
    /// UAV: how far before a gate its approach begins, metres along the racing line.
    pub gate_approach_m: f32,
    /// Seed of the pose sampling.
    pub seed: u64,
}

impl Default for DatasetConfig {
    fn default() -> Self {
        DatasetConfig {
            input: InputSize::PAPER,
            samples_per_track: 500,
            centre_share: 0.3,
            car_lateral_share: 0.7,
            uav_lateral_m: 2.0,
            uav_vertical_m: 1.0,
            uav_roll_deg: 10.0,
            uav_pitch_deg: [-5.0, 30.0],
            heading_deg: 15.0,
            gate_share: 0.0,
            gate_approach_m: 12.0,
            seed: 0,
        }
    }
}

/// The camera of `cfg` rendering at `input` (intrinsics scaled with the image).
pub fn camera_for(cfg: &CameraConfig, input: InputSize) -> CameraConfig {
    let (sx, sy) = (input.width as f32 / cfg.width as f32, input.height as f32 / cfg.height as f32);
    CameraConfig {
        width: input.width as u32,
        height: input.height as u32,
        fx: cfg.fx * sx,
        fy: cfg.fy * sy,
        cx: cfg.cx * sx,
        cy: cfg.cy * sy,
        ..cfg.clone()
    }
}

/// One labelled sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// rgb8, row-major, packed.
    pub rgb: Vec<u8>,
    /// The ground-truth waypoints it shows, metres.
    pub waypoints: Waypoints,
}

fn path_msg(w: &Waypoints, stamp: Time) -> PathMsg {
    let header = Header::new(stamp, "base_link");
    let poses =
        w.0.iter()
            .map(|p| PoseStamped {
                header: header.clone(),
                pose: Pose { position: Point { x: p.x as f64, y: p.y as f64, z: p.z as f64 }, ..Pose::default() },
            })
            .collect();
    PathMsg { header, poses }
}

/// The waypoints of a Path of exactly five finite poses.
pub fn waypoints_of(p: &PathMsg) -> Option<Waypoints> {
    if p.poses.len() != NUM_WAYPOINTS {
        return None;
    }
    let mut w = Waypoints::default();
    for (i, q) in p.poses.iter().enumerate() {
        let q = &q.pose.position;
        w.0[i] = Waypoint { x: q.x as f32, y: q.y as f32, z: q.z as f32 };
    }
    w.0.iter().all(|p| p.x.is_finite() && p.y.is_finite() && p.z.is_finite()).then_some(w)
}

/// Where one sample's camera is placed: along the track's line and off it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledPose {
    /// Metres along the line (the car's centre line, the UAV's racing line), within one lap.
    pub progress: f64,
    /// Metres to the left of the line.
    pub lateral: f32,
    /// UAV: metres above the line (0 for the car).
    pub vertical: f32,
    /// Radians, counter-clockwise from the line's direction.
    pub heading: f32,
    /// UAV: radians (0 for the car).
    pub roll: f32,
    /// UAV: radians, positive nose down (0 for the car).
    pub pitch: f32,
}

/// The poses of one track's samples (its own generator, so tracks can be
/// made in any order).
pub fn track_poses(track: &Track, cfg: &DatasetConfig, track_index: usize) -> Vec<SampledPose> {
    let lap = track.length() as f64;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (track_index as u64 + 1));
    let max_lateral = match track {
        Track::Car(t) => cfg.car_lateral_share * t.width_m / 2.0,
        Track::Uav(_) => cfg.uav_lateral_m,
    };
    let max_heading = cfg.heading_deg.to_radians();
    let max_roll = cfg.uav_roll_deg.to_radians();
    let [pitch_lo, pitch_hi] = cfg.uav_pitch_deg.map(f32::to_radians);
    // Nothing is drawn for the gates at a share of 0: the same seed gives
    // the same poses as before the share existed.
    let gates: &[f32] = match track {
        Track::Uav(t) if cfg.gate_share > 0.0 => t.gate_arc_lengths(),
        _ => &[],
    };
    let approach = cfg.gate_approach_m.max(0.0) as f64;
    (0..cfg.samples_per_track)
        .map(|_| {
            let near_gate = !gates.is_empty() && rng.random_bool(cfg.gate_share.clamp(0.0, 1.0));
            let progress = if near_gate {
                let gate = gates[rng.random_range(0..gates.len())] as f64;
                (gate - rng.random_range(0.0..=approach)).rem_euclid(lap)
            } else {
                rng.random_range(0.0..lap)
            };
            let centre = rng.random_bool(cfg.centre_share.clamp(0.0, 1.0));
            let mut draw = |max: f32| if centre { 0.0 } else { rng.random_range(-1.0f32..=1.0) * max };
            let (lateral, heading) = (draw(max_lateral), draw(max_heading));
            let (vertical, roll) = match track {
                Track::Car(_) => (0.0, 0.0),
                Track::Uav(_) => (draw(cfg.uav_vertical_m), draw(max_roll)),
            };
            let pitch = match track {
                Track::Car(_) => 0.0,
                Track::Uav(_) if pitch_hi > pitch_lo => rng.random_range(pitch_lo..=pitch_hi),
                Track::Uav(_) => pitch_lo,
            };
            SampledPose { progress, lateral, vertical, heading, roll, pitch }
        })
        .collect()
}

/// Renders the samples of one track at the poses of [`track_poses`].
pub fn track_samples(track: &Track, sim_cfg: &SimConfig, cfg: &DatasetConfig, track_index: usize) -> Vec<Sample> {
    let mut sim = Simulator::new(track, sim_cfg.clone());
    let renderer = SceneRenderer::for_simulator(&sim, camera_for(&sim_cfg.camera, cfg.input));
    track_poses(track, cfg, track_index)
        .into_iter()
        .map(|p| {
            sim.place_with_attitude(p.progress, p.lateral, p.vertical, p.heading, p.roll, p.pitch);
            let waypoints = sim.observe().waypoints;
            Sample { rgb: renderer.render(&sim).data, waypoints }
        })
        .collect()
}

/// Writes labelled samples to a dataset bag, one Image and one Path per
/// sample with the same stamp (the sample's index in ms).
pub struct DatasetWriter {
    /// `None` once finished.
    bag: Option<BagWriter<std::io::BufWriter<std::fs::File>>>,
    out: PathBuf,
    partial: PathBuf,
    images: u16,
    paths: u16,
    vehicle: VehicleKind,
    input: InputSize,
    n: u64,
}

impl DatasetWriter {
    /// Starts the bag for `out` (as `out.partial`, renamed by [`finish`](Self::finish))
    /// for `vehicle`'s images of size `input`. A `.partial` file already there
    /// is refused: another writer is on it, or one was stopped before the end.
    pub fn create(out: &Path, vehicle: VehicleKind, input: InputSize) -> Result<DatasetWriter, PerceptionError> {
        input.conv_output()?;
        let name = out.file_name().ok_or_else(|| PerceptionError::Dataset(format!("{}: not a file name", out.display())))?;
        let mut partial_name = name.to_os_string();
        partial_name.push(".partial");
        let partial = out.with_file_name(partial_name);
        let file = std::fs::OpenOptions::new().write(true).create_new(true).open(&partial).map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                PerceptionError::Dataset(format!(
                    "{} exists: another `oil dataset` is writing {}, or one was stopped before it finished (remove the file to start again)",
                    partial.display(),
                    out.display()
                ))
            } else {
                PerceptionError::Dataset(format!("{}: {e}", partial.display()))
            }
        })?;
        // Chunks close by size only (not also after a second, as a live
        // recording's do): the same samples give the same bytes however fast they come.
        let opts = BagOptions { flush_every: std::time::Duration::MAX, ..BagOptions::default() };
        let mut bag = BagWriter::new(std::io::BufWriter::new(file), &opts)?.with_file_name(&name.to_string_lossy());
        let qos = QosDescription { reliable: true, transient_local: false, depth: 10 };
        let images = bag.add_topic::<Image>(topics::CAMERA_IMAGE.name, &qos)?;
        let paths = bag.add_topic::<PathMsg>(topics::WAYPOINTS.name, &qos)?;
        Ok(DatasetWriter { bag: Some(bag), out: out.to_path_buf(), partial, images, paths, vehicle, input, n: 0 })
    }

    fn bag(&mut self) -> Result<&mut BagWriter<std::io::BufWriter<std::fs::File>>, PerceptionError> {
        self.bag.as_mut().ok_or_else(|| PerceptionError::Dataset("the dataset is already finished".into()))
    }

    /// Appends a sample; an image of another size is refused.
    pub fn write(&mut self, s: &Sample) -> Result<(), PerceptionError> {
        if s.rgb.len() != self.input.pixels() {
            return Err(PerceptionError::Image(format!(
                "sample {}: {} bytes, a {} rgb8 image has {}",
                self.n,
                s.rgb.len(),
                self.input,
                self.input.pixels()
            )));
        }
        let (n, input) = (self.n, self.input);
        let stamp = Time::from_nanos(n as i64 * 1_000_000);
        let img = Image::rgb8(Header::new(stamp, "camera"), input.width as u32, input.height as u32, s.rgb.clone());
        let (images, paths) = (self.images, self.paths);
        self.bag()?.write(images, &img, n * 1_000_000, n * 1_000_000)?;
        self.bag()?.write(paths, &path_msg(&s.waypoints, stamp), n * 1_000_000 + 1, n * 1_000_000 + 1)?;
        self.n += 1;
        Ok(())
    }

    /// Samples written so far.
    pub fn len(&self) -> u64 {
        self.n
    }

    /// True before the first sample.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Writes the `oil_dataset` metadata record (vehicle, input size, sample
    /// count, and `extra`: how the samples were made), closes the bag and
    /// gives it its name.
    pub fn finish(mut self, extra: BTreeMap<String, String>) -> Result<u64, PerceptionError> {
        let mut meta = extra;
        meta.insert("vehicle".to_string(), self.vehicle.as_str().to_string());
        meta.insert("height".to_string(), self.input.height.to_string());
        meta.insert("width".to_string(), self.input.width.to_string());
        meta.insert("samples".to_string(), self.n.to_string());
        let mut bag = self.bag.take().ok_or_else(|| PerceptionError::Dataset("the dataset is already finished".into()))?;
        bag.write_metadata("oil_dataset", meta)?;
        bag.finish()?;
        std::fs::rename(&self.partial, &self.out)
            .map_err(|e| PerceptionError::Dataset(format!("renaming {} to {}: {e}", self.partial.display(), self.out.display())))?;
        Ok(self.n)
    }
}

impl Drop for DatasetWriter {
    /// A writer dropped before [`finish`](Self::finish) (an error on the way)
    /// removes its partial file, so the next run can start.
    fn drop(&mut self) {
        if let Some(bag) = self.bag.take() {
            drop(bag);
            if let Err(e) = std::fs::remove_file(&self.partial) {
                tracing::warn!("could not remove the unfinished dataset {}: {e}", self.partial.display());
            }
        }
    }
}

/// Writes the dataset of `tracks` to `out`; `progress` gets the samples written so far.
pub fn generate(
    vehicle: VehicleKind,
    tracks: &[Track],
    sim_cfg: &SimConfig,
    cfg: &DatasetConfig,
    out: &Path,
    progress: &mut dyn FnMut(u64),
) -> Result<u64, PerceptionError> {
    cfg.input.conv_output()?;
    let [lo, hi] = cfg.uav_pitch_deg;
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return Err(PerceptionError::Dataset(format!("uav_pitch_deg [{lo}, {hi}] must be a finite range, low to high")));
    }
    let approach_ok = cfg.gate_approach_m.is_finite() && cfg.gate_approach_m >= 0.0;
    if !(0.0..=1.0).contains(&cfg.gate_share) || !approach_ok {
        return Err(PerceptionError::Dataset(format!(
            "gate_share {} must be within 0-1 and gate_approach_m {} finite, 0 or more",
            cfg.gate_share, cfg.gate_approach_m
        )));
    }
    check_tracks(vehicle, tracks)?;
    let mut w = DatasetWriter::create(out, vehicle, cfg.input)?;
    for (i, track) in tracks.iter().enumerate() {
        for s in track_samples(track, sim_cfg, cfg, i) {
            w.write(&s)?;
            progress(w.len());
        }
    }
    w.finish(BTreeMap::from([
        ("source".to_string(), "sampled poses".to_string()),
        ("seed".to_string(), cfg.seed.to_string()),
        ("tracks".to_string(), tracks.iter().map(|t| t.name()).collect::<Vec<_>>().join(",")),
        ("config".to_string(), serde_json::to_string(cfg).unwrap_or_default()),
    ]))
}

/// Refuses a track of another vehicle, naming it.
pub fn check_tracks(vehicle: VehicleKind, tracks: &[Track]) -> Result<(), PerceptionError> {
    match tracks.iter().find(|t| t.vehicle() != vehicle) {
        Some(t) => Err(PerceptionError::Dataset(format!("track {} is a {} track, not a {vehicle} track", t.name(), t.vehicle()))),
        None => Ok(()),
    }
}

/// What a dataset bag holds, from its `oil_dataset` metadata record alone
/// (no image is decoded; [`BagReader`] still loads the file to find the
/// record): enough to check several bags fit together, and in memory,
/// before minutes go into decoding them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DatasetHeader {
    /// The vehicle its labels are for.
    pub vehicle: VehicleKind,
    /// Its images' size.
    pub input: InputSize,
    /// The sample count the bag's writer recorded (`None` in a bag without one).
    pub samples: Option<u64>,
}

impl DatasetHeader {
    /// Reads the metadata record of the dataset bag at `path`.
    pub fn read(path: &Path) -> Result<DatasetHeader, PerceptionError> {
        let bag = BagReader::open(path)?;
        let meta = bag.metadata("oil_dataset")?.ok_or_else(|| {
            PerceptionError::Dataset(format!("{}: no oil_dataset metadata record (not made by `oil dataset`?)", path.display()))
        })?;
        let get =
            |k: &str| meta.get(k).cloned().ok_or_else(|| PerceptionError::Dataset(format!("{}: metadata has no `{k}`", path.display())));
        let vehicle: VehicleKind = get("vehicle")?.parse().map_err(|e| PerceptionError::Dataset(format!("{}: {e}", path.display())))?;
        let dims = |k: &str| -> Result<usize, PerceptionError> {
            get(k)?.parse().map_err(|_| PerceptionError::Dataset(format!("{}: metadata `{k}` is not a number", path.display())))
        };
        let input = InputSize { height: dims("height")?, width: dims("width")? };
        let samples = match meta.get("samples") {
            Some(v) => {
                Some(v.parse().map_err(|_| PerceptionError::Dataset(format!("{}: metadata `samples` is not a number", path.display())))?)
            }
            None => None,
        };
        Ok(DatasetHeader { vehicle, input, samples })
    }

    /// The bytes [`DatasetReader`] holds for `samples` samples of this
    /// header: rgb8 images and f32 labels.
    pub fn bytes_for(&self, samples: u64) -> u64 {
        let label_bytes = (NUM_WAYPOINTS * crate::architecture::coords(self.vehicle) * 4) as u64;
        samples.saturating_mul(self.input.pixels() as u64 + label_bytes)
    }
}

/// The headers of several dataset bags meant to be read as one: refused,
/// naming both files, when they are not of one vehicle and one input size.
pub fn dataset_headers(paths: &[&Path]) -> Result<Vec<DatasetHeader>, PerceptionError> {
    let Some(first) = paths.first() else {
        return Err(PerceptionError::Dataset("no dataset given".into()));
    };
    let headers = paths.iter().map(|p| DatasetHeader::read(p)).collect::<Result<Vec<_>, _>>()?;
    let h0 = headers[0];
    for (p, h) in paths.iter().zip(&headers).skip(1) {
        if (h.vehicle, h.input) != (h0.vehicle, h0.input) {
            return Err(PerceptionError::Dataset(format!(
                "{} holds {} {} images, {} holds {} {}",
                p.display(),
                h.vehicle,
                h.input,
                first.display(),
                h0.vehicle,
                h0.input
            )));
        }
    }
    Ok(headers)
}

/// The samples `headers` announce together (saturating: the counts come
/// from the files).
pub fn announced_samples(headers: &[DatasetHeader]) -> u64 {
    headers.iter().filter_map(|h| h.samples).fold(0, u64::saturating_add)
}

/// A dataset read back: images as rgb8 bytes (a quarter of the memory of
/// floats), held raw or compressed ([`ViewStorage`]), labels as the
/// network's vectors.
pub struct DatasetReader {
    /// The vehicle its labels are for.
    pub vehicle: VehicleKind,
    /// Its images' size.
    pub input: InputSize,
    views: ViewStore,
    labels: Vec<f32>,
}

impl DatasetReader {
    /// Reads a dataset bag; an image of the wrong size or a sample without
    /// its waypoints is a clear error naming the sample.
    pub fn open(path: &Path) -> Result<DatasetReader, PerceptionError> {
        DatasetReader::open_all(&[path])
    }

    /// Reads several dataset bags as one (e.g. sampled poses and views from
    /// flights); they must be of one vehicle and one input size, which is
    /// checked from their metadata before any image is decoded.
    pub fn open_all(paths: &[&Path]) -> Result<DatasetReader, PerceptionError> {
        DatasetReader::open_all_with(paths, |_| {})
    }

    /// [`open_all`](Self::open_all), calling `progress` with the samples
    /// read so far (every 256 and at the end).
    pub fn open_all_with(paths: &[&Path], progress: impl FnMut(u64)) -> Result<DatasetReader, PerceptionError> {
        DatasetReader::read_all(paths, &dataset_headers(paths)?, ViewStorage::Raw, progress)
    }

    /// Reads the bags `paths` whose headers [`dataset_headers`] gave (for a
    /// caller that looked at them first) into views held as `storage`,
    /// calling `progress` as [`open_all_with`](Self::open_all_with) does.
    /// The memory for the samples the headers announce is taken once, up
    /// front (a bag holding more grows it as it reads; compressed views
    /// grow it as they come); where it cannot be had, a clear error
    /// instead of an abort.
    pub fn read_all(
        paths: &[&Path],
        headers: &[DatasetHeader],
        storage: ViewStorage,
        mut progress: impl FnMut(u64),
    ) -> Result<DatasetReader, PerceptionError> {
        let Some(h0) = headers.first().filter(|_| headers.len() == paths.len()) else {
            return Err(PerceptionError::Dataset(format!("{} headers for {} datasets", headers.len(), paths.len())));
        };
        let (vehicle, input) = (h0.vehicle, h0.input);
        let announced = announced_samples(headers);
        let label_len = NUM_WAYPOINTS * crate::architecture::coords(vehicle);
        let mut all = DatasetReader { vehicle, input, views: ViewStore::new(storage, input.pixels()), labels: Vec::new() };
        let reserve = |what: &str, r: Result<(), std::collections::TryReserveError>| {
            r.map_err(|e| {
                PerceptionError::Dataset(format!(
                    "{announced} samples of {input} ({:.1} GB) do not fit in memory ({what}: {e}): read fewer datasets",
                    h0.bytes_for(announced) as f64 / 1e9
                ))
            })
        };
        let count = usize::try_from(announced).unwrap_or(usize::MAX);
        reserve("images", all.views.try_reserve(count))?;
        reserve("labels", all.labels.try_reserve_exact(count.saturating_mul(label_len)))?;
        for path in paths {
            all.read_bag(path, &mut progress)?;
        }
        progress(all.len() as u64);
        Ok(all)
    }

    /// Appends the samples of one bag (of this reader's vehicle and size).
    fn read_bag(&mut self, path: &Path, progress: &mut impl FnMut(u64)) -> Result<(), PerceptionError> {
        let bag = BagReader::open(path)?;
        let input = self.input;
        let first = self.len();
        let mut pending: Option<(Time, Vec<u8>)> = None;
        for item in bag.messages() {
            let (m, _) = item?;
            let n = self.len() - first;
            match m.topic.as_str() {
                t if t == topics::CAMERA_IMAGE.name => {
                    let img: Image = m.decode()?;
                    img.check(Some((input.width as u32, input.height as u32, "rgb8")))
                        .map_err(|e| PerceptionError::Image(format!("{} sample {n}: {e}", path.display())))?;
                    pending = Some((img.header.stamp, img.data));
                }
                t if t == topics::WAYPOINTS.name => {
                    let p: PathMsg = m.decode()?;
                    let Some((stamp, data)) = pending.take() else {
                        return Err(PerceptionError::Dataset(format!(
                            "{}: waypoints at {:?} without an image",
                            path.display(),
                            p.header.stamp
                        )));
                    };
                    if stamp != p.header.stamp {
                        return Err(PerceptionError::Dataset(format!(
                            "{}: sample {n}: image and waypoints have different stamps",
                            path.display()
                        )));
                    }
                    let w = waypoints_of(&p)
                        .ok_or_else(|| PerceptionError::Dataset(format!("{}: sample {n}: unusable waypoints", path.display())))?;
                    self.views.push(&data)?;
                    self.labels.extend(label(self.vehicle, &w));
                    if self.len().is_multiple_of(256) {
                        progress(self.len() as u64);
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.views.len()
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.views.is_empty()
    }

    /// Label values per sample.
    pub fn label_len(&self) -> usize {
        self.labels.len() / self.len().max(1)
    }

    /// Every sample's label, one after another.
    pub fn labels(&self) -> &[f32] {
        &self.labels
    }

    /// How the views are held.
    pub fn storage(&self) -> ViewStorage {
        self.views.storage()
    }

    /// The bytes the views take in memory.
    pub fn view_bytes(&self) -> usize {
        self.views.bytes_held()
    }

    /// The rgb8 bytes and label of sample `i`.
    pub fn sample(&self, i: usize) -> Result<(Cow<'_, [u8]>, &[f32]), PerceptionError> {
        let l = self.label_len();
        let label = self.labels.get(i * l..(i + 1) * l).ok_or_else(|| PerceptionError::Dataset(format!("sample {i} of {}", self.len())))?;
        Ok((self.views.get(i)?, label))
    }

    /// The network's inputs and labels of the samples `indices`.
    pub fn batch(&self, indices: &[usize]) -> Result<(Vec<f32>, Vec<f32>), PerceptionError> {
        let mut x = Vec::with_capacity(indices.len() * self.input.pixels());
        let mut y = Vec::with_capacity(indices.len() * self.label_len());
        for &i in indices {
            let (rgb, l) = self.sample(i)?;
            image_input(&rgb, self.input.height, self.input.width, &mut x)?;
            y.extend_from_slice(l);
        }
        Ok((x, y))
    }
}
