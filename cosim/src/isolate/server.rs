//! The worker's side: load the library, instantiate, run batches of calls.

use std::ffi::OsStr;
use std::io::{self, BufReader, Write};
use std::os::fd::AsFd;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::sync::{Arc, Mutex};

use super::Slave;
use super::wire::{self, Malformed, Reader, op};
use crate::component::Interface;
use crate::fmi2::{CallTrace, FmiError, FmiErrorKind, LogRecord, LogSink, Status, StatusKind};
use crate::fmu::Fmu;

/// Why serving stopped early.
enum Stop {
    Io(io::Error),
    Malformed(Malformed),
}

impl From<io::Error> for Stop {
    fn from(e: io::Error) -> Self {
        Stop::Io(e)
    }
}

impl From<Malformed> for Stop {
    fn from(e: Malformed) -> Self {
        Stop::Malformed(e)
    }
}

/// The writing end, shared with the log sink and the call trace (an FMU may log from its
/// own threads).
type Out = Arc<Mutex<UnixStream>>;

fn send(out: &Out, frame: &[u8]) -> io::Result<()> {
    let mut stream = out.lock().unwrap_or_else(|p| p.into_inner());
    stream.write_all(frame)
}

pub(super) fn serve() -> i32 {
    let stream = match io::stdin().as_fd().try_clone_to_owned() {
        Ok(fd) => UnixStream::from(fd),
        Err(e) => {
            eprintln!("cosim worker: cannot use standard input: {e}");
            return 1;
        }
    };
    match run(stream) {
        Ok(()) => 0,
        Err(Stop::Io(e)) => {
            eprintln!("cosim worker: the connection to the master broke: {e}");
            1
        }
        Err(Stop::Malformed(e)) => {
            eprintln!("cosim worker: {e}");
            1
        }
    }
}

fn run(stream: UnixStream) -> Result<(), Stop> {
    let out: Out = Arc::new(Mutex::new(stream.try_clone()?));
    let mut input = BufReader::new(stream);
    let mut body = Vec::new();
    let mut reply = Vec::new();
    if !wire::read_frame(&mut input, &mut body)? {
        return Ok(());
    }
    let mut r = Reader::new(&body);
    if r.u8()? != wire::INSTANTIATE {
        return Err(Malformed("the first message is not an instantiation").into());
    }
    let dir = Path::new(OsStr::from_bytes(r.bytes()?)).to_path_buf();
    let interface = match r.u8()? {
        0 => Interface::CoSimulation,
        1 => Interface::ModelExchange,
        _ => return Err(Malformed("an unknown interface").into()),
    };
    let name = r.str()?.to_owned();
    let logging_on = r.bool()?;
    let tracing = r.bool()?;
    let mut structural = Vec::new();
    for _ in 0..r.u32()? {
        let name = r.str()?.to_owned();
        structural.push((name, r.u64()?));
    }
    // The FMU as the master opened it: its binary loaded by the capability flags (so a
    // binary without the optional functions runs here too), the instance the master's
    // own would be, in this process. The master extracted the folder and keeps it.
    let trace = tracing.then(|| call_trace(&out));
    let made = Fmu::from_unpacked_dir(&dir).and_then(|mut fmu| {
        if !structural.is_empty() {
            fmu.set_structural(&structural)
                .map_err(|message| crate::Error::Setting {
                    origin: format!("instance `{name}`"),
                    message,
                })?;
        }
        let slave = Slave::instantiate_as(
            &fmu,
            interface,
            &name,
            logging_on,
            log_sink(&out),
            trace,
            None,
        )?;
        Ok((fmu, slave))
    });
    // `_fmu` lives as long as the instance: the binaries stay loaded until it is freed.
    let (_fmu, mut instance) = match made {
        Ok(made) => made,
        Err(e) => {
            wire::begin(&mut reply, wire::NOT_INSTANTIATED);
            match e {
                crate::Error::Instantiate { message, .. } => {
                    wire::put_u8(&mut reply, 1);
                    wire::put_str(&mut reply, message.as_deref().unwrap_or(""));
                }
                other => {
                    wire::put_u8(&mut reply, 0);
                    wire::put_str(&mut reply, &other.to_string());
                }
            }
            wire::end(&mut reply);
            send(&out, &reply)?;
            return Ok(());
        }
    };
    wire::begin(&mut reply, wire::INSTANTIATED);
    wire::end(&mut reply);
    send(&out, &reply)?;
    let mut scratch = Scratch::default();
    while wire::read_frame(&mut input, &mut body)? {
        let mut r = Reader::new(&body);
        if r.u8()? != wire::BATCH {
            return Err(Malformed("a message that is not a batch of calls").into());
        }
        batch(&mut instance, &mut r, &mut reply, &mut scratch, &out)?;
        wire::end(&mut reply);
        send(&out, &reply)?;
    }
    // The master closed the connection: the instance is freed as it drops.
    Ok(())
}

