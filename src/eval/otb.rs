// SPDX-License-Identifier: MIT OR Apache-2.0
//! Sequences in the OTB layout and box files in the OTB `x,y,w,h` text format.
//!
//! ```text
//! NAME/img/0001.jpg ...        frames; sorted file name = frame order
//! NAME/groundtruth_rect.txt    one box per frame: x,y,w,h (top-left corner + size, pixels)
//! ```
//!
//! Box files (ground truth and tracker results alike) hold one box per line. Values may be
//! separated by commas, spaces, tabs or any mix (OTB uses commas, some sequences tabs).
//! `NaN,NaN,NaN,NaN` marks a frame without a box (UAV123: target hidden / out of view) and is
//! kept as `None` so line `i` stays frame `i`. Blank lines at the end are ignored; a blank line
//! before the last box is an error because it would shift every later frame.

use std::fmt;
use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::tracking::geometry::BBox;

/// Ground-truth file name inside a sequence folder.
pub const GROUNDTRUTH_FILE: &str = "groundtruth_rect.txt";
/// Frame folder name inside a sequence folder.
pub const FRAMES_DIR: &str = "img";
/// Frame file extensions, compared case-insensitively.
const FRAME_EXTENSIONS: [&str; 3] = ["jpg", "jpeg", "png"];

/// The shared sequences folder: `$SPARSETRACK_SEQUENCES`, or `../shared/data/sequences` next
/// to this source checkout; `None` when it is not a folder (the tests and benches that need
/// it then skip).
pub fn sequences_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("SPARSETRACK_SEQUENCES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/sequences"));
    dir.is_dir().then_some(dir)
}

/// One sequence: its frames in order and one ground-truth entry per frame.
#[derive(Debug, Clone)]
pub struct Sequence {
    /// Folder name, e.g. `Car4`.
    pub name: String,
    /// The folder as given to [`Sequence::open`].
    pub dir: PathBuf,
    /// Frame files, sorted by file name.
    pub frames: Vec<PathBuf>,
    /// `groundtruth[i]` is the box in `frames[i]`; `None` where the target is absent.
    pub groundtruth: Vec<Option<BBox>>,
}

impl Sequence {
    /// Lists `dir/img` and parses `dir/groundtruth_rect.txt`.
    ///
    /// Fails unless there is exactly one box line per frame and the first box is present
    /// (one-pass evaluation starts the tracker from it).
    pub fn open(dir: &Path) -> Result<Sequence, OtbError> {
        let gt_path = dir.join(GROUNDTRUTH_FILE);
        let text = match fs::read_to_string(&gt_path) {
            Ok(text) => text,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                return Err(OtbError::NoGroundTruth(gt_path))
            }
            Err(source) => {
                return Err(OtbError::Io {
                    path: gt_path,
                    source,
                })
            }
        };
        let frames = list_frames(&dir.join(FRAMES_DIR))?;
        let groundtruth = parse_groundtruth(&text).map_err(|(line, msg)| OtbError::Parse {
            path: gt_path.clone(),
            line,
            msg,
        })?;
        if groundtruth.len() != frames.len() {
            return Err(OtbError::LengthMismatch {
                path: gt_path,
                frames: frames.len(),
                boxes: groundtruth.len(),
            });
        }
        if groundtruth[0].is_none() {
            return Err(OtbError::NoInitialBox(gt_path));
        }
        Ok(Sequence {
            name: sequence_name(dir),
            dir: dir.to_path_buf(),
            frames,
            groundtruth,
        })
    }

    /// Number of frames.
    /// Frames in the sequence.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True when there is no frame.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The box that initialises the tracker (the first ground-truth box).
    pub fn init_box(&self) -> Option<BBox> {
        self.groundtruth.first().copied().flatten()
    }
}

/// `dir`'s last component; falls back to the canonical path for `.` or `..`.
fn sequence_name(dir: &Path) -> String {
    let name = match dir.file_name() {
        Some(n) => Some(n.to_os_string()),
        None => fs::canonicalize(dir)
            .ok()
            .and_then(|p| p.file_name().map(|n| n.to_os_string())),
    };
    name.map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| dir.display().to_string())
}

