//! Loading a `.fmu`: unpacking it into a content-addressed cache, reading its
//! `modelDescription.xml` (of FMI 2.0 or 3.0, into the neutral [`crate::model`]) and
//! opening the version's binary for this platform.

use std::fs::{self, File};
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use sha2::{Digest, Sha256};

use crate::cache::{self, cache_root, EntryLock};
use crate::error::{Error, FmiVersion, Result};
use crate::model::{CoSimulation, ModelDescription, Variable};
use crate::suggest::nearest;
use crate::xml::root_attribute;
use crate::{fmi2, fmi3, python};

/// The environment variable that raises (or lowers) the size limits of
/// [`UnpackLimits`]: a whole number of MiB, for each entry and for the whole FMU.
pub const MAX_UNPACKED_ENV: &str = "FMU_RUNNER_MAX_UNPACKED_MB";

/// How much an archive may unpack to: a compression bomb (a small zip that inflates
/// to terabytes, or holds millions of entries) is refused with
/// [`Error::TooLarge`] before it fills the disk. The declared sizes are checked
/// before anything is written, and the bytes actually inflated while writing (an
/// entry that inflates beyond the size it declares is refused too).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnpackLimits {
    pub entries: usize,
    pub entry_bytes: u64,
    pub total_bytes: u64,
}

impl Default for UnpackLimits {
    /// 100 000 entries, 2 GiB per entry, 4 GiB in all. That is some hundred times the largest
    /// FMUs we know (a binary of tens of MiB, resource tables of some hundreds). It is also the
    /// zip format's classic 65 535 entries with room to spare.
    fn default() -> Self {
        UnpackLimits {
            entries: 100_000,
            entry_bytes: 2 << 30,
            total_bytes: 4 << 30,
        }
    }
}

impl UnpackLimits {
    /// The error for an archive over these limits, `what` saying by how much.
    fn refuse(&self, fmu: &Path, what: String) -> Error {
        Error::TooLarge {
            path: fmu.to_path_buf(),
            what,
            entries: self.entries,
            entry_bytes: self.entry_bytes,
            total_bytes: self.total_bytes,
            env: MAX_UNPACKED_ENV,
        }
    }

    /// The defaults, or both sizes from [`MAX_UNPACKED_ENV`] when it is set.
    pub fn from_env() -> Result<UnpackLimits> {
        match std::env::var_os(MAX_UNPACKED_ENV) {
            None => Ok(UnpackLimits::default()),
            Some(text) => UnpackLimits::with_mib(&text.to_string_lossy()),
        }
    }

    /// The defaults with both sizes `text` MiB (a whole number, as [`MAX_UNPACKED_ENV`]
    /// gives it).
    fn with_mib(text: &str) -> Result<UnpackLimits> {
        let mib = text
            .trim()
            .parse::<u64>()
            .ok()
            .filter(|&m| m > 0 && m < (1 << 40))
            .ok_or_else(|| {
                Error::Setup(format!(
                    "{MAX_UNPACKED_ENV}={text}: give the most an FMU may unpack to as a whole number of MiB, such as 8192"
                ))
            })?;
        Ok(UnpackLimits {
            entry_bytes: mib << 20,
            total_bytes: mib << 20,
            ..UnpackLimits::default()
        })
    }
}

/// The `binaries/` folder and library extension of the platform we run on, for FMI
/// 2.0 (FMI 3.0 names the folder by a platform tuple: [`PLATFORM_TUPLE`]).
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
pub const PLATFORM: (&str, &str) = ("linux64", "so");
#[cfg(all(target_os = "macos", target_pointer_width = "64"))]
pub const PLATFORM: (&str, &str) = ("darwin64", "dylib");
#[cfg(all(target_os = "windows", target_pointer_width = "64"))]
pub const PLATFORM: (&str, &str) = ("win64", "dll");

/// The FMI 3.0 `binaries/` folder of the platform we run on.
#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
pub const PLATFORM_TUPLE: &str = "x86_64-linux";
#[cfg(all(target_os = "linux", target_arch = "aarch64"))]
pub const PLATFORM_TUPLE: &str = "aarch64-linux";
#[cfg(all(target_os = "macos", target_arch = "x86_64"))]
pub const PLATFORM_TUPLE: &str = "x86_64-darwin";
#[cfg(all(target_os = "macos", target_arch = "aarch64"))]
pub const PLATFORM_TUPLE: &str = "aarch64-darwin";
#[cfg(all(target_os = "windows", target_arch = "x86_64"))]
pub const PLATFORM_TUPLE: &str = "x86_64-windows";

/// An FMU's binary, loaded with the functions of its FMI version.
#[derive(Debug, Clone)]
pub enum Binary {
    Fmi2(Arc<fmi2::Library>),
    Fmi3(Arc<fmi3::Library>),
}

impl Binary {
    /// The shared library's path.
    pub fn path(&self) -> &Path {
        match self {
            Binary::Fmi2(l) => l.path(),
            Binary::Fmi3(l) => l.path(),
        }
    }