/// Reused buffers for the calls' arguments and values.
#[derive(Default)]
struct Scratch {
    vrs: Vec<u32>,
    reals: Vec<f64>,
    integers: Vec<i32>,
    booleans: Vec<bool>,
    strings: Vec<String>,
    /// The value references of a [`op::PREFETCH`].
    prefetch_reals: Vec<u32>,
    prefetch_integers: Vec<u32>,
    prefetch_booleans: Vec<u32>,
}

fn status_kind(raw: u8) -> Result<StatusKind, Malformed> {
    Ok(match raw {
        0 => StatusKind::DoStepStatus,
        1 => StatusKind::PendingStatus,
        2 => StatusKind::LastSuccessfulTime,
        3 => StatusKind::Terminated,
        _ => return Err(Malformed("an unknown fmi2StatusKind")),
    })
}

/// Runs the calls of one batch; leaves the reply (without its length) in `reply`: the
/// last call's status and values, or the first failure. A batch that ends with
/// [`op::PREFETCH`] sends that reply on `out` first and leaves the `PREFETCHED` frame.
fn batch(
    inst: &mut Slave,
    r: &mut Reader<'_>,
    reply: &mut Vec<u8>,
    s: &mut Scratch,
    out: &Out,
) -> Result<(), Stop> {
    let n = r.u32()?;
    wire::begin(reply, wire::DONE);
    wire::put_u8(reply, Status::Ok.as_raw() as u8);
    for i in 0..n {
        let code = r.u8()?;
        if code == op::PREFETCH {
            if i + 1 != n {
                return Err(Malformed("a prefetch that is not the last call of a batch").into());
            }
            r.values_into(&mut s.prefetch_reals)?;
            r.values_into(&mut s.prefetch_integers)?;
            r.values_into(&mut s.prefetch_booleans)?;
            if !r.is_empty() {
                return Err(Malformed("bytes after the last call of a batch").into());
            }
            // The outcome of the calls before goes now, so that a crash in the gets below
            // is not taken for a crash in them.
            let before = reply[5];
            wire::end(reply);
            send(out, reply)?;
            prefetch(inst, before, reply, s);
            return Ok(());
        }
        wire::begin(reply, wire::DONE);
        wire::put_u8(reply, 0);
        let outcome = match code {
            op::SETUP_EXPERIMENT => {
                let (defined, tolerance) = (r.bool()?, r.f64()?);
                let start = r.f64()?;
                let (stop_defined, stop) = (r.bool()?, r.f64()?);
                let (tolerance, stop) =
                    (defined.then_some(tolerance), stop_defined.then_some(stop));
                inst.setup_experiment(tolerance, start, stop)
            }
            op::ENTER_INITIALIZATION_MODE => inst.enter_initialization_mode(),
            op::EXIT_INITIALIZATION_MODE => inst.exit_initialization_mode(),
            op::TERMINATE => inst.terminate(),
            op::RESET => inst.reset(),
            op::CANCEL_STEP => inst.cancel_step(),
            op::DO_STEP => {
                let (t, h, no_prior) = (r.f64()?, r.f64()?, r.bool()?);
                inst.do_step(t, h, no_prior)
            }
            op::SET_REAL => {
                r.values_into(&mut s.vrs)?;
                r.values_into(&mut s.reals)?;
                inst.set_real(&s.vrs, &s.reals)
            }
            op::SET_INTEGER => {
                r.values_into(&mut s.vrs)?;
                r.values_into(&mut s.integers)?;
                inst.set_integer(&s.vrs, &s.integers)
            }
            op::SET_BOOLEAN => {
                r.values_into(&mut s.vrs)?;
                r.values_into(&mut s.booleans)?;
                inst.set_boolean(&s.vrs, &s.booleans)
            }
            op::SET_STRING => {
                r.values_into(&mut s.vrs)?;
                r.strs_into(&mut s.strings)?;
                inst.set_string(&s.vrs, &s.strings)
            }
            op::GET_REAL => {
                r.values_into(&mut s.vrs)?;
                s.reals.clear();
                s.reals.resize(s.vrs.len(), 0.0);
                let st = inst.get_real(&s.vrs, &mut s.reals);
                wire::put_f64s(reply, &s.reals);
                st
            }
            op::GET_INTEGER => {
                r.values_into(&mut s.vrs)?;
                s.integers.clear();
                s.integers.resize(s.vrs.len(), 0);
                let st = inst.get_integer(&s.vrs, &mut s.integers);
                wire::put_i32s(reply, &s.integers);
                st
            }
            op::GET_BOOLEAN => {
                r.values_into(&mut s.vrs)?;
                s.booleans.clear();
                s.booleans.resize(s.vrs.len(), false);
                let st = inst.get_boolean(&s.vrs, &mut s.booleans);
                wire::put_bools(reply, &s.booleans);
                st
            }
            op::GET_STRING => {
                r.values_into(&mut s.vrs)?;
                inst.get_string(&s.vrs).map(|values| {
                    wire::put_strs(reply, &values);
                    Status::Ok
                })
            }
            op::GET_BOOLEAN_STATUS => {
                let kind = status_kind(r.u8()?)?;
                inst.get_boolean_status(kind).map(|b| {
                    wire::put_u8(reply, u8::from(b));
                    Status::Ok
                })
            }
            op::GET_REAL_STATUS => {
                let kind = status_kind(r.u8()?)?;
                inst.get_real_status(kind).map(|x| {
                    wire::put_f64(reply, x);
                    Status::Ok
                })
            }
            _ => return Err(Malformed("an unknown call").into()),
        };
        match outcome {
            Ok(status) => reply[5] = status.as_raw() as u8,
            Err(e) => {
                failure(reply, &e);
                return Ok(());
            }
        }
    }
    if !r.is_empty() {
        return Err(Malformed("bytes after the last call of a batch").into());
    }
    Ok(())
}