/// Image files in `img`, sorted by file name.
fn list_frames(img: &Path) -> Result<Vec<PathBuf>, OtbError> {
    let io_err = |source| OtbError::Io {
        path: img.to_path_buf(),
        source,
    };
    let entries = match fs::read_dir(img) {
        Ok(entries) => entries,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(OtbError::NoFrames(img.to_path_buf()))
        }
        Err(e) => return Err(io_err(e)),
    };
    let mut frames = Vec::new();
    for entry in entries {
        let path = entry.map_err(io_err)?.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        // Dot files are editor/OS droppings (e.g. macOS `._0001.jpg`), never frames.
        if name.starts_with('.') {
            continue;
        }
        let is_image = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| FRAME_EXTENSIONS.iter().any(|x| e.eq_ignore_ascii_case(x)));
        // is_file follows symlinks, so linked frame folders work.
        if is_image && path.is_file() {
            frames.push(path);
        }
    }
    if frames.is_empty() {
        return Err(OtbError::NoFrames(img.to_path_buf()));
    }
    // Plain byte order of the name: OTB names are zero-padded, so this is frame order.
    frames.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
    Ok(frames)
}

/// Parses a box file: one `x,y,w,h` per line, `NaN,NaN,NaN,NaN` = no box.
///
/// On error returns the 1-based line number and what is wrong with that line.
pub fn parse_groundtruth(text: &str) -> Result<Vec<Option<BBox>>, (usize, String)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines: Vec<&str> = text.lines().collect();
    let used = lines
        .iter()
        .rposition(|l| !l.trim().is_empty())
        .map_or(0, |i| i + 1);
    lines[..used]
        .iter()
        .enumerate()
        .map(|(i, line)| parse_line(line).map_err(|msg| (i + 1, msg)))
        .collect()
}

fn parse_line(line: &str) -> Result<Option<BBox>, String> {
    let line = line.trim();
    if line.is_empty() {
        return Err("blank line before the last box".into());
    }
    let mut v = Vec::with_capacity(4);
    for field in line.split(',') {
        let field = field.trim();
        // ",," is a missing value, not a separator run.
        if field.is_empty() {
            return Err(format!("empty field in `{line}`"));
        }
        for token in field.split_whitespace() {
            let value: f64 = token
                .parse()
                .map_err(|_| format!("`{token}` is not a number in `{line}`"))?;
            v.push(value);
        }
    }
    if v.len() != 4 {
        return Err(format!(
            "expected 4 values x,y,w,h, found {} in `{line}`",
            v.len()
        ));
    }
    if v.iter().all(|x| x.is_nan()) {
        return Ok(None);
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(format!("partly NaN or infinite box `{line}`"));
    }
    // f32 (the tracker's box type) holds OTB's pixel boxes to 1e-4 px and more
    Ok(Some(BBox::new(
        v[0] as f32,
        v[1] as f32,
        v[2] as f32,
        v[3] as f32,
    )))
}

