//! The point records of a sweep on disk: an append-only journal per run and sweep,
//! `sweeps/<name>/<NNNNNN>.journal` in the results folder, written by the run's
//! supervisor (its worker processes answer it with their points' outcomes).
//!
//! A journal is lines of JSON, each followed by a tab and the CRC-32 of the JSON text
//! in 8 hex digits. First comes a [`Header`] (the sweep, the script hash, the number
//! of points), then one [`PointRecord`] per finished point, in the order they finished.
//!
//! Lines are buffered and handed to the file within [`WRITE_EVERY`]: a killed run
//! loses at most those not yet written. They are committed (`fdatasync`) once per
//! [`BATCH`] records or [`COMMIT_EVERY`], whichever comes first, and at the sweep's end.
//! A machine that goes down loses at most those not yet synced: one sync per batch,
//! not per point. A reader keeps only whole lines whose checksum holds. A line torn
//! by a kill, or garbage after a crash, is dropped and that point computed again. A run never appends to an existing journal: a resumed run
//! starts the next number, and where two records of one point exist the later wins.
//!
//! `runner merge` gathers the shards' journals into one per sweep ([`gather`]).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::errors::FileError;
use crate::records::{valid_name, PointRecord};
use crate::shard::Shard;

/// A journal's file name ends so.
pub const EXTENSION: &str = "journal";
/// What a header's `journal` field says.
pub const FORMAT: &str = "runner sweep records";
/// The format's version: a journal of another is not read.
pub const VERSION: u32 = 1;
/// Records committed at once at most (about a megabyte of lines).
pub const BATCH: usize = 10_000;
/// The longest a finished record waits in memory before it is committed.
pub const COMMIT_EVERY: Duration = Duration::from_secs(1);

/// The first line of a journal: whose records follow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// [`FORMAT`].
    pub journal: String,
    /// [`VERSION`].
    pub version: u32,
    pub sweep: String,
    /// The hash of the script and its modules that made the records
    /// ([`crate::hash::script_hash`]): a run reuses only records of the same script.
    pub script_hash: String,
    /// The number of points of the sweep.
    pub points: usize,
}

impl Header {
    pub fn new(sweep: &str, script_hash: &str, points: usize) -> Header {
        Header {
            journal: FORMAT.to_string(),
            version: VERSION,
            sweep: sweep.to_string(),
            script_hash: script_hash.to_string(),
            points,
        }
    }
}

/// Appends `json` framed as a journal line: a tab, its CRC-32 in hex, a newline.
fn frame(buf: &mut Vec<u8>, json_start: usize) {
    let crc = crc32fast::hash(&buf[json_start..]);
    let _ = writeln!(buf, "\t{crc:08x}");
}

/// The JSON text of a whole journal line (`None`: torn, or its checksum fails).
fn unframe(line: &[u8]) -> Option<&[u8]> {
    let line = line.strip_suffix(b"\n")?;
    let tab = line.iter().rposition(|&b| b == b'\t')?;
    let (json, crc) = (&line[..tab], &line[tab + 1..]);
    let crc = u32::from_str_radix(std::str::from_utf8(crc).ok()?, 16).ok()?;
    (crc32fast::hash(json) == crc && !json.is_empty()).then_some(json)
}

/// What a checksummed line that does not parse as a record is.
const NOT_A_RECORD: &str = "a line is not a point record";

/// The journals in the sweep folder `dir`, in the order they were written (none if
/// there is no such folder).
pub fn journals(dir: &Path) -> Result<Vec<PathBuf>, FileError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(FileError::io("read the folder", dir)(e)),
    };
    let mut found: Vec<(u64, PathBuf)> = Vec::new();
    for entry in entries {
        let path = entry.map_err(FileError::io("read the folder", dir))?.path();
        if path.extension().is_some_and(|x| x == EXTENSION) {
            let number = path
                .file_stem()
                .and_then(|s| s.to_str())
                .and_then(|s| s.parse().ok())
                .unwrap_or(u64::MAX);
            found.push((number, path));
        }
    }
    found.sort();
    Ok(found.into_iter().map(|(_, p)| p).collect())
}

