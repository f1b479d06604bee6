//! The worker protocol's encoding: frames of a little-endian `u32` length and a body, the
//! body a tag byte and fields (`u8`, `u32`, `i32`, `u64`, `f64` little-endian; strings as
//! a `u32` length and UTF-8 bytes; arrays as a `u32` count and their elements).
//!
//! Both ends build a frame into a reused `Vec<u8>` ([`begin`] … [`end`]) and send it with
//! one `write_all`, and read one with [`read_frame`] into a reused buffer, so a step
//! allocates nothing.

use std::io::{self, Read};

/// Master → worker: open the FMU unpacked in a folder and instantiate it for an interface
/// (the first frame: the folder, the interface, the instance name, loggingOn, tracing).
pub(crate) const INSTANTIATE: u8 = 1;
/// Master → worker: a batch of calls, executed in order up to the first failure.
pub(crate) const BATCH: u8 = 2;

/// Worker → master: the instance is made.
pub(crate) const INSTANTIATED: u8 = 1;
/// Worker → master: loading or the instantiation failed (a message follows).
pub(crate) const NOT_INSTANTIATED: u8 = 2;
/// Worker → master: one message the FMU logged.
pub(crate) const LOG: u8 = 3;
/// Worker → master: one call-trace line.
pub(crate) const TRACE: u8 = 4;
/// Worker → master: every call of the batch succeeded; the last one's status and values.
pub(crate) const DONE: u8 = 5;
/// Worker → master: a call of the batch failed; the error follows.
pub(crate) const FAILED: u8 = 6;
/// Worker → master: the values of a batch's [`op::PREFETCH`], in a frame of their own that
/// follows the batch's `DONE`: a `u8` (0: not read, because the call before it did not
/// return fmi2OK or fmi2Warning; 1: read; 2: one of the gets failed), then for 1 the gets'
/// worst status (`u8`) and the Real, Integer and Boolean values.
pub(crate) const PREFETCHED: u8 = 7;

/// The calls of a batch.
pub(crate) mod op {
    pub const SETUP_EXPERIMENT: u8 = 1;
    pub const ENTER_INITIALIZATION_MODE: u8 = 2;
    pub const EXIT_INITIALIZATION_MODE: u8 = 3;
    pub const TERMINATE: u8 = 4;
    pub const RESET: u8 = 5;
    pub const CANCEL_STEP: u8 = 6;
    pub const DO_STEP: u8 = 7;
    pub const SET_REAL: u8 = 8;
    pub const SET_INTEGER: u8 = 9;
    pub const SET_BOOLEAN: u8 = 10;
    pub const SET_STRING: u8 = 11;
    pub const GET_REAL: u8 = 12;
    pub const GET_INTEGER: u8 = 13;
    pub const GET_BOOLEAN: u8 = 14;
    pub const GET_STRING: u8 = 15;
    pub const GET_BOOLEAN_STATUS: u8 = 16;
    pub const GET_REAL_STATUS: u8 = 17;
    /// The last call of a batch, if present: after the batch's `DONE` is sent, the worker
    /// reads the Real, Integer and Boolean value references it carries (three arrays) and
    /// sends their values as a `PREFETCHED` frame, so the master's next gets need no round
    /// trip.
    pub const PREFETCH: u8 = 18;
}

/// A malformed frame (a bug or a foreign process on the other end).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Malformed(pub &'static str);

impl std::fmt::Display for Malformed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "malformed message from the other process: {}", self.0)
    }
}

/// The largest frame either side accepts (a String array of this size is absurd).
const MAX_FRAME: usize = 1 << 30;

/// Starts a frame with `tag` in `buf` (cleared), its length to be filled by [`end`].
pub(crate) fn begin(buf: &mut Vec<u8>, tag: u8) {
    buf.clear();
    buf.extend_from_slice(&[0; 4]);
    buf.push(tag);
}

/// Writes the frame's length into its first four bytes.
pub(crate) fn end(buf: &mut [u8]) {
    let len = (buf.len() - 4) as u32;
    buf[..4].copy_from_slice(&len.to_le_bytes());
}

pub(crate) fn put_u8(buf: &mut Vec<u8>, x: u8) {
    buf.push(x);
}

pub(crate) fn put_u32(buf: &mut Vec<u8>, x: u32) {
    buf.extend_from_slice(&x.to_le_bytes());
}