    /// Whether an instance of this binary returned a fatal status, after which no
    /// function of any of its instances may be called again.
    #[inline]
    pub fn is_fatal(&self) -> bool {
        match self {
            Binary::Fmi2(l) => l.is_fatal(),
            Binary::Fmi3(l) => l.is_fatal(),
        }
    }

    /// The FMI 2.0 library, for calls at the raw C ABI.
    pub fn fmi2(&self) -> Option<&Arc<fmi2::Library>> {
        match self {
            Binary::Fmi2(l) => Some(l),
            Binary::Fmi3(_) => None,
        }
    }

    /// The FMI 3.0 library, for calls at the raw C ABI.
    pub fn fmi3(&self) -> Option<&Arc<fmi3::Library>> {
        match self {
            Binary::Fmi3(l) => Some(l),
            Binary::Fmi2(_) => None,
        }
    }
}

/// A loaded Co-Simulation FMU of FMI 2.0 or 3.0: its description and its binary,
/// shared by all of its instances.
#[derive(Debug)]
pub struct Fmu {
    path: PathBuf,
    dir: PathBuf,
    md: ModelDescription,
    /// `md.co_simulation`, which `load` requires.
    cs: CoSimulation,
    binary: Binary,
    /// The cache entry the FMU was unpacked into, locked while it is loaded (after
    /// `binary`: released once the binary is unloaded; instances hold it too).
    entry: Option<Arc<EntryLock>>,
}

impl Fmu {
    /// Loads a `.fmu` archive (unpacked into the cache, see [`unpack`]) or an already
    /// unpacked FMU folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Fmu> {
        let path = path.as_ref();
        let (dir, entry) = if path.is_dir() {
            (path.to_path_buf(), None)
        } else {
            let (dir, entry) = unpack_into(path, &cache_root(), &UnpackLimits::from_env()?)?;
            (dir, Some(entry))
        };
        let md = read_model_description(path, &dir)?;
        let cs = md
            .co_simulation
            .clone()
            .ok_or_else(|| Error::NoCoSimulation {
                path: path.to_path_buf(),
                model_exchange: md.model_exchange.is_some(),
            })?;
        let relative = match md.version {
            FmiVersion::Fmi2 => {
                let (platform, ext) = PLATFORM;
                format!("binaries/{platform}/{}.{ext}", cs.model_identifier)
            }
            FmiVersion::Fmi3 => {
                let ext = PLATFORM.1;
                format!("binaries/{PLATFORM_TUPLE}/{}.{ext}", cs.model_identifier)
            }
        };
        let binary = dir.join(&relative);
        if !binary.is_file() {
            return Err(Error::NoBinary {
                path: path.to_path_buf(),
                expected: relative,
                found: binaries_in(&dir),
            });
        }
        // Name the FMU and the entry rather than the cache folder's copy.
        let inside = || PathBuf::from(format!("{} ({relative})", path.display()));
        let binary = load_binary(md.version, &binary, &dir).map_err(|e| match e {
            Error::MissingSymbol {
                symbol,
                version,
                required,
                ..
            } => Error::MissingSymbol {
                library: inside(),
                symbol,
                version,
                required,
            },
            Error::Load { reason, .. } => Error::Load {
                library: inside(),
                reason,
            },
            e => e,
        })?;
        Ok(Fmu {
            path: path.to_path_buf(),
            dir,
            md,
            cs,
            binary,
            // Locked for as long as the binary is loaded: `runner cache clean` leaves it.
            entry: entry.map(Arc::new),
        })
    }

    /// The file (or folder) it was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The unpacked folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn model_description(&self) -> &ModelDescription {
        &self.md
    }

    pub fn version(&self) -> FmiVersion {
        self.md.version
    }

    pub fn co_simulation(&self) -> &CoSimulation {
        &self.cs
    }

    pub fn model_identifier(&self) -> &str {
        &self.co_simulation().model_identifier
    }

    /// The GUID (FMI 2.0) or instantiation token (FMI 3.0).
    pub fn guid(&self) -> &str {
        &self.md.guid
    }

    pub fn library(&self) -> &Binary {
        &self.binary
    }

    /// The cache entry's lock, which an instance keeps while it lives.
    pub(crate) fn entry(&self) -> Option<&Arc<EntryLock>> {
        self.entry.as_ref()
    }

    /// The `fmi2Instantiate` resource location: a `file:///` URI of `resources/`.
    pub fn resource_uri(&self) -> String {
        file_uri(&self.dir.join("resources"))
    }

    /// The `fmi3Instantiate*` resource path: the native path of `resources/` with a
    /// trailing separator.
    pub fn resource_path(&self) -> String {
        let mut path = self.dir.join("resources").display().to_string();
        path.push(std::path::MAIN_SEPARATOR);
        path
    }

    /// A variable by name, or an error that suggests the nearest existing name.
    pub fn variable(&self, name: &str) -> Result<&Variable> {
        self.md
            .variable(name)
            .ok_or_else(|| Error::UnknownVariable {
                owner: format!("FMU {}", self.path.display()),
                name: name.to_string(),
                suggestion: nearest(name, self.md.variables().iter().map(|v| v.name.as_str())),
            })
    }
}

