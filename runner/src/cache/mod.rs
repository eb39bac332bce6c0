//! The FMU cache: where `.fmu` archives are unpacked (one folder per archive, named
//! by its SHA-256, see [`crate::fmu::unpack`]), who may use it, and how it is kept
//! from growing forever.
//!
//! An entry in use is never removed. A process that loads an FMU from the cache holds a
//! shared advisory lock on the entry's folder for as long as the binary is loaded. The
//! [`Fmu`](crate::Fmu) and each of its instances keep it. The lock is `flock`; on Windows
//! `LockFileEx` on the file `<entry>.lock` beside it (see `cache/lock.rs`). [`clean`] removes
//! only the entries it can lock exclusively at that moment. It moves each out of the way in
//! one rename before deleting it, so that a run never finds half an entry. A loader that was
//! waiting for the lock checks that the folder it locked is still the entry, and unpacks
//! anew otherwise. Each load stamps the entry's modification time: that is its last use, for
//! `clean`'s `older_than`.
//!
//! Runners from before the lock do not take it: an entry one of them uses can be
//! removed under it. Nor can a file system that does not lock (NFS without lock
//! support, say, where Linux emulates `flock` with POSIX locks): loaders then load
//! without the lock, with a note, and `clean` keeps every entry, unable to tell.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use crate::error::{Error, Result};

mod lock;
use lock::{cannot_lock, FolderLock, Lock};

/// The environment variable that overrides the cache folder.
pub const CACHE_ENV: &str = "FMU_RUNNER_CACHE";

/// The cache root, private to the user: `$FMU_RUNNER_CACHE`, else `fmu-runner` in the
/// platform's folder for caches (Linux and other Unix: `$XDG_CACHE_HOME`, else
/// `$HOME/.cache`; macOS: `~/Library/Caches`; Windows: `%LOCALAPPDATA%`), else
/// `<temp dir>/fmu-runner-<uid>`.
///
/// Per user, because [`unpack`](crate::fmu::unpack) trusts what it finds there. An FMU
/// already unpacked under its hash is loaded without being extracted again, so whoever can
/// write into the cache can plant a binary that the next run executes. The runner creates the
/// root with mode 0700. It refuses one that is a symbolic link, not owned by the current
/// user, or writable by others. On Windows it refuses one that is a symbolic link or
/// junction; the folders of `%LOCALAPPDATA%` are the user's by their access lists.
pub fn cache_root() -> PathBuf {
    cache_root_from(|name| std::env::var_os(name), current_uid())
}

/// [`cache_root`] with the environment and the user id given.
fn cache_root_from(env: impl Fn(&str) -> Option<std::ffi::OsString>, uid: u32) -> PathBuf {
    if let Some(dir) = env(CACHE_ENV).filter(|v| !v.is_empty()) {
        return PathBuf::from(dir);
    }
    if let Some(dir) = platform_cache_dir(&env) {
        return dir.join("fmu-runner");
    }
    std::env::temp_dir().join(format!("fmu-runner-{uid}"))
}

/// The XDG base directory rules: `$XDG_CACHE_HOME`, else `$HOME/.cache`; relative or
/// empty values are invalid and are to be ignored.
#[cfg(not(any(windows, target_os = "macos")))]
fn platform_cache_dir(env: &impl Fn(&str) -> Option<std::ffi::OsString>) -> Option<PathBuf> {
    let absolute = |name| env(name).map(PathBuf::from).filter(|p| p.is_absolute());
    absolute("XDG_CACHE_HOME").or_else(|| Some(absolute("HOME")?.join(".cache")))
}

/// The platform's own: `~/Library/Caches` (macOS), the Local AppData known folder
/// (Windows).
#[cfg(any(windows, target_os = "macos"))]
fn platform_cache_dir(_: &impl Fn(&str) -> Option<std::ffi::OsString>) -> Option<PathBuf> {
    dirs::cache_dir()
}