/// The next journal's number in `dir`: one above the highest there.
fn next_number(dir: &Path) -> Result<u64, FileError> {
    Ok(journals(dir)?
        .iter()
        .filter_map(|p| p.file_stem()?.to_str()?.parse::<u64>().ok())
        .max()
        .map_or(1, |n| n + 1))
}

/// The path of journal `number` in `dir`.
fn journal_path(dir: &Path, number: u64) -> PathBuf {
    dir.join(format!("{number:06}.{EXTENSION}"))
}

/// What [`read`] found in a sweep's journals.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Found {
    pub journals: usize,
    /// Whole records read.
    pub records: usize,
    /// Lines dropped: torn by a kill, or failing their checksum.
    pub dropped: usize,
    /// Journals skipped whole: no header of this format and version.
    pub foreign: usize,
}

/// A whole line of a journal, as [`scan`] passes it on.
enum Line<'a> {
    Header(Header),
    /// The JSON text of a record after the header.
    Record(&'a [u8]),
}

/// Reads the journal at `path`: `each` gets its header, then the JSON text of each
/// whole record after it, in order. A journal without a header of this format and
/// version is skipped whole.
fn scan(
    path: &Path,
    found: &mut Found,
    mut each: impl FnMut(Line) -> Result<(), FileError>,
) -> Result<(), FileError> {
    let file = File::open(path).map_err(FileError::io("open", path))?;
    let mut reader = BufReader::with_capacity(1 << 16, file);
    let mut line = Vec::new();
    let mut headed = false;
    loop {
        line.clear();
        let n = reader
            .read_until(b'\n', &mut line)
            .map_err(FileError::io("read", path))?;
        if n == 0 {
            return Ok(());
        }
        let Some(json) = unframe(&line) else {
            found.dropped += 1;
            continue;
        };
        if headed {
            found.records += 1;
            each(Line::Record(json))?;
            continue;
        }
        match serde_json::from_slice::<Header>(json) {
            Ok(h) if h.journal == FORMAT && h.version == VERSION => {
                headed = true;
                each(Line::Header(h))?;
            }
            _ => {
                found.foreign += 1;
                return Ok(());
            }
        }
    }
}

/// Calls `each` with every whole record of the journals in the sweep folder `dir`
/// and its journal's header, in the order they were written.
pub fn read(dir: &Path, mut each: impl FnMut(&Header, PointRecord)) -> Result<Found, FileError> {
    let mut found = Found::default();
    for path in journals(dir)? {
        found.journals += 1;
        let mut current: Option<Header> = None;
        scan(&path, &mut found, |line| {
            match line {
                Line::Header(h) => current = Some(h),
                Line::Record(json) => {
                    // A line whose checksum holds but that is no record: a bug, not a kill.
                    let record: PointRecord = serde_json::from_slice(json)
                        .map_err(FileError::json(NOT_A_RECORD, &path))?;
                    if let Some(h) = &current {
                        each(h, record);
                    }
                }
            }
            Ok(())
        })?;
    }
    Ok(found)
}

/// A journal being written: one per run and sweep, by the run's supervisor.
pub struct Writer {
    shared: Arc<Shared>,
    ticker: Option<std::thread::JoinHandle<()>>,
}

struct Shared {
    state: Mutex<State>,
    wake: Condvar,
}

struct State {
    file: File,
    path: PathBuf,
    /// Lines not yet written to the file.
    buf: Vec<u8>,
    /// When the oldest line in `buf` was appended.
    oldest_unwritten: Instant,
    /// Records written to the file but not yet synced, and when the oldest was
    /// appended.
    unsynced: usize,
    oldest_unsynced: Instant,
    /// Syncs so far (the header's included).
    syncs: usize,
    /// The first error writing the file; nothing is written after it.
    error: Option<FileError>,
    finished: bool,
}

