//! Small helpers shared by the library and the CLI: atomic file writes and number parsing.

use std::io::Write;
use std::path::Path;

/// The largest input file the library and the CLI read \[bytes\] (64 MiB): URDF, robot and scenario
/// TOML, recording CSV, cases JSON, campaign shards. A larger file (or an endless one such as
/// `/dev/zero`) is an error after reading at most this much, not an unbounded read.
pub const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// A number for a message: plain decimal in the everyday range, scientific notation outside it (so
/// `1e308` prints as `1e308`, not as 309 digits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// A reader that fails (`InvalidData`, naming the limit) once more than [`MAX_INPUT_BYTES`] would be
/// read: for inputs parsed as they stream in.
pub struct LimitedReader<R> {
    inner: R,
    left: u64,
}

impl<R: std::io::Read> LimitedReader<R> {
    /// Wrap `inner`.
    pub fn new(inner: R) -> Self {
        Self {
            inner,
            left: MAX_INPUT_BYTES,
        }
    }
}

impl<R: std::io::Read> std::io::Read for LimitedReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.left == 0 {
            let mut one = [0u8; 1];
            if self.inner.read(&mut one)? > 0 {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!(
                        "larger than the {} MiB input limit",
                        MAX_INPUT_BYTES / (1024 * 1024)
                    ),
                ));
            }
            return Ok(0);
        }
        let n = (buf.len() as u64).min(self.left) as usize;
        let got = self.inner.read(&mut buf[..n])?;
        self.left -= got as u64;
        Ok(got)
    }
}

/// Read a UTF-8 text file of at most [`MAX_INPUT_BYTES`].
pub fn read_text(path: &Path) -> std::io::Result<String> {
    read_text_from(std::fs::File::open(path)?)
}

/// Read UTF-8 text of at most [`MAX_INPUT_BYTES`] from `reader` (e.g. stdin). A leading byte-order
/// mark (U+FEFF, which spreadsheet programs write) is dropped.
pub fn read_text_from(reader: impl std::io::Read) -> std::io::Result<String> {
    use std::io::Read;
    let mut s = String::new();
    reader.take(MAX_INPUT_BYTES + 1).read_to_string(&mut s)?;
    if s.starts_with('\u{feff}') {
        s.drain(..'\u{feff}'.len_utf8());
    }
    if s.len() as u64 > MAX_INPUT_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "larger than the {} MiB input limit",
                MAX_INPUT_BYTES / (1024 * 1024)
            ),
        ));
    }
    Ok(s)
}

/// Write `contents` to `path` atomically: write a temporary file beside it, flush it to disk, then
/// rename it over the target, so a crash or an error never leaves a half-written file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name")
    })?;
    // only a regular file or a new path: never replace a directory, FIFO, device or symlink
    match std::fs::symlink_metadata(path) {
        Ok(m) if !m.file_type().is_file() => {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "exists and is not a regular file (a directory, FIFO, device or symlink); refusing to replace it",
            ));
        }
        _ => {}
    }
    let tmp = dir.join(temp_name(&name.to_string_lossy(), std::process::id()));
    pending().push(tmp.clone());
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(contents)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    pending().retain(|p| p != &tmp);
    result
}

/// The temporary file name beside `name` for process `pid`: `.NAME.tmpPID`; a name over 200 bytes is
/// cut there (at a character boundary) and followed by a hash of the whole, so that the result fits
/// the 255-byte limit of common file systems for any legal name (a 254-byte name once failed with
/// "File name too long").
fn temp_name(name: &str, pid: u32) -> String {
    if name.len() <= 200 {
        return format!(".{name}.tmp{pid}");
    }
    let mut cut = 200;
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    // two long names with one prefix stay apart
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    name.hash(&mut h);
    format!(".{}.{:016x}.tmp{pid}", &name[..cut], h.finish())
}

/// Temporary files of [`write_atomic`] calls in progress.
fn pending() -> std::sync::MutexGuard<'static, Vec<std::path::PathBuf>> {
    static PENDING: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());
    PENDING
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Remove the temporary files of [`write_atomic`] calls in progress: for an interrupt handler, so that
/// Ctrl-C leaves neither a partial output (the target is only ever replaced whole) nor a stray
/// temporary file.
pub fn remove_pending_temp_files() {
    for p in pending().drain(..) {
        let _ = std::fs::remove_file(p);
    }
}

/// Encode an 8-bit RGB image (`width × height × 3` bytes, row major) as PNG and write it atomically.
pub fn write_png_rgb(path: &Path, width: u32, height: u32, rgb: Vec<u8>) -> std::io::Result<()> {
    let bad = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, m);
    let img = image::RgbImage::from_raw(width, height, rgb)
        .ok_or_else(|| bad(format!("{width}x{height} RGB image: wrong buffer length")))?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageOutputFormat::Png)
        .map_err(|e| bad(e.to_string()))?;
    write_atomic(path, &out.into_inner())
}

/// Parse a comma-separated list of finite numbers such as `0,0.5,-1.571`.
///
/// Errors name the offending item (1-based) and its text.
pub fn parse_list(text: &str) -> Result<Vec<f64>, ListError> {
    let mut out = Vec::new();
    for (i, item) in text.split(',').enumerate() {
        let item = item.trim();
        let bad = |problem| ListError {
            item: i + 1,
            text: item.to_string(),
            problem,
        };
        let v: f64 = item.parse().map_err(|_| bad("is not a number"))?;
        if !v.is_finite() {
            return Err(bad("is not finite"));
        }
        out.push(v);
    }
    Ok(out)
}

/// An item of a comma-separated list that is not a finite number.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("item {item} ({text:?}) {problem}")]
pub struct ListError {
    /// 1-based position of the item.
    pub item: usize,
    /// Its text.
    pub text: String,
    /// What is wrong.
    pub problem: &'static str,
}