pub(crate) fn put_i32(buf: &mut Vec<u8>, x: i32) {
    buf.extend_from_slice(&x.to_le_bytes());
}

pub(crate) fn put_u64(buf: &mut Vec<u8>, x: u64) {
    buf.extend_from_slice(&x.to_le_bytes());
}

pub(crate) fn put_f64(buf: &mut Vec<u8>, x: f64) {
    buf.extend_from_slice(&x.to_bits().to_le_bytes());
}

pub(crate) fn put_str(buf: &mut Vec<u8>, s: &str) {
    put_u32(buf, s.len() as u32);
    buf.extend_from_slice(s.as_bytes());
}

pub(crate) fn put_bytes(buf: &mut Vec<u8>, s: &[u8]) {
    put_u32(buf, s.len() as u32);
    buf.extend_from_slice(s);
}

pub(crate) fn put_u32s(buf: &mut Vec<u8>, xs: &[u32]) {
    put_u32(buf, xs.len() as u32);
    for &x in xs {
        put_u32(buf, x);
    }
}

pub(crate) fn put_f64s(buf: &mut Vec<u8>, xs: &[f64]) {
    put_u32(buf, xs.len() as u32);
    for &x in xs {
        put_f64(buf, x);
    }
}

pub(crate) fn put_i32s(buf: &mut Vec<u8>, xs: &[i32]) {
    put_u32(buf, xs.len() as u32);
    for &x in xs {
        put_i32(buf, x);
    }
}

pub(crate) fn put_bools(buf: &mut Vec<u8>, xs: &[bool]) {
    put_u32(buf, xs.len() as u32);
    buf.extend(xs.iter().map(|&b| u8::from(b)));
}

pub(crate) fn put_strs<S: AsRef<str>>(buf: &mut Vec<u8>, xs: &[S]) {
    put_u32(buf, xs.len() as u32);
    for x in xs {
        put_str(buf, x.as_ref());
    }
}

/// Reads one frame's body (tag first) into `buf`; `Ok(false)` on a clean end of stream
/// before the frame.
pub(crate) fn read_frame(r: &mut impl Read, buf: &mut Vec<u8>) -> io::Result<bool> {
    let mut len = [0u8; 4];
    let mut got = 0;
    while got < 4 {
        match r.read(&mut len[got..]) {
            Ok(0) if got == 0 => return Ok(false),
            Ok(0) => return Err(io::ErrorKind::UnexpectedEof.into()),
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    let len = u32::from_le_bytes(len) as usize;
    if len == 0 || len > MAX_FRAME {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("a frame of {len} bytes"),
        ));
    }
    buf.resize(len, 0);
    r.read_exact(buf)?;
    Ok(true)
}