impl State {
    /// Hands the buffered lines to the file (a kill no longer loses them).
    fn write_out(&mut self) {
        if self.buf.is_empty() || self.error.is_some() {
            return;
        }
        if let Err(e) = self.file.write_all(&self.buf) {
            self.error = Some(FileError::io("write", &self.path)(e));
        }
        self.buf.clear();
    }

    /// Writes out the buffered lines and syncs the file (a crash of the machine no
    /// longer loses them).
    fn commit(&mut self) {
        self.write_out();
        if self.unsynced == 0 || self.error.is_some() {
            return;
        }
        if let Err(e) = self.file.sync_data() {
            self.error = Some(FileError::io("sync", &self.path)(e));
        }
        self.unsynced = 0;
        self.syncs += 1;
    }

    /// Commits, or writes out, what has waited long enough or grown large enough.
    fn keep_up(&mut self) {
        if self.unsynced >= BATCH
            || (self.unsynced > 0 && self.oldest_unsynced.elapsed() >= COMMIT_EVERY)
        {
            self.commit();
        } else if self.buf.len() >= WRITE_BYTES
            || (!self.buf.is_empty() && self.oldest_unwritten.elapsed() >= WRITE_EVERY)
        {
            self.write_out();
        }
    }
}

/// Lines are handed to the file (where a kill of the process no longer reaches
/// them) once this old, or once this many bytes wait.
pub const WRITE_EVERY: Duration = Duration::from_millis(100);
const WRITE_BYTES: usize = 1 << 16;

impl Writer {
    /// Starts the next journal in the sweep folder `dir` (which exists) with `header`,
    /// which is synced, with the folder, before any record is appended.
    pub fn create(dir: &Path, header: &Header) -> Result<Writer, FileError> {
        let mut number = next_number(dir)?;
        let (file, path) = loop {
            let path = journal_path(dir, number);
            match std::fs::OpenOptions::new()
                .append(true)
                .create_new(true)
                .open(&path)
            {
                Ok(file) => break (file, path),
                // Another run started the same number a moment ago.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => number += 1,
                Err(e) => return Err(FileError::io("create", &path)(e)),
            }
        };
        let now = Instant::now();
        let mut state = State {
            file,
            path,
            buf: Vec::with_capacity(WRITE_BYTES + 4096),
            oldest_unwritten: now,
            unsynced: 1,
            oldest_unsynced: now,
            syncs: 0,
            error: None,
            finished: false,
        };
        serde_json::to_writer(&mut state.buf, header)
            .map_err(FileError::unwritable(&state.path))?;
        frame(&mut state.buf, 0);
        state.commit();
        if let Some(e) = state.error.take() {
            return Err(e);
        }
        // The new file's name is durable once its folder is synced.
        sync_folder(dir).map_err(FileError::io("sync the folder", dir))?;
        let shared = Arc::new(Shared {
            state: Mutex::new(state),
            wake: Condvar::new(),
        });
        let ticking = shared.clone();
        let ticker = std::thread::Builder::new()
            .name("journal".into())
            .spawn(move || ticking.tick())
            .map_err(FileError::io("start the journal's thread", dir))?;
        Ok(Writer {
            shared,
            ticker: Some(ticker),
        })
    }

    /// The journal's path.
    pub fn path(&self) -> PathBuf {
        self.shared.lock().path.clone()
    }

    /// How many times the journal was synced so far (its header's included).
    pub fn syncs(&self) -> usize {
        self.shared.lock().syncs
    }

    /// Appends `record`: handed to the file within [`WRITE_EVERY`], synced within
    /// [`COMMIT_EVERY`] or with the [`BATCH`] it completes. An error once the journal
    /// could not be written.
    pub fn append(&self, record: &PointRecord) -> Result<(), FileError> {
        let mut guard = self.shared.lock();
        let state = &mut *guard;
        if let Some(e) = &state.error {
            return Err(e.clone());
        }
        let start = state.buf.len();
        serde_json::to_writer(&mut state.buf, record)
            .map_err(FileError::unwritable(&state.path))?;
        frame(&mut state.buf, start);
        let now = Instant::now();
        if start == 0 {
            state.oldest_unwritten = now;
        }
        if state.unsynced == 0 {
            state.oldest_unsynced = now;
        }
        state.unsynced += 1;
        state.keep_up();
        state.error.clone().map_or(Ok(()), Err)
    }

