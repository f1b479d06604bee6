//! The master's side: an FMU instance in a worker process, driven with [`Instance`]'s
//! calls.
//!
//! [`Instance`]: crate::fmi2::Instance

use std::io::{self, BufReader, Write};
use std::net::Shutdown;
use std::os::fd::OwnedFd;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::net::UnixStream;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::Duration;

use super::WorkerCommand;
use super::wire::{self, Malformed, Reader, Scalar, op};
use crate::component::Interface;
use crate::error::Error;
use crate::fmi2::{
    CallTrace, FmiError, FmiErrorKind, LogRecord, LogSink, SYMBOLS, Status, StatusKind,
};
use crate::fmu::Fmu;

/// One FMU instance in a worker process ([`super::worker_main`]). Made by
/// [`super::Slave::instantiate`]; dropping it closes the connection, so the worker frees
/// the instance and exits, and reaps the process.
pub struct WorkerInstance {
    name: String,
    /// The interface the worker instantiated (its Model Exchange is not prefetched from).
    interface: Interface,
    child: Child,
    writer: UnixStream,
    reader: BufReader<UnixStream>,
    /// The batch being built: deferred calls, then the call that waits for the reply.
    send: Vec<u8>,
    /// Calls in `send`.
    pending: u32,
    /// The function of the first deferred call in `send`, if any.
    deferred: Option<&'static str>,
    recv: Vec<u8>,
    log_sink: LogSink,
    trace: Option<CallTrace>,
    /// How the worker ended, once it has.
    dead: Option<String>,
    /// The values the master reads after each step, fetched with it
    /// ([`WorkerInstance::set_prefetch`]).
    prefetch: Option<Box<Prefetch>>,
    /// The batch in `send` ends with [`op::PREFETCH`]: a `PREFETCHED` frame follows its
    /// reply.
    prefetching: bool,
    /// The `PREFETCHED` frame after the last reply is still to be read: it is read by the
    /// next call ([`WorkerInstance::settle`]), by when it has usually arrived, so that the
    /// master does not wait for the worker's gets right after the reply.
    unread_prefetch: bool,
    /// The last fmi2DoStep returned fmi2OK or fmi2Warning, and no call but sets and gets
    /// came since: a get that the cache cannot serve fetches the whole prefetch list.
    stepping: bool,
    /// A batch sent by [`WorkerInstance::start_do_step`] or
    /// [`WorkerInstance::start_flush`] whose reply is still to be read: its function and
    /// the deferred call sent with it, or the failure of sending it.
    in_flight: Option<Result<(&'static str, Option<&'static str>), FmiError>>,
    /// Batches sent.
    round_trips: u64,
}

/// The values of the value references that the master reads after each step (its
/// exchange's outputs and its recorded columns), read by the worker at the end of a batch
/// ([`op::PREFETCH`]) and served from here while nothing else has been sent to the worker.
#[derive(Debug)]
struct Prefetch {
    /// Sorted, without duplicates.
    real_vrs: Vec<u32>,
    integer_vrs: Vec<u32>,
    boolean_vrs: Vec<u32>,
    /// The encoded `op::PREFETCH` call.
    call: Vec<u8>,
    reals: Vec<f64>,
    integers: Vec<i32>,
    booleans: Vec<bool>,
    /// The worst status of the worker's gets.
    status: Status,
    /// The values are what the FMU returns now: they were read at the end of the last
    /// batch, and no call has been sent (or deferred) since.
    valid: bool,
    /// A get of the list failed (the FMU logged why): no more prefetching until
    /// fmi2Reset, so the master's own gets meet the failure.
    failed: bool,
}

/// Fills `out` with the values of `vrs` from `keys` (sorted) and `values`; false if one is
/// missing.
fn lookup<T: Copy>(keys: &[u32], values: &[T], vrs: &[u32], out: &mut [T]) -> bool {
    for (o, vr) in out.iter_mut().zip(vrs) {
        match keys.binary_search(vr).ok().and_then(|i| values.get(i)) {
            Some(&v) => *o = v,
            None => return false,
        }
    }
    true
}

impl std::fmt::Debug for WorkerInstance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WorkerInstance")
            .field("name", &self.name)
            .field("pid", &self.child.id())
            .field("dead", &self.dead)
            .finish_non_exhaustive()
    }
}

