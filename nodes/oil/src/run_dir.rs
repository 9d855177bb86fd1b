//! The output folder of a long run (`oil train`): checked before any work —
//! it can be made, it can be written, and its file system has room for what
//! the run will write (a full disk is an error in the first second, not
//! after hours) — and the run's checkpoint in it, replaced atomically (the
//! new one is written beside the old, synced, then renamed over it), so a
//! run killed at any moment leaves the last complete checkpoint.

use anyhow::{bail, Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The checkpoint file of a run in `out`.
pub fn checkpoint_path(out: &Path) -> PathBuf {
    out.join("checkpoint.oil")
}

/// Bytes free for this user on the file system holding `path`.
pub fn free_bytes(path: &Path) -> Result<u64> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes()).context("a path with a NUL byte")?;
    // SAFETY: statvfs(3) writes into the zeroed struct we own; the path is a valid C string.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 {
        return Err(std::io::Error::last_os_error()).with_context(|| format!("reading the free space of {}", path.display()));
    }
    Ok((st.f_bavail as u64).saturating_mul(st.f_frsize as u64))
}

fn mb(bytes: u64) -> String {
    format!("{:.1} MB", bytes as f64 / 1e6)
}

/// Makes `out` if needed and checks that a file can be written in it and
/// that `need` bytes are free there.
pub fn check_out_dir(out: &Path, need: u64) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating the output folder {}", out.display()))?;
    let probe = out.join(".oil-write-probe");
    let written = std::fs::File::create(&probe).and_then(|mut f| f.write_all(b"oil").and_then(|_| f.sync_all()));
    let _ = std::fs::remove_file(&probe);
    written.with_context(|| format!("the output folder {} cannot be written", out.display()))?;
    let free = free_bytes(out)?;
    if free < need {
        bail!(
            "the output folder {} has {} free; this run writes up to {} (model, metrics and its checkpoints): free some space or choose another --out",
            out.display(),
            mb(free),
            mb(need)
        );
    }
    Ok(())
}

/// Writes `bytes` as `path` atomically: `path.partial`, synced, renamed over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let partial = path.with_extension("partial");
    let written = std::fs::File::create(&partial).and_then(|mut f| f.write_all(bytes).and_then(|_| f.sync_all()));
    if let Err(e) = written {
        let _ = std::fs::remove_file(&partial);
        return Err(e).with_context(|| format!("writing {} (the previous checkpoint is kept)", partial.display()));
    }
    std::fs::rename(&partial, path).with_context(|| format!("replacing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_folder_that_cannot_be_made_or_has_no_room_is_refused_before_work() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a_file");
        std::fs::write(&file, b"x").unwrap();
        let err = format!("{:#}", check_out_dir(&file.join("model"), 0).unwrap_err());
        assert!(err.contains("creating the output folder"), "{err}");
        let err = format!("{:#}", check_out_dir(&dir.path().join("m"), u64::MAX).unwrap_err());
        assert!(err.contains("free; this run writes up to"), "{err}");
        check_out_dir(&dir.path().join("m"), 1).unwrap();
        assert_eq!(std::fs::read_dir(dir.path().join("m")).unwrap().count(), 0, "the probe is gone");
    }

    #[test]
    fn a_checkpoint_is_replaced_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let path = checkpoint_path(dir.path());
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        assert!(!path.with_extension("partial").exists());
        // A folder in the way of the partial file: the error says so and the old checkpoint stays.
        std::fs::create_dir(path.with_extension("partial")).unwrap();
        assert!(write_atomic(&path, b"third").is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
    }
}
