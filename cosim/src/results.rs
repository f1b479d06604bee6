//! Simulation results: the CSV format of the contract, written as the run goes and read back.
//!
//! The file is `time,instance.variable,...` then one row per communication point, t = t_0
//! included. Every number is printed so that it parses back to the identical `f64`
//! ([`format_f64`]): results are compared bit-for-bit across masters, and a CSV that
//! rounds to 6 digits would make those comparisons meaningless.
//!
//! A run hands each row to a [`RowSink`]. [`CsvWriter`] formats and writes rows on a
//! background thread, because turning ~40 numbers into text costs a few microseconds per
//! row — more than the master's whole per-step budget — while copying them into a buffer
//! costs nanoseconds. [`Results`] keeps rows in memory (tests, embedding), and [`NullSink`]
//! drops them (benchmarks of the master alone).

use std::collections::VecDeque;
use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::error::Error;
use crate::os;

/// Receives the rows of a run: `values[0]` is the time, then one value per column in the
/// order of the column names given when the sink was made. Integer and Boolean variables
/// arrive as exact `f64` (Booleans as 0 and 1).
pub trait RowSink {
    /// One communication point. Called from the master's hot loop: must not block for long.
    fn row(&mut self, values: &[f64]) -> io::Result<()>;
    /// A communication point of a run that records String variables: `strings` holds
    /// their values in column order, and their places in `values` hold NaN. A sink that
    /// keeps only numbers drops them (the default).
    fn row_with_strings(&mut self, values: &[f64], strings: &[String]) -> io::Result<()> {
        let _ = strings;
        self.row(values)
    }
    /// Called once after the last row, also when the run failed part-way, so that
    /// everything received so far reaches its destination.
    fn finish(&mut self) -> io::Result<()>;
}

/// Drops every row (for benchmarks of the master's own work).
#[derive(Debug, Default, Clone, Copy)]
pub struct NullSink;

impl RowSink for NullSink {
    fn row(&mut self, _values: &[f64]) -> io::Result<()> {
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Formats `x` so that `x.to_string().parse::<f64>()` (and Python's `float`, numpy's
/// `loadtxt`) give back exactly `x`: the shortest digits that round-trip (the `zmij` crate,
/// Schubfach), positional for 1e-5 ≤ |x| < 1e16 (`0.001`, `20.0`), scientific otherwise
/// (`1.5e-7`, `1e+16`), so tiny values do not print as hundreds of zeros. NaN and
/// infinities print as `NaN`, `inf`, `-inf`. Formatting is most of the cost of writing a row
/// (it is the CSV thread's whole work), and zmij takes about 60 % of the time of Ryū, which
/// is itself three times faster than the standard library's Display, with the same
/// round-trip guarantee.
pub fn format_f64(x: f64, out: &mut String) {
    let mut buffer = zmij::Buffer::new();
    out.push_str(buffer.format(x));
}

/// Displays an `f64` as [`format_f64`] does (shortest round-trip digits, scientific for
/// very large and very small magnitudes), for messages: `Shortest(1e308)` is `1e308`, where
/// `{}` would print 309 digits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shortest(pub f64);

impl std::fmt::Display for Shortest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut buffer = zmij::Buffer::new();
        f.write_str(buffer.format(self.0))
    }
}

/// Results held in memory: the column names (without `time`), the time column, and the
/// values row by row.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Results {
    names: Vec<String>,
    time: Vec<f64>,
    data: Vec<f64>,
    /// Indices (into `names`) of the String columns, ascending; their places in `data` hold NaN.
    string_columns: Vec<usize>,
    /// The String columns' values, row by row.
    text: Vec<String>,
}

impl Results {
    /// Empty results with these columns (not counting `time`), all numeric.
    pub fn new(names: Vec<String>) -> Self {
        Results::with_string_columns(names, Vec::new())
    }

    /// Empty results whose columns `string_columns` (indices into `names`) hold text.
    pub fn with_string_columns(names: Vec<String>, mut string_columns: Vec<usize>) -> Self {
        string_columns.sort_unstable();
        string_columns.dedup();
        string_columns.retain(|&j| j < names.len());
        Results {
            names,
            time: Vec::new(),
            data: Vec::new(),
            string_columns,
            text: Vec::new(),
        }
    }

    /// Whether column `j` (an index into [`Results::names`]) holds text.
    pub fn is_string_column(&self, j: usize) -> bool {
        self.string_columns.binary_search(&j).is_ok()
    }

    /// The values of a String column, or `None` if `name` is not one.
    pub fn strings(&self, name: &str) -> Option<Vec<&str>> {
        let j = self.column_index(name)?;
        let i = self.string_columns.binary_search(&j).ok()?;
        let width = self.string_columns.len();
        Some(
            self.text
                .iter()
                .skip(i)
                .step_by(width)
                .map(String::as_str)
                .collect(),
        )
    }