/// A number of the wire format: its encoded size and how it is read.
pub(crate) trait Scalar: Sized {
    /// Bytes per element.
    const SIZE: usize;
    /// Reads one element.
    fn read(r: &mut Reader<'_>) -> Result<Self, Malformed>;
}

macro_rules! scalar {
    ($($t:ty: $size:expr, $read:ident;)*) => {$(
        impl Scalar for $t {
            const SIZE: usize = $size;
            fn read(r: &mut Reader<'_>) -> Result<Self, Malformed> {
                r.$read()
            }
        }
    )*};
}

scalar! {
    u32: 4, u32;
    i32: 4, i32;
    f64: 8, f64;
    bool: 1, bool;
}

/// Reads fields from a frame body.
pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Reader { bytes }
    }

    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], Malformed> {
        if self.bytes.len() < n {
            return Err(Malformed("truncated"));
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Ok(head)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], Malformed> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }

    pub fn u8(&mut self) -> Result<u8, Malformed> {
        Ok(self.take(1)?[0])
    }

    pub fn bool(&mut self) -> Result<bool, Malformed> {
        Ok(self.u8()? != 0)
    }

    pub fn u32(&mut self) -> Result<u32, Malformed> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    pub fn i32(&mut self) -> Result<i32, Malformed> {
        Ok(i32::from_le_bytes(self.array()?))
    }

    pub fn u64(&mut self) -> Result<u64, Malformed> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    pub fn f64(&mut self) -> Result<f64, Malformed> {
        Ok(f64::from_bits(u64::from_le_bytes(self.array()?)))
    }

    pub fn bytes(&mut self) -> Result<&'a [u8], Malformed> {
        let n = self.u32()? as usize;
        self.take(n)
    }

    pub fn str(&mut self) -> Result<&'a str, Malformed> {
        let n = self.u32()? as usize;
        std::str::from_utf8(self.take(n)?).map_err(|_| Malformed("a string is not UTF-8"))
    }

    /// The element count of an array of `size`-byte elements, checked against what is left.
    pub fn count(&mut self, size: usize) -> Result<usize, Malformed> {
        let n = self.u32()? as usize;
        if n.saturating_mul(size) > self.bytes.len() {
            return Err(Malformed("an array is longer than its message"));
        }
        Ok(n)
    }

    /// An array of numbers (`u32`, `i32`, `f64`, `bool`) into `out`, replacing its contents.
    pub fn values_into<T: Scalar>(&mut self, out: &mut Vec<T>) -> Result<(), Malformed> {
        let n = self.count(T::SIZE)?;
        out.clear();
        for _ in 0..n {
            out.push(T::read(self)?);
        }
        Ok(())
    }

    /// An array of numbers that must hold exactly `out.len()` of them, into `out`.
    pub fn values_exact<T: Scalar>(&mut self, out: &mut [T]) -> Result<(), Malformed> {
        if self.count(T::SIZE)? != out.len() {
            return Err(Malformed("a reply with another number of values"));
        }
        for v in out.iter_mut() {
            *v = T::read(self)?;
        }
        Ok(())
    }

    pub fn strs_into(&mut self, out: &mut Vec<String>) -> Result<(), Malformed> {
        let n = self.count(4)?;
        out.clear();
        for _ in 0..n {
            out.push(self.str()?.to_owned());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_round_trip_through_a_frame() {
        let mut buf = Vec::new();
        begin(&mut buf, BATCH);
        put_u8(&mut buf, 7);
        put_u32(&mut buf, 0xdead_beef);
        put_i32(&mut buf, -5);
        put_u64(&mut buf, u64::MAX - 1);
        put_f64(&mut buf, -0.0);
        put_f64(&mut buf, f64::NAN);
        put_str(&mut buf, "plant.q[1] é");
        put_u32s(&mut buf, &[1, 2, 3]);
        put_f64s(&mut buf, &[0.1, 1e-300]);
        put_i32s(&mut buf, &[i32::MIN]);
        put_bools(&mut buf, &[true, false]);
        put_strs(&mut buf, &["a", ""]);
        end(&mut buf);
        let mut body = Vec::new();
        assert!(read_frame(&mut buf.as_slice(), &mut body).expect("frame"));
        let mut r = Reader::new(&body);
        assert_eq!(r.u8(), Ok(BATCH));
        assert_eq!(r.u8(), Ok(7));
        assert_eq!(r.u32(), Ok(0xdead_beef));
        assert_eq!(r.i32(), Ok(-5));
        assert_eq!(r.u64(), Ok(u64::MAX - 1));
        assert_eq!(r.f64().map(f64::to_bits), Ok((-0.0f64).to_bits()));
        assert!(r.f64().expect("nan").is_nan());
        assert_eq!(r.str(), Ok("plant.q[1] é"));
        let (mut u, mut f, mut i, mut b, mut s) = (vec![9], vec![], vec![], vec![], vec![]);
        r.values_into(&mut u).expect("u32s");
        r.values_into(&mut f).expect("f64s");
        r.values_into(&mut i).expect("i32s");
        r.values_into(&mut b).expect("bools");
        r.strs_into(&mut s).expect("strs");
        assert_eq!(
            (u, f, i, b),
            (
                vec![1, 2, 3],
                vec![0.1, 1e-300],
                vec![i32::MIN],
                vec![true, false]
            )
        );
        assert_eq!(s, ["a", ""]);
        assert!(r.is_empty());
        assert_eq!(r.u8(), Err(Malformed("truncated")));
    }

    #[test]
    fn a_short_or_lying_frame_is_refused() {
        let mut body = Vec::new();
        // End of stream before a frame: a clean end.
        assert!(!read_frame(&mut [].as_slice(), &mut body).expect("clean end"));
        // Within the length or the body: an error.
        assert!(read_frame(&mut [3u8, 0].as_slice(), &mut body).is_err());
        assert!(read_frame(&mut [3u8, 0, 0, 0, 1].as_slice(), &mut body).is_err());
        // An array count beyond the message.
        let bytes = [0xff, 0xff, 0xff, 0x0f];
        let mut r = Reader::new(&bytes);
        assert!(r.values_into(&mut Vec::<u32>::new()).is_err());
    }
}