/// Reads a box file (ground truth or tracker results); same format as `groundtruth_rect.txt`.
pub fn read_boxes(path: &Path) -> Result<Vec<Option<BBox>>, OtbError> {
    let text = fs::read_to_string(path).map_err(|source| OtbError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_groundtruth(&text).map_err(|(line, msg)| OtbError::Parse {
        path: path.to_path_buf(),
        line,
        msg,
    })
}

/// Reads the boxes of a `sparsetracker` results CSV (`frame,pts_ns,x,y,w,h,...` with a header
/// line); rows whose box fields are NaN (not tracking) become `None`.
pub fn read_results_csv(path: &Path) -> Result<Vec<Option<BBox>>, OtbError> {
    let text = fs::read_to_string(path).map_err(|source| OtbError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut boxes = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let parse = |k: usize| -> Result<f64, OtbError> {
            f.get(k)
                .and_then(|v| v.trim().parse::<f64>().ok())
                .ok_or_else(|| OtbError::Parse {
                    path: path.to_path_buf(),
                    line: i + 1,
                    msg: format!("expected a number in column {}", k + 1),
                })
        };
        let r = BBox::new(
            parse(2)? as f32,
            parse(3)? as f32,
            parse(4)? as f32,
            parse(5)? as f32,
        );
        boxes.push(r.is_finite().then_some(r));
    }
    Ok(boxes)
}

/// Writes results in the OTB format, one `x,y,w,h` line per frame.
///
/// `None` (and any box with a non-finite value) is written as `NaN,NaN,NaN,NaN`, which
/// [`read_boxes`] reads back as `None`. Values use Rust's shortest round-trip formatting, so
/// finite boxes read back bit-exactly.
pub fn write_boxes(path: &Path, boxes: &[Option<BBox>]) -> io::Result<()> {
    let mut out = BufWriter::new(fs::File::create(path)?);
    for b in boxes {
        match b {
            Some(r) if r.is_finite() => writeln!(out, "{},{},{},{}", r.x, r.y, r.w, r.h)?,
            _ => writeln!(out, "NaN,NaN,NaN,NaN")?,
        }
    }
    // Explicit flush: dropping a BufWriter swallows write errors.
    out.flush()
}

/// Why a sequence or box file could not be read.
#[derive(Debug)]
#[allow(missing_docs)] // each variant's doc names its fields
pub enum OtbError {
    /// Reading `path` failed.
    Io { path: PathBuf, source: io::Error },
    /// The ground-truth file (path given) does not exist.
    NoGroundTruth(PathBuf),
    /// The frame folder (path given) is missing or holds no .jpg/.jpeg/.png file.
    NoFrames(PathBuf),
    /// Line `line` (1-based) of `path` is not a box.
    Parse {
        path: PathBuf,
        line: usize,
        msg: String,
    },
    /// The ground truth `path` has a different number of boxes than there are frames.
    LengthMismatch {
        path: PathBuf,
        frames: usize,
        boxes: usize,
    },
    /// The first box in `path` is NaN, so there is nothing to initialise the tracker with.
    NoInitialBox(PathBuf),
}

impl fmt::Display for OtbError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OtbError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            OtbError::NoGroundTruth(p) => write!(f, "{}: ground truth not found", p.display()),
            OtbError::NoFrames(p) => {
                write!(f, "{}: no .jpg/.jpeg/.png frames found", p.display())
            }
            OtbError::Parse { path, line, msg } => {
                write!(f, "{}:{line}: {msg}", path.display())
            }
            OtbError::LengthMismatch {
                path,
                frames,
                boxes,
            } => write!(
                f,
                "{}: {boxes} boxes for {frames} frames (need one box per frame)",
                path.display()
            ),
            OtbError::NoInitialBox(p) => write!(
                f,
                "{}:1: first box is NaN; the tracker needs it to start",
                p.display()
            ),
        }
    }
}