    /// The column names, without `time`.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The time column.
    pub fn time(&self) -> &[f64] {
        &self.time
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// True when there is no row.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The index of a column among [`Results::names`].
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// A copy of one column (`time` gives the time column).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        if name == "time" {
            return Some(self.time.clone());
        }
        let j = self.column_index(name)?;
        let width = self.names.len();
        Some(self.data.iter().skip(j).step_by(width).copied().collect())
    }

    /// Row `k` without its time, or `None` past the end.
    pub fn row(&self, k: usize) -> Option<&[f64]> {
        let width = self.names.len();
        self.data.get(k * width..(k + 1) * width)
    }

    /// Removes every row, keeping the columns (and the memory, for the next run).
    pub fn clear(&mut self) {
        self.time.clear();
        self.data.clear();
        self.text.clear();
    }

    /// Appends a row: its time and one value per column (NaN in String columns, whose
    /// values are then empty: see [`Results::push_with_strings`]).
    pub fn push(&mut self, time: f64, values: &[f64]) -> Result<(), String> {
        let blank = vec![String::new(); self.string_columns.len()];
        self.push_with_strings(time, values, &blank)
    }

    /// Appends a row with the values of its String columns, in column order.
    pub fn push_with_strings(
        &mut self,
        time: f64,
        values: &[f64],
        strings: &[String],
    ) -> Result<(), String> {
        if values.len() != self.names.len() {
            return Err(format!(
                "a row of {} values for {} columns",
                values.len(),
                self.names.len()
            ));
        }
        if strings.len() != self.string_columns.len() {
            return Err(format!(
                "a row of {} strings for {} String columns",
                strings.len(),
                self.string_columns.len()
            ));
        }
        self.time.push(time);
        self.data.extend_from_slice(values);
        let row_start = self.data.len() - values.len();
        for &j in &self.string_columns {
            self.data[row_start + j] = f64::NAN;
        }
        self.text.extend_from_slice(strings);
        Ok(())
    }

    /// Reads a CSV file written by [`CsvWriter`] or [`Results::write_csv`] (or any CSV of
    /// numbers whose first column is `time`). Errors name the file, line and column.
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Results, Error> {
        let path = path.as_ref();
        let file = File::open(path).map_err(|source| Error::Io {
            action: "open",
            path: path.to_path_buf(),
            source,
        })?;
        let bad = |line: usize, message: String| Error::Results {
            file: path.to_path_buf(),
            line: Some(line),
            message,
        };
        let mut text = String::new();
        BufReader::new(file)
            .read_to_string(&mut text)
            .map_err(|source| Error::Io {
                action: "read",
                path: path.to_path_buf(),
                source,
            })?;
        let mut records = Records::new(&text);
        let (_, header) = match records.next() {
            Some(Ok(record)) => record,
            Some(Err((line, message))) => return Err(bad(line, message)),
            None => {
                return Err(Error::Results {
                    file: path.to_path_buf(),
                    line: None,
                    message: "the file is empty (no header)".to_owned(),
                });
            }
        };
        let mut columns = header.into_iter().map(Field::into_text);
        if columns.next().as_deref() != Some("time") {
            return Err(bad(1, "the first column must be `time`".to_owned()));
        }
        let names: Vec<String> = columns.collect();
        let width = names.len();
        // A column is text when its first row's field is quoted: the writer quotes every
        // String value and never a number.
        let mut results: Option<Results> = None;
        let mut row = Vec::with_capacity(width);
        let mut strings = Vec::new();
        for record in records {
            let (number, fields) = record.map_err(|(line, message)| bad(line, message))?;
            if fields.len() == 1 && matches!(&fields[0], Field::Plain(f) if f.trim().is_empty()) {
                continue;
            }
            if fields.len() != width + 1 {
                return Err(bad(
                    number,
                    format!(
                        "{} values, but the header has {} columns",
                        fields.len(),
                        width + 1
                    ),
                ));
            }
            let r = results.get_or_insert_with(|| {
                let text_columns = fields[1..]
                    .iter()
                    .enumerate()
                    .filter(|(_, f)| matches!(f, Field::Quoted(_)))
                    .map(|(j, _)| j)
                    .collect();
                Results::with_string_columns(names.clone(), text_columns)
            });
            row.clear();
            strings.clear();
            let mut time = 0.0;
            for (j, field) in fields.into_iter().enumerate() {
                if j > 0 && r.is_string_column(j - 1) {
                    row.push(f64::NAN);
                    strings.push(field.into_text());
                    continue;
                }
                let value: f64 = match &field {
                    Field::Plain(f) => f.trim().parse().ok(),
                    Field::Quoted(_) => None,
                }
                .ok_or_else(|| {
                    let column = if j == 0 { "time" } else { &r.names[j - 1] };
                    bad(
                        number,
                        format!("column `{column}`: `{}` is not a number", field.as_text()),
                    )
                })?;
                if j == 0 {
                    time = value;
                } else {
                    row.push(value);
                }
            }
            r.push_with_strings(time, &row, &strings)
                .map_err(|m| bad(number, m))?;
        }
        Ok(results.unwrap_or_else(|| Results::new(names)))
    }

    /// Writes the results as CSV (the same format as [`CsvWriter`]).
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), Error> {
        let path = path.as_ref();
        let io_error = |source| Error::Io {
            action: "write",
            path: path.to_path_buf(),
            source,
        };
        let file = File::create(path).map_err(io_error)?;
        let mut out = BufWriter::new(file);
        out.write_all(header(&self.names).as_bytes())
            .map_err(io_error)?;
        let mut text = String::new();
        let width = self.names.len();
        let n_text = self.string_columns.len();
        let is_text: Vec<bool> = (0..width).map(|j| self.is_string_column(j)).collect();
        for (k, &t) in self.time.iter().enumerate() {
            text.clear();
            format_row(
                t,
                &self.data[k * width..(k + 1) * width],
                &is_text,
                &self.text[k * n_text..(k + 1) * n_text],
                &mut text,
            );
            out.write_all(text.as_bytes()).map_err(io_error)?;
        }
        out.flush().map_err(io_error)
    }
}