/// Loads an FMU's binary with the functions of `version`.
fn load_binary(version: FmiVersion, binary: &Path, dir: &Path) -> Result<Binary> {
    match version {
        FmiVersion::Fmi2 => {
            with_python(binary, dir, fmi2::Library::load).map(|l| Binary::Fmi2(Arc::new(l)))
        }
        FmiVersion::Fmi3 => {
            with_python(binary, dir, fmi3::Library::load).map(|l| Binary::Fmi3(Arc::new(l)))
        }
    }
}

/// Loads an FMU's binary with `load`; one that needs Python's C API (a PythonFMU
/// export) gets the libpython of the `python3` on `PATH` first (see [`crate::python`]).
fn with_python<L>(binary: &Path, dir: &Path, load: fn(&Path) -> Result<L>) -> Result<L> {
    let (library, reason) = match load(binary) {
        Err(Error::Load { library, reason }) => (library, reason),
        other => return other,
    };
    let Some(why) = python::needed(&reason, dir) else {
        return Err(Error::Load { library, reason });
    };
    let python = python::load().map_err(|how| Error::Load {
        library: library.clone(),
        reason: format!("{why}, and {how} (the loader said: {reason})"),
    })?;
    load(binary).map_err(|e| match e {
        Error::Load { library, reason } => Error::Load {
            library,
            reason: python::still_failing(&reason, python),
        },
        e => e,
    })
}

/// Unpacks a `.fmu` into `<cache root>/<sha256 of the file>/` unless it is there
/// already, and returns that folder.
///
/// The archive is read once and both hashed and extracted from those bytes, so a
/// file changed on disk meanwhile cannot land under another content's hash. It is
/// extracted into a temporary sibling folder that is renamed into place only when
/// complete, so a crash never leaves a half-extracted cache entry.
/// Entries that would escape the folder (`..`, absolute paths, symbolic links) are
/// refused before anything is written, and so is an archive that would unpack to more
/// than [`UnpackLimits::from_env`] allows.
///
/// The folder is safe from `runner cache clean` only while an [`Fmu`] loaded from it
/// lives ([`Fmu::load`] keeps it locked); this function releases it on return.
pub fn unpack(fmu: &Path) -> Result<PathBuf> {
    unpack_with(fmu, &UnpackLimits::from_env()?)
}

/// [`unpack`] with the given limits.
pub fn unpack_with(fmu: &Path, limits: &UnpackLimits) -> Result<PathBuf> {
    unpack_into(fmu, &cache_root(), limits).map(|(dir, _)| dir)
}