/// How long a worker whose connection closed may take to exit before it is killed.
const EXIT_GRACE: Duration = Duration::from_secs(5);

impl WorkerInstance {
    /// Starts `command`, has it open `fmu` from the folder it is unpacked in and
    /// instantiate it as `name` for `interface` (FMI 2.0 or 3.0; a Model Exchange one
    /// behind the worker's own [`crate::me::MeStepper`]).
    pub(super) fn spawn(
        command: &WorkerCommand,
        fmu: &Fmu,
        interface: Interface,
        name: &str,
        logging_on: bool,
        log_sink: LogSink,
        trace: Option<CallTrace>,
    ) -> Result<WorkerInstance, Error> {
        if !fmu.offers(interface) {
            return Err(Error::InterfaceNotOffered {
                file: fmu.source().join("modelDescription.xml"),
                instance: Some(name.to_owned()),
                interface,
            });
        }
        let library = fmu.library_path();
        let fail = |message: String| Error::Instantiate {
            library: library.to_path_buf(),
            instance: name.to_owned(),
            message: Some(message),
        };
        let (ours, theirs) = UnixStream::pair()
            .map_err(|e| fail(format!("cannot make a socket for its worker process: {e}")))?;
        let child = {
            let mut cmd = Command::new(&command.program);
            cmd.args(&command.args)
                .stdin(Stdio::from(OwnedFd::from(theirs)))
                // The FMU's printf goes to our stderr, never into the protocol.
                .stdout(Stdio::from(io::stderr()))
                // Ctrl-C at the terminal goes to the master, which ends its workers.
                .process_group(0);
            cmd.spawn().map_err(|e| {
                fail(format!(
                    "cannot start its worker process {}: {e}",
                    command.program.display()
                ))
            })?
            // `cmd` drops here, closing our copy of the worker's end: its exit is then
            // the end of our stream.
        };
        let reader = ours
            .try_clone()
            .map_err(|e| fail(format!("cannot use the worker's socket: {e}")))?;
        let mut w = WorkerInstance {
            name: name.to_owned(),
            interface,
            child,
            writer: ours,
            reader: BufReader::new(reader),
            send: Vec::with_capacity(256),
            pending: 0,
            deferred: None,
            recv: Vec::with_capacity(256),
            log_sink,
            trace,
            dead: None,
            prefetch: None,
            prefetching: false,
            unread_prefetch: false,
            stepping: false,
            in_flight: None,
            round_trips: 0,
        };
        wire::begin(&mut w.send, wire::INSTANTIATE);
        wire::put_bytes(&mut w.send, fmu.unpacked_dir().as_os_str().as_bytes());
        wire::put_u8(
            &mut w.send,
            match interface {
                Interface::CoSimulation => 0,
                Interface::ModelExchange => 1,
            },
        );
        wire::put_str(&mut w.send, name);
        wire::put_u8(&mut w.send, u8::from(logging_on));
        wire::put_u8(&mut w.send, u8::from(w.trace.is_some()));
        // The structural parameters the FMU's scalars were sized by: the worker sizes its
        // copy the same way (Fmu::set_structural).
        let structural = fmu.structural_values();
        wire::put_u32(&mut w.send, structural.len() as u32);
        for (name, value) in &structural {
            wire::put_str(&mut w.send, name);
            wire::put_u64(&mut w.send, *value);
        }
        wire::end(&mut w.send);
        if w.writer.write_all(&w.send).is_err() {
            return Err(fail(format!("its worker process {}", w.reap())));
        }
        loop {
            match w.next_frame() {
                Ok(None) => {}
                Ok(Some(wire::INSTANTIATED)) => return Ok(w),
                Ok(Some(wire::NOT_INSTANTIATED)) => {
                    let mut r = Reader::new(&w.recv[1..]);
                    let is_instantiate = r.bool().unwrap_or(false);
                    let text = r.str().unwrap_or("(unreadable)").to_owned();
                    return Err(if is_instantiate {
                        Error::Instantiate {
                            library: library.to_path_buf(),
                            instance: name.to_owned(),
                            message: (!text.is_empty()).then_some(text),
                        }
                    } else {
                        fail(format!("in its worker process: {text}"))
                    });
                }
                Ok(Some(_)) => {
                    let cause = w.kill("answered the instantiation with something else");
                    return Err(fail(format!("its worker process {cause}")));
                }
                Err(Gone::Closed) => return Err(fail(format!("its worker process {}", w.reap()))),
                Err(Gone::Malformed(m)) => {
                    let cause = w.kill(&m.to_string());
                    return Err(fail(format!("its worker process {cause}")));
                }
            }
        }
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The worker's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The batches of calls sent to the worker so far: each is one round trip (or, for
    /// [`WorkerInstance::start_do_step`], one that overlaps with others).
    pub fn round_trips(&self) -> u64 {
        self.round_trips
    }

    /// The value references of each type that the master reads after every
    /// `fmi2DoStep` (the outputs its exchange reads and the recorded columns; Strings are
    /// not prefetched). From now on the worker reads them at the end of each
    /// `fmi2DoStep` that returns fmi2OK or fmi2Warning, and of each batch of deferred
    /// sets sent between two steps, and sends them with its reply; a get of some of them
    /// is then served here, without a round trip, as long as no other call has been made
    /// (any call, a set included, makes the values stale: an output may depend on an input
    /// directly). Empty lists: no prefetching.
    ///
    /// A Model Exchange component is never prefetched from: a get there is not free of
    /// effects (it finishes a time event left pending at the end of a step with the inputs
    /// set so far, [`crate::me`]), so its gets are made when the master makes them, after
    /// the inputs it sets, as in process.
    pub fn set_prefetch(&mut self, reals: &[u32], integers: &[u32], booleans: &[u32]) {
        self.settle();
        if self.interface == Interface::ModelExchange {
            self.prefetch = None;
            return;
        }
        let sorted = |vrs: &[u32]| {
            let mut v = vrs.to_vec();
            v.sort_unstable();
            v.dedup();
            v
        };
        let (real_vrs, integer_vrs, boolean_vrs) =
            (sorted(reals), sorted(integers), sorted(booleans));
        if real_vrs.is_empty() && integer_vrs.is_empty() && boolean_vrs.is_empty() {
            self.prefetch = None;
            return;
        }
        let mut call = Vec::new();
        wire::put_u8(&mut call, op::PREFETCH);
        wire::put_u32s(&mut call, &real_vrs);
        wire::put_u32s(&mut call, &integer_vrs);
        wire::put_u32s(&mut call, &boolean_vrs);
        self.prefetch = Some(Box::new(Prefetch {
            reals: vec![0.0; real_vrs.len()],
            integers: vec![0; integer_vrs.len()],
            booleans: vec![false; boolean_vrs.len()],
            real_vrs,
            integer_vrs,
            boolean_vrs,
            call,
            status: Status::Ok,
            valid: false,
            failed: false,
        }));
    }

    /// Reads the next frame into `recv`: `Ok(None)` after forwarding a log message or a
    /// trace line, else the reply's tag.
    fn next_frame(&mut self) -> Result<Option<u8>, Gone> {
        match wire::read_frame(&mut self.reader, &mut self.recv) {
            Ok(true) => {}
            Ok(false) => return Err(Gone::Closed),
            Err(e) if e.kind() == io::ErrorKind::InvalidData => {
                return Err(Gone::Malformed(Malformed("a frame of a wrong length")));
            }
            Err(_) => return Err(Gone::Closed),
        }
        let mut r = Reader::new(&self.recv[1..]);
        match self.recv[0] {
            wire::LOG => {
                let instance_name = r.str()?;
                let status = Status::from_raw(i32::from(r.u8()?)).unwrap_or(Status::Error);
                let category = r.str()?;
                let message = r.str()?;
                (self.log_sink)(&LogRecord {
                    instance_name,
                    status,
                    category,
                    message,
                });
                Ok(None)
            }
            wire::TRACE => {
                let line = r.str()?;
                if let Some(trace) = &self.trace {
                    trace(line);
                }
                Ok(None)
            }
            tag => Ok(Some(tag)),
        }
    }

    /// Waits for the worker to end (killing it if it does not within [`EXIT_GRACE`]) and
    /// says how it ended; remembered, so that later calls fail the same way.
    fn reap(&mut self) -> String {
        if let Some(cause) = &self.dead {
            return cause.clone();
        }
        let cause = match wait_bounded(&mut self.child) {
            Ok(Some(status)) => describe(status),
            Ok(None) => {
                let _ = self.child.kill();
                let _ = self.child.wait();
                "closed its connection but did not exit, and was killed".to_owned()
            }
            Err(e) => format!("could not be waited for: {e}"),
        };
        self.dead = Some(cause.clone());
        cause
    }

    /// Kills a worker that broke the protocol.
    fn kill(&mut self, why: &str) -> String {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let cause = format!("broke the protocol ({why}) and was killed");
        self.dead = Some(cause.clone());
        cause
    }

    fn gone_error(
        &mut self,
        function: &'static str,
        along: Option<&'static str>,
        gone: Gone,
    ) -> FmiError {
        let cause = match gone {
            Gone::Closed => self.reap(),
            Gone::Malformed(m) => self.kill(&m.to_string()),
        };
        FmiError {
            instance: self.name.clone(),
            function,
            kind: FmiErrorKind::WorkerDied { cause, along },
        }
    }

    /// Appends a call to the batch; the prefetched values are stale from now on.
    fn push_op(&mut self, code: u8) {
        debug_assert!(
            self.in_flight.is_none(),
            "a call while a batch is in flight"
        );
        self.settle();
        if let Some(p) = self.prefetch.as_deref_mut() {
            p.valid = false;
        }
        self.begin_call();
        wire::put_u8(&mut self.send, code);
    }

    fn begin_call(&mut self) {
        if self.pending == 0 {
            wire::begin(&mut self.send, wire::BATCH);
            wire::put_u32(&mut self.send, 0);
        }
        self.pending += 1;
    }

    /// Ends the batch with the prefetch, if there is one to make.
    fn push_prefetch(&mut self) {
        if self.prefetch.as_deref().is_none_or(|p| p.failed) {
            return;
        }
        self.begin_call();
        if let Some(p) = self.prefetch.as_deref() {
            self.send.extend_from_slice(&p.call);
        }
        self.prefetching = true;
    }

    /// Marks the call just pushed as deferred (sent with the next round trip).
    fn defer(&mut self, function: &'static str) {
        self.deferred.get_or_insert(function);
    }

    /// Sends the batch and waits for its reply: the last call's status, with its values
    /// from `recv[2..]`, or the failure of the first call that failed.
    fn round_trip(&mut self, function: &'static str) -> Result<Status, FmiError> {
        let along = self.send_batch(function)?;
        self.receive(function, along)
    }

    /// Sends the batch, whose reply [`WorkerInstance::receive`] reads; the deferred call
    /// sent with `function`, if any.
    fn send_batch(&mut self, function: &'static str) -> Result<Option<&'static str>, FmiError> {
        let along = self.deferred.take().filter(|_| self.pending > 1);
        if let Some(cause) = self.dead.clone() {
            self.pending = 0;
            self.prefetching = false;
            return Err(FmiError {
                instance: self.name.clone(),
                function,
                kind: FmiErrorKind::WorkerDied { cause, along: None },
            });
        }
        let n = std::mem::take(&mut self.pending);
        self.send[5..9].copy_from_slice(&n.to_le_bytes());
        wire::end(&mut self.send);
        if self.writer.write_all(&self.send).is_err() {
            self.prefetching = false;
            return Err(self.gone_error(function, along, Gone::Closed));
        }
        self.round_trips += 1;
        Ok(along)
    }

    /// Waits for the reply to the batch sent: as [`WorkerInstance::round_trip`]. After a
    /// batch that ended with the prefetch, its values are read by the next call
    /// ([`WorkerInstance::settle`]); a worker that died or broke the protocol meanwhile
    /// fails that call.
    fn receive(
        &mut self,
        function: &'static str,
        along: Option<&'static str>,
    ) -> Result<Status, FmiError> {
        let prefetching = std::mem::take(&mut self.prefetching);
        loop {
            match self.next_frame() {
                Ok(None) => {}
                Ok(Some(wire::DONE)) => {
                    let raw = self.recv.get(1).copied().unwrap_or(u8::MAX);
                    return match Status::from_raw(i32::from(raw)) {
                        Some(status) => {
                            self.unread_prefetch = prefetching;
                            Ok(status)
                        }
                        None => Err(self.gone_error(
                            function,
                            along,
                            Gone::Malformed(Malformed("an unknown status")),
                        )),
                    };
                }
                Ok(Some(wire::FAILED)) => {
                    return match decode_failure(&self.name, &self.recv[1..]) {
                        Ok(e) => Err(e),
                        Err(m) => Err(self.gone_error(function, along, Gone::Malformed(m))),
                    };
                }
                Ok(Some(_)) => {
                    return Err(self.gone_error(
                        function,
                        along,
                        Gone::Malformed(Malformed("an unknown reply")),
                    ));
                }
                Err(gone) => return Err(self.gone_error(function, along, gone)),
            }
        }
    }

    /// Reads the `PREFETCHED` frame that follows the last reply, if it has not been read;
    /// first thing in every call after a batch that ended with the prefetch.
    fn settle(&mut self) {
        if std::mem::take(&mut self.unread_prefetch) {
            self.read_prefetched();
        }
    }

    /// Reads the `PREFETCHED` frame that follows a batch's `DONE` into the cache.
    fn read_prefetched(&mut self) {
        let outcome = loop {
            match self.next_frame() {
                Ok(None) => {}
                Ok(Some(wire::PREFETCHED)) => break self.fill_cache(),
                Ok(Some(_)) => break Err(Gone::Malformed(Malformed("an unknown reply"))),
                Err(gone) => break Err(gone),
            }
        };
        match outcome {
            Ok(()) => {}
            // Remembered: the next call fails with it.
            Err(Gone::Closed) => drop(self.reap()),
            Err(Gone::Malformed(m)) => drop(self.kill(&m.to_string())),
        }
    }

    fn fill_cache(&mut self) -> Result<(), Gone> {
        let Some(p) = self.prefetch.as_deref_mut() else {
            return Err(Gone::Malformed(Malformed("values that were not asked for")));
        };
        let mut r = Reader::new(&self.recv[1..]);
        match r.u8()? {
            // Not read: the call before did not leave the FMU readable.
            0 => {}
            1 => {
                p.status =
                    Status::from_raw(i32::from(r.u8()?)).ok_or(Malformed("an unknown status"))?;
                r.values_into(&mut p.reals)?;
                r.values_into(&mut p.integers)?;
                r.values_into(&mut p.booleans)?;
                if p.reals.len() != p.real_vrs.len()
                    || p.integers.len() != p.integer_vrs.len()
                    || p.booleans.len() != p.boolean_vrs.len()
                {
                    return Err(Gone::Malformed(Malformed(
                        "a prefetch with another number of values",
                    )));
                }
                p.valid = true;
            }
            2 => p.failed = true,
            _ => return Err(Gone::Malformed(Malformed("an unknown prefetch outcome"))),
        }
        Ok(())
    }

    /// Serves a get of `vrs` from the prefetched values (`pick` chooses the type's list
    /// and values): `Some(status)` when served. When the values are stale but the
    /// instance is stepping and the list holds every one of `vrs`, the deferred sets are
    /// sent with a new prefetch first (one round trip, which serves the gets that follow
    /// too). `None`: the caller asks the worker for `vrs` alone.
    fn cached<T: Copy>(
        &mut self,
        function: &'static str,
        vrs: &[u32],
        out: &mut [T],
        pick: fn(&Prefetch) -> (&[u32], &[T]),
    ) -> Result<Option<Status>, FmiError> {
        self.settle();
        let Some(p) = self.prefetch.as_deref() else {
            return Ok(None);
        };
        if vrs.is_empty() {
            return Ok(None);
        }
        let (keys, values) = pick(p);
        if p.valid {
            return Ok(lookup(keys, values, vrs, out).then_some(p.status));
        }
        if !self.stepping || p.failed || !vrs.iter().all(|vr| keys.binary_search(vr).is_ok()) {
            return Ok(None);
        }
        self.push_prefetch();
        self.round_trip(function)?;
        self.settle();
        Ok(self.prefetch.as_deref().and_then(|p| {
            let (keys, values) = pick(p);
            (p.valid && lookup(keys, values, vrs, out)).then_some(p.status)
        }))
    }

    /// The reply's values, after the status byte.
    fn values(&self) -> Reader<'_> {
        Reader::new(&self.recv[2..])
    }

    fn mismatch(&self, function: &'static str, expected: usize, actual: usize) -> FmiError {
        FmiError {
            instance: self.name.clone(),
            function,
            kind: FmiErrorKind::LengthMismatch { expected, actual },
        }
    }

    fn same_len(&self, function: &'static str, a: usize, b: usize) -> Result<(), FmiError> {
        if a == b {
            Ok(())
        } else {
            Err(self.mismatch(function, a, b))
        }
    }

    /// The values of a reply did not fit the call: the worker is not to be trusted.
    fn bad_reply(&mut self, function: &'static str, m: Malformed) -> FmiError {
        self.gone_error(function, None, Gone::Malformed(m))
    }

    /// Sends the deferred calls, if any, and waits for their outcome.
    pub fn flush(&mut self) -> Result<(), FmiError> {
        self.start_flush();
        self.finish_flush()
    }

    /// Sends the deferred calls, if any (with the prefetch, between two steps), without
    /// waiting for their outcome: [`WorkerInstance::finish_flush`] waits. No other call
    /// may come in between.
    pub fn start_flush(&mut self) {
        self.settle();
        if let Some(function) = self.deferred.filter(|_| self.pending > 0) {
            if self.stepping {
                self.push_prefetch();
            }
            self.in_flight = Some(self.send_batch(function).map(|along| (function, along)));
        }
    }

    /// Waits for the outcome of [`WorkerInstance::start_flush`].
    pub fn finish_flush(&mut self) -> Result<(), FmiError> {
        match self.in_flight.take() {
            None => Ok(()),
            Some(Ok((function, along))) => self.receive(function, along).map(drop),
            Some(Err(e)) => Err(e),
        }
    }

    fn simple(&mut self, code: u8, function: &'static str) -> Result<Status, FmiError> {
        self.stepping = false;
        self.push_op(code);
        self.round_trip(function)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<Status, FmiError> {
        self.stepping = false;
        self.push_op(op::SETUP_EXPERIMENT);
        wire::put_u8(&mut self.send, u8::from(tolerance.is_some()));
        wire::put_f64(&mut self.send, tolerance.unwrap_or(0.0));
        wire::put_f64(&mut self.send, start_time);
        wire::put_u8(&mut self.send, u8::from(stop_time.is_some()));
        wire::put_f64(&mut self.send, stop_time.unwrap_or(0.0));
        self.round_trip("fmi2SetupExperiment")
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<Status, FmiError> {
        self.simple(op::ENTER_INITIALIZATION_MODE, "fmi2EnterInitializationMode")
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<Status, FmiError> {
        self.simple(op::EXIT_INITIALIZATION_MODE, "fmi2ExitInitializationMode")
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<Status, FmiError> {
        self.simple(op::TERMINATE, "fmi2Terminate")
    }

    /// `fmi2Reset`.
    pub fn reset(&mut self) -> Result<Status, FmiError> {
        let status = self.simple(op::RESET, "fmi2Reset")?;
        if let Some(p) = self.prefetch.as_deref_mut() {
            p.failed = false;
        }
        Ok(status)
    }

    /// `fmi2CancelStep`.
    pub fn cancel_step(&mut self) -> Result<Status, FmiError> {
        self.simple(op::CANCEL_STEP, "fmi2CancelStep")
    }

    /// `fmi2DoStep`.
    pub fn do_step(
        &mut self,
        current_time: f64,
        step_size: f64,
        no_set_fmu_state_prior: bool,
    ) -> Result<Status, FmiError> {
        self.start_do_step(current_time, step_size, no_set_fmu_state_prior);
        self.finish_do_step()
    }

    /// `fmi2DoStep` (with the prefetch) sent without waiting for its outcome, so that
    /// other workers may step meanwhile: [`WorkerInstance::finish_do_step`] waits. No
    /// other call may come in between.
    pub fn start_do_step(
        &mut self,
        current_time: f64,
        step_size: f64,
        no_set_fmu_state_prior: bool,
    ) {
        const F: &str = "fmi2DoStep";
        self.stepping = false;
        self.push_op(op::DO_STEP);
        wire::put_f64(&mut self.send, current_time);
        wire::put_f64(&mut self.send, step_size);
        wire::put_u8(&mut self.send, u8::from(no_set_fmu_state_prior));
        self.push_prefetch();
        self.in_flight = Some(self.send_batch(F).map(|along| (F, along)));
    }

    /// The outcome of [`WorkerInstance::start_do_step`].
    pub fn finish_do_step(&mut self) -> Result<Status, FmiError> {
        let outcome = match self.in_flight.take() {
            Some(Ok((function, along))) => self.receive(function, along),
            Some(Err(e)) => Err(e),
            None => Err(FmiError {
                instance: self.name.clone(),
                function: "fmi2DoStep",
                kind: FmiErrorKind::Worker {
                    message: "no fmi2DoStep was started".to_owned(),
                },
            }),
        };
        self.stepping = matches!(outcome, Ok(Status::Ok | Status::Warning));
        outcome
    }

    /// `fmi2SetReal`, deferred: its failure is reported by the next call that waits.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetReal";
        self.same_len(F, vrs.len(), values.len())?;
        self.push_op(op::SET_REAL);
        wire::put_u32s(&mut self.send, vrs);
        wire::put_f64s(&mut self.send, values);
        self.defer(F);
        Ok(Status::Ok)
    }

    /// `fmi2SetInteger`, deferred.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetInteger";
        self.same_len(F, vrs.len(), values.len())?;
        self.push_op(op::SET_INTEGER);
        wire::put_u32s(&mut self.send, vrs);
        wire::put_i32s(&mut self.send, values);
        self.defer(F);
        Ok(Status::Ok)
    }

    /// `fmi2SetBoolean`, deferred.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetBoolean";
        self.same_len(F, vrs.len(), values.len())?;
        self.push_op(op::SET_BOOLEAN);
        wire::put_u32s(&mut self.send, vrs);
        wire::put_bools(&mut self.send, values);
        self.defer(F);
        Ok(Status::Ok)
    }

    /// `fmi2SetString`, deferred (a NUL byte is refused at once).
    pub fn set_string<S: AsRef<str>>(
        &mut self,
        vrs: &[u32],
        values: &[S],
    ) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetString";
        self.same_len(F, vrs.len(), values.len())?;
        if let Some(index) = values.iter().position(|s| s.as_ref().contains('\0')) {
            return Err(FmiError {
                instance: self.name.clone(),
                function: F,
                kind: FmiErrorKind::InteriorNul { index },
            });
        }
        self.push_op(op::SET_STRING);
        wire::put_u32s(&mut self.send, vrs);
        wire::put_strs(&mut self.send, values);
        self.defer(F);
        Ok(Status::Ok)
    }

    /// `fmi2GetReal` into `values`.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<Status, FmiError> {
        self.get_values("fmi2GetReal", op::GET_REAL, vrs, values, |p| {
            (&p.real_vrs, &p.reals)
        })
    }

