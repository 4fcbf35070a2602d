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

/// FNV-1a (64-bit) of `bytes`: a checksum that catches edited or damaged files (shards, recordings), not
/// forged ones.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Read a UTF-8 text file of at most `limit` bytes (for inputs allowed beyond [`MAX_INPUT_BYTES`],
/// such as a campaign's shard files).
pub fn read_text_up_to(path: &Path, limit: u64) -> std::io::Result<String> {
    read_limited(std::fs::File::open(path)?, limit)
}

/// Read UTF-8 text of at most [`MAX_INPUT_BYTES`] from `reader` (e.g. stdin). A leading byte-order
/// mark (U+FEFF, which spreadsheet programs write) is dropped.
pub fn read_text_from(reader: impl std::io::Read) -> std::io::Result<String> {
    read_limited(reader, MAX_INPUT_BYTES)
}

fn read_limited(reader: impl std::io::Read, limit: u64) -> std::io::Result<String> {
    use std::io::Read;
    let mut s = String::new();
    reader.take(limit + 1).read_to_string(&mut s)?;
    if s.starts_with('\u{feff}') {
        s.drain(..'\u{feff}'.len_utf8());
    }
    if s.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than the {} MiB input limit", limit / (1024 * 1024)),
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

/// The temporary file name beside `name` for process `pid`: `.NAME.tmpPID`; a name too long for that is
/// cut at 200 bytes (at a character boundary) and followed by a hash of the whole ([`fitted`]), so that the result fits
/// the 255-byte limit of common file systems for any legal name (a 254-byte name once failed with
/// "File name too long").
fn temp_name(name: &str, pid: u32) -> String {
    format!(".{}", fitted(name, &format!(".tmp{pid}")))
}

/// `name` followed by `suffix`, within the 255-byte limit of a file name with a byte to spare (for
/// [`temp_name`]'s dot): a name too long for both is cut at 200 bytes and followed by a hash of the whole.
fn fitted(name: &str, suffix: &str) -> String {
    if name.len() + suffix.len() <= 254 {
        return format!("{name}{suffix}");
    }
    let mut cut = 200;
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    name.hash(&mut h);
    format!("{}.{:016x}{suffix}", &name[..cut], h.finish())
}

/// A file written as a stream and put in place whole: the bytes go to a temporary sibling (as for
/// [`write_atomic`]), and [`AtomicFile::commit`] flushes it to disk and renames it over the target.
/// Dropped without a commit (an error), the temporary file is removed; an interrupt removes it too
/// ([`remove_pending_temp_files`]).
#[derive(Debug)]
pub struct AtomicFile {
    path: std::path::PathBuf,
    tmp: std::path::PathBuf,
    file: Option<std::io::BufWriter<std::fs::File>>,
}

impl AtomicFile {
    /// Start writing `path` (refused when it exists and is not a regular file).
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let name = path.file_name().ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name")
        })?;
        if let Ok(m) = std::fs::symlink_metadata(path)
            && !m.file_type().is_file()
        {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "exists and is not a regular file (a directory, FIFO, device or symlink); refusing to replace it",
            ));
        }
        let tmp = dir.join(temp_name(&name.to_string_lossy(), std::process::id()));
        pending().push(tmp.clone());
        match std::fs::File::create(&tmp) {
            Ok(f) => Ok(Self {
                path: path.to_path_buf(),
                tmp,
                file: Some(std::io::BufWriter::with_capacity(1 << 16, f)),
            }),
            Err(e) => {
                pending().retain(|p| p != &tmp);
                Err(e)
            }
        }
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut impl std::io::Write {
        self.file.as_mut().expect("open until commit")
    }

    /// Flush to disk and rename over the target.
    pub fn commit(mut self) -> std::io::Result<()> {
        let file = self.file.take().expect("open until commit");
        let result = (|| {
            let f = file.into_inner().map_err(|e| e.into_error())?;
            f.sync_all()?;
            std::fs::rename(&self.tmp, &self.path)
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        let tmp = self.tmp.clone();
        pending().retain(|p| p != &tmp);
        result
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
            let tmp = self.tmp.clone();
            pending().retain(|p| p != &tmp);
        }
    }
}