    /// Commits what is left and closes the journal; the first error it met, if any.
    pub fn finish(mut self) -> Result<(), FileError> {
        self.stop()
    }

    fn stop(&mut self) -> Result<(), FileError> {
        {
            let mut state = self.shared.lock();
            state.finished = true;
            state.commit();
        }
        self.shared.wake.notify_all();
        if let Some(ticker) = self.ticker.take() {
            let _ = ticker.join();
        }
        let state = self.shared.lock();
        state.error.clone().map_or(Ok(()), Err)
    }
}

impl Drop for Writer {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Writes out and commits records that have waited long enough while no new one
    /// comes.
    fn tick(&self) {
        let mut state = self.lock();
        while !state.finished {
            state = self
                .wake
                .wait_timeout(state, WRITE_EVERY / 4)
                .map_or_else(|e| e.into_inner().0, |(s, _)| s);
            state.keep_up();
        }
    }
}

/// Writes a whole journal at `path` (atomically: a temporary file and a rename).
pub fn write_whole<'a>(
    path: &Path,
    header: &Header,
    records: impl IntoIterator<Item = &'a [u8]>,
) -> Result<(), FileError> {
    let mut buf = Vec::new();
    serde_json::to_writer(&mut buf, header).map_err(FileError::unwritable(path))?;
    frame(&mut buf, 0);
    for json in records {
        let start = buf.len();
        buf.extend_from_slice(json);
        frame(&mut buf, start);
    }
    crate::report::write_atomic(path, &buf).map_err(FileError::io("write", path))
}

/// The index of a record's JSON text, without the rest of it.
#[derive(Deserialize)]
struct IndexOnly {
    index: usize,
}

/// The best record of one point seen so far by [`gather`].
struct Best {
    /// Made by the shard that owns the point, which computed it last.
    owner: bool,
    /// The order it was read in: later wins among equals.
    order: u64,
    json: Box<[u8]>,
}

/// Gathers the journals of `shards` (results folders and the shard each is) into one
/// journal per sweep and script hash under `out/sweeps/`, in point order. Each point
/// gets the latest record from the shard that owns it, if there is one. Otherwise it
/// gets the latest from the others (a copy of a merged folder that a later stage
/// started from). Returns the number of records written.
pub fn gather(shards: &[(PathBuf, Shard)], out: &Path) -> Result<usize, FileError> {
    type Key = (String, String);
    let mut groups: BTreeMap<Key, (usize, Vec<Option<Best>>)> = BTreeMap::new();
    let mut order = 0u64;
    for (dir, shard) in shards {
        let sweeps = dir.join("sweeps");
        let entries = match std::fs::read_dir(&sweeps) {
            Ok(entries) => entries,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(FileError::io("read the folder", &sweeps)(e)),
        };
        let mut folders: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_dir())
            .collect();
        folders.sort();
        for folder in folders {
            for path in journals(&folder)? {
                let mut found = Found::default();
                let mut key: Option<Key> = None;
                scan(&path, &mut found, |line| {
                    match line {
                        Line::Header(h) => {
                            key = None;
                            if valid_name(&h.sweep) {
                                let group = groups
                                    .entry((h.sweep.clone(), h.script_hash.clone()))
                                    .or_insert_with(|| (h.points, Vec::new()));
                                group.0 = group.0.max(h.points);
                                key = Some((h.sweep, h.script_hash));
                            }
                        }
                        Line::Record(json) => {
                            let Some(group) = key.as_ref().and_then(|k| groups.get_mut(k)) else {
                                return Ok(());
                            };
                            let index = serde_json::from_slice::<IndexOnly>(json)
                                .map_err(FileError::json(NOT_A_RECORD, &path))?
                                .index;
                            order += 1;
                            let owner = shard.owns(index);
                            let best = &mut group.1;
                            if best.len() <= index {
                                best.resize_with(index + 1, || None);
                            }
                            if best[index]
                                .as_ref()
                                .is_none_or(|b| (owner, order) > (b.owner, b.order))
                            {
                                best[index] = Some(Best {
                                    owner,
                                    order,
                                    json: json.into(),
                                });
                            }
                        }
                    }
                    Ok(())
                })?;
            }
        }
    }
    let mut written = 0;
    for ((sweep, hash), (points, best)) in groups {
        let dir = crate::records::sweep_dir(out, &sweep);
        std::fs::create_dir_all(&dir).map_err(FileError::io("create the folder", &dir))?;
        let records: Vec<&[u8]> = best.iter().flatten().map(|b| &*b.json).collect();
        written += records.len();
        let path = journal_path(&dir, next_number(&dir)?);
        write_whole(&path, &Header::new(&sweep, &hash, points), records)?;
    }
    Ok(written)
}