/// One CSV line: the time, then each column, String columns RFC 4180-quoted (always, so a
/// reader tells text from numbers), numbers in round-trip form.
fn format_row(time: f64, values: &[f64], is_text: &[bool], strings: &[String], out: &mut String) {
    format_f64(time, out);
    let mut strings = strings.iter();
    for (&v, &text) in values.iter().zip(is_text) {
        out.push(',');
        if text {
            quote(strings.next().map_or("", String::as_str), out);
        } else {
            format_f64(v, out);
        }
    }
    out.push('\n');
}

/// `s` in double quotes, each `"` doubled (RFC 4180).
fn quote(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        if c == '"' {
            out.push('"');
        }
        out.push(c);
    }
    out.push('"');
}

impl RowSink for Results {
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        let (time, rest) = values
            .split_first()
            .ok_or_else(|| io::Error::other("a row without its time"))?;
        self.push(*time, rest).map_err(io::Error::other)
    }
    fn row_with_strings(&mut self, values: &[f64], strings: &[String]) -> io::Result<()> {
        let (time, rest) = values
            .split_first()
            .ok_or_else(|| io::Error::other("a row without its time"))?;
        self.push_with_strings(*time, rest, strings)
            .map_err(io::Error::other)
    }
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// The header line. A name with a comma, quote or line break (legal in FMI: structured
/// names such as `x[1,2]` are common in Modelica FMUs) is quoted as RFC 4180 says, so
/// every CSV reader splits the header where the writer meant it.
fn header(names: &[String]) -> String {
    let mut h = String::from("time");
    for n in names {
        h.push(',');
        if n.contains([',', '"', '\n', '\r']) {
            quote(n, &mut h);
        } else {
            h.push_str(n);
        }
    }
    h.push('\n');
    h
}

/// One CSV field: as written, or from between double quotes (`""` inside is one quote).
#[derive(Debug, Clone, PartialEq)]
enum Field<'a> {
    Plain(&'a str),
    Quoted(String),
}

impl Field<'_> {
    fn as_text(&self) -> &str {
        match self {
            Field::Plain(s) => s,
            Field::Quoted(s) => s,
        }
    }

    fn into_text(self) -> String {
        match self {
            Field::Plain(s) => s.to_owned(),
            Field::Quoted(s) => s,
        }
    }
}

/// The records of a CSV text (RFC 4180: comma-separated fields, a quoted field may hold
/// commas, quotes doubled and line breaks), each with the line it starts on. An error
/// carries its line and says what is wrong.
struct Records<'a> {
    rest: &'a str,
    line: usize,
}

impl<'a> Records<'a> {
    fn new(text: &'a str) -> Self {
        Records {
            rest: text,
            line: 1,
        }
    }

    fn record(&mut self) -> Result<Vec<Field<'a>>, (usize, String)> {
        let start_line = self.line;
        let mut fields = Vec::new();
        loop {
            let s = self.rest;
            if let Some(body) = s.strip_prefix('"') {
                let mut text = String::new();
                let mut chars = body.char_indices();
                let end = loop {
                    match chars.next() {
                        None => {
                            return Err((start_line, "a quoted field is not closed".to_owned()));
                        }
                        Some((i, '"')) => {
                            if body[i + 1..].starts_with('"') {
                                text.push('"');
                                chars.next();
                            } else {
                                break i + 1;
                            }
                        }
                        Some((_, c)) => {
                            if c == '\n' {
                                self.line += 1;
                            }
                            text.push(c);
                        }
                    }
                };
                let after = &body[end..];
                fields.push(Field::Quoted(text));
                match after.as_bytes().first() {
                    Some(b',') => self.rest = &after[1..],
                    Some(b'\r') if after[1..].starts_with('\n') => {
                        self.rest = &after[2..];
                        self.line += 1;
                        return Ok(fields);
                    }
                    Some(b'\n') => {
                        self.rest = &after[1..];
                        self.line += 1;
                        return Ok(fields);
                    }
                    None => {
                        self.rest = after;
                        return Ok(fields);
                    }
                    Some(_) => {
                        return Err((
                            self.line,
                            "a quoted field must end at a comma or the end of the line".to_owned(),
                        ));
                    }
                }
            } else {
                let end = s.find([',', '\n']).unwrap_or(s.len());
                let field = s[..end].trim_end_matches('\r');
                fields.push(Field::Plain(field));
                match s.as_bytes().get(end) {
                    Some(b',') => self.rest = &s[end + 1..],
                    Some(_) => {
                        self.rest = &s[end + 1..];
                        self.line += 1;
                        return Ok(fields);
                    }
                    None => {
                        self.rest = &s[end..];
                        return Ok(fields);
                    }
                }
            }
        }
    }
}