#[cfg(unix)]
fn current_uid() -> u32 {
    extern "C" {
        fn geteuid() -> u32;
    }
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { geteuid() }
}

#[cfg(not(unix))]
fn current_uid() -> u32 {
    0
}

/// Creates the cache root (mode 0700, with its missing parents) unless it exists, and
/// checks that nobody else can write into it.
pub(crate) fn prepare_cache_root(root: &Path) -> Result<()> {
    let mut builder = fs::DirBuilder::new();
    builder.recursive(true);
    #[cfg(unix)]
    std::os::unix::fs::DirBuilderExt::mode(&mut builder, 0o700);
    // Not when it exists: the mode of an existing folder is the user's choice, and
    // a symbolic link must be refused below, not followed.
    if fs::symlink_metadata(root).is_err() {
        builder
            .create(root)
            .map_err(Error::io(root, "create the FMU cache folder"))?;
    }
    check_cache_root(root, current_uid())
}

/// Refuses a cache root that another user could have planted or could write into.
fn check_cache_root(root: &Path, uid: u32) -> Result<()> {
    let refuse = |why: String| {
        Err(Error::UnsafeCache {
            path: root.to_path_buf(),
            why,
            env: CACHE_ENV,
        })
    };
    let meta =
        fs::symlink_metadata(root).map_err(Error::io(root, "inspect the FMU cache folder"))?;
    if meta.file_type().is_symlink() {
        return refuse("it is a symbolic link".into());
    }
    if !meta.is_dir() {
        return refuse("it is not a folder".into());
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if meta.uid() != uid {
            return refuse(format!(
                "it is owned by user id {}, not by the current user ({uid})",
                meta.uid()
            ));
        }
        if meta.mode() & 0o022 != 0 {
            return refuse(format!(
                "others can write into it (mode {:o}); `chmod go-w` it",
                meta.mode() & 0o777
            ));
        }
    }
    #[cfg(not(unix))]
    let _ = uid;
    Ok(())
}

/// A shared lock on a cache entry: while it lives, [`clean`] leaves the entry alone.
#[derive(Debug)]
pub(crate) struct EntryLock {
    _folder: FolderLock,
}

/// Locks the entry folder `entry` for use (waiting while a [`clean`] holds it, with a
/// note after [`QUIET_WAIT`]) and stamps its last use. `None` if there is no complete
/// entry there (anymore): unpack it then.
pub(crate) fn hold(entry: &Path) -> Result<Option<EntryLock>> {
    let folder = match FolderLock::open(entry) {
        Ok(Some(f)) => f,
        Ok(None) => return Ok(None),
        Err(e) => return Err(Error::io(entry, "open the cache entry")(e)),
    };
    match lock_shared(&folder, entry) {
        Ok(()) => {}
        Err(e) if cannot_lock(&e) => note_unlocked(entry, &e),
        Err(e) => return Err(Error::io(entry, "lock the cache entry")(e)),
    }
    // A cleaner may have moved the folder away while we waited for the lock.
    if !folder.is_at(entry) || !entry.join("modelDescription.xml").is_file() {
        return Ok(None);
    }
    folder.stamp(entry);
    Ok(Some(EntryLock { _folder: folder }))
}

/// How long a loader waits for a locked entry before it says so: a clean holds an
/// entry for the moment it takes to remove it, so a longer wait is news (a `runner
/// cache clean` suspended with Ctrl-Z, say).
const QUIET_WAIT: Duration = Duration::from_secs(1);

