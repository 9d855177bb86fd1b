//! `oil bag recover`: a recorder killed mid-run (SIGKILL, power loss) leaves
//! an MCAP file with no summary and a half-written last chunk, which indexed
//! readers (Foxglove, rosbags) refuse. Recovery streams the file, keeps every
//! message of its finished chunks, and writes them into a new, complete bag.

use crate::reader::BagReader;
use crate::writer::{BagOptions, BagWriter};
use crate::BagError;
use std::collections::HashMap;
use std::path::Path;

/// What a recovery kept.
#[derive(Debug, Clone, PartialEq)]
pub struct RecoverReport {
    /// Messages rewritten into the new bag.
    pub messages: u64,
    /// Topics they were on.
    pub topics: usize,
    /// Why reading stopped before the end of the file, if it did.
    pub stopped: Option<String>,
}

/// Rewrites the readable part of `input` into a finished bag at `output`.
pub fn recover(input: &Path, output: &Path, opts: &BagOptions) -> Result<RecoverReport, BagError> {
    if input == output {
        return Err(BagError::File { path: output.display().to_string(), reason: "the output must not be the input".into() });
    }
    let reader = BagReader::open(input)?;
    let mut writer = BagWriter::create(output, opts)?;
    let mut channels: HashMap<(String, String), u16> = HashMap::new();
    let mut stopped = None;
    let mut messages = 0u64;
    for item in reader.messages() {
        match item {
            Ok((msg, spec)) => {
                let key = (spec.topic.clone(), spec.type_name.clone());
                let id = match channels.get(&key) {
                    Some(id) => *id,
                    None => {
                        let id = writer.add_channel(&spec)?;
                        channels.insert(key, id);
                        id
                    }
                };
                writer.write_cdr(id, &msg.data, msg.log_time, msg.publish_time)?;
                messages += 1;
            }
            Err(e) => {
                stopped = Some(e.to_string());
                break;
            }
        }
    }
    writer.finish()?;
    Ok(RecoverReport { messages, topics: channels.len(), stopped })
}
