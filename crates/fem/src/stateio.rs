//! Binary state streams for checkpoint files: a little-endian writer and a reader
//! that checks every value it takes.
//!
//! A solver writes what its future depends on with [`StateWriter`] (`u64`, `f64` as
//! its IEEE bits, so that a value comes back bit for bit, length-prefixed vectors and
//! strings, and named section markers), and reads it back in the same order with
//! [`StateReader`]. Every read names what it reads: a stream that ends early, a
//! length that does not fit the model it is read into, or a section marker out of
//! place is an error ([`FemError::Checkpoint`]) that says which value and where,
//! never a panic or a silent misread. The file around the stream (magic, format
//! version, fingerprint, checksum, atomic writing) is `voxrs_coupling::checkpoint`.

use crate::error::{FemError, Result};

/// Appends values to a byte buffer, little-endian.
#[derive(Debug, Default, Clone)]
pub struct StateWriter {
    buf: Vec<u8>,
}

impl StateWriter {
    /// An empty stream.
    pub fn new() -> Self {
        Self::default()
    }
    /// The bytes written so far.
    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }
    /// The stream.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn usize(&mut self, v: usize) {
        self.u64(v as u64);
    }
    /// The IEEE bits of `v` (NaN payloads and signed zeros included).
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }
    /// A small code (an enum's discriminant).
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    /// Length, then UTF-8 bytes.
    pub fn str(&mut self, s: &str) {
        self.usize(s.len());
        self.buf.extend_from_slice(s.as_bytes());
    }
    /// Length, then the values.
    pub fn f64s(&mut self, v: &[f64]) {
        self.usize(v.len());
        self.buf.reserve(8 * v.len());
        for &x in v {
            self.f64(x);
        }
    }
    /// Length, then the values.
    pub fn usizes(&mut self, v: &[usize]) {
        self.usize(v.len());
        for &x in v {
            self.usize(x);
        }
    }
    /// Length, then one byte each.
    pub fn bools(&mut self, v: &[bool]) {
        self.usize(v.len());
        self.buf.extend(v.iter().map(|&b| u8::from(b)));
    }
    /// Number of points, then `x, y` of each.
    pub fn points(&mut self, v: &[[f64; 2]]) {
        self.usize(v.len());
        for p in v {
            self.f64(p[0]);
            self.f64(p[1]);
        }
    }
    /// Number of triples, then the three values of each.
    pub fn triples(&mut self, v: &[[f64; 3]]) {
        self.usize(v.len());
        for p in v {
            self.f64(p[0]);
            self.f64(p[1]);
            self.f64(p[2]);
        }
    }
    /// A flag, then the value if there is one.
    pub fn opt_usize(&mut self, v: Option<usize>) {
        self.bool(v.is_some());
        if let Some(x) = v {
            self.usize(x);
        }
    }
    /// A marker that the reader checks with [`StateReader::section`]: a stream read
    /// with the layout of another version fails at the first marker out of place,
    /// naming it, instead of reading numbers as other numbers.
    pub fn section(&mut self, name: &str) {
        self.str(name);
    }
}

/// Reads a [`StateWriter`] stream back, checking each value.
#[derive(Debug, Clone)]
pub struct StateReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

fn bad(msg: String) -> FemError {
    FemError::Checkpoint(msg)
}

impl<'a> StateReader<'a> {
    /// A reader of `buf` from its start.
    pub fn new(buf: &'a [u8]) -> Self {
        StateReader { buf, pos: 0 }
    }
    /// Bytes read so far.
    pub fn position(&self) -> usize {
        self.pos
    }
    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
    /// Checks that the whole stream was read.
    pub fn finish(&self) -> Result<()> {
        if self.remaining() > 0 {
            return Err(bad(format!(
                "{} bytes left after the last value (at byte {}): written by another version?",
                self.remaining(),
                self.pos
            )));
        }
        Ok(())
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if n > self.remaining() {
            return Err(bad(format!(
                "the data ends while reading '{what}' at byte {} ({n} bytes wanted, {} left)",
                self.pos,
                self.remaining()
            )));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    pub fn u64(&mut self, what: &str) -> Result<u64> {
        let b = self.take(8, what)?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    pub fn usize(&mut self, what: &str) -> Result<usize> {
        let at = self.pos;
        let v = self.u64(what)?;
        usize::try_from(v).map_err(|_| {
            bad(format!(
                "'{what}' at byte {at} is {v}, beyond this machine's usize"
            ))
        })
    }
    pub fn f64(&mut self, what: &str) -> Result<f64> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    pub fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.take(1, what)?[0])
    }
    pub fn bool(&mut self, what: &str) -> Result<bool> {
        let at = self.pos;
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(bad(format!(
                "'{what}' at byte {at} is {v} where a flag (0 or 1) belongs"
            ))),
        }
    }