/// Temporary files of [`write_atomic`] calls in progress.
fn pending() -> std::sync::MutexGuard<'static, Vec<std::path::PathBuf>> {
    static PENDING: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());
    PENDING
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Remove the temporary files of [`write_atomic`] calls in progress, and the temporary directories and
/// lock files of [`StagedDir`]s: for an interrupt handler, so that Ctrl-C leaves neither a partial
/// output (the target is only ever replaced whole) nor a stray temporary file.
pub fn remove_pending_temp_files() {
    for p in pending().drain(..) {
        if p.is_dir() {
            let _ = std::fs::remove_dir_all(p);
        } else {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// An output directory written as one unit: files go into a temporary sibling `.NAME.tmpPID`, and
/// [`StagedDir::commit`] renames it into place, so that an interrupted or failed run leaves the old
/// output whole and a finished one leaves no file of an older run. An existing `NAME` is kept as
/// `NAME.previous` (an older `NAME.previous` is removed). `NAME.lock`, created exclusively while the
/// directory is staged, refuses a second writer of the same `NAME` (remove it if a killed run left it).
/// Dropped without a commit, the temporary directory and the lock are removed.
#[derive(Debug)]
pub struct StagedDir {
    target: std::path::PathBuf,
    tmp: std::path::PathBuf,
    lock: std::path::PathBuf,
    done: bool,
}

impl StagedDir {
    /// Stage `target`: refuse it when it exists and is not a directory, or when another run holds its
    /// lock; create the lock and the temporary directory. Call it before the work whose output it
    /// holds, so that a bad path fails at once.
    pub fn new(target: &Path) -> std::io::Result<Self> {
        let bad = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, m);
        let name = target
            .file_name()
            .ok_or_else(|| bad("has no directory name".into()))?
            .to_string_lossy()
            .into_owned();
        if let Ok(m) = std::fs::symlink_metadata(target)
            && !m.is_dir()
        {
            return Err(bad(
                "exists and is not a directory; refusing to replace it".into()
            ));
        }
        let parent = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => std::path::PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent)?;
        let lock = parent.join(fitted(&name, ".lock"));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&lock)
        {
            Ok(mut f) => {
                let _ = writeln!(f, "{}", std::process::id());
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    format!(
                        "another run is writing it ({} exists; remove it if that run was killed)",
                        lock.display()
                    ),
                ));
            }
            Err(e) => return Err(e),
        }
        pending().push(lock.clone());
        let tmp = parent.join(temp_name(&name, std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        if let Err(e) = std::fs::create_dir(&tmp) {
            let _ = std::fs::remove_file(&lock);
            pending().retain(|p| p != &lock);
            return Err(e);
        }
        pending().push(tmp.clone());
        Ok(Self {
            target: target.to_path_buf(),
            tmp,
            lock,
            done: false,
        })
    }

    /// Where to write the files.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Put the staged directory in place of the target (the old one becomes `NAME.previous`).
    pub fn commit(mut self) -> std::io::Result<()> {
        let name = self
            .target
            .file_name()
            .unwrap_or_default()
            .to_string_lossy();
        let previous = self.target.with_file_name(fitted(&name, ".previous"));
        if self.target.exists() {
            let _ = std::fs::remove_dir_all(&previous);
            std::fs::rename(&self.target, &previous)?;
        }
        std::fs::rename(&self.tmp, &self.target)?;
        self.done = true;
        self.release();
        Ok(())
    }

    fn release(&mut self) {
        let _ = std::fs::remove_file(&self.lock);
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
        let (tmp, lock) = (self.tmp.clone(), self.lock.clone());
        pending().retain(|p| p != &tmp && p != &lock);
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.done {
            self.release();
        }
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