/// Takes a shared lock on the entry `folder` (opened from `entry`), polling while an
/// exclusive one is held: a wait of more than [`QUIET_WAIT`] is noted on stderr.
fn lock_shared(folder: &FolderLock, entry: &Path) -> io::Result<()> {
    let start = Instant::now();
    let mut noted = false;
    loop {
        match folder.lock(Lock::SharedNow) {
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {}
            done => return done,
        }
        if !noted && start.elapsed() >= QUIET_WAIT {
            eprintln!(
                "note: waiting for the FMU cache entry {}, which another process has locked \
                 (a `runner cache clean` or `runner cache list`; resume it if it is suspended)",
                entry.display()
            );
            noted = true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Says once per process that entries are loaded without the lock.
fn note_unlocked(entry: &Path, e: &io::Error) {
    static NOTED: std::sync::Once = std::sync::Once::new();
    NOTED.call_once(|| {
        eprintln!(
            "note: the FMU cache entry {} cannot be locked ({e}; a file system without \
             locks, such as NFS without lockd?): loading it unlocked, so a `runner cache \
             clean` meanwhile could remove it under this run; set {CACHE_ENV} to a local \
             folder to avoid that",
            entry.display()
        );
    });
}

/// One unpacked FMU in the cache.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The SHA-256 of the `.fmu`, the folder's name.
    pub hash: String,
    pub path: PathBuf,
    /// `modelName` of its `modelDescription.xml`, if it can be read.
    pub model_name: Option<String>,
    /// The size of its files.
    pub bytes: u64,
    /// When a run last loaded it (or when it was unpacked).
    pub last_used: SystemTime,
    /// A process has it loaded now; `None` if the file system cannot lock it, so
    /// that it cannot tell.
    pub in_use: Option<bool>,
}

/// What [`clean`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cleaned {
    pub removed: Vec<Entry>,
    /// Entries that would have been removed but are in use.
    pub in_use: Vec<Entry>,
    /// Entries kept because the file system cannot lock them: whether a process uses
    /// them cannot be told.
    pub unknown: Vec<Entry>,
    /// Entries used more recently than `older_than`.
    pub recent: Vec<Entry>,
    /// Folders left over by unpacking or cleaning that was interrupted.
    pub leftovers: usize,
}

/// The entries of the cache at `root`, by last use (the most recent first). A root
/// that does not exist is an empty cache.
pub fn entries(root: &Path) -> Result<Vec<Entry>> {
    let mut found = Vec::new();
    if !existing_root(root)? {
        return Ok(found);
    }
    for (hash, path) in entry_folders(root)? {
        let Ok(Some(folder)) = FolderLock::open(&path) else {
            continue; // removed meanwhile
        };
        let in_use = match try_lock_exclusive(&folder, &path)? {
            Probe::Gone => continue,
            Probe::Locked => Some(false),
            Probe::InUse => Some(true),
            Probe::CannotLock => None,
        };
        // Released before the slow part: loaders of the entry must not wait for a
        // listing (nor for one that was suspended).
        // (Should that fail, the lock goes when the folder is closed, a moment later.)
        let _ = folder.lock(Lock::Release);
        found.push(describe(hash, path, &folder, in_use));
    }
    found.sort_by_key(|e| std::cmp::Reverse(e.last_used));
    Ok(found)
}

/// Removes the entries of the cache at `root` that no process uses and that were last
/// used more than `older_than` ago (all unused ones if `None`). Also removes what
/// interrupted unpacking or cleaning left behind.
pub fn clean(root: &Path, older_than: Option<Duration>) -> Result<Cleaned> {
    let mut cleaned = Cleaned::default();
    if !existing_root(root)? {
        return Ok(cleaned);
    }
    let now = SystemTime::now();
    for (hash, path) in entry_folders(root)? {
        let Ok(Some(folder)) = FolderLock::open(&path) else {
            continue;
        };
        match try_lock_exclusive(&folder, &path)? {
            Probe::Locked => {}
            Probe::Gone => continue,
            Probe::InUse => {
                cleaned
                    .in_use
                    .push(describe(hash, path, &folder, Some(true)));
                continue;
            }
            Probe::CannotLock => {
                cleaned.unknown.push(describe(hash, path, &folder, None));
                continue;
            }
        }
        let entry = describe(hash, path, &folder, Some(false));
        let age = now.duration_since(entry.last_used).unwrap_or_default();
        if older_than.is_some_and(|limit| age <= limit) {
            cleaned.recent.push(entry);
            continue;
        }
        // Still under the exclusive lock: nobody uses it, and a loader waiting for it
        // finds it gone and unpacks anew.
        discard(root, &entry.hash, &entry.path)?;
        cleaned.removed.push(entry);
    }
    cleaned.leftovers = remove_leftovers(root, now)?;
    Ok(cleaned)
}

/// Clears the way for unpacking into the entry folder `entry` of `root` when
/// something other than a complete entry is there (a folder whose files were deleted,
/// say): removed under an exclusive lock, as [`clean`] would. Left alone while a
/// process has it locked; moving the unpacked FMU into place then fails.
pub(crate) fn clear_damaged(root: &Path, hash: &str, entry: &Path) -> Result<()> {
    let Ok(meta) = fs::symlink_metadata(entry) else {
        return Ok(());
    };
    if !meta.is_dir() {
        return match fs::remove_file(entry) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => {
                Err(Error::io(entry, "remove a damaged cache entry")(e))
            }
            _ => Ok(()),
        };
    }
    let Ok(Some(folder)) = FolderLock::open(entry) else {
        return Ok(());
    };
    if try_lock_exclusive(&folder, entry)? == Probe::Locked
        && !entry.join("modelDescription.xml").is_file()
    {
        discard(root, hash, entry)?;
    }
    Ok(())
}