impl<'a> Iterator for Records<'a> {
    /// The line the record starts on, and its fields.
    type Item = Result<(usize, Vec<Field<'a>>), (usize, String)>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        let line = self.line;
        Some(match self.record() {
            Ok(fields) => Ok((line, fields)),
            Err(e) => {
                self.rest = "";
                Err(e)
            }
        })
    }
}

/// Rows per chunk handed to the writer thread: large enough that the channel is touched
/// once every few hundred steps.
const CHUNK_ROWS: usize = 512;
/// Chunks in flight; the hot loop blocks only if the writer falls this far behind.
const CHUNKS_IN_FLIGHT: usize = 4;
/// Bytes of formatted rows gathered before one `write(2)`.
const FILE_BUFFER: usize = 1 << 16;

/// Rows on their way to the writer thread. The numbers are `f64` bits in atomics, so that
/// the writer's thread may read the chunk still being filled when the thread filling it has
/// crashed inside an FMU ([`crate::os`]), without any `unsafe`: on x86-64 and AArch64 a
/// relaxed atomic store is a plain store.
struct ChunkBuf {
    values: Box<[AtomicU64]>,
    /// The String columns' values, row by row.
    text: Mutex<Vec<String>>,
}

impl ChunkBuf {
    fn new(width: usize) -> Arc<ChunkBuf> {
        Arc::new(ChunkBuf {
            values: (0..width * CHUNK_ROWS).map(|_| AtomicU64::new(0)).collect(),
            text: Mutex::new(Vec::new()),
        })
    }
}

/// The hand-off between the master side and the writer thread, under [`Shared::queue`]:
/// both sides block on [`Shared::wake_writer`] / [`Shared::wake_master`] (no polling), and
/// each is woken only when there is something for it.
#[derive(Default)]
struct Queue {
    /// Full chunks for the writer, oldest first, with their row counts.
    chunks: VecDeque<(Arc<ChunkBuf>, usize)>,
    /// Emptied chunks for the master side to fill again.
    free: Vec<Arc<ChunkBuf>>,
    /// The master side has handed over its last chunk.
    closed: bool,
    /// The thread feeding the rows crashed inside an FMU: write out everything now.
    drain_requested: bool,
    /// The drain is done (or the writer thread has ended).
    drained: bool,
    /// The writer thread is waiting on `wake_writer`, the master side on `wake_master`:
    /// a notification (a `futex` system call) is sent only to a side that waits.
    writer_waits: bool,
    master_waits: bool,
}

/// What the master side and the writer thread of a [`CsvWriter`] share.
struct Shared {
    queue: Mutex<Queue>,
    /// Signalled when the writer has work: a chunk, the close, a drain request.
    wake_writer: Condvar,
    /// Signalled when a chunk is emptied, and when a drain is done.
    wake_master: Condvar,
    path: PathBuf,
    /// The chunk being filled (replaced at each hand-over), and its complete rows.
    current: Mutex<Option<Arc<ChunkBuf>>>,
    current_rows: AtomicUsize,
    /// The thread that handed over the last row ([`os::thread_tag`]).
    owner: AtomicUsize,
    /// Complete rows in the file, and the time of the last one (`f64` bits).
    rows: AtomicU64,
    last_time: AtomicU64,
    /// The file ends in an incomplete row that could not be truncated away.
    torn: AtomicBool,
    /// The CPU the master side ran on at its last hand-over (`usize::MAX`: unknown).
    master_cpu: AtomicUsize,
}

impl Shared {
    fn queue(&self) -> MutexGuard<'_, Queue> {
        self.queue.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn summary(&self) -> String {
        let rows = self.rows.load(Ordering::Acquire);
        let mut text = if rows == 0 {
            format!("{} holds only the header", self.path.display())
        } else {
            let mut t = String::new();
            format_f64(
                f64::from_bits(self.last_time.load(Ordering::Acquire)),
                &mut t,
            );
            format!(
                "the {rows} rows up to t = {t} are in {}",
                self.path.display()
            )
        };
        if self.torn.load(Ordering::Acquire) {
            text.push_str(" (its last line is incomplete: the file could not be truncated)");
        }
        text
    }
}

