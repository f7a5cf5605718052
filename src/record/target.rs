//! Output targets: what may be replaced, what is written in place, and who holds a recording.
//!
//! Every file gearsfd writes is written beside its target and renamed over it (a recording's
//! `FILE.partial`, a figure's `NAME.png.partial`), so a failed write never leaves a truncated file. A rename
//! replaces whatever the target path names, a device node or a FIFO included, so the target is looked at
//! first ([`std::fs::symlink_metadata`], which does not follow a symbolic link):
//!
//! * nothing there, or a regular file that the command may replace (`--force` for recordings): written;
//! * a symbolic link: replaced (the link, never the file it points to) only where a regular file would be;
//! * a directory, a character or block device, a FIFO or a socket: refused before any work, by name. Text
//!   outputs (`gearsfd sfd --csv`) are the exception: to an existing character device or FIFO they are
//!   written in place (so `--csv /dev/stdout` works), never renamed over.
//!
//! A recording being written holds a POSIX record lock (`fcntl(F_SETLK)`, a write lock over the whole
//! `.partial`) for the writer's whole life; [`lock_holder`] asks for it with `F_GETLK`, which names the
//! holding process (POSIX.1-2017, `fcntl`, "Advisory record locking"; `flock` locks cannot name their
//! holder). `--resume`, `--force` and a second writer refuse a locked `.partial`, naming the holder. Two
//! limits of record locks, the second documented for users in `schemas/README.md` ("Recording lifecycle"): a process loses its locks on
//! a file when it closes *any* descriptor of that file, so gearsfd never opens its own `.partial` a second
//! time while it writes it; and on network file systems locks may be local to one node (NFS without a lock
//! manager, some cluster file systems mounted without `flock`/`localflocks`), so a writer on another node may
//! not be seen.

use std::fs::File;
use std::path::Path;

use super::RecordError;

/// What an output path names, before gearsfd writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Found {
    /// Nothing: the path is free.
    Nothing,
    /// A regular file.
    Regular,
    /// A symbolic link (to anything, dangling included).
    Symlink,
    /// Something that is not a regular file: a directory, a device, a FIFO or a socket (the words).
    Special(&'static str),
}

/// What is at `path`, without following a symbolic link.
pub fn found(path: &Path) -> Result<Found, RecordError> {
    use std::os::unix::fs::FileTypeExt;
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Found::Nothing),
        Err(source) => Err(RecordError::Io { path: path.to_path_buf(), source }),
        Ok(m) => {
            let t = m.file_type();
            Ok(if t.is_file() {
                Found::Regular
            } else if t.is_symlink() {
                Found::Symlink
            } else if t.is_dir() {
                Found::Special("a directory")
            } else if t.is_char_device() {
                Found::Special("a character device")
            } else if t.is_block_device() {
                Found::Special("a block device")
            } else if t.is_fifo() {
                Found::Special("a FIFO (named pipe)")
            } else if t.is_socket() {
                Found::Special("a socket")
            } else {
                Found::Special("not a regular file")
            })
        }
    }
}

/// Check a target that will be written beside and renamed over (a recording, a figure, a report, an
/// `.rrd`): free, or a regular file or symbolic link that may be replaced (`replace`, the command's
/// `--force`; `partial` says the path is a recording's `.partial`, for the error). Anything else is
/// refused whatever `replace` says.
pub fn check_replaceable(path: &Path, replace: bool, partial: bool) -> Result<(), RecordError> {
    match found(path)? {
        Found::Nothing => Ok(()),
        Found::Regular | Found::Symlink if replace => Ok(()),
        Found::Regular | Found::Symlink => Err(RecordError::Exists { path: path.to_path_buf(), partial }),
        Found::Special(what) => Err(RecordError::NotRegular { path: path.to_path_buf(), what }),
    }
}

/// The file an output is written to before it is renamed over `path`: `NAME.partial.EXT`, the extension
/// kept last so that writers choosing the format by extension (the PNG encoder) still do.
pub fn beside(path: &Path) -> std::path::PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    path.with_file_name(format!("{stem}.partial{ext}"))
}