/// Removes the entry folder `path` of `root` (named `hash`), which the caller has
/// locked exclusively: moved out of the way in one rename first, so that a run never
/// finds half an entry.
fn discard(root: &Path, hash: &str, path: &Path) -> Result<()> {
    let trash = root.join(format!(".{hash}-removing-{}", std::process::id()));
    remove_folder(&trash)?;
    fs::rename(path, &trash).map_err(Error::io(path, "move the cache entry out of the way"))?;
    remove_folder(&trash)
}

/// Whether the cache root exists; one that others control is refused (as by the
/// loader): listing or cleaning it would probe, lock and remove folders of theirs.
fn existing_root(root: &Path) -> Result<bool> {
    if fs::symlink_metadata(root).is_err() {
        return Ok(false);
    }
    check_cache_root(root, current_uid())?;
    Ok(true)
}

/// Locks the new staging folder `dir` of an unpacker, so that [`clean`] leaves it
/// alone (whatever its age) for as long as the lock lives. `None` where the file
/// system cannot lock, or staging folders are not locked (Windows): the age
/// protects it then.
pub(crate) fn claim_staging(dir: &Path) -> Result<Option<EntryLock>> {
    let folder = match FolderLock::of_staging(dir) {
        Ok(Some(folder)) => folder,
        Ok(None) => return Ok(None),
        Err(e) => return Err(Error::io(dir, "open a folder in the FMU cache")(e)),
    };
    match folder.lock(Lock::SharedNow) {
        Ok(()) => Ok(Some(EntryLock { _folder: folder })),
        Err(e) if cannot_lock(&e) => Ok(None),
        Err(e) => Err(Error::io(dir, "lock a folder in the FMU cache")(e)),
    }
}

/// How long a half-unpacked folder may sit in the cache before `clean` takes it for
/// the leftover of a process that died: unpacking takes seconds.
const LEFTOVER_AGE: Duration = Duration::from_secs(3600);