impl std::error::Error for OtbError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            OtbError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(x: f32, y: f32, w: f32, h: f32) -> Option<BBox> {
        Some(BBox::new(x, y, w, h))
    }

    /// `root/NAME` with the given frame files (contents are irrelevant) and ground truth.
    fn make_seq(root: &tempfile::TempDir, frames: &[&str], gt: Option<&str>) -> PathBuf {
        let dir = root.path().join("Seq1");
        fs::create_dir_all(dir.join(FRAMES_DIR)).unwrap();
        for f in frames {
            fs::write(dir.join(FRAMES_DIR).join(f), b"not really a jpeg").unwrap();
        }
        if let Some(gt) = gt {
            fs::write(dir.join(GROUNDTRUTH_FILE), gt).unwrap();
        }
        dir
    }

    #[test]
    fn results_csv_reads_boxes_and_nan_rows() {
        let dir = tempfile::Builder::new().prefix("csv").tempdir().unwrap();
        let p = dir.path().join("r.csv");
        fs::write(
            &p,
            "frame,pts_ns,x,y,w,h,confidence,occlusion,state\n1,0,1,2,3,4,1,0,tracking\n2,,NaN,NaN,NaN,NaN,0.1,0,lost\n",
        )
        .unwrap();
        let b = read_results_csv(&p).unwrap();
        assert_eq!(b, vec![Some(BBox::new(1.0, 2.0, 3.0, 4.0)), None]);
        fs::write(&p, "header\n1,0,x,2,3,4\n").unwrap();
        assert!(matches!(
            read_results_csv(&p),
            Err(OtbError::Parse { line: 2, .. })
        ));
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn parse_commas() {
        let b = parse_groundtruth("1,2,3,4\n5.5,6,7,8\n").unwrap();
        assert_eq!(b, vec![r(1., 2., 3., 4.), r(5.5, 6., 7., 8.)]);
    }

    #[test]
    fn parse_tabs_spaces_and_mixed() {
        let want = vec![r(1., 2., 3., 4.)];
        assert_eq!(parse_groundtruth("1\t2\t3\t4").unwrap(), want);
        assert_eq!(parse_groundtruth("1 2 3 4").unwrap(), want);
        assert_eq!(parse_groundtruth("  1,  2\t3 ,\t4  ").unwrap(), want);
        assert_eq!(parse_groundtruth("1 \t 2, 3\t\t4\r\n").unwrap(), want);
    }

    #[test]
    fn parse_trailing_blank_lines_and_bom() {
        let b = parse_groundtruth("\u{feff}1,2,3,4\r\n5,6,7,8\r\n\r\n  \n\t\n").unwrap();
        assert_eq!(b, vec![r(1., 2., 3., 4.), r(5., 6., 7., 8.)]);
        assert_eq!(parse_groundtruth("").unwrap(), vec![]);
        assert_eq!(parse_groundtruth("\n\n").unwrap(), vec![]);
    }

    #[test]
    fn parse_nan_is_none() {
        let b = parse_groundtruth("1,2,3,4\nNaN,NaN,NaN,NaN\nnan nan nan nan\n5,6,7,8").unwrap();
        assert_eq!(b, vec![r(1., 2., 3., 4.), None, None, r(5., 6., 7., 8.)]);
    }

    #[test]
    fn parse_errors_give_1_based_line() {
        let (line, msg) = parse_groundtruth("1,2,3,4\n1,2,3,4\n1,2,x,4\n").unwrap_err();
        assert_eq!(line, 3);
        assert!(msg.contains("`x`"), "{msg}");

        assert_eq!(parse_groundtruth("1,2,3\n").unwrap_err().0, 1);
        assert_eq!(parse_groundtruth("1,2,3,4\n1,2,3,4,5").unwrap_err().0, 2);
        assert_eq!(parse_groundtruth("1,2,3,4\n1,,3,4").unwrap_err().0, 2);
        assert_eq!(parse_groundtruth("1,2,3,4\nNaN,2,3,4").unwrap_err().0, 2);
        assert_eq!(parse_groundtruth("1,2,inf,4").unwrap_err().0, 1);
        // An interior blank line would shift later frames, so it is an error, not skipped.
        assert_eq!(parse_groundtruth("1,2,3,4\n\n1,2,3,4\n").unwrap_err().0, 2);
    }

    #[test]
    fn open_success_sorted_by_name_and_filtered() {
        let root = tempfile::Builder::new().prefix("ok").tempdir().unwrap();
        let dir = make_seq(
            &root,
            &[
                "0003.jpg",
                "0001.JPG",
                "0002.png",
                "0004.jpeg",
                "notes.txt",
                "._0000.jpg",
            ],
            Some("10,20,30,40\n11,21,30,40\nNaN,NaN,NaN,NaN\n13,23,30,40\n\n"),
        );
        fs::create_dir(dir.join(FRAMES_DIR).join("sub.jpg")).unwrap(); // a folder, not a frame
        let seq = Sequence::open(&dir).unwrap();
        assert_eq!(seq.name, "Seq1");
        assert_eq!(seq.dir, dir);
        assert_eq!(seq.len(), 4);
        assert!(!seq.is_empty());
        let names: Vec<_> = seq
            .frames
            .iter()
            .map(|p| p.file_name().unwrap().to_str().unwrap())
            .collect();
        assert_eq!(names, ["0001.JPG", "0002.png", "0003.jpg", "0004.jpeg"]);
        assert_eq!(seq.groundtruth[2], None);
        assert_eq!(seq.init_box(), r(10., 20., 30., 40.));
    }

    #[test]
    fn sort_is_by_file_name_not_number() {
        // Names are compared as strings: unpadded numbers do not sort numerically.
        let root = tempfile::Builder::new().prefix("sort").tempdir().unwrap();
        let dir = make_seq(
            &root,
            &["b.jpg", "a.jpg", "10.jpg", "9.jpg"],
            Some("1,1,1,1\n".repeat(4).as_str()),
        );
        let seq = Sequence::open(&dir).unwrap();
        let names: Vec<_> = seq
            .frames
            .iter()
            .map(|p| p.file_name().unwrap().to_str().unwrap())
            .collect();
        assert_eq!(names, ["10.jpg", "9.jpg", "a.jpg", "b.jpg"]);
    }

    #[test]
    fn open_missing_groundtruth() {
        let root = tempfile::Builder::new().prefix("nogt").tempdir().unwrap();
        let dir = make_seq(&root, &["0001.jpg"], None);
        match Sequence::open(&dir) {
            Err(OtbError::NoGroundTruth(p)) => assert_eq!(p, dir.join(GROUNDTRUTH_FILE)),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn open_fewer_boxes_than_frames() {
        let root = tempfile::Builder::new().prefix("short").tempdir().unwrap();
        let dir = make_seq(
            &root,
            &["1.jpg", "2.jpg", "3.jpg"],
            Some("1,2,3,4\n1,2,3,4\n"),
        );
        let err = Sequence::open(&dir).unwrap_err();
        assert!(
            matches!(
                err,
                OtbError::LengthMismatch {
                    frames: 3,
                    boxes: 2,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains(GROUNDTRUTH_FILE), "{err}");
    }

    #[test]
    fn open_more_boxes_than_frames() {
        let root = tempfile::Builder::new().prefix("long").tempdir().unwrap();
        let dir = make_seq(&root, &["1.jpg"], Some("1,2,3,4\n1,2,3,4\n"));
        let err = Sequence::open(&dir).unwrap_err();
        assert!(
            matches!(
                err,
                OtbError::LengthMismatch {
                    frames: 1,
                    boxes: 2,
                    ..
                }
            ),
            "{err:?}"
        );
    }

    #[test]
    fn open_no_frames() {
        let root = tempfile::Builder::new()
            .prefix("noframes")
            .tempdir()
            .unwrap();
        // img/ exists but holds no image.
        let dir = make_seq(&root, &["readme.txt"], Some("1,2,3,4\n"));
        match Sequence::open(&dir) {
            Err(OtbError::NoFrames(p)) => assert_eq!(p, dir.join(FRAMES_DIR)),
            other => panic!("{other:?}"),
        }
        // img/ missing altogether.
        fs::remove_dir_all(dir.join(FRAMES_DIR)).unwrap();
        assert!(matches!(Sequence::open(&dir), Err(OtbError::NoFrames(_))));
    }

    #[test]
    fn open_nan_first_box() {
        let root = tempfile::Builder::new().prefix("nan0").tempdir().unwrap();
        let dir = make_seq(
            &root,
            &["1.jpg", "2.jpg"],
            Some("NaN,NaN,NaN,NaN\n1,2,3,4\n"),
        );
        assert!(matches!(
            Sequence::open(&dir),
            Err(OtbError::NoInitialBox(_))
        ));
    }

    #[test]
    fn open_parse_error_names_file_and_line() {
        let root = tempfile::Builder::new().prefix("bad").tempdir().unwrap();
        let dir = make_seq(&root, &["1.jpg", "2.jpg"], Some("1,2,3,4\n1;2;3;4\n"));
        let err = Sequence::open(&dir).unwrap_err();
        assert!(matches!(err, OtbError::Parse { line: 2, .. }), "{err:?}");
        let shown = err.to_string();
        assert!(shown.contains(&format!("{GROUNDTRUTH_FILE}:2:")), "{shown}");
    }

    #[test]
    fn write_read_round_trip() {
        let root = tempfile::Builder::new().prefix("rt").tempdir().unwrap();
        let path = root.path().join("res.txt");
        let boxes = vec![
            r(1.0, 2.0, 3.0, 4.0),
            None,
            r(0.1, -2.5, 1e-7, 123456.79),
            r(1.0 / 3.0, 2.0 / 3.0, 10.0, 20.0),
        ];
        write_boxes(&path, &boxes).unwrap();
        assert_eq!(read_boxes(&path).unwrap(), boxes);
        let text = fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("1,2,3,4\nNaN,NaN,NaN,NaN\n"), "{text}");
        // A non-finite box cannot be written as a box, so it becomes "no box".
        write_boxes(&path, &[r(f32::NAN, 1.0, 2.0, 3.0)]).unwrap();
        assert_eq!(read_boxes(&path).unwrap(), vec![None]);
    }

    #[test]
    fn read_boxes_missing_file_is_io_error() {
        let root = tempfile::Builder::new()
            .prefix("missing")
            .tempdir()
            .unwrap();
        let path = root.path().join("absent.txt");
        let err = read_boxes(&path).unwrap_err();
        assert!(matches!(err, OtbError::Io { .. }));
        assert!(std::error::Error::source(&err).is_some());
        assert!(err.to_string().contains("absent.txt"));
    }
}
