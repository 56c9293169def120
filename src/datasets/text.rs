//! Line-by-line reading of plain or gzip-compressed text files, with line numbers.

use super::DatasetError;
use flate2::bufread::MultiGzDecoder;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// The two bytes every gzip member starts with.
const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// Numbered lines of a text file; a read error (e.g. a truncated gzip stream) ends the
/// iteration with an error instead of a silently short file.
pub(crate) struct NumberedLines {
    reader: Box<dyn BufRead>,
    path: PathBuf,
    gzip: bool,
    line: usize,
    failed: bool,
}

impl NumberedLines {
    /// Opens `path`, decompressing it when it starts with the gzip magic bytes.
    pub(crate) fn open(path: &Path) -> Result<Self, DatasetError> {
        let file = File::open(path).map_err(|e| DatasetError::io(path, e))?;
        let mut buffered = BufReader::new(file);
        let head = buffered.fill_buf().map_err(|e| DatasetError::io(path, e))?;
        let gzip = head.starts_with(&GZIP_MAGIC);
        let reader: Box<dyn BufRead> = if gzip {
            Box::new(BufReader::new(MultiGzDecoder::new(buffered)))
        } else {
            Box::new(buffered)
        };
        Ok(Self::new(reader, path, gzip))
    }

    /// Reads from an already open source (`name` is used in errors).
    pub(crate) fn from_reader(reader: impl Read + 'static, name: &Path) -> Self {
        Self::new(Box::new(BufReader::new(reader)), name, false)
    }

    fn new(reader: Box<dyn BufRead>, path: &Path, gzip: bool) -> Self {
        Self {
            reader,
            path: path.to_path_buf(),
            gzip,
            line: 0,
            failed: false,
        }
    }

    /// The file name used in errors.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }
}

impl Iterator for NumberedLines {
    /// The 1-based line number and the line without its line ending.
    type Item = Result<(usize, String), DatasetError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        let mut bytes = Vec::new();
        match self.reader.read_until(b'\n', &mut bytes) {
            Ok(0) => None,
            Ok(_) => {
                self.line += 1;
                let text = String::from_utf8_lossy(&bytes);
                Some(Ok((
                    self.line,
                    text.trim_end_matches(['\n', '\r']).to_string(),
                )))
            }
            Err(e) => {
                self.failed = true;
                let reason = if self.gzip {
                    format!("gzip stream: {e} (is the file truncated or corrupt?)")
                } else {
                    e.to_string()
                };
                Some(Err(DatasetError::Corrupt {
                    path: self.path.clone(),
                    line: self.line,
                    reason,
                }))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flate2::Compression;
    use flate2::write::GzEncoder;
    use std::io::Write;

    fn gzip(text: &str) -> Vec<u8> {
        let mut enc = GzEncoder::new(Vec::new(), Compression::default());
        enc.write_all(text.as_bytes()).unwrap();
        enc.finish().unwrap()
    }

    fn write_temp(bytes: &[u8]) -> tempfile::NamedTempFile {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(bytes).unwrap();
        f
    }

    #[test]
    fn reads_plain_and_gzip_alike() {
        let text = "a 1\r\nb 2\n\nc 3";
        for bytes in [text.as_bytes().to_vec(), gzip(text)] {
            let f = write_temp(&bytes);
            let lines: Vec<_> = NumberedLines::open(f.path())
                .unwrap()
                .collect::<Result<_, _>>()
                .unwrap();
            let want = [(1, "a 1"), (2, "b 2"), (3, ""), (4, "c 3")];
            let want: Vec<_> = want.iter().map(|(n, s)| (*n, s.to_string())).collect();
            assert_eq!(lines, want);
        }
    }

    #[test]
    fn truncated_gzip_is_an_error_not_a_short_file() {
        let text: String = (0..5000)
            .map(|i| format!("ODOM {i} 0 0 0 0 0 {i}\n"))
            .collect();
        let bytes = gzip(&text);
        let f = write_temp(&bytes[..bytes.len() * 2 / 3]);
        let result: Result<Vec<_>, _> = NumberedLines::open(f.path()).unwrap().collect();
        let err = result.unwrap_err();
        assert!(matches!(err, DatasetError::Corrupt { .. }), "{err}");
        assert!(err.to_string().contains("gzip"), "{err}");
    }
}