    /// A length prefix of items of `item_bytes` bytes each, checked against the bytes
    /// left (so that a corrupt length cannot ask for a huge allocation).
    fn len(&mut self, what: &str, item_bytes: usize) -> Result<usize> {
        let at = self.pos;
        let n = self.usize(what)?;
        match n.checked_mul(item_bytes) {
            Some(bytes) if bytes <= self.remaining() => Ok(n),
            _ => Err(bad(format!(
                "'{what}' at byte {at} claims {n} values, more than the {} bytes left",
                self.remaining()
            ))),
        }
    }

    /// A length prefix that must be `expected` (the size of the model read into).
    fn len_exact(&mut self, what: &str, item_bytes: usize, expected: usize) -> Result<usize> {
        let n = self.len(what, item_bytes)?;
        if n != expected {
            return Err(bad(format!(
                "'{what}' has {n} values in the checkpoint where this model has {expected}"
            )));
        }
        Ok(n)
    }

    pub fn str(&mut self, what: &str) -> Result<String> {
        let at = self.pos;
        let n = self.len(what, 1)?;
        let b = self.take(n, what)?;
        String::from_utf8(b.to_vec())
            .map_err(|_| bad(format!("'{what}' at byte {at} is not UTF-8 text")))
    }
    /// A vector of any length.
    pub fn f64s(&mut self, what: &str) -> Result<Vec<f64>> {
        let n = self.len(what, 8)?;
        (0..n).map(|_| self.f64(what)).collect()
    }
    /// A vector of exactly `out.len()` values, into `out`.
    pub fn f64s_into(&mut self, what: &str, out: &mut [f64]) -> Result<()> {
        self.len_exact(what, 8, out.len())?;
        for v in out.iter_mut() {
            *v = self.f64(what)?;
        }
        Ok(())
    }
    /// A vector of exactly `n` values.
    pub fn f64s_exact(&mut self, what: &str, n: usize) -> Result<Vec<f64>> {
        let mut v = vec![0.0; n];
        self.f64s_into(what, &mut v)?;
        Ok(v)
    }
    pub fn usizes(&mut self, what: &str) -> Result<Vec<usize>> {
        let n = self.len(what, 8)?;
        (0..n).map(|_| self.usize(what)).collect()
    }
    /// Indices that must all be below `bound` (e.g. node indices of a mesh).
    pub fn indices(&mut self, what: &str, bound: usize) -> Result<Vec<usize>> {
        let v = self.usizes(what)?;
        if let Some(&i) = v.iter().find(|&&i| i >= bound) {
            return Err(bad(format!(
                "'{what}' holds index {i}, out of range for this model (< {bound})"
            )));
        }
        Ok(v)
    }
    pub fn bools_exact(&mut self, what: &str, n: usize) -> Result<Vec<bool>> {
        self.len_exact(what, 1, n)?;
        (0..n).map(|_| self.bool(what)).collect()
    }
    pub fn points_exact(&mut self, what: &str, n: usize) -> Result<Vec<[f64; 2]>> {
        self.len_exact(what, 16, n)?;
        (0..n)
            .map(|_| Ok([self.f64(what)?, self.f64(what)?]))
            .collect()
    }
    /// Points into `out` (exactly `out.len()` of them).
    pub fn points_into(&mut self, what: &str, out: &mut [[f64; 2]]) -> Result<()> {
        self.len_exact(what, 16, out.len())?;
        for p in out.iter_mut() {
            *p = [self.f64(what)?, self.f64(what)?];
        }
        Ok(())
    }
    pub fn triples_exact(&mut self, what: &str, n: usize) -> Result<Vec<[f64; 3]>> {
        self.len_exact(what, 24, n)?;
        (0..n)
            .map(|_| Ok([self.f64(what)?, self.f64(what)?, self.f64(what)?]))
            .collect()
    }
    pub fn opt_usize(&mut self, what: &str) -> Result<Option<usize>> {
        Ok(if self.bool(what)? {
            Some(self.usize(what)?)
        } else {
            None
        })
    }
    /// Checks a [`StateWriter::section`] marker.
    pub fn section(&mut self, name: &str) -> Result<()> {
        let at = self.pos;
        let what = format!("section '{name}'");
        let ok = match self.len(&what, 1) {
            Ok(n) => self.take(n, &what)? == name.as_bytes(),
            Err(_) => false,
        };
        if !ok {
            return Err(bad(format!(
                "section '{name}' expected at byte {at} but not found: the data is from \
                 another version or damaged"
            )));
        }
        Ok(())
    }
}