/// [`unpack`] into the cache at `root`; the entry comes locked (see [`cache`]).
fn unpack_into(fmu: &Path, root: &Path, limits: &UnpackLimits) -> Result<(PathBuf, EntryLock)> {
    // An archive holds at most what it unpacks to (stored entries). So a file larger than that
    // is refused before it is read into memory. So is one that grows past it while it is read:
    // the size and the bytes are of the one open file.
    let too_large = |what: String| limits.refuse(fmu, what);
    let mut file = File::open(fmu).map_err(Error::io(fmu, "read the FMU"))?;
    let size = file
        .metadata()
        .map_err(Error::io(fmu, "read the FMU"))?
        .len();
    if size > limits.total_bytes {
        return Err(too_large(format!(
            "the archive itself is {} MiB",
            size >> 20
        )));
    }
    let mut bytes = Vec::with_capacity(size as usize);
    (&mut file)
        .take(limits.total_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(Error::io(fmu, "read the FMU"))?;
    if bytes.len() as u64 > limits.total_bytes {
        return Err(too_large(format!(
            "the archive grew while it was read, to more than {} MiB",
            limits.total_bytes >> 20
        )));
    }
    let hash = sha256_hex(&bytes);
    // Before anything in it is trusted.
    cache::prepare_cache_root(root)?;
    let target = root.join(&hash);
    // Unpacked and gone again only if a `runner cache clean` removes it between the
    // rename and the lock, each time: a few rounds are plenty.
    for _ in 0..5 {
        if let Some(entry) = cache::hold(&target)? {
            return Ok((target, entry));
        }
        cache::clear_damaged(root, &hash, &target)?;
        let staging = tempfile::Builder::new()
            .prefix(&format!(".{hash}-"))
            .tempdir_in(root)
            .map_err(Error::io(root, "create a folder in the FMU cache"))?;
        // Until it is in place (or removed when `staging` drops).
        let _claim = cache::claim_staging(staging.path())?;
        extract(fmu, &bytes, staging.path(), limits)?;
        match fs::rename(staging.path(), &target) {
            Ok(()) => {}
            // Another process finished the same extraction first: use theirs.
            Err(_) if target.join("modelDescription.xml").is_file() => {}
            Err(e) => {
                return Err(Error::Setup(format!(
                    "{}: cannot move the unpacked FMU into the cache: {e}; if the folder there \
                     is a damaged entry that a process has open, `runner cache clean` removes it \
                     once that process has ended",
                    target.display()
                )))
            }
        }
    }
    Err(Error::Setup(format!(
        "{}: its cache entry {} was removed each time it was unpacked (is a `runner cache clean` running in a loop?)",
        fmu.display(),
        target.display()
    )))
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Why an archive entry name would escape the extraction folder, if it would.
fn unsafe_entry(name: &str) -> Option<&'static str> {
    let bytes = name.as_bytes();
    if name.starts_with('/') || name.starts_with('\\') {
        return Some("it is an absolute path");
    }
    if bytes.len() >= 2 && bytes[0].is_ascii_alphabetic() && bytes[1] == b':' {
        return Some("it is an absolute path (a drive letter)");
    }
    if name.split(['/', '\\']).any(|part| part == "..") {
        return Some("it contains a \"..\" component");
    }
    None
}

/// Extracts the archive `bytes` (read from `fmu`, which names it in errors) into `dir`,
/// after checking every entry's name and declared size against `limits`.
fn extract(fmu: &Path, bytes: &[u8], dir: &Path, limits: &UnpackLimits) -> Result<()> {
    let not_a_zip = |e: zip::result::ZipError| Error::NotAZip {
        path: fmu.to_path_buf(),
        reason: e.to_string(),
    };
    let too_large = |what: String| limits.refuse(fmu, what);
    let mut archive = zip::ZipArchive::new(io::Cursor::new(bytes)).map_err(not_a_zip)?;
    if archive.len() > limits.entries {
        return Err(too_large(format!("it has {} entries", archive.len())));
    }
    let mut has_model_description = false;
    let mut declared_total: u64 = 0;
    let mut entries = Vec::with_capacity(archive.len());
    for i in 0..archive.len() {
        let entry = archive.by_index(i).map_err(not_a_zip)?;
        let name = entry.name().map_err(not_a_zip)?.into_owned();
        let refuse = |why| Error::UnsafeEntry {
            path: fmu.to_path_buf(),
            entry: name.clone(),
            why,
        };
        if let Some(why) = unsafe_entry(&name) {
            return Err(refuse(why));
        }
        if entry.is_symlink() {
            return Err(refuse("it is a symbolic link"));
        }
        let Some(relative) = entry.enclosed_name() else {
            return Err(refuse("it is not a relative path inside the archive"));
        };
        let declared = entry.size();
        if declared > limits.entry_bytes {
            return Err(too_large(format!(
                "the entry \"{name}\" unpacks to {} MiB",
                declared >> 20
            )));
        }
        declared_total = declared_total.saturating_add(declared);
        has_model_description |= name == "modelDescription.xml";
        entries.push((relative, entry.is_dir(), declared, name));
    }
    if declared_total > limits.total_bytes {
        return Err(too_large(format!(
            "its entries unpack to {} MiB",
            declared_total >> 20
        )));
    }
    if !has_model_description {
        return Err(Error::NoModelDescription {
            path: fmu.to_path_buf(),
        });
    }
    for (i, (relative, is_dir, declared, name)) in entries.into_iter().enumerate() {
        let out = dir.join(relative);
        if is_dir {
            fs::create_dir_all(&out).map_err(Error::io(&out, "create a folder"))?;
            continue;
        }
        if let Some(parent) = out.parent() {
            fs::create_dir_all(parent).map_err(Error::io(parent, "create a folder"))?;
        }
        let entry = archive.by_index(i).map_err(not_a_zip)?;
        let mut file = File::create(&out).map_err(Error::io(&out, "create a file"))?;
        // One byte more than declared, so that an entry whose header lies about its
        // size is caught. One that tells the truth reaches its end, where the reader
        // checks the CRC.
        let written =
            io::copy(&mut entry.take(declared + 1), &mut file).map_err(|e| Error::NotAZip {
                path: fmu.to_path_buf(),
                reason: format!("cannot extract {}: {e}", out.display()),
            })?;
        if written > declared {
            return Err(too_large(format!(
                "the entry \"{name}\" inflates beyond the {declared} bytes its header declares"
            )));
        }
    }
    Ok(())
}

/// Reads and checks `modelDescription.xml` of an unpacked FMU; `fmu` is for messages.
fn read_model_description(fmu: &Path, dir: &Path) -> Result<ModelDescription> {
    let file = dir.join("modelDescription.xml");
    if !file.is_file() {
        return Err(Error::NoModelDescription {
            path: fmu.to_path_buf(),
        });
    }
    let bytes = fs::read(&file).map_err(Error::io(&file, "read"))?;
    let xml = String::from_utf8_lossy(&bytes);
    // Look at the version first: it chooses the reader, and "wrong version" is the
    // useful message for a description of any other.
    let version = root_attribute(&xml, "fmiVersion");
    let unsupported = |version: String| Error::UnsupportedVersion {
        path: fmu.to_path_buf(),
        version,
    };
    let invalid = |source: Box<dyn std::error::Error + Send + Sync>| Error::ModelDescription {
        path: fmu.to_path_buf(),
        source,
    };
    match version.as_deref().map(str::trim) {
        // Without the attribute the FMI 2.0 reader says what is wrong.
        Some("2.0") | None => fmi2::description::read(&xml).map_err(|source| match source {
            ::fmi2::md::Error::Version(version) => unsupported(version),
            source => invalid(source.into()),
        }),
        Some(v) if v.starts_with("3.") => {
            fmi3::description::read(&xml).map_err(|source| match source {
                ::fmi3::md::Error::Version(version) => unsupported(version),
                source => invalid(source.into()),
            })
        }
        Some(_) => Err(unsupported(version.unwrap_or_default())),
    }
}

/// The `binaries/<platform>/<file>` entries of an unpacked FMU, for error messages.
fn binaries_in(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    let Ok(platforms) = fs::read_dir(dir.join("binaries")) else {
        return found;
    };
    for platform in platforms.flatten() {
        let platform_name = platform.file_name().to_string_lossy().into_owned();
        if let Ok(files) = fs::read_dir(platform.path()) {
            for f in files.flatten() {
                found.push(format!(
                    "binaries/{platform_name}/{}",
                    f.file_name().to_string_lossy()
                ));
            }
        }
    }
    found.sort();
    found
}

/// A `file:///` URI for an absolute path, percent-encoding what a URI cannot hold.
fn file_uri(path: &Path) -> String {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let text = absolute.to_string_lossy().replace('\\', "/");
    let mut uri = String::from("file://");
    if !text.starts_with('/') {
        uri.push('/');
    }
    for b in text.bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~:".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;
    use zip::write::SimpleFileOptions;

    fn write_zip(path: &Path, entries: &[(&str, &str)]) {
        let mut zip = zip::ZipWriter::new(File::create(path).unwrap());
        for (name, content) in entries {
            zip.start_file(*name, SimpleFileOptions::default()).unwrap();
            zip.write_all(content.as_bytes()).unwrap();
        }
        zip.finish().unwrap();
    }

    #[test]
    fn refuses_entries_that_escape() {
        assert_eq!(unsafe_entry("binaries/linux64/M.so"), None);
        assert_eq!(unsafe_entry("a..b/c"), None);
        assert!(unsafe_entry("../evil").is_some());
        assert!(unsafe_entry("resources/../../evil").is_some());
        assert!(unsafe_entry("/etc/passwd").is_some());
        assert!(unsafe_entry("C:/x").is_some());
        assert!(unsafe_entry("a\\..\\b").is_some());

        let tmp = tempfile::tempdir().unwrap();
        let fmu = tmp.path().join("slip.fmu");
        write_zip(
            &fmu,
            &[
                ("modelDescription.xml", "<x/>"),
                ("resources/../../evil.txt", "boo"),
            ],
        );
        let e = refused_unwritten(&fmu, &UnpackLimits::default()).to_string();
        assert!(e.contains("\"resources/../../evil.txt\""), "{e}");
        assert!(e.contains("slip.fmu"), "{e}");
        assert!(!tmp.path().join("evil.txt").exists());
    }

    #[test]
    fn refuses_symlinks() {
        let tmp = tempfile::tempdir().unwrap();
        let fmu = tmp.path().join("link.fmu");
        let mut zip = zip::ZipWriter::new(File::create(&fmu).unwrap());
        zip.start_file("modelDescription.xml", SimpleFileOptions::default())
            .unwrap();
        zip.add_symlink(
            "resources/passwd",
            "/etc/passwd",
            SimpleFileOptions::default(),
        )
        .unwrap();
        zip.finish().unwrap();
        let e = refused_unwritten(&fmu, &UnpackLimits::default()).to_string();
        assert!(
            e.contains("\"resources/passwd\"") && e.contains("symbolic link"),
            "{e}"
        );
        // Nothing was written (refused_unwritten): not the link, not the description
        // before it (every entry is checked before any is extracted).
    }

    /// A zip of `entries` copies of one deflated entry of `size` zero bytes (deflated
    /// once, then copied raw: a bomb of any size is quick to make).
    fn zero_bomb(path: &Path, size: usize, entries: usize) {
        let one = path.with_extension("one.zip");
        let mut zip = zip::ZipWriter::new(File::create(&one).unwrap());
        let deflated =
            SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        zip.start_file("resources/zeros.bin", deflated).unwrap();
        let block = vec![0u8; 1 << 20];
        for _ in 0..size / block.len() {
            zip.write_all(&block).unwrap();
        }
        zip.write_all(&block[..size % block.len()]).unwrap();
        zip.finish().unwrap();
        let mut source = zip::ZipArchive::new(File::open(&one).unwrap()).unwrap();
        let mut bomb = zip::ZipWriter::new(File::create(path).unwrap());
        bomb.start_file("modelDescription.xml", SimpleFileOptions::default())
            .unwrap();
        bomb.write_all(b"<x/>").unwrap();
        for i in 0..entries {
            let entry = source.by_index(0).unwrap();
            bomb.raw_copy_file_rename(entry, format!("resources/zeros{i}.bin"))
                .unwrap();
        }
        bomb.finish().unwrap();
    }

    /// The error of extracting `fmu` into a new folder, which must stay empty (every
    /// entry is checked before any is written).
    fn refused_unwritten(fmu: &Path, limits: &UnpackLimits) -> Error {
        let out = fmu.with_extension("out");
        fs::create_dir(&out).unwrap();
        let e = extract(fmu, &fs::read(fmu).unwrap(), &out, limits).unwrap_err();
        assert_eq!(
            fs::read_dir(&out).unwrap().count(),
            0,
            "nothing was written"
        );
        e
    }

    /// [`refused_unwritten`] for an archive over the limits.
    fn refused(fmu: &Path, limits: &UnpackLimits) -> String {
        let e = refused_unwritten(fmu, limits);
        assert!(matches!(e, Error::TooLarge { .. }), "{e}");
        e.to_string()
    }

    #[test]
    fn refuses_compression_bombs_before_writing() {
        let tmp = tempfile::tempdir().unwrap();
        // 200 entries of 30 MiB of zeros: 5.9 GiB from a zip of some 6 MB, beyond the
        // default 4 GiB in all (each entry is below the 2 GiB per entry).
        let bomb = tmp.path().join("bomb.fmu");
        zero_bomb(&bomb, 30 << 20, 200);
        let zip_size = fs::metadata(&bomb).unwrap().len();
        assert!(zip_size < 8 << 20, "{zip_size} bytes");
        let e = refused(&bomb, &UnpackLimits::default());
        assert!(
            e.contains("bomb.fmu")
                && e.contains("its entries unpack to 6000 MiB")
                && e.contains("4096 MiB in all")
                && e.contains(MAX_UNPACKED_ENV),
            "{e}"
        );

        // One entry above the limit per entry (here 16 MiB, a deflated 64 MiB).
        let one = tmp.path().join("one.fmu");
        zero_bomb(&one, 64 << 20, 1);
        let limits = UnpackLimits {
            entry_bytes: 16 << 20,
            ..UnpackLimits::default()
        };
        let e = refused(&one, &limits);
        assert!(
            e.contains("the entry \"resources/zeros0.bin\" unpacks to 64 MiB"),
            "{e}"
        );
        // Within the limits it unpacks, all of it.
        let out = tmp.path().join("fine");
        fs::create_dir(&out).unwrap();
        extract(
            &one,
            &fs::read(&one).unwrap(),
            &out,
            &UnpackLimits::default(),
        )
        .unwrap();
        let len = fs::metadata(out.join("resources/zeros0.bin"))
            .unwrap()
            .len();
        assert_eq!(len, 64 << 20);
    }

    #[test]
    fn refuses_too_many_entries() {
        let tmp = tempfile::tempdir().unwrap();
        let fmu = tmp.path().join("many.fmu");
        let names: Vec<String> = (0..100_001).map(|i| format!("r/{i}")).collect();
        let mut entries: Vec<(&str, &str)> = vec![("modelDescription.xml", "<x/>")];
        entries.extend(names.iter().map(|n| (n.as_str(), "")));
        write_zip(&fmu, &entries);
        let e = refused(&fmu, &UnpackLimits::default());
        assert!(
            e.contains("it has 100002 entries") && e.contains("at most 100000 entries"),
            "{e}"
        );
    }

    #[test]
    fn refuses_an_archive_larger_than_it_may_unpack_to() {
        let tmp = tempfile::tempdir().unwrap();
        let fmu = tmp.path().join("big.fmu");
        // 3 MB drawn from 64 characters by a xorshift generator (6 bits of 8):
        // deflated, still over 2 MiB.
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let text: String = (0..3_000_000)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                char::from(b'0' + (x >> 58) as u8)
            })
            .collect();
        write_zip(
            &fmu,
            &[("modelDescription.xml", "<x/>"), ("resources/r", &text)],
        );
        let limits = UnpackLimits {
            total_bytes: 1 << 20,
            ..UnpackLimits::default()
        };
        let cache = tmp.path().join("cache");
        let e = unpack_into(&fmu, &cache, &limits).unwrap_err();
        assert!(matches!(e, Error::TooLarge { .. }), "{e}");
        assert!(e.to_string().contains("the archive itself is 2 MiB"), "{e}");
        assert!(!cache.exists(), "refused before the cache was touched");
    }

    #[test]
    fn refuses_an_entry_that_inflates_beyond_its_declared_size() {
        let tmp = tempfile::tempdir().unwrap();
        let fmu = tmp.path().join("liar.fmu");
        zero_bomb(&fmu, 1 << 20, 1);
        // Declare 1000 bytes where 1 MiB inflates, in the local header (offset 22)
        // and in the central directory (offset 24), as a hostile archive would.
        let mut bytes = fs::read(&fmu).unwrap();
        let mut patched = 0;
        for (signature, offset) in [(b"PK\x03\x04", 22), (b"PK\x01\x02", 24)] {
            let mut at = 0;
            while let Some(i) = bytes[at..].windows(4).position(|w| w == signature) {
                let field = at + i + offset;
                if bytes[field..field + 4] == ((1u32 << 20).to_le_bytes()) {
                    bytes[field..field + 4].copy_from_slice(&1000u32.to_le_bytes());
                    patched += 1;
                }
                at += i + 4;
            }
        }
        assert_eq!(patched, 2, "both size fields of the entry");
        fs::write(&fmu, &bytes).unwrap();
        let out = tmp.path().join("out");
        fs::create_dir(&out).unwrap();
        let e = extract(&fmu, &bytes, &out, &UnpackLimits::default()).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("liar.fmu") && text.contains("resources/zeros0.bin"),
            "{text}"
        );
        // At most the declared 1000 bytes (and the one beyond) reached the disk.
        let len = fs::metadata(out.join("resources/zeros0.bin")).map_or(0, |m| m.len());
        assert!(len <= 1001, "{len} bytes written");
    }

    #[test]
    fn unpack_limits_from_the_environment() {
        let l = UnpackLimits::with_mib("8192").unwrap();
        assert_eq!(
            (l.entry_bytes, l.total_bytes, l.entries),
            (8 << 30, 8 << 30, 100_000)
        );
        for bad in ["", "0", "-1", "8G", "1.5"] {
            let e = UnpackLimits::with_mib(bad).unwrap_err().to_string();
            assert!(
                e.contains(MAX_UNPACKED_ENV) && e.contains("whole number of MiB"),
                "{e}"
            );
        }
    }

    #[test]
    fn names_what_is_missing() {
        let tmp = tempfile::tempdir().unwrap();
        let not_zip = tmp.path().join("text.fmu");
        fs::write(&not_zip, "hello").unwrap();
        let e = extract(&not_zip, b"hello", tmp.path(), &UnpackLimits::default()).unwrap_err();
        assert!(matches!(e, Error::NotAZip { .. }), "{e}");

        let empty = tmp.path().join("empty.fmu");
        write_zip(&empty, &[("resources/a.txt", "a")]);
        let e = extract(
            &empty,
            &fs::read(&empty).unwrap(),
            tmp.path(),
            &UnpackLimits::default(),
        )
        .unwrap_err();
        assert!(matches!(e, Error::NoModelDescription { .. }), "{e}");
    }

    #[test]
    fn unpacks_once_into_the_cache() {
        let tmp = tempfile::tempdir().unwrap();
        let fmu = tmp.path().join("m.fmu");
        write_zip(
            &fmu,
            &[
                ("modelDescription.xml", "<x/>"),
                ("resources/data/a.txt", "a"),
            ],
        );
        // Not through CACHE_ENV: tests run in parallel and the environment is shared.
        let hash = sha256_hex(&fs::read(&fmu).unwrap());
        assert_eq!(hash.len(), 64);
        let root = tmp.path().join("new/cache");
        let (dir, _entry) = unpack_into(&fmu, &root, &UnpackLimits::default()).unwrap();
        assert!(dir.ends_with(&hash));
        assert_eq!(
            fs::read_to_string(dir.join("resources/data/a.txt")).unwrap(),
            "a"
        );
        // Once: the second call finds the folder and extracts nothing, neither into it
        // nor beside it (a staging folder would come and go in `root`); it only stamps
        // the entry's own time as its last use (for `runner cache clean`). Time stamps
        // set into the past first, so that any write would move them.
        let past = std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_000_000);
        let extracted = dir.join("resources/data/a.txt");
        for d in [&root, &dir, &extracted] {
            File::open(d).unwrap().set_modified(past).unwrap();
        }
        let mtime = |d: &Path| fs::metadata(d).unwrap().modified().unwrap();
        assert_eq!(
            unpack_into(&fmu, &root, &UnpackLimits::default())
                .unwrap()
                .0,
            dir
        );
        assert_eq!(mtime(&root), past, "the cache root was written to");
        assert_eq!(mtime(&extracted), past, "the FMU was extracted again");
        assert_ne!(mtime(&dir), past, "the entry's last use is stamped");
        // Positive control: unpacking another FMU does write into the root.
        let other = tmp.path().join("other.fmu");
        write_zip(&other, &[("modelDescription.xml", "<y/>")]);
        unpack_into(&other, &root, &UnpackLimits::default()).unwrap();
        assert_ne!(mtime(&root), past);
        // Created private: nobody else can plant an unpacked FMU in it.
        use std::os::unix::fs::PermissionsExt;
        let mode = fs::metadata(&root).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o700, "{mode:o}");
    }

    #[test]
    fn an_unpacked_entry_stays_while_it_is_held_and_comes_back_when_needed() {
        let tmp = tempfile::tempdir().unwrap();
        let fmu = tmp.path().join("m.fmu");
        write_zip(&fmu, &[("modelDescription.xml", "<x/>")]);
        let root = tmp.path().join("cache");
        let (dir, entry) = unpack_into(&fmu, &root, &UnpackLimits::default()).unwrap();
        let cleaned = cache::clean(&root, None).unwrap();
        assert_eq!((cleaned.removed.len(), cleaned.in_use.len()), (0, 1));
        assert!(dir.join("modelDescription.xml").is_file());
        drop(entry);
        assert_eq!(cache::clean(&root, None).unwrap().removed.len(), 1);
        assert!(!dir.exists());
        let (again, _entry) = unpack_into(&fmu, &root, &UnpackLimits::default()).unwrap();
        assert_eq!(again, dir);
        assert!(dir.join("modelDescription.xml").is_file(), "unpacked anew");
    }

    #[test]
    fn a_damaged_entry_is_unpacked_anew() {
        let tmp = tempfile::tempdir().unwrap();
        let fmu = tmp.path().join("m.fmu");
        write_zip(
            &fmu,
            &[("modelDescription.xml", "<x/>"), ("resources/a.txt", "a")],
        );
        let root = tmp.path().join("cache");
        let (dir, entry) = unpack_into(&fmu, &root, &UnpackLimits::default()).unwrap();
        drop(entry);
        // Its description deleted (by hand, or a disk clean-up), the rest left.
        fs::remove_file(dir.join("modelDescription.xml")).unwrap();
        let (again, _entry) = unpack_into(&fmu, &root, &UnpackLimits::default()).unwrap();
        assert_eq!(again, dir);
        assert!(dir.join("modelDescription.xml").is_file(), "unpacked anew");
        drop(_entry);
        // A file where the folder should be.
        fs::remove_dir_all(&dir).unwrap();
        fs::write(&dir, "x").unwrap();
        assert!(unpack_into(&fmu, &root, &UnpackLimits::default()).is_ok());
        assert!(dir.join("resources/a.txt").is_file());
        // Damaged while a process has it loaded (and locked): left to that process,
        // and named with what removes it.
        let (_, user) = unpack_into(&fmu, &root, &UnpackLimits::default()).unwrap();
        fs::remove_file(dir.join("modelDescription.xml")).unwrap();
        let e = unpack_into(&fmu, &root, &UnpackLimits::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&dir.display().to_string()) && e.contains("`runner cache clean`"),
            "{e}"
        );
        drop(user);
        assert!(unpack_into(&fmu, &root, &UnpackLimits::default()).is_ok());
        // Nothing left beside the entry: no staging or removal folder.
        assert_eq!(fs::read_dir(&root).unwrap().count(), 1);
    }

    #[test]
    fn version_and_cosimulation_checks() {
        let tmp = tempfile::tempdir().unwrap();
        let md = |xml: &str| {
            fs::write(tmp.path().join("modelDescription.xml"), xml).unwrap();
            Fmu::load(tmp.path()).unwrap_err().to_string()
        };
        // FMI 3.0 is read; its binary is under the platform tuple.
        let e =
            md(r#"<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="x"/>"#);
        assert!(e.contains("no <CoSimulation>"), "{e}");
        let e = md(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="x"><CoSimulation modelIdentifier="M"/></fmiModelDescription>"#,
        );
        assert!(
            e.contains(&format!("binaries/{PLATFORM_TUPLE}/M.so")),
            "{e}"
        );
        let e = md(r#"<fmiModelDescription fmiVersion="4.0" modelName="M"/>"#);
        assert!(e.contains("fmiVersion=\"4.0\""), "{e}");
        let e = md(r#"<fmiModelDescription fmiVersion="1.0" modelName="M" guid="x"/>"#);
        assert!(e.contains("fmiVersion=\"1.0\""), "{e}");
        let e = md(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="x"><ModelExchange modelIdentifier="M"/></fmiModelDescription>"#,
        );
        assert!(
            e.contains("no <CoSimulation>") && e.contains("Model Exchange only"),
            "{e}"
        );
        let e = md(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="x"><CoSimulation modelIdentifier="M"/></fmiModelDescription>"#,
        );
        assert!(e.contains("binaries/linux64/M.so"), "{e}");
    }

    #[test]
    fn file_uris() {
        assert_eq!(file_uri(Path::new("/a b/rés")), "file:///a%20b/r%C3%A9s");
    }
}
