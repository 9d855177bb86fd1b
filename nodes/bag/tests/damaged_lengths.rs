//! Lengths read from a damaged bag are bounded before anything is allocated.

use oil_bag::BagReader;

/// A zstd frame holding `content` as one raw (stored) block.
fn zstd_stored(content: &[u8]) -> Vec<u8> {
    assert!(content.len() < 256);
    let mut f = vec![0x28, 0xB5, 0x2F, 0xFD, 0x20, content.len() as u8];
    let block = ((content.len() as u32) << 3) | 1; // raw block, the last
    f.extend_from_slice(&block.to_le_bytes()[..3]);
    f.extend_from_slice(content);
    f
}

fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
    let mut r = vec![opcode];
    r.extend_from_slice(&(body.len() as u64).to_le_bytes());
    r.extend_from_slice(body);
    r
}

fn string(s: &str) -> Vec<u8> {
    let mut v = (s.len() as u32).to_le_bytes().to_vec();
    v.extend_from_slice(s.as_bytes());
    v
}

/// An MCAP file whose one zstd chunk holds a message record claiming `length` bytes.
fn bag_with_inner_record_length(length: u64) -> Vec<u8> {
    let mut inner = vec![0x05];
    inner.extend_from_slice(&length.to_le_bytes());
    inner.extend_from_slice(&[0; 16]);
    let compressed = zstd_stored(&inner);
    let mut chunk = Vec::new();
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message start time
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message end time
    chunk.extend_from_slice(&(inner.len() as u64).to_le_bytes());
    chunk.extend_from_slice(&0u32.to_le_bytes()); // no CRC
    chunk.extend_from_slice(&string("zstd"));
    chunk.extend_from_slice(&(compressed.len() as u64).to_le_bytes());
    chunk.extend_from_slice(&compressed);
    let mut file = b"\x89MCAP0\r\n".to_vec();
    file.extend(record(0x01, &[string("ros2"), string("damaged")].concat()));
    file.extend(record(0x06, &chunk));
    file
}

#[test]
fn a_damaged_record_length_in_a_compressed_chunk_is_an_error_not_an_abort() {
    // The length the issue saw: "memory allocation of 216172782113783818 bytes failed" (SIGABRT),
    // and one past isize::MAX ("capacity overflow", a panic in the mcap crate).
    for length in [216_172_782_113_783_809, isize::MAX as u64 + 1, u64::MAX - 8] {
        let reader = BagReader::from_bytes("damaged.mcap".into(), bag_with_inner_record_length(length)).expect("MCAP magic");
        let results: Vec<_> = reader.messages().collect();
        assert_eq!(results.len(), 1, "one error and nothing more");
        let err = results[0].as_ref().expect_err("an error").to_string();
        assert!(err.contains("damaged.mcap"), "{err}");
    }
}

#[test]
fn a_record_within_the_limit_is_still_read() {
    // A length the file can hold is not refused by the limit: the file just ends inside the record.
    let reader = BagReader::from_bytes("short.mcap".into(), bag_with_inner_record_length(1000)).expect("MCAP magic");
    let err = reader.messages().next().expect("one item").expect_err("an error").to_string();
    assert!(!err.contains("too large"), "{err}");
}

/// Regression (found by oil-fuzz's bag target, seed 1, input 4780: a
/// reference bag's first 64 KiB, mutated): `oil bag info` looped for ever on
/// this file, reading on past an error that mcap's LinearReader repeats.
#[test]
fn a_bag_with_a_damaged_header_record_is_read_not_hung_on() {
    let file = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/damaged_header_hung_bag_info.mcap")).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let info = oil_bag::BagInfo::from_bytes(&file).map(|_| ()).map_err(|e| e.to_string());
        let read: Vec<bool> = BagReader::from_bytes("damaged.mcap".into(), file).expect("magic").messages().map(|r| r.is_ok()).collect();
        let _ = tx.send((info, read));
    });
    let (info, read) = rx.recv_timeout(std::time::Duration::from_secs(20)).expect("BagInfo and BagReader return on a damaged header");
    if let Err(e) = &info {
        assert!(!e.is_empty());
    }
    assert_eq!(read.last(), Some(&false), "the damage is an error: {read:?}");
}

/// Regression (found by oil-fuzz's long run, bag target, seed 2, inputs
/// 176338 and 254885): a damaged metadata index in the summary made the
/// mcap crate add its offset and length with overflow ("attempt to add with
/// overflow", mcap 0.26 `read.rs:954`) when a dataset's or rosbag2's
/// metadata was read.
#[test]
fn a_metadata_index_that_overflows_is_the_files_error_not_a_panic() {
    let file = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/metadata_index_overflows.mcap")).unwrap();
    let reader = BagReader::from_bytes("damaged.mcap".into(), file).expect("magic");
    for name in ["rosbag2", "oil_dataset"] {
        match reader.metadata(name) {
            Ok(_) => {}
            Err(e) => assert!(e.to_string().starts_with("damaged.mcap: "), "{e}"),
        }
    }
    let err = reader.metadata("rosbag2").err().map(|e| e.to_string()).unwrap_or_default();
    assert!(err.contains("points past the file's end") || err.contains("caught"), "the damage is named: {err}");
}