/// Makes the names of new files in `dir` durable.
#[cfg(unix)]
fn sync_folder(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

/// Windows cannot open a folder for writing, so it cannot flush one: NTFS journals
/// the names in a folder itself.
#[cfg(not(unix))]
fn sync_folder(_dir: &Path) -> std::io::Result<()> {
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::Outcome;
    use serde_json::json;

    fn record(index: usize, y: f64) -> PointRecord {
        PointRecord::new(
            index,
            json!({ "x": index }),
            Outcome::new(Ok(json!({ "y": y })), 0.25),
        )
    }

    fn all(dir: &Path) -> (Vec<(String, PointRecord)>, Found) {
        let mut out = Vec::new();
        let found = read(dir, |h, r| out.push((h.script_hash.clone(), r))).unwrap();
        (out, found)
    }

    #[test]
    fn records_come_back_whole_and_torn_lines_are_dropped() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let w = Writer::create(dir, &Header::new("s", "h", 3)).unwrap();
        assert_eq!(w.path(), dir.join("000001.journal"));
        w.append(&record(0, 0.5)).unwrap();
        w.append(&record(2, 1.5)).unwrap();
        w.finish().unwrap();
        let (read_back, found) = all(dir);
        assert_eq!(
            read_back,
            [("h".into(), record(0, 0.5)), ("h".into(), record(2, 1.5))]
        );
        assert_eq!(found.records, 2);
        assert_eq!(found.dropped, 0);
        // A kill in the middle of a line leaves half of it: dropped, the rest kept.
        let path = dir.join("000001.journal");
        let mut text = std::fs::read(&path).unwrap();
        let whole = text.len();
        text.extend_from_slice(b"{\"index\":1,\"id\":\"ab");
        std::fs::write(&path, &text).unwrap();
        let (read_back, found) = all(dir);
        assert_eq!(read_back.len(), 2);
        assert_eq!(found.dropped, 1);
        // A line whose bytes changed (its checksum fails) is dropped too, alone.
        text.truncate(whole);
        let flip = text.windows(3).rposition(|w| w == b"1.5").unwrap();
        text[flip] = b'2';
        std::fs::write(&path, &text).unwrap();
        let (read_back, found) = all(dir);
        assert_eq!(read_back, [("h".into(), record(0, 0.5))]);
        assert_eq!(found.dropped, 1);
        // The next run starts the next journal; its records come after.
        let w = Writer::create(dir, &Header::new("s", "other", 3)).unwrap();
        w.append(&record(1, 9.0)).unwrap();
        drop(w);
        let (read_back, found) = all(dir);
        assert_eq!(read_back.last().unwrap(), &("other".into(), record(1, 9.0)));
        assert_eq!(found.journals, 2);
        // A file of another format is skipped whole.
        std::fs::write(dir.join("000003.journal"), "{\"x\":1}\tdeadbeef\n").unwrap();
        std::fs::write(
            dir.join("000004.journal"),
            "{\"journal\":\"something else\"}\t00000000\n",
        )
        .unwrap();
        let mut text = b"{\"journal\":\"other\",\"version\":1}".to_vec();
        frame(&mut text, 0);
        std::fs::write(dir.join("000005.journal"), &text).unwrap();
        let (read_back, found) = all(dir);
        assert_eq!(read_back.len(), 2);
        assert_eq!(found.foreign, 1, "a whole header of another format");
        assert_eq!(found.dropped, 1 + 2, "the flipped line and two bad headers");
    }

    #[test]
    fn records_are_written_at_once_and_synced_per_batch_or_second() {
        let tmp = tempfile::tempdir().unwrap();
        let w = Writer::create(tmp.path(), &Header::new("s", "h", BATCH + 1)).unwrap();
        assert_eq!(w.syncs(), 1, "the header");
        let on_disk = || all(tmp.path()).0.len();
        // Appended records reach the file within WRITE_EVERY (a kill spares them).
        w.append(&record(0, 1.0)).unwrap();
        let start = Instant::now();
        while on_disk() == 0 {
            assert!(start.elapsed() < WRITE_EVERY * 20, "not written");
            std::thread::sleep(Duration::from_millis(5));
        }
        // A batch is synced once, when it is full (or has waited COMMIT_EVERY: read
        // the count first, then the clock).
        let start = Instant::now();
        for i in 1..BATCH - 1 {
            w.append(&record(i, 1.0)).unwrap();
        }
        let syncs = w.syncs();
        if start.elapsed() < COMMIT_EVERY {
            assert_eq!(syncs, 1);
        }
        w.append(&record(BATCH - 1, 1.0)).unwrap();
        assert_eq!(w.syncs(), syncs + 1, "a full batch is synced at once");
        assert_eq!(on_disk(), BATCH);
        // A lone record is synced within about a second.
        w.append(&record(BATCH, 2.0)).unwrap();
        let start = Instant::now();
        while w.syncs() == syncs + 1 {
            assert!(start.elapsed() < COMMIT_EVERY * 10, "not synced");
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(start.elapsed() >= COMMIT_EVERY / 2, "synced too early");
        assert_eq!(on_disk(), BATCH + 1);
        w.finish().unwrap();
    }

    #[test]
    fn shards_gather_owner_first_in_point_order() {
        let tmp = tempfile::tempdir().unwrap();
        let shard = |k: usize| {
            (
                tmp.path().join(format!("s{k}")),
                Shard { index: k, count: 2 },
            )
        };
        let shards = [shard(0), shard(1)];
        for (k, (dir, _)) in shards.iter().enumerate() {
            let d = dir.join("sweeps/s");
            std::fs::create_dir_all(&d).unwrap();
            // Each shard holds a copy of an older record of every point, then its own
            // newer ones (as after a second stage).
            let w = Writer::create(&d, &Header::new("s", "h", 4)).unwrap();
            for i in 0..4 {
                w.append(&record(i, -1.0)).unwrap();
            }
            w.finish().unwrap();
            let w = Writer::create(&d, &Header::new("s", "h", 4)).unwrap();
            for i in (k..4).step_by(2) {
                w.append(&record(i, i as f64)).unwrap();
            }
            w.finish().unwrap();
        }
        // Shard 1 also has a newer record of point 0, which shard 0 owns.
        let w = Writer::create(&shards[1].0.join("sweeps/s"), &Header::new("s", "h", 4)).unwrap();
        w.append(&record(0, 99.0)).unwrap();
        w.finish().unwrap();
        let out = tmp.path().join("out");
        assert_eq!(gather(&shards, &out).unwrap(), 4);
        let (read_back, found) = all(&out.join("sweeps/s"));
        assert_eq!(found.journals, 1);
        let ys: Vec<(usize, f64)> = read_back
            .iter()
            .map(|(_, r)| (r.index, r.result.as_ref().unwrap()["y"].as_f64().unwrap()))
            .collect();
        assert_eq!(ys, [(0, 0.0), (1, 1.0), (2, 2.0), (3, 3.0)]);
    }
}
