//! `cargo xtask dist`: the release archives, one per platform, in `target/dist/`. They are
//! `runner-<version>-<target>.zip` for Windows and `.tar.gz` for Linux and macOS. Each is one
//! folder `runner-<version>-<target>/` with the `runner` binary built in release mode for
//! that target. Beside the binary are the shipped FMUs (`fmu/*.fmu`, `fmu/fmi3/*.fmu`, as
//! `cargo xtask pack` wrote them), `README.md` and `LICENSE` (from `xtask/dist/`), and
//! `SHA256SUMS` of those files. Beside the archives, `target/dist/SHA256SUMS` lists the
//! archives. Both are in the format `sha256sum -c` reads.
//!
//! The Windows and macOS binaries are built with the cross toolchain of `pack`
//! (cargo-zigbuild); where it cannot be had, as in `pack`, the Linux archive alone is
//! written and `target/dist/cross-build.txt` says why.

use std::io::Write;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::pack::{cross_toolchain, oldest_macos, Platforms, MACOS, WINDOWS};
use crate::{cargo, root, run, target_dir, Result};

/// The Linux target, this machine's.
const LINUX: &str = "x86_64-unknown-linux-gnu";

/// The time stamp of every tar entry: 1980-01-01, the zip format's earliest and the
/// zip crate's default, so that both kinds of archive show the same date.
const ZIP_EPOCH: u64 = 315_532_800;

/// Where `dist` says why it wrote the Linux archive alone.
pub fn cross_note() -> PathBuf {
    dist_dir().join("cross-build.txt")
}

fn dist_dir() -> PathBuf {
    target_dir().join("dist")
}

/// A file of an archive: its path below the archive's folder, its bytes, whether it
/// is executable.
struct Item {
    name: String,
    data: Vec<u8>,
    executable: bool,
}

/// Packs the FMUs (all platforms), builds the runner for each platform and writes the
/// archives; returns their paths.
pub fn dist() -> Result<Vec<PathBuf>> {
    crate::pack::pack(Platforms::All)?;
    let out = dist_dir();
    match std::fs::remove_dir_all(&out) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(format!("{}: {e}", out.display()))
        }
        _ => {}
    }
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    run(cargo()
        .args([
            "build",
            "--release",
            "--package",
            "runner-cli",
            "--bin",
            "runner",
        ])
        .current_dir(root()))?;
    let mut binaries = vec![(LINUX, target_dir().join("release").join("runner"))];
    match cross_toolchain() {
        Ok((_, path)) => {
            for target in std::iter::once(WINDOWS).chain(MACOS) {
                let mut build = cargo();
                build
                    .args(["zigbuild", "--release", "--package", "runner-cli"])
                    .args(["--bin", "runner", "--target", target])
                    .current_dir(root())
                    .env("PATH", &path);
                if let Some(version) = oldest_macos(target) {
                    build.env("MACOSX_DEPLOYMENT_TARGET", version);
                }
                run(&mut build).map_err(|e| format!("the runner's {target} build failed: {e}"))?;
                let exe = if target == WINDOWS {
                    "runner.exe"
                } else {
                    "runner"
                };
                binaries.push((target, target_dir().join(target).join("release").join(exe)));
            }
        }
        Err(e) => {
            eprintln!("xtask: the Linux archive alone: {e}");
            let note = cross_note();
            std::fs::write(&note, format!("{e}\n"))
                .map_err(|e| format!("{}: {e}", note.display()))?;
        }
    }
    let shared = shared_items()?;
    let version = env!("CARGO_PKG_VERSION");
    let mut written = Vec::new();
    let mut sums = String::new();
    for (target, binary) in binaries {
        let folder = format!("runner-{version}-{target}");
        let exe = binary
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut items = vec![Item {
            name: exe,
            data: read(&binary)?,
            executable: true,
        }];
        items.extend(shared.iter().map(|i| Item {
            name: i.name.clone(),
            data: i.data.clone(),
            executable: false,
        }));
        let listing: String = items
            .iter()
            .map(|i| format!("{}  {}\n", sha256_hex(&i.data), i.name))
            .collect();
        items.push(Item {
            name: "SHA256SUMS".into(),
            data: listing.into_bytes(),
            executable: false,
        });
        let archive = if target == WINDOWS {
            out.join(format!("{folder}.zip"))
        } else {
            out.join(format!("{folder}.tar.gz"))
        };
        let bytes = if target == WINDOWS {
            zip_archive(&folder, &items)?
        } else {
            tar_gz_archive(&folder, &items)?
        };
        std::fs::write(&archive, &bytes).map_err(|e| format!("{}: {e}", archive.display()))?;
        let name = archive
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        sums.push_str(&format!("{}  {name}\n", sha256_hex(&bytes)));
        println!(
            "wrote {} ({:.1} MB)",
            archive.display(),
            bytes.len() as f64 / 1e6
        );
        written.push(archive);
    }
    let sums_path = out.join("SHA256SUMS");
    std::fs::write(&sums_path, sums).map_err(|e| format!("{}: {e}", sums_path.display()))?;
    Ok(written)
}

