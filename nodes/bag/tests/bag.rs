//! The bag library end to end on real files: write, read back, summarise,
//! split, recover a truncated file, refuse what is not a bag.

use oil_bag::{recover, BagInfo, BagOptions, BagReader, BagWriter, ChannelSpec, Compression, QosDescription, SplitPolicy, SplitRecorder};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::Odometry;
use oil_msgs::oil_msgs::CarControl;
use oil_msgs::sensor_msgs::Image;
use oil_msgs::std_msgs::Header;
use std::time::Duration;

/// A fresh scratch folder, removed again when dropped.
fn dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("oil-bag-test-{name}-")).tempdir().expect("scratch folder")
}

const RELIABLE: QosDescription = QosDescription { reliable: true, transient_local: false, depth: 10 };

fn command(i: u32) -> CarControl {
    CarControl {
        header: Header { stamp: Time::from_nanos(i as i64 * 50_000_000), frame_id: "base_link".into() },
        throttle: i as f32 * 0.01,
        steering: -(i as f32) * 0.001,
    }
}

fn image(i: u32) -> Image {
    let header = Header { stamp: Time::from_nanos(i as i64 * 50_000_000), frame_id: "camera".into() };
    Image::rgb8(header, 16, 8, (0..16 * 8 * 3).map(|k| (k as u32 + i) as u8).collect())
}

#[test]
fn written_messages_read_back_with_their_times_for_every_compression() {
    for compression in [Compression::Zstd, Compression::Lz4, Compression::None] {
        let scratch = dir("round");
        let path = scratch.path().join(format!("{compression:?}.mcap"));
        let mut w = BagWriter::create(&path, &BagOptions { compression, ..BagOptions::default() }).expect("create");
        let cmd = w.add_topic::<CarControl>("/cmd", &RELIABLE).expect("channel");
        let cam = w
            .add_topic::<Image>("/camera/image_raw", &QosDescription { reliable: false, transient_local: false, depth: 5 })
            .expect("channel");
        for i in 0..50u32 {
            w.write(cmd, &command(i), 1_000 + i as u64 * 10, 990 + i as u64 * 10).expect("write");
            w.write(cam, &image(i), 1_005 + i as u64 * 10, 1_000 + i as u64 * 10).expect("write");
        }
        w.write_metadata("oil_test", [("k".to_string(), "v".to_string())].into()).expect("metadata");
        assert!(w.write_metadata("rosbag2", Default::default()).is_err(), "rosbag2 is finish's");
        assert_eq!(w.finish().expect("finish"), 100);

        let r = BagReader::open(&path).expect("open");
        assert_eq!(r.metadata("oil_test").expect("summary").expect("record").get("k").map(String::as_str), Some("v"));
        assert!(r.metadata("rosbag2").expect("summary").expect("record").contains_key("serialized_metadata"));
        assert_eq!(r.metadata("none").expect("summary"), None);
        let all = r.read_all().expect("read");
        assert_eq!(all.len(), 100);
        let cmds: Vec<CarControl> = all.iter().filter(|m| m.topic == "/cmd").map(|m| m.decode().expect("decode")).collect();
        assert_eq!(cmds, (0..50).map(command).collect::<Vec<_>>());
        let first_image = all.iter().find(|m| m.topic == "/camera/image_raw").expect("image");
        assert_eq!(first_image.decode::<Image>().expect("decode"), image(0));
        assert_eq!((first_image.log_time, first_image.publish_time), (1_005, 1_000));
        assert!(first_image.decode::<CarControl>().is_err(), "decoding as the wrong type must fail");

        let info = BagInfo::read(&path).expect("info");
        assert_eq!(info.profile, "ros2");
        assert_eq!(info.messages, 100);
        assert_eq!((info.start_ns, info.end_ns), (1_000, 1_495));
        let counts: Vec<(String, String, u64)> = info.topics.iter().map(|t| (t.topic.clone(), t.type_name.clone(), t.count)).collect();
        assert_eq!(
            counts,
            vec![("/camera/image_raw".into(), "sensor_msgs/msg/Image".into(), 50), ("/cmd".into(), "oil_msgs/msg/CarControl".into(), 50)]
        );
    }
}

#[test]
fn writing_the_wrong_type_on_a_channel_is_refused() {
    let scratch = dir("wrongtype");
    let path = scratch.path().join("b.mcap");
    let mut w = BagWriter::create(&path, &BagOptions::default()).expect("create");
    let cmd = w.add_topic::<CarControl>("/cmd", &RELIABLE).expect("channel");
    let err = w.write(cmd, &Odometry::default(), 1, 1).expect_err("wrong type");
    assert!(err.to_string().contains("oil_msgs/msg/CarControl"), "{err}");
    assert!(w.write_cdr(77, &[0, 1, 0, 0], 1, 1).is_err(), "unknown channel");
}

