//! The text files of a TUM RGB-D folder: `rgb.txt`/`depth.txt` (`timestamp filename`) and
//! `accelerometer.txt` (`timestamp ax ay az`).

use crate::datasets::DatasetError;
use crate::datasets::text::NumberedLines;
use std::path::{Path, PathBuf};

/// One image of `rgb.txt` or `depth.txt`: its time and file, relative to the folder.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ListedImage {
    pub stamp: f64,
    pub file: PathBuf,
}

/// One Kinect accelerometer sample, in m/s² in the camera's optical frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelSample {
    pub stamp: f64,
    pub accel_mps2: [f64; 3],
}

/// Reads an image list; comments (`#`) and blank lines are skipped, any other line must be
/// `timestamp filename` naming a file that exists in `folder`.
pub(crate) fn read_image_list(folder: &Path, name: &str) -> Result<Vec<ListedImage>, DatasetError> {
    let path = folder.join(name);
    let mut out = Vec::new();
    for item in NumberedLines::open(&path)? {
        let (line, text) = item?;
        let Some(fields) = data_fields(&text) else {
            continue;
        };
        let bad = |reason: String| DatasetError::parse(&path, line, reason);
        let [stamp, file] = fields[..] else {
            return Err(bad(format!(
                "expected `timestamp filename`, found {} fields",
                fields.len()
            )));
        };
        let stamp = parse_number(stamp).map_err(bad)?;
        let file = PathBuf::from(file);
        if !folder.join(&file).is_file() {
            return Err(bad(format!(
                "{} does not exist",
                folder.join(&file).display()
            )));
        }
        out.push(ListedImage { stamp, file });
    }
    Ok(out)
}

/// Reads `accelerometer.txt` (`timestamp ax ay az` per line).
pub(crate) fn read_accelerometer(path: &Path) -> Result<Vec<AccelSample>, DatasetError> {
    let mut out = Vec::new();
    for item in NumberedLines::open(path)? {
        let (line, text) = item?;
        let Some(fields) = data_fields(&text) else {
            continue;
        };
        let bad = |reason: String| DatasetError::parse(path, line, reason);
        if fields.len() != 4 {
            return Err(bad(format!(
                "expected `timestamp ax ay az`, found {} fields",
                fields.len()
            )));
        }
        let v = fields
            .iter()
            .map(|f| parse_number(f))
            .collect::<Result<Vec<f64>, String>>()
            .map_err(bad)?;
        out.push(AccelSample {
            stamp: v[0],
            accel_mps2: [v[1], v[2], v[3]],
        });
    }
    Ok(out)
}

/// The fields of a data line (split on whitespace or commas), `None` for comments and blanks.
fn data_fields(text: &str) -> Option<Vec<&str>> {
    let t = text.trim();
    if t.is_empty() || t.starts_with('#') {
        return None;
    }
    Some(
        t.split(|c: char| c.is_whitespace() || c == ',')
            .filter(|f| !f.is_empty())
            .collect(),
    )
}

fn parse_number(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a finite number")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_skip_comments_and_refuse_bad_lines_with_their_number() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a.png"), b"x").unwrap();
        let write = |text: &str| std::fs::write(dir.path().join("rgb.txt"), text).unwrap();
        write("# color images\n\n1.5 a.png\n");
        let list = read_image_list(dir.path(), "rgb.txt").unwrap();
        assert_eq!(
            list,
            vec![ListedImage {
                stamp: 1.5,
                file: "a.png".into()
            }]
        );
        for (text, line, what) in [
            ("# c\n1.5\n", 2, "fields"),
            ("1.5 a.png\nabc a.png\n", 2, "not a finite number"),
            ("1.5 a.png extra\n", 1, "fields"),
            ("# c\n# d\n1.5 missing.png\n", 3, "does not exist"),
        ] {
            write(text);
            let err = read_image_list(dir.path(), "rgb.txt").unwrap_err();
            assert_eq!(err.line(), Some(line), "{text:?}: {err}");
            assert!(err.to_string().contains(what), "{err}");
        }
    }

    #[test]
    fn accelerometer_samples_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("accelerometer.txt");
        std::fs::write(&path, "# accelerometer data\n1.0 0.1 -9.8 0.2\n").unwrap();
        let s = read_accelerometer(&path).unwrap();
        assert_eq!(
            s,
            vec![AccelSample {
                stamp: 1.0,
                accel_mps2: [0.1, -9.8, 0.2]
            }]
        );
        std::fs::write(&path, "1.0 0.1 -9.8\n").unwrap();
        assert_eq!(read_accelerometer(&path).unwrap_err().line(), Some(1));
    }
}