    /// `fmi2GetInteger` into `values`.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<Status, FmiError> {
        self.get_values("fmi2GetInteger", op::GET_INTEGER, vrs, values, |p| {
            (&p.integer_vrs, &p.integers)
        })
    }

    /// `fmi2GetBoolean` into `values`.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<Status, FmiError> {
        self.get_values("fmi2GetBoolean", op::GET_BOOLEAN, vrs, values, |p| {
            (&p.boolean_vrs, &p.booleans)
        })
    }

    /// A get of numbers: served from the prefetch (`pick` chooses the type's list and
    /// values) when it can be, else one round trip.
    fn get_values<T: Scalar + Copy>(
        &mut self,
        function: &'static str,
        code: u8,
        vrs: &[u32],
        values: &mut [T],
        pick: fn(&Prefetch) -> (&[u32], &[T]),
    ) -> Result<Status, FmiError> {
        self.same_len(function, vrs.len(), values.len())?;
        if let Some(status) = self.cached(function, vrs, values, pick)? {
            return Ok(status);
        }
        self.push_op(code);
        wire::put_u32s(&mut self.send, vrs);
        let status = self.round_trip(function)?;
        let filled = self.values().values_exact(values);
        filled.map_err(|m| self.bad_reply(function, m))?;
        Ok(status)
    }

    /// `fmi2GetString`.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, FmiError> {
        const F: &str = "fmi2GetString";
        self.push_op(op::GET_STRING);
        wire::put_u32s(&mut self.send, vrs);
        self.round_trip(F)?;
        let mut out = Vec::with_capacity(vrs.len());
        let mut read = self.values().strs_into(&mut out);
        if read.is_ok() && out.len() != vrs.len() {
            read = Err(Malformed("a reply with another number of values"));
        }
        read.map_err(|m| self.bad_reply(F, m))?;
        Ok(out)
    }

    /// `fmi2GetBooleanStatus`.
    pub fn get_boolean_status(&mut self, kind: StatusKind) -> Result<bool, FmiError> {
        const F: &str = "fmi2GetBooleanStatus";
        self.push_op(op::GET_BOOLEAN_STATUS);
        wire::put_u8(&mut self.send, kind.as_raw() as u8);
        self.round_trip(F)?;
        let value = self.values().bool();
        value.map_err(|m| self.bad_reply(F, m))
    }

    /// `fmi2GetRealStatus`.
    pub fn get_real_status(&mut self, kind: StatusKind) -> Result<f64, FmiError> {
        const F: &str = "fmi2GetRealStatus";
        self.push_op(op::GET_REAL_STATUS);
        wire::put_u8(&mut self.send, kind.as_raw() as u8);
        self.round_trip(F)?;
        let value = self.values().f64();
        value.map_err(|m| self.bad_reply(F, m))
    }
}