#[test]
fn a_truncated_bag_gives_back_every_finished_chunk() {
    let d = dir("recover");
    let path = d.path().join("killed.mcap");
    // A chunk per 10 messages, as the recorder's flush timer would make them.
    let mut w = BagWriter::create(&path, &BagOptions { flush_every: Duration::from_secs(3600), ..BagOptions::default() }).expect("create");
    let cmd = w.add_topic::<CarControl>("/cmd", &RELIABLE).expect("channel");
    for i in 0..100u32 {
        w.write(cmd, &command(i), i as u64, i as u64).expect("write");
        if i % 10 == 9 {
            w.flush().expect("flush");
        }
    }
    w.finish().expect("finish");
    // Cut the file inside the data section, as a SIGKILL mid-chunk leaves it.
    let bytes = std::fs::read(&path).expect("read");
    let cut = bytes.len() * 6 / 10;
    std::fs::write(&path, &bytes[..cut]).expect("truncate");

    let err = BagInfo::read(&path).expect_err("no summary");
    assert!(err.to_string().contains("oil bag recover"), "{err}");
    let r = BagReader::open(&path).expect("open");
    let stream: Vec<_> = r.messages().collect();
    assert!(stream.last().is_some_and(|m| m.is_err()), "the stream must end with the damage");

    let out = d.path().join("recovered.mcap");
    let report = recover(&path, &out, &BagOptions::default()).expect("recover");
    assert!(report.stopped.is_some());
    assert!(report.messages >= 40 && report.messages.is_multiple_of(10), "{} messages", report.messages);
    let got: Vec<CarControl> =
        BagReader::open(&out).expect("open").read_all().expect("read").iter().map(|m| m.decode().expect("decode")).collect();
    assert_eq!(got, (0..report.messages as u32).map(command).collect::<Vec<_>>(), "a prefix, in order");
    assert_eq!(BagInfo::read(&out).expect("complete").messages, report.messages);
}

#[test]
fn a_split_recording_makes_complete_files_that_together_hold_everything() {
    let d = dir("split");
    let base = d.path().join("run.mcap");
    let policy = SplitPolicy { max_bytes: None, max_duration_ns: Some(1_000) };
    let mut r = SplitRecorder::create(&base, BagOptions::default(), policy).expect("create");
    let spec = ChannelSpec::of::<CarControl>("/cmd", &RELIABLE);
    let ch = r.add_channel(spec).expect("channel");
    for i in 0..35u32 {
        r.write_cdr(ch, &oil_msgs::encode(&command(i)).expect("encode"), i as u64 * 100, 0).expect("write");
    }
    let files = r.finish().expect("finish");
    assert_eq!(
        files.iter().map(|f| f.file_name().expect("name").to_string_lossy().into_owned()).collect::<Vec<_>>(),
        ["run_0.mcap", "run_1.mcap", "run_2.mcap", "run_3.mcap"]
    );
    let mut all = Vec::new();
    for f in &files {
        let info = BagInfo::read(f).expect("each file is complete");
        assert!(info.end_ns - info.start_ns < 1_000);
        all.extend(BagReader::open(f).expect("open").read_all().expect("read").iter().map(|m| m.decode::<CarControl>().expect("decode")));
    }
    assert_eq!(all, (0..35).map(command).collect::<Vec<_>>());
}

#[test]
fn a_size_limit_splits_into_files_near_that_size() {
    let d = dir("split_size");
    let base = d.path().join("big.mcap");
    let max = 50_000u64;
    let opts = BagOptions { compression: Compression::None, ..BagOptions::default() };
    let mut r = SplitRecorder::create(&base, opts, SplitPolicy { max_bytes: Some(max), max_duration_ns: None }).expect("create");
    let ch = r.add_channel(ChannelSpec::of::<CarControl>("/cmd", &RELIABLE)).expect("channel");
    for i in 0..3000u32 {
        r.write_cdr(ch, &oil_msgs::encode(&command(i)).expect("encode"), i as u64, 0).expect("write");
    }
    let files = r.finish().expect("finish");
    assert!(files.len() >= 3, "{} files", files.len());
    let mut total = 0;
    for (k, f) in files.iter().enumerate() {
        let size = std::fs::metadata(f).expect("file").len();
        if k + 1 < files.len() {
            assert!(size >= max / 2 && size <= max + (16 << 10) + 8_000, "file {k}: {size} bytes for a {max}-byte limit");
        }
        total += BagInfo::read(f).expect("complete").messages;
    }
    assert_eq!(total, 3000);
}

#[test]
fn what_is_not_a_bag_is_a_clear_error() {
    let d = dir("bad");
    let missing = BagReader::open(&d.path().join("nope.mcap")).err().expect("missing");
    assert!(missing.to_string().contains("nope.mcap"), "{missing}");
    let text = d.path().join("notes.mcap");
    std::fs::write(&text, "this is a text file, not a bag").expect("write");
    let err = BagReader::open(&text).err().expect("not mcap");
    assert!(err.to_string().contains("not an MCAP file"), "{err}");
    assert!(BagInfo::read(&text).is_err());
    assert!(recover(&text, &d.path().join("out.mcap"), &BagOptions::default()).is_err());
    // The magic and then garbage: the stream reports the damage instead of panicking.
    let mut junk = b"\x89MCAP0\r\n".to_vec();
    junk.extend((0..200u32).map(|i| (i * 37 % 251) as u8));
    let bad = d.path().join("junk.mcap");
    std::fs::write(&bad, &junk).expect("write");
    let r = BagReader::open(&bad).expect("magic is fine");
    assert!(r.messages().any(|m| m.is_err()));
}