/// The `PREFETCHED` frame (without its length) in `reply`: the values of the prefetch's
/// value references, read only when the call before returned fmi2OK or fmi2Warning (raw
/// status `before`; after fmi2Pending, say, the FMU may not be read).
fn prefetch(inst: &mut Slave, before: u8, reply: &mut Vec<u8>, s: &mut Scratch) {
    wire::begin(reply, wire::PREFETCHED);
    let readable = [Status::Ok, Status::Warning]
        .iter()
        .any(|st| st.as_raw() as u8 == before);
    if !readable {
        wire::put_u8(reply, 0);
        return;
    }
    s.reals.clear();
    s.reals.resize(s.prefetch_reals.len(), 0.0);
    s.integers.clear();
    s.integers.resize(s.prefetch_integers.len(), 0);
    s.booleans.clear();
    s.booleans.resize(s.prefetch_booleans.len(), false);
    let mut worst = Status::Ok;
    let mut read = |outcome: Result<Status, FmiError>| match outcome {
        Ok(st) => {
            if st == Status::Warning {
                worst = Status::Warning;
            }
            true
        }
        Err(_) => false,
    };
    // An empty list is not asked for: the gets are exactly those the master would make.
    let ok = (s.prefetch_reals.is_empty() || read(inst.get_real(&s.prefetch_reals, &mut s.reals)))
        && (s.prefetch_integers.is_empty()
            || read(inst.get_integer(&s.prefetch_integers, &mut s.integers)))
        && (s.prefetch_booleans.is_empty()
            || read(inst.get_boolean(&s.prefetch_booleans, &mut s.booleans)));
    if !ok {
        wire::put_u8(reply, 2);
        return;
    }
    wire::put_u8(reply, 1);
    wire::put_u8(reply, worst.as_raw() as u8);
    wire::put_f64s(reply, &s.reals);
    wire::put_i32s(reply, &s.integers);
    wire::put_bools(reply, &s.booleans);
}

/// The reply for a failed call: its function and the error's kind.
fn failure(reply: &mut Vec<u8>, e: &FmiError) {
    wire::begin(reply, wire::FAILED);
    wire::put_str(reply, e.function);
    match &e.kind {
        FmiErrorKind::Status { status, message } => {
            wire::put_u8(reply, 1);
            wire::put_u8(reply, status.as_raw() as u8);
            wire::put_u8(reply, u8::from(message.is_some()));
            wire::put_str(reply, message.as_deref().unwrap_or(""));
        }
        FmiErrorKind::UnknownStatus(raw) => {
            wire::put_u8(reply, 2);
            wire::put_i32(reply, *raw);
        }
        FmiErrorKind::AfterFatal => wire::put_u8(reply, 3),
        FmiErrorKind::LengthMismatch { expected, actual } => {
            wire::put_u8(reply, 4);
            wire::put_u64(reply, *expected as u64);
            wire::put_u64(reply, *actual as u64);
        }
        FmiErrorKind::InteriorNul { index } => {
            wire::put_u8(reply, 5);
            wire::put_u64(reply, *index as u64);
        }
        FmiErrorKind::NullPointer => wire::put_u8(reply, 6),
        FmiErrorKind::ForeignState => wire::put_u8(reply, 7),
        other => {
            // Any other kind travels as its text.
            let text = FmiError {
                instance: e.instance.clone(),
                function: e.function,
                kind: other.clone(),
            }
            .to_string();
            wire::put_u8(reply, 8);
            wire::put_str(reply, &text);
        }
    }
}

/// Sends each log message to the master at once.
fn log_sink(out: &Out) -> LogSink {
    let out = Arc::clone(out);
    Arc::new(move |record: &LogRecord<'_>| {
        let mut frame = Vec::new();
        wire::begin(&mut frame, wire::LOG);
        wire::put_str(&mut frame, record.instance_name);
        wire::put_u8(&mut frame, record.status.as_raw() as u8);
        wire::put_str(&mut frame, record.category);
        wire::put_str(&mut frame, record.message);
        wire::end(&mut frame);
        // A master that is gone is seen at the next read.
        let _ = send(&out, &frame);
    })
}

/// Sends each call-trace line to the master at once.
fn call_trace(out: &Out) -> CallTrace {
    let out = Arc::clone(out);
    Arc::new(move |line: &str| {
        let mut frame = Vec::new();
        wire::begin(&mut frame, wire::TRACE);
        wire::put_str(&mut frame, line);
        wire::end(&mut frame);
        let _ = send(&out, &frame);
    })
}