/// Removes `.<hash>-…` folders (a staging folder or a removal that did not finish)
/// not changed for [`LEFTOVER_AGE`] and not locked (an unpacker locks its staging
/// folder, see [`claim_staging`]); returns how many.
fn remove_leftovers(root: &Path, now: SystemTime) -> Result<usize> {
    let mut removed = 0;
    for item in fs::read_dir(root).map_err(Error::io(root, "list the FMU cache"))? {
        let Ok(item) = item else { continue };
        let is_leftover = is_leftover_name(&item.file_name().to_string_lossy());
        let Ok(meta) = fs::symlink_metadata(item.path()) else {
            continue;
        };
        let age = meta
            .modified()
            .ok()
            .and_then(|m| now.duration_since(m).ok());
        if !is_leftover || !meta.is_dir() || age.is_none_or(|a| a < LEFTOVER_AGE) {
            continue;
        }
        let unclaimed = match FolderLock::of_staging(&item.path()) {
            Ok(Some(folder)) => try_lock_exclusive(&folder, &item.path())? == Probe::Locked,
            // Not locked where staging folders are not (Windows): old enough is enough.
            Ok(None) => item.path().is_dir(),
            Err(_) => false,
        };
        if unclaimed {
            remove_folder(&item.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Whether `name` is that of a staging or removal folder: `.<hash>-…`. Any other
/// name (even one with a multi-byte character where the hash would end) is not.
fn is_leftover_name(name: &str) -> bool {
    name.strip_prefix('.').is_some_and(|rest| {
        // `get` is `None` where byte 64 is inside a character.
        rest.get(..64).is_some_and(is_hash) && rest.as_bytes().get(64) == Some(&b'-')
    })
}

/// The folders named like a SHA-256 in `root`, sorted by name.
fn entry_folders(root: &Path) -> Result<Vec<(String, PathBuf)>> {
    let items = match fs::read_dir(root) {
        Ok(items) => items,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::io(root, "list the FMU cache")(e)),
    };
    let mut found: Vec<_> = items
        .flatten()
        .filter(|i| i.file_type().is_ok_and(|t| t.is_dir()))
        .filter_map(|i| {
            let name = i.file_name().into_string().ok()?;
            is_hash(&name).then(|| (name, i.path()))
        })
        .collect();
    found.sort();
    Ok(found)
}

fn is_hash(name: &str) -> bool {
    name.len() == 64
        && name
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

fn describe(hash: String, path: PathBuf, folder: &FolderLock, in_use: Option<bool>) -> Entry {
    let model_name = fs::read(path.join("modelDescription.xml"))
        .ok()
        .and_then(|xml| crate::xml::root_attribute(&String::from_utf8_lossy(&xml), "modelName"));
    let last_used = folder.last_used(&path);
    Entry {
        bytes: size_of(&path),
        hash,
        path,
        model_name,
        last_used,
        in_use,
    }
}

/// The size of the files below `path` (symbolic links not followed).
fn size_of(path: &Path) -> u64 {
    let Ok(meta) = fs::symlink_metadata(path) else {
        return 0;
    };
    if !meta.is_dir() {
        return meta.len();
    }
    fs::read_dir(path)
        .map(|items| items.flatten().map(|i| size_of(&i.path())).sum())
        .unwrap_or(0)
}

fn remove_folder(path: &Path) -> Result<()> {
    match fs::remove_dir_all(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => {
            Err(Error::io(path, "remove a folder from the FMU cache")(e))
        }
        _ => Ok(()),
    }
}

/// What [`try_lock_exclusive`] found.
#[derive(Debug, PartialEq)]
enum Probe {
    /// Locked exclusively, until the folder is closed: nobody uses it.
    Locked,
    /// Another process holds a lock on it.
    InUse,
    /// Not the folder at the path anymore (moved away by a clean).
    Gone,
    /// The file system cannot lock it (see [`cannot_lock`]).
    CannotLock,
}

/// Tries to lock `folder` (opened from `path`) exclusively. Another `list` or `clean` may
/// hold an exclusive lock for a moment to probe the entry, unlike a loader's shared one. That
/// lock is waited for, up to [`QUIET_WAIT`], so that the two do not report each other as a
/// process using it.
fn try_lock_exclusive(folder: &FolderLock, path: &Path) -> Result<Probe> {
    let start = Instant::now();
    loop {
        let found = probe(folder.lock(Lock::ExclusiveNow), || folder.is_at(path), path)?;
        if found != Probe::InUse || start.elapsed() >= QUIET_WAIT {
            return Ok(found);
        }
        // A shared lock is had only beside loaders' shared ones: then it is in use.
        if folder.lock(Lock::SharedNow).is_ok() {
            let _ = folder.lock(Lock::Release);
            return Ok(Probe::InUse);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The [`Probe`] for the outcome `locked` of an exclusive lock attempt on `path`;
/// `is_at` says whether the folder locked is still the one at `path`.
fn probe(locked: io::Result<()>, is_at: impl FnOnce() -> bool, path: &Path) -> Result<Probe> {
    match locked {
        Ok(()) if is_at() => Ok(Probe::Locked),
        Ok(()) => Ok(Probe::Gone),
        Err(e) if e.kind() == io::ErrorKind::WouldBlock => Ok(Probe::InUse),
        Err(e) if cannot_lock(&e) => Ok(Probe::CannotLock),
        Err(e) => Err(Error::io(path, "lock the cache entry")(e)),
    }
}

#[cfg(test)]
#[cfg(unix)]
mod tests {
    use super::*;
    use std::fs::File;

    /// A cache entry of `model` with a file of `len` bytes, last used `age` ago.
    fn entry(root: &Path, hash_digit: char, model: &str, age: Duration) -> PathBuf {
        let path = root.join(hash_digit.to_string().repeat(64));
        fs::create_dir_all(path.join("resources")).unwrap();
        fs::write(
            path.join("modelDescription.xml"),
            format!(r#"<fmiModelDescription fmiVersion="2.0" modelName="{model}" guid="g"/>"#),
        )
        .unwrap();
        fs::write(path.join("resources/data.bin"), vec![0u8; 1000]).unwrap();
        stamp(&path, age);
        path
    }

    fn stamp(path: &Path, age: Duration) {
        File::open(path)
            .unwrap()
            .set_modified(SystemTime::now() - age)
            .unwrap();
    }

    const DAY: Duration = Duration::from_secs(86_400);

    #[test]
    fn clean_removes_what_no_process_holds() {
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path().join("cache");
        prepare_cache_root(&root).unwrap();
        let held = entry(&root, 'a', "Held", DAY);
        let idle = entry(&root, 'b', "Idle", 2 * DAY);
        // flock locks belong to open files, so a lock taken here excludes `clean`'s
        // own open of the folder as another process's would.
        let lock = hold(&held).unwrap().expect("a complete entry");
        let listed = entries(&root).unwrap();
        let names: Vec<_> = listed.iter().map(|e| e.model_name.as_deref()).collect();
        assert_eq!(names, [Some("Held"), Some("Idle")], "the last used first");
        assert_eq!(
            listed.iter().map(|e| e.in_use).collect::<Vec<_>>(),
            [Some(true), Some(false)]
        );
        assert!(listed[1].bytes > 1000, "{:?}", listed[1]);
        // Holding stamped the last use.
        let age = SystemTime::now()
            .duration_since(listed[0].last_used)
            .unwrap();
        assert!(age < Duration::from_secs(60), "{age:?}");

        // Leftovers of interrupted unpacking: an old one goes, a fresh one may be a
        // process unpacking right now and stays.
        let old = root.join(format!(".{}-x1", "c".repeat(64)));
        let fresh = root.join(format!(".{}-x2", "c".repeat(64)));
        // And one an unpacker still works in, however old.
        let claimed = root.join(format!(".{}-x3", "c".repeat(64)));
        for (dir, age) in [
            (&old, 2 * LEFTOVER_AGE),
            (&fresh, Duration::ZERO),
            (&claimed, 2 * LEFTOVER_AGE),
        ] {
            fs::create_dir(dir).unwrap();
            stamp(dir, age);
        }
        let claim = claim_staging(&claimed)
            .unwrap()
            .expect("a local file system locks");
        let cleaned = clean(&root, None).unwrap();
        assert_eq!(cleaned.removed.len(), 1);
        assert_eq!(cleaned.removed[0].path, idle);
        assert_eq!(cleaned.in_use.len(), 1);
        assert_eq!(cleaned.in_use[0].path, held);
        assert_eq!(cleaned.leftovers, 1);
        assert!(held.join("modelDescription.xml").is_file() && !idle.exists());
        assert!(!old.exists() && fresh.exists() && claimed.exists());
        drop(claim);
        fs::remove_dir(&claimed).unwrap();

        drop(lock);
        let cleaned = clean(&root, None).unwrap();
        assert_eq!(cleaned.removed.len(), 1);
        assert!(!held.exists());
        let left: Vec<_> = fs::read_dir(&root).unwrap().flatten().collect();
        assert_eq!(left.len(), 1, "only the fresh leftover: {left:?}");
        assert!(entries(&root).unwrap().is_empty());
    }

    #[test]
    fn older_than_keeps_what_was_used_since() {
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path().join("cache");
        prepare_cache_root(&root).unwrap();
        let recent = entry(&root, '1', "Recent", DAY);
        let stale = entry(&root, '2', "Stale", 3 * DAY);
        let cleaned = clean(&root, Some(2 * DAY)).unwrap();
        assert_eq!(cleaned.removed.len(), 1);
        assert_eq!(cleaned.removed[0].model_name.as_deref(), Some("Stale"));
        assert_eq!(cleaned.recent.len(), 1);
        assert!(recent.exists() && !stale.exists());
        assert!(clean(&root, Some(2 * DAY)).unwrap().removed.is_empty());
        assert!(clean(&tmp.path().join("none"), None)
            .unwrap()
            .removed
            .is_empty());
    }

    #[test]
    fn leftovers_are_told_by_their_name_and_other_names_are_left_alone() {
        let hash = "c".repeat(64);
        assert!(is_leftover_name(&format!(".{hash}-x1Yz")));
        assert!(is_leftover_name(&format!(".{hash}-removing-42")));
        assert!(!is_leftover_name(&hash), "an entry");
        assert!(!is_leftover_name(&format!(".{hash}x")));
        assert!(!is_leftover_name(&format!(".{}-x", "C".repeat(64))));
        assert!(!is_leftover_name(&format!(".{}-x", "c".repeat(63))));
        // Byte 64 inside the "é" (2 bytes from byte 63 on): slicing there panicked.
        let odd = format!(".{}é-x", "a".repeat(63));
        assert!(odd.get(1..66).is_some() && odd.get(1..65).is_none());
        assert!(!is_leftover_name(&odd));
        // `clean` walks past such a folder, however old, and keeps it.
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path().join("cache");
        prepare_cache_root(&root).unwrap();
        let folder = root.join(&odd);
        fs::create_dir(&folder).unwrap();
        stamp(&folder, 2 * LEFTOVER_AGE);
        let cleaned = clean(&root, None).unwrap();
        assert_eq!(cleaned.leftovers, 0);
        assert!(folder.is_dir());
        assert!(entries(&root).unwrap().is_empty());
    }

    #[test]
    fn a_file_system_that_cannot_lock_is_told_from_a_lock_that_is_held() {
        let path = Path::new("/c/entry");
        let os = io::Error::from_raw_os_error;
        assert_eq!(probe(Ok(()), || true, path).unwrap(), Probe::Locked);
        assert_eq!(probe(Ok(()), || false, path).unwrap(), Probe::Gone);
        assert_eq!(
            probe(Err(os(libc::EWOULDBLOCK)), || true, path).unwrap(),
            Probe::InUse
        );
        for errno in [libc::ENOLCK, libc::EBADF, libc::EINVAL, libc::EOPNOTSUPP] {
            assert_eq!(
                probe(Err(os(errno)), || true, path).unwrap(),
                Probe::CannotLock,
                "{}",
                os(errno)
            );
        }
        // Anything else is an error that names the entry.
        let e = probe(Err(os(libc::EIO)), || true, path).unwrap_err();
        assert!(e.to_string().contains("/c/entry: cannot lock"), "{e}");
    }

    #[test]
    fn a_held_folder_that_was_moved_away_is_not_the_entry() {
        let tmp = tempfile::tempdir().unwrap();
        let path = entry(tmp.path(), 'd', "M", Duration::ZERO);
        let opened = FolderLock::open(&path).unwrap().unwrap();
        assert!(opened.is_at(&path));
        // What a cleaner does under its lock: the waiting loader must see it.
        fs::rename(&path, tmp.path().join("moved")).unwrap();
        assert!(!opened.is_at(&path));
        assert!(hold(&path).unwrap().is_none(), "nothing there");
        entry(tmp.path(), 'd', "M", Duration::ZERO);
        assert!(!opened.is_at(&path), "another folder under the same name");
        // An incomplete folder is not an entry either.
        fs::remove_file(path.join("modelDescription.xml")).unwrap();
        assert!(hold(&path).unwrap().is_none());
    }

    #[test]
    fn the_default_cache_is_per_user() {
        fn env<'a>(vars: &'a [(&str, &str)]) -> impl Fn(&str) -> Option<std::ffi::OsString> + 'a {
            move |name: &str| {
                vars.iter()
                    .find(|(n, _)| *n == name)
                    .map(|(_, v)| std::ffi::OsString::from(v))
            }
        }
        let all = [
            (CACHE_ENV, "/c/own"),
            ("XDG_CACHE_HOME", "/x"),
            ("HOME", "/h"),
        ];
        assert_eq!(cache_root_from(env(&all[..]), 7), Path::new("/c/own"));
        assert_eq!(
            cache_root_from(env(&all[1..]), 7),
            Path::new("/x/fmu-runner")
        );
        // A relative XDG_CACHE_HOME is invalid (XDG base directory spec): ignored.
        assert_eq!(
            cache_root_from(env(&[("XDG_CACHE_HOME", "rel"), ("HOME", "/h")]), 7),
            Path::new("/h/.cache/fmu-runner")
        );
        assert_eq!(
            cache_root_from(env(&[(CACHE_ENV, ""), ("HOME", "")]), 1234),
            std::env::temp_dir().join("fmu-runner-1234")
        );
    }

    #[test]
    fn a_cache_root_others_control_is_refused() {
        use std::os::unix::fs::PermissionsExt;
        let tmp = tempfile::tempdir().unwrap();
        let real = tmp.path().join("real");
        prepare_cache_root(&real).unwrap();
        let uid = current_uid();
        check_cache_root(&real, uid).unwrap();

        let refused = |path: &Path, uid: u32, why: &str| {
            let e = check_cache_root(path, uid).unwrap_err().to_string();
            assert!(
                e.contains(&path.display().to_string()) && e.contains(why),
                "{e}"
            );
            assert!(e.contains(CACHE_ENV), "{e}");
        };
        // Another user's folder (as if planted in /tmp before us).
        refused(&real, uid.wrapping_add(1), "owned by user id");
        // A symbolic link, even to a folder of ours.
        let link = tmp.path().join("link");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        refused(&link, uid, "symbolic link");
        assert!(prepare_cache_root(&link).is_err(), "not followed either");
        // Nor listed or cleaned: both would lock (and clean remove) folders in it.
        assert!(entries(&link).is_err() && clean(&link, None).is_err());
        // Ours, but others may write into it.
        fs::set_permissions(&real, fs::Permissions::from_mode(0o777)).unwrap();
        refused(&real, uid, "others can write");
        let file = tmp.path().join("file");
        fs::write(&file, "").unwrap();
        refused(&file, uid, "not a folder");
    }
}
