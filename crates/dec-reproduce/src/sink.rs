//! Where the reproduction's files go. The library produces each file's bytes and hands
//! them to a [`FileSink`] under a relative name; the front end decides how they are stored
//! (the CLI and the Python module write each one atomically into a folder; tests keep
//! them in memory).

use crate::error::SinkError;

/// Receives the reproduction's files one by one: a relative file name (no folder part,
/// e.g. `report.md`) and the complete contents.
pub trait FileSink {
    /// Stores `contents` as `name`; an error stops the reproduction.
    fn write_file(&mut self, name: &str, contents: &[u8]) -> Result<(), SinkError>;
}

/// A sink that keeps every file in memory, in the order written.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MemorySink {
    /// (file name, contents) in the order written.
    pub files: Vec<(String, Vec<u8>)>,
}

impl MemorySink {
    /// The contents of `name`, if written.
    pub fn get(&self, name: &str) -> Option<&[u8]> {
        self.files
            .iter()
            .find(|(file, _)| file == name)
            .map(|(_, contents)| contents.as_slice())
    }
}

impl FileSink for MemorySink {
    fn write_file(&mut self, name: &str, contents: &[u8]) -> Result<(), SinkError> {
        self.files.push((name.to_string(), contents.to_vec()));
        Ok(())
    }
}