/// What every archive carries besides the binary: the FMUs, README.md, LICENSE.
fn shared_items() -> Result<Vec<Item>> {
    let mut items = Vec::new();
    for (dir, prefix) in [
        (target_dir().join("fmu"), "fmu"),
        (target_dir().join("fmu").join("fmi3"), "fmu/fmi3"),
    ] {
        let mut fmus: Vec<PathBuf> = std::fs::read_dir(&dir)
            .map_err(|e| format!("{}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
            .collect();
        fmus.sort();
        for fmu in fmus {
            let name = fmu
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            items.push(Item {
                name: format!("{prefix}/{name}"),
                data: read(&fmu)?,
                executable: false,
            });
        }
    }
    for doc in ["README.md", "LICENSE"] {
        items.push(Item {
            name: doc.into(),
            data: read(&root().join("xtask").join("dist").join(doc))?,
            executable: false,
        });
    }
    Ok(items)
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A zip of `items` in the folder `folder`, the binary marked executable (for
/// unzip on Unix; Windows ignores it).
fn zip_archive(folder: &str, items: &[Item]) -> Result<Vec<u8>> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for item in items {
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .unix_permissions(if item.executable { 0o755 } else { 0o644 });
        let name = format!("{folder}/{}", item.name);
        zip.start_file(name.as_str(), options)
            .map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(&item.data)
            .map_err(|e| format!("{name}: {e}"))?;
    }
    zip.finish()
        .map(std::io::Cursor::into_inner)
        .map_err(|e| format!("{folder}.zip: {e}"))
}

/// A gzip-compressed tar of `items` in the folder `folder`. It has the modes and owner
/// a user unpacks (the binary 0755, everything else 0644). One fixed time stamp makes
/// the same inputs give the same archive.
fn tar_gz_archive(folder: &str, items: &[Item]) -> Result<Vec<u8>> {
    let gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    let mut tar = tar::Builder::new(gz);
    let mut dirs: Vec<String> = vec![folder.to_string()];
    for item in items {
        if let Some((dir, _)) = item.name.rsplit_once('/') {
            let dir = format!("{folder}/{dir}");
            if !dirs.contains(&dir) {
                dirs.push(dir);
            }
        }
    }
    for dir in &dirs {
        let mut header = tar::Header::new_gnu();
        header.set_entry_type(tar::EntryType::Directory);
        header.set_mode(0o755);
        header.set_size(0);
        header.set_mtime(ZIP_EPOCH);
        tar.append_data(&mut header, format!("{dir}/"), std::io::empty())
            .map_err(|e| format!("{dir}: {e}"))?;
    }
    for item in items {
        let mut header = tar::Header::new_gnu();
        header.set_mode(if item.executable { 0o755 } else { 0o644 });
        header.set_size(item.data.len() as u64);
        header.set_mtime(ZIP_EPOCH);
        let name = format!("{folder}/{}", item.name);
        tar.append_data(&mut header, &name, item.data.as_slice())
            .map_err(|e| format!("{name}: {e}"))?;
    }
    tar.into_inner()
        .and_then(|gz| gz.finish())
        .map_err(|e| format!("{folder}.tar.gz: {e}"))
}