impl Drop for WorkerInstance {
    fn drop(&mut self) {
        if self.dead.is_some() {
            return;
        }
        // The end of its input: the worker frees the instance and exits.
        let _ = self.writer.shutdown(Shutdown::Write);
        if !matches!(wait_bounded(&mut self.child), Ok(Some(_))) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Why the conversation with a worker ended.
enum Gone {
    /// The connection closed (the process ended, or is ending).
    Closed,
    /// The worker sent something that is not the protocol.
    Malformed(Malformed),
}

impl From<Malformed> for Gone {
    fn from(m: Malformed) -> Self {
        Gone::Malformed(m)
    }
}

/// The exit status within [`EXIT_GRACE`], or `None` if the child is still running then.
fn wait_bounded(child: &mut Child) -> io::Result<Option<ExitStatus>> {
    let mut waited = Duration::ZERO;
    let mut pause = Duration::from_micros(50);
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(Some(status));
        }
        if waited >= EXIT_GRACE {
            return Ok(None);
        }
        std::thread::sleep(pause);
        waited += pause;
        pause = (pause * 2).min(Duration::from_millis(50));
    }
}

/// `was killed by signal 11 (SIGSEGV)`, `exited with status 0`.
fn describe(status: ExitStatus) -> String {
    if let Some(signal) = status.signal() {
        let core = if status.core_dumped() {
            ", core dumped"
        } else {
            ""
        };
        format!(
            "was killed by signal {signal} ({}{core})",
            signal_name(signal)
        )
    } else if let Some(code) = status.code() {
        format!("exited with status {code} during the call")
    } else {
        format!("ended: {status}")
    }
}