impl os::CrashDrain for Shared {
    fn owner(&self) -> usize {
        self.owner.load(Ordering::Relaxed)
    }

    fn drain(&self, wait: Duration) -> Option<String> {
        let deadline = Instant::now() + wait;
        let mut q = self.queue();
        if !q.drained {
            q.drain_requested = true;
            self.wake_writer.notify_all();
        }
        while !q.drained {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            q = self
                .wake_master
                .wait_timeout(q, left)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
        drop(q);
        Some(self.summary())
    }
}

/// Marks the hand-off drained when the writer thread ends, however it ends (a write error,
/// a panic), so that neither a drain nor the master side waits for it.
struct AliveGuard(Arc<Shared>);

impl Drop for AliveGuard {
    fn drop(&mut self) {
        self.0.queue().drained = true;
        self.0.wake_master.notify_all();
    }
}

/// The writer thread's file: formatted rows gathered into one buffer, written with one
/// `write_all`, the complete rows counted in [`Shared`] only once they are in the file.
struct FileOut {
    file: File,
    buf: Vec<u8>,
    /// End offset (in `buf`) and time of each row in `buf`.
    ends: Vec<usize>,
    times: Vec<f64>,
    /// Bytes of the file that hold the header and complete rows.
    durable: u64,
    shared: Arc<Shared>,
}

impl FileOut {
    fn push_row(&mut self, row: &str, time: f64) -> io::Result<()> {
        self.buf.extend_from_slice(row.as_bytes());
        self.ends.push(self.buf.len());
        self.times.push(time);
        if self.buf.len() >= FILE_BUFFER {
            self.flush()
        } else {
            Ok(())
        }
    }

    /// Writes the buffer. On an error (disk full, file size limit) the rows that reached
    /// the file whole are counted and anything after them is truncated away.
    fn flush(&mut self) -> io::Result<()> {
        if self.buf.is_empty() {
            return Ok(());
        }
        let result = self.file.write_all(&self.buf);
        let complete = match &result {
            Ok(()) => self.ends.len(),
            Err(_) => {
                let on_disk = self.file.metadata().map_or(self.durable, |m| m.len());
                let written = on_disk.saturating_sub(self.durable) as usize;
                let complete = self.ends.partition_point(|&end| end <= written);
                let keep =
                    self.durable + complete.checked_sub(1).map_or(0, |i| self.ends[i]) as u64;
                if on_disk != keep && self.file.set_len(keep).is_err() {
                    self.shared.torn.store(true, Ordering::Release);
                }
                complete
            }
        };
        if complete > 0 {
            self.durable += self.ends[complete - 1] as u64;
            self.shared
                .last_time
                .store(self.times[complete - 1].to_bits(), Ordering::Release);
            self.shared
                .rows
                .fetch_add(complete as u64, Ordering::AcqRel);
        }
        self.buf.clear();
        self.ends.clear();
        self.times.clear();
        result
    }
}

/// Writes rows to a CSV file on a background thread, as they come.
///
/// The hot loop copies each row into a preallocated chunk; full chunks go to the thread,
/// which formats them, writes them, and hands the emptied buffer back for reuse, so the
/// steady state allocates nothing. The hand-off is a mutex and two condition variables:
/// the writer thread sleeps until a chunk (or the end, or a crash drain) arrives, and the
/// master side waits only if the writer is [`CHUNKS_IN_FLIGHT`] chunks behind; nothing
/// wakes up on a timer. [`RowSink::finish`] (also after a failed run) hands over
/// the last partial chunk, flushes the file and reports any write error.
///
/// Honest partial results: [`CsvWriter::summary`] counts the rows that are in the file
/// whole. A write that fails part-way (disk full, `RLIMIT_FSIZE`) has its incomplete last
/// row truncated away (or reported, if truncating fails). When the thread feeding the rows
/// crashes inside an FMU and [`os::install_crash_handler`] is on, the writer's thread
/// writes out every complete row handed over, the partial chunk included, before the
/// process ends.
pub struct CsvWriter {
    path: PathBuf,
    width: usize,
    chunk: Arc<ChunkBuf>,
    rows_in_chunk: usize,
    shared: Arc<Shared>,
    /// The last chunk has been handed over ([`RowSink::finish`]).
    closed: bool,
    thread: Option<JoinHandle<io::Result<()>>>,
}

impl std::fmt::Debug for CsvWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvWriter")
            .field("path", &self.path)
            .field("width", &self.width)
            .finish_non_exhaustive()
    }
}

/// The writer thread's formatting: the row layout and its scratch buffers.
struct Formatter {
    width: usize,
    is_text: Vec<bool>,
    n_text: usize,
    row: Vec<f64>,
    text: String,
}

