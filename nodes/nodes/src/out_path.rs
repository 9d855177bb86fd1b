//! Output paths: every command that writes a file creates the folder it goes
//! into first, as `oil eval --plot DIR` always did, so a recipe that names a
//! new folder (`--out data/car_train.mcap`) works on a fresh clone.

use crate::NodeError;
use std::path::Path;

/// Creates the folder `path` is to be written into (and its parents), if it
/// names one that does not exist yet; a bare file name needs none.
pub fn create_parent(path: &Path) -> Result<(), NodeError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => std::fs::create_dir_all(dir).map_err(|source| NodeError::Io {
            what: "creating the folder for",
            path: path.to_path_buf(),
            source,
        }),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn creates_nested_folders_and_accepts_bare_names() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a/b/c.mcap");
        create_parent(&file).unwrap();
        assert!(dir.path().join("a/b").is_dir());
        create_parent(Path::new("bare.mcap")).unwrap();
        create_parent(&file).unwrap();
    }

    #[test]
    fn a_file_in_the_way_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a"), b"x").unwrap();
        let err = create_parent(&dir.path().join("a/c.mcap")).unwrap_err();
        assert!(err.to_string().contains("creating the folder for"), "{err}");
    }
}
