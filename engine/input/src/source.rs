//! Reading an input file that a user, or an adversary, names: only regular files, never more than a
//! limit of bytes (enforced on the stream, so `/dev/zero` stops at the limit), text as UTF-8 with
//! the byte-order mark removed, and an encoding error given as a line and column.
//!
//! Used for task files (the loader), scenarios (`mocaman-sim`), state files and scripts (the
//! command line). Opening uses `O_NONBLOCK`, so a named pipe with no writer is refused at once
//! instead of blocking the open; the handle's own metadata then decides (no race with a swap).

use std::fmt;
use std::io::Read;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

/// Why a file could not be read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ReadError {
    /// The OS refused (missing file, permissions).
    Io(String),
    /// A FIFO, a device, a directory, a socket.
    NotRegular(&'static str),
    /// More than the limit, in bytes.
    TooLarge {
        /// The limit (bytes).
        limit: usize,
    },
    /// Not UTF-8: the first bad byte, and where it is.
    NotUtf8 {
        /// Line of the first bad byte, 1-based.
        line: u32,
        /// Column (characters before it on its line, plus one).
        col: u32,
        /// The byte.
        byte: u8,
    },
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::Io(e) => write!(f, "{e}"),
            ReadError::NotRegular(kind) => write!(f, "not a regular file ({kind})"),
            ReadError::TooLarge { limit } => write!(
                f,
                "larger than {} kB, the limit for this kind of file",
                limit / 1024
            ),
            ReadError::NotUtf8 { line, col, byte } => write!(
                f,
                "not UTF-8 text: byte 0x{byte:02X} at line {line}, column {col}"
            ),
        }
    }
}

/// What kind of non-regular file this is, for the message.
fn kind_of(ft: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if ft.is_dir() {
        "a directory"
    } else if ft.is_fifo() {
        "a named pipe"
    } else if ft.is_char_device() {
        "a character device"
    } else if ft.is_block_device() {
        "a block device"
    } else if ft.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

/// The bytes of the regular file at `path`, at most `limit` of them.
pub fn read_bytes(path: &Path, limit: usize) -> Result<Vec<u8>, ReadError> {
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| ReadError::Io(e.to_string()))?;
    let meta = file.metadata().map_err(|e| ReadError::Io(e.to_string()))?;
    if !meta.file_type().is_file() {
        return Err(ReadError::NotRegular(kind_of(&meta.file_type())));
    }
    read_limited(file, limit)
}

/// At most `limit` bytes of a stream (standard input, say); more is an error, not a wait for the
/// end of an endless stream.
pub fn read_limited(r: impl Read, limit: usize) -> Result<Vec<u8>, ReadError> {
    let mut out = Vec::new();
    r.take(limit as u64 + 1)
        .read_to_end(&mut out)
        .map_err(|e| ReadError::Io(e.to_string()))?;
    if out.len() > limit {
        return Err(ReadError::TooLarge { limit });
    }
    Ok(out)
}

/// Bytes to text: UTF-8, a leading byte-order mark removed.
pub fn text(bytes: Vec<u8>) -> Result<String, ReadError> {
    match String::from_utf8(bytes) {
        Ok(mut s) => {
            if s.starts_with('\u{feff}') {
                s.drain(..'\u{feff}'.len_utf8());
            }
            Ok(s)
        }
        Err(e) => {
            let good = e.utf8_error().valid_up_to();
            let bytes = e.as_bytes();
            let prefix = String::from_utf8_lossy(&bytes[..good]);
            let line = prefix.matches('\n').count() as u32 + 1;
            let col = prefix.rsplit('\n').next().map_or(0, |l| l.chars().count()) as u32 + 1;
            Err(ReadError::NotUtf8 {
                line,
                col,
                byte: bytes[good],
            })
        }
    }
}

/// The text of the regular file at `path` (at most `limit` bytes, UTF-8, BOM removed).
pub fn read_text(path: &Path, limit: usize) -> Result<String, ReadError> {
    text(read_bytes(path, limit)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bom_removed_and_bad_bytes_located() {
        assert_eq!(text(b"\xEF\xBB\xBFTree".to_vec()), Ok("Tree".into()));
        assert_eq!(
            text(b"ab\ncd\xFFe".to_vec()),
            Err(ReadError::NotUtf8 {
                line: 2,
                col: 3,
                byte: 0xFF
            })
        );
    }

    #[test]
    fn the_limit_holds_on_an_endless_stream() {
        let zeros = std::io::repeat(0);
        assert_eq!(
            read_limited(zeros, 1000),
            Err(ReadError::TooLarge { limit: 1000 })
        );
        assert!(matches!(
            read_bytes(Path::new("/dev/zero"), 1000),
            Err(ReadError::NotRegular("a character device"))
        ));
        assert!(matches!(
            read_bytes(Path::new("/"), 1000),
            Err(ReadError::NotRegular("a directory"))
        ));
    }
}