impl Formatter {
    /// Formats and writes the first `rows` rows of `chunk`.
    fn write_chunk(&mut self, out: &mut FileOut, chunk: &ChunkBuf, rows: usize) -> io::Result<()> {
        let width = self.width;
        let strings = chunk.text.lock().unwrap_or_else(|p| p.into_inner());
        for k in 0..rows {
            self.row.clear();
            self.row.extend(
                chunk.values[k * width..(k + 1) * width]
                    .iter()
                    .map(|v| f64::from_bits(v.load(Ordering::Relaxed))),
            );
            self.text.clear();
            let s = strings
                .get(k * self.n_text..(k + 1) * self.n_text)
                .unwrap_or(&[]);
            format_row(
                self.row[0],
                &self.row[1..],
                &self.is_text,
                s,
                &mut self.text,
            );
            out.push_row(&self.text, self.row[0])?;
        }
        Ok(())
    }
}

impl CsvWriter {
    /// Creates (truncates) the file and writes the header `time,<names>`.
    pub fn create(path: impl AsRef<Path>, names: &[String]) -> Result<CsvWriter, Error> {
        CsvWriter::create_with_strings(path, names, &[])
    }

    /// As [`CsvWriter::create`], for rows whose columns `string_columns` (indices into
    /// `names`) are String variables, delivered by [`RowSink::row_with_strings`] and
    /// written RFC 4180-quoted.
    pub fn create_with_strings(
        path: impl AsRef<Path>,
        names: &[String],
        string_columns: &[usize],
    ) -> Result<CsvWriter, Error> {
        let path = path.as_ref().to_path_buf();
        let mut file = File::create(&path).map_err(|source| Error::Io {
            action: "create",
            path: path.clone(),
            source,
        })?;
        let head = header(names);
        file.write_all(head.as_bytes())
            .map_err(|source| Error::Io {
                action: "write",
                path: path.clone(),
                source,
            })?;
        let width = names.len() + 1;
        let is_text: Vec<bool> = (0..names.len())
            .map(|j| string_columns.contains(&j))
            .collect();
        let n_text = is_text.iter().filter(|&&t| t).count();
        let chunk = ChunkBuf::new(width);
        let shared = Arc::new(Shared {
            queue: Mutex::new(Queue::default()),
            wake_writer: Condvar::new(),
            wake_master: Condvar::new(),
            path: path.clone(),
            current: Mutex::new(Some(Arc::clone(&chunk))),
            current_rows: AtomicUsize::new(0),
            owner: AtomicUsize::new(os::thread_tag()),
            rows: AtomicU64::new(0),
            last_time: AtomicU64::new(0),
            torn: AtomicBool::new(false),
            master_cpu: AtomicUsize::new(usize::MAX),
        });
        let mut out = FileOut {
            file,
            buf: Vec::with_capacity(FILE_BUFFER + width * 32),
            ends: Vec::new(),
            times: Vec::new(),
            durable: head.len() as u64,
            shared: Arc::clone(&shared),
        };
        let alive = AliveGuard(Arc::clone(&shared));
        // Beside the master, not in its place at every chunk.
        let thread = os::spawn_beside(
            std::thread::Builder::new().name("cosim-csv".to_owned()),
            move || -> io::Result<()> {
                let _alive = alive;
                let shared = Arc::clone(&out.shared);
                let mut fmt = Formatter {
                    width,
                    is_text,
                    n_text,
                    row: Vec::with_capacity(width),
                    text: String::with_capacity(width * 24 + 1),
                };
                loop {
                    let mut q = shared.queue();
                    while q.chunks.is_empty() && !q.closed && !q.drain_requested {
                        q.writer_waits = true;
                        q = shared
                            .wake_writer
                            .wait(q)
                            .unwrap_or_else(|p| p.into_inner());
                        q.writer_waits = false;
                    }
                    if q.drain_requested {
                        // The thread feeding us crashed inside an FMU: write out everything
                        // it handed over (the chunks queued, then the one it was filling),
                        // then stop for good (the process is ending).
                        let queued: Vec<_> = q.chunks.drain(..).collect();
                        drop(q);
                        let mut result = Ok(());
                        for (chunk, rows) in queued {
                            result = result.and_then(|()| fmt.write_chunk(&mut out, &chunk, rows));
                        }
                        let current = shared
                            .current
                            .lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .clone();
                        let rows = shared.current_rows.load(Ordering::Acquire);
                        if let Some(chunk) = current {
                            result = result.and_then(|()| fmt.write_chunk(&mut out, &chunk, rows));
                        }
                        let _ = result.and_then(|()| out.flush());
                        shared.queue().drained = true;
                        shared.wake_master.notify_all();
                        loop {
                            std::thread::park();
                        }
                    }
                    let Some((chunk, rows)) = q.chunks.pop_front() else {
                        // Closed, and nothing left.
                        break;
                    };
                    drop(q);
                    // Woken on the master's CPU (the scheduler keeps a woken thread where
                    // it last ran, or puts it with its waker: the master moved, or this
                    // thread did), this thread would run in the master's place at every
                    // chunk: it moves to another CPU once, and is woken there from then on.
                    let master = shared.master_cpu.load(Ordering::Relaxed);
                    if os::current_cpu() == Some(master) {
                        os::move_off_cpu(master);
                    }
                    fmt.write_chunk(&mut out, &chunk, rows)?;
                    chunk.text.lock().unwrap_or_else(|p| p.into_inner()).clear();
                    let mut q = shared.queue();
                    q.free.push(chunk);
                    if q.master_waits {
                        shared.wake_master.notify_all();
                    }
                }
                out.flush()
            },
        )
        .map_err(|source| Error::Io {
            action: "start the writer thread for",
            path: path.clone(),
            source,
        })?;
        let drain: Arc<dyn os::CrashDrain> = shared.clone();
        os::register_drain(Arc::downgrade(&drain));
        Ok(CsvWriter {
            path,
            width,
            chunk,
            rows_in_chunk: 0,
            shared,
            closed: false,
            thread: Some(thread),
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The complete rows in the file so far (all rows handed over, after
    /// [`RowSink::finish`] succeeded; fewer after a write error).
    pub fn rows_written(&self) -> u64 {
        self.shared.rows.load(Ordering::Acquire)
    }

    /// What the file holds, for a message: `the N rows up to t = T are in PATH`, or
    /// `PATH holds only the header`, with a note if its last line is incomplete.
    pub fn summary(&self) -> String {
        self.shared.summary()
    }

    /// Hands the full chunk to the writer thread and takes an empty one: an emptied chunk
    /// back from the writer, else a new one (so a file has at most [`CHUNKS_IN_FLIGHT`] + 2).
    fn send_chunk(&mut self) -> io::Result<()> {
        let rows = std::mem::take(&mut self.rows_in_chunk);
        let mut q = self.shared.queue();
        while q.chunks.len() >= CHUNKS_IN_FLIGHT && !q.drained {
            q.master_waits = true;
            q = self
                .shared
                .wake_master
                .wait(q)
                .unwrap_or_else(|p| p.into_inner());
            q.master_waits = false;
        }
        if q.drained {
            // The thread has stopped: it hit a write error; finish() reports it.
            drop(q);
            self.finish()?;
            return Err(io::Error::other(format!(
                "the writer of {} stopped",
                self.path.display()
            )));
        }
        if let Some(cpu) = os::current_cpu() {
            self.shared.master_cpu.store(cpu, Ordering::Relaxed);
        }
        let next = q.free.pop();
        let next = next.unwrap_or_else(|| ChunkBuf::new(self.width));
        let full = std::mem::replace(&mut self.chunk, next);
        q.chunks.push_back((full, rows));
        let wake = q.writer_waits;
        drop(q);
        if wake {
            self.shared.wake_writer.notify_one();
        }
        *self
            .shared
            .current
            .lock()
            .unwrap_or_else(|p| p.into_inner()) = Some(Arc::clone(&self.chunk));
        self.shared.current_rows.store(0, Ordering::Release);
        Ok(())
    }
}

impl RowSink for CsvWriter {
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        self.row_with_strings(values, &[])
    }

    #[inline]
    fn row_with_strings(&mut self, values: &[f64], strings: &[String]) -> io::Result<()> {
        if values.len() != self.width {
            return Err(io::Error::other(format!(
                "a row of {} values for {} columns",
                values.len(),
                self.width
            )));
        }
        if self.closed {
            return Err(io::Error::other(format!(
                "the writer of {} is finished",
                self.path.display()
            )));
        }
        let start = self.rows_in_chunk * self.width;
        for (slot, v) in self.chunk.values[start..start + self.width]
            .iter()
            .zip(values)
        {
            slot.store(v.to_bits(), Ordering::Relaxed);
        }
        if !strings.is_empty() {
            self.chunk
                .text
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .extend_from_slice(strings);
        }
        self.rows_in_chunk += 1;
        self.shared.owner.store(os::thread_tag(), Ordering::Relaxed);
        self.shared
            .current_rows
            .store(self.rows_in_chunk, Ordering::Release);
        if self.rows_in_chunk == CHUNK_ROWS {
            self.send_chunk()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        if !self.closed {
            self.closed = true;
            let mut q = self.shared.queue();
            if self.rows_in_chunk > 0 {
                let rows = std::mem::take(&mut self.rows_in_chunk);
                q.chunks.push_back((Arc::clone(&self.chunk), rows));
            }
            q.closed = true;
            drop(q);
            self.shared.wake_writer.notify_one();
        }
        match self.thread.take() {
            Some(handle) => match handle.join() {
                Ok(result) => result,
                Err(_) => Err(io::Error::other("the CSV writer thread panicked")),
            },
            None => Ok(()),
        }
    }
}

impl Drop for CsvWriter {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_bit_for_bit() {
        let values = [
            0.0,
            -0.0,
            1.0,
            0.1 + 0.2,
            1e-3,
            20.0,
            std::f64::consts::PI,
            1e-300,
            -2.5e-7,
            1.7976931348623157e308,
            5e-324,
            123456789012345680.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for &x in &values {
            let mut s = String::new();
            format_f64(x, &mut s);
            let back: f64 = s.parse().expect("parses");
            assert_eq!(back.to_bits(), x.to_bits(), "{x} printed as {s}");
        }
        let mut s = String::new();
        format_f64(f64::NAN, &mut s);
        assert!(s.parse::<f64>().expect("NaN parses").is_nan());
        let mut s = String::new();
        format_f64(0.001, &mut s);
        assert_eq!(s, "0.001");
    }

    #[test]
    fn csv_writer_and_reader_agree() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("r.csv");
        let names = vec!["a.x".to_owned(), "b.y[1]".to_owned()];
        let mut w = CsvWriter::create(&path, &names).expect("create");
        let n = CHUNK_ROWS * 3 + 7;
        for k in 0..n {
            let t = k as f64 * 1e-3;
            w.row(&[t, (t * 7.0).sin(), -1.0 / (1.0 + t)]).expect("row");
        }
        w.finish().expect("finish");
        let r = Results::read_csv(&path).expect("read");
        assert_eq!(r.names(), &names[..]);
        assert_eq!(r.len(), n);
        for k in 0..n {
            let t = k as f64 * 1e-3;
            assert_eq!(r.time()[k].to_bits(), t.to_bits());
            let row = r.row(k).expect("row");
            assert_eq!(row[0].to_bits(), (t * 7.0).sin().to_bits());
            assert_eq!(row[1].to_bits(), (-1.0 / (1.0 + t)).to_bits());
        }
        assert_eq!(r.column("b.y[1]").expect("column").len(), n);
        assert!(r.column("nope").is_none());
    }

    #[test]
    fn names_with_commas_are_quoted_and_read_back() {
        let names = vec![
            "a.x[1,2]".to_owned(),
            "b.y".to_owned(),
            "c.\"q\"".to_owned(),
        ];
        let line = header(&names);
        assert_eq!(line, "time,\"a.x[1,2]\",b.y,\"c.\"\"q\"\"\"\n");
        let (_, fields) = Records::new(&line).next().unwrap().unwrap();
        let mut back: Vec<String> = fields.into_iter().map(Field::into_text).collect();
        assert_eq!(back.remove(0), "time");
        assert_eq!(back, names);
        assert!(Records::new("time,\"open").next().unwrap().is_err());
        assert!(Records::new("time,\"a\"b\n").next().unwrap().is_err());
    }

    #[test]
    fn bad_csv_names_line_and_column() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("bad.csv");
        std::fs::write(&path, "time,a\n0,1\n0.1,x\n").expect("write");
        let e = Results::read_csv(&path).expect_err("bad number");
        let text = e.to_string();
        assert!(text.contains("bad.csv:3") && text.contains("`a`"), "{text}");
        std::fs::write(&path, "t,a\n").expect("write");
        assert!(Results::read_csv(&path).is_err());
        std::fs::write(&path, "time,a,b\n0,1\n").expect("write");
        let text = Results::read_csv(&path).expect_err("short row").to_string();
        assert!(text.contains(":2"), "{text}");
    }

    #[test]
    fn string_columns_round_trip_rfc4180() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("s.csv");
        let names = vec!["a.x".to_owned(), "a.note".to_owned(), "a.n".to_owned()];
        let texts = [
            "plain",
            "with, comma",
            "say \"hi\"",
            "two\nlines\r\nand more",
            "",
            "1.5",
        ];
        let mut w = CsvWriter::create_with_strings(&path, &names, &[1]).expect("create");
        let n = CHUNK_ROWS + 3;
        for k in 0..n {
            let t = k as f64 * 0.5;
            let s = texts[k % texts.len()].to_owned();
            w.row_with_strings(&[t, t * 2.0, f64::NAN, k as f64], &[s])
                .expect("row");
        }
        w.finish().expect("finish");
        let r = Results::read_csv(&path).expect("read");
        assert_eq!(r.names(), &names[..]);
        assert_eq!(r.len(), n);
        assert!(r.is_string_column(1) && !r.is_string_column(0) && !r.is_string_column(2));
        let back = r.strings("a.note").expect("a String column");
        for (k, s) in back.iter().enumerate() {
            assert_eq!(*s, texts[k % texts.len()], "row {k}");
        }
        assert_eq!(r.column("a.n").unwrap()[7], 7.0);
        assert!(r.strings("a.x").is_none());
        // Results writes the same file.
        let again = dir.path().join("t.csv");
        r.write_csv(&again).expect("write");
        assert_eq!(
            std::fs::read(&path).expect("read"),
            std::fs::read(&again).expect("read")
        );
        // A number column must not hold text.
        std::fs::write(&path, "time,a\n0,1\n1,\"x\"\n").expect("write");
        assert!(Results::read_csv(&path).is_err());
    }
}
