//! The locks on the cache's folders, with each platform's own file locks (the `fs4`
//! crate: `flock` on Unix, `LockFileEx` on Windows).
//!
//! On Unix a folder is locked itself, through its open descriptor. A loader can then tell
//! that the folder it locked is still the one at the path (a cleaner moves an entry away
//! under its lock). Windows cannot lock a folder, so an entry is locked through the file
//! `<entry>.lock` beside it: a lock on the name rather than on the folder. The file stays
//! when the entry is removed; deleted while another process has it open, it would refuse
//! that process's next open. Staging folders are not locked on Windows: their age protects
//! them, as on a file system that cannot lock.

use std::fs::{self, File};
use std::io;
use std::path::Path;
use std::time::SystemTime;

use fs4::{FileExt, TryLockError};

/// What to do with a [`FolderLock`].
pub(super) enum Lock {
    /// Fail with WouldBlock if an exclusive lock is held.
    SharedNow,
    /// Fail with WouldBlock if any lock is held.
    ExclusiveNow,
    /// Give up the lock this open file holds.
    Release,
}

/// The lock of one cache folder: a lock on an open file (not on the process: two
/// opens in one process exclude each other too), released when it is dropped.
#[derive(Debug)]
pub(super) struct FolderLock {
    file: File,
}

impl FolderLock {
    /// The lock of the cache entry at `path`, unlocked; `None` if nothing is there.
    pub fn open(path: &Path) -> io::Result<Option<FolderLock>> {
        match open_lock_file(path) {
            Ok(file) => Ok(Some(FolderLock { file })),
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// The lock of the staging (or leftover) folder at `path`; `None` where such
    /// folders are not locked (Windows) or nothing is there.
    pub fn of_staging(path: &Path) -> io::Result<Option<FolderLock>> {
        if cfg!(windows) {
            return Ok(None);
        }
        FolderLock::open(path)
    }

    pub fn lock(&self, kind: Lock) -> io::Result<()> {
        let tried = match kind {
            Lock::SharedNow => FileExt::try_lock_shared(&self.file),
            Lock::ExclusiveNow => FileExt::try_lock(&self.file),
            Lock::Release => return FileExt::unlock(&self.file),
        };
        tried.map_err(|e| match e {
            TryLockError::WouldBlock => io::ErrorKind::WouldBlock.into(),
            TryLockError::Error(e) => e,
        })
    }

    /// Whether the folder this locks is the one at `path` (not one moved away or
    /// replaced since): always on Windows, where the lock is on the name.
    pub fn is_at(&self, path: &Path) -> bool {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            match (self.file.metadata(), fs::metadata(path)) {
                (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
                _ => false,
            }
        }
        #[cfg(not(unix))]
        {
            path.exists()
        }
    }

    /// When the entry at `path` was last used (or unpacked): its modification time.
    pub fn last_used(&self, path: &Path) -> SystemTime {
        #[cfg(unix)]
        let meta = {
            let _ = path;
            self.file.metadata()
        };
        #[cfg(not(unix))]
        let meta = fs::metadata(path);
        meta.and_then(|m| m.modified())
            .unwrap_or(SystemTime::UNIX_EPOCH)
    }

    /// Stamps the entry at `path` as used now; a cache on a read-only file system
    /// simply keeps the old stamp.
    pub fn stamp(&self, path: &Path) {
        #[cfg(unix)]
        {
            let _ = path;
            let _ = self.file.set_modified(SystemTime::now());
        }
        #[cfg(windows)]
        {
            use std::os::windows::fs::OpenOptionsExt;
            use windows_sys::Win32::Storage::FileSystem::{
                FILE_FLAG_BACKUP_SEMANTICS, FILE_WRITE_ATTRIBUTES,
            };
            // A folder opens only with backup semantics, and its time needs the right
            // to write attributes; closed at once, so that it can be moved.
            let folder = fs::OpenOptions::new()
                .access_mode(FILE_WRITE_ATTRIBUTES)
                .custom_flags(FILE_FLAG_BACKUP_SEMANTICS)
                .open(path);
            if let Ok(folder) = folder {
                let _ = folder.set_modified(SystemTime::now());
            }
        }
    }
}

/// The file whose lock is the folder's: the folder itself on Unix.
#[cfg(unix)]
fn open_lock_file(path: &Path) -> io::Result<File> {
    File::open(path)
}

/// The file whose lock is the folder's: `<folder>.lock` beside it on Windows,
/// made on first use, for a folder that is there.
#[cfg(windows)]
fn open_lock_file(path: &Path) -> io::Result<File> {
    fs::symlink_metadata(path)?;
    let mut name = path.as_os_str().to_owned();
    name.push(".lock");
    fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(name)
}

/// Whether `e` says that the file system cannot lock:
/// - ENOLCK (NFS without lockd);
/// - EBADF (NFS emulates `flock` with POSIX locks, and an exclusive one needs a file open
///   for writing, which a folder is not);
/// - EINVAL or EOPNOTSUPP (file systems without `flock`, some FUSE ones).
///
/// Windows locks on every file system it writes.
pub(super) fn cannot_lock(e: &io::Error) -> bool {
    #[cfg(unix)]
    {
        matches!(
            e.raw_os_error(),
            Some(libc::ENOLCK | libc::EBADF | libc::EINVAL | libc::EOPNOTSUPP)
        )
    }
    #[cfg(not(unix))]
    {
        let _ = e;
        false
    }
}