/// FNV-1a, 64 bits: the checksum of checkpoint files (not cryptographic; it catches
/// truncation and damage, not tampering).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_come_back_bit_for_bit() {
        let mut w = StateWriter::new();
        w.section("a");
        w.f64s(&[1.5, -0.0, f64::NAN, f64::MIN_POSITIVE / 3.0]);
        w.usizes(&[3, 7]);
        w.points(&[[1.0, 2.0]]);
        w.triples(&[[1.0, 2.0, 3.0]]);
        w.opt_usize(Some(9));
        w.opt_usize(None);
        w.bools(&[true, false]);
        w.str("x = 1");
        w.u8(2);
        let b = w.into_bytes();
        let mut r = StateReader::new(&b);
        r.section("a").unwrap();
        let v = r.f64s("v").unwrap();
        let want = [1.5, -0.0, f64::NAN, f64::MIN_POSITIVE / 3.0];
        assert!(v.iter().zip(want).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(r.usizes("i").unwrap(), vec![3, 7]);
        assert_eq!(r.points_exact("p", 1).unwrap(), vec![[1.0, 2.0]]);
        assert_eq!(r.triples_exact("t", 1).unwrap(), vec![[1.0, 2.0, 3.0]]);
        assert_eq!(r.opt_usize("o").unwrap(), Some(9));
        assert_eq!(r.opt_usize("o").unwrap(), None);
        assert_eq!(r.bools_exact("b", 2).unwrap(), vec![true, false]);
        assert_eq!(r.str("s").unwrap(), "x = 1");
        assert_eq!(r.u8("c").unwrap(), 2);
        r.finish().unwrap();
    }

    #[test]
    fn bad_streams_are_named_errors() {
        let mut w = StateWriter::new();
        w.section("flow");
        w.f64s(&[1.0, 2.0, 3.0]);
        let b = w.into_bytes();
        // Truncated.
        let mut r = StateReader::new(&b[..b.len() - 4]);
        r.section("flow").unwrap();
        let e = r.f64s("flow.y").unwrap_err().to_string();
        assert!(
            e.contains("'flow.y'") && e.contains("claims 3 values"),
            "{e}"
        );
        // Wrong size for the model.
        let mut r = StateReader::new(&b);
        r.section("flow").unwrap();
        let e = r.f64s_exact("flow.y", 4).unwrap_err().to_string();
        assert!(
            e.contains("3 values in the checkpoint where this model has 4"),
            "{e}"
        );
        // Wrong section.
        let e = StateReader::new(&b)
            .section("solid")
            .unwrap_err()
            .to_string();
        assert!(e.contains("section 'solid' expected at byte 0"), "{e}");
        // Left-over bytes.
        let mut r = StateReader::new(&b);
        r.section("flow").unwrap();
        assert!(r.finish().unwrap_err().to_string().contains("bytes left"));
        // A huge length does not allocate.
        let mut w = StateWriter::new();
        w.u64(u64::MAX / 2);
        let b = w.into_bytes();
        assert!(StateReader::new(&b).f64s("v").is_err());
        // Index bounds.
        let mut w = StateWriter::new();
        w.usizes(&[1, 5]);
        let b = w.into_bytes();
        let e = StateReader::new(&b)
            .indices("nodes", 5)
            .unwrap_err()
            .to_string();
        assert!(e.contains("index 5"), "{e}");
    }

    #[test]
    fn checksum_sees_one_changed_bit() {
        let a = vec![7u8; 1000];
        let mut b = a.clone();
        b[500] ^= 1;
        assert_ne!(fnv1a64(&a), fnv1a64(&b));
    }
}