/// Write `path` by `write` into [`beside`]`(path)`, fsync it and rename it over `path` (the caller has
/// checked that `path` may be replaced); on any error the file beside is removed, so nothing truncated
/// is left.
pub fn write_replacing(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let tmp = beside(path);
    let result = (|| {
        let mut w = std::io::BufWriter::new(File::create(&tmp)?);
        write(&mut w)?;
        w.into_inner().map_err(std::io::IntoInnerError::into_error)?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// How a text output is to be written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TextSink {
    /// Beside the target, then renamed over it (a new or regular file, or a symbolic link with `--force`).
    Replace,
    /// Into the existing character device or FIFO itself (`/dev/stdout`, a pipe).
    InPlace,
}

/// Check a text output (`gearsfd sfd --csv`): an existing character device or FIFO is written in place; a
/// regular file is replaced (text outputs are replaced as they always were); a symbolic link only with
/// `replace`; a directory, a block device or a socket is refused.
pub fn text_sink(path: &Path, replace: bool) -> Result<TextSink, RecordError> {
    match found(path)? {
        Found::Nothing | Found::Regular => Ok(TextSink::Replace),
        Found::Symlink if replace => Ok(TextSink::Replace),
        Found::Symlink => Err(RecordError::Exists { path: path.to_path_buf(), partial: false }),
        Found::Special("a character device" | "a FIFO (named pipe)") => Ok(TextSink::InPlace),
        Found::Special(what) => Err(RecordError::NotRegular { path: path.to_path_buf(), what }),
    }
}

/// A whole-file `flock` structure of type `kind` (`F_WRLCK`, `F_UNLCK`).
fn whole_file(kind: libc::c_int) -> libc::flock {
    libc::flock {
        l_type: kind as libc::c_short,
        l_whence: libc::SEEK_SET as libc::c_short,
        l_start: 0,
        l_len: 0, // to the end of the file, however far it grows
        l_pid: 0,
    }
}

/// Take the write lock over all of `file` (open for writing), without waiting. `Ok(false)`: another
/// process holds a lock on it. A file system without record locks (`ENOLCK`, `EINVAL`, `EOPNOTSUPP`)
/// gives `Ok(true)`: the recording is still written, only unguarded.
pub fn lock(file: &File) -> std::io::Result<bool> {
    use nix::errno::Errno;
    use nix::fcntl::{FcntlArg, fcntl};
    let l = whole_file(libc::F_WRLCK);
    match fcntl(file, FcntlArg::F_SETLK(&l)) {
        Ok(_) | Err(Errno::ENOLCK | Errno::EINVAL | Errno::EOPNOTSUPP) => Ok(true),
        Err(Errno::EACCES | Errno::EAGAIN) => Ok(false),
        Err(e) => Err(std::io::Error::from(e)),
    }
}

/// The process that holds a lock on `path`, if any (`fcntl(F_GETLK)`). The caller's own locks are never
/// reported (POSIX: a process's locks do not conflict with themselves), and this opens and closes `path`,
/// which drops the caller's own locks on it: never call it on a file this process is writing.
pub fn lock_holder(path: &Path) -> Result<Option<i32>, RecordError> {
    use nix::errno::Errno;
    use nix::fcntl::{FcntlArg, fcntl};
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(RecordError::Io { path: path.to_path_buf(), source }),
    };
    let mut l = whole_file(libc::F_WRLCK);
    match fcntl(&file, FcntlArg::F_GETLK(&mut l)) {
        Ok(_) => Ok((l.l_type != libc::F_UNLCK as libc::c_short).then_some(l.l_pid)),
        Err(Errno::ENOLCK | Errno::EINVAL | Errno::EOPNOTSUPP) => Ok(None),
        Err(e) => Err(RecordError::Io { path: path.to_path_buf(), source: e.into() }),
    }
}

/// Refuse `path` (a recording's `.partial`) when another process holds its lock: that process is writing it.
pub fn refuse_locked(path: &Path) -> Result<(), RecordError> {
    match lock_holder(path)? {
        Some(pid) => Err(RecordError::Locked { path: path.to_path_buf(), pid }),
        None => Ok(()),
    }
}