fn signal_name(signal: i32) -> &'static str {
    match signal {
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGILL => "SIGILL",
        libc::SIGTRAP => "SIGTRAP",
        libc::SIGSYS => "SIGSYS",
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGHUP => "SIGHUP",
        libc::SIGQUIT => "SIGQUIT",
        libc::SIGPIPE => "SIGPIPE",
        libc::SIGXCPU => "SIGXCPU",
        libc::SIGXFSZ => "SIGXFSZ",
        _ => "another signal",
    }
}

/// The function's name as the `&'static str` an [`FmiError`] carries.
fn static_name(name: &str) -> &'static str {
    SYMBOLS
        .iter()
        .copied()
        .find(|s| *s == name)
        .unwrap_or("an FMI call")
}

/// The error of a `FAILED` reply (after its tag).
fn decode_failure(instance: &str, body: &[u8]) -> Result<FmiError, Malformed> {
    let mut r = Reader::new(body);
    let function = static_name(r.str()?);
    let kind = match r.u8()? {
        1 => {
            let status =
                Status::from_raw(i32::from(r.u8()?)).ok_or(Malformed("an unknown status"))?;
            let has_message = r.bool()?;
            let message = r.str()?;
            FmiErrorKind::Status {
                status,
                message: has_message.then(|| message.to_owned()),
            }
        }
        2 => FmiErrorKind::UnknownStatus(r.i32()?),
        3 => FmiErrorKind::AfterFatal,
        4 => FmiErrorKind::LengthMismatch {
            expected: r.u64()? as usize,
            actual: r.u64()? as usize,
        },
        5 => FmiErrorKind::InteriorNul {
            index: r.u64()? as usize,
        },
        6 => FmiErrorKind::NullPointer,
        7 => FmiErrorKind::ForeignState,
        8 => FmiErrorKind::Worker {
            message: r.str()?.to_owned(),
        },
        _ => return Err(Malformed("an unknown kind of error")),
    };
    Ok(FmiError {
        instance: instance.to_owned(),
        function,
        kind,
    })
}
