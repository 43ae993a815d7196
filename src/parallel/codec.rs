//! Little-endian byte buffers for what ranks exchange (DE state, contact and link histories).

use crate::core::error::{FracasError, Result};
use crate::core::vec3::V3;

/// A growing buffer.
#[derive(Debug, Default, Clone)]
pub struct Out(pub Vec<u8>);

impl Out {
    /// One byte.
    pub fn u8(&mut self, x: u8) {
        self.0.push(x);
    }
    /// A u32.
    pub fn u32(&mut self, x: u32) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    /// A u64.
    pub fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    /// An f64, bit for bit.
    pub fn f64(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    /// Three f64.
    pub fn v3(&mut self, v: V3) {
        for x in v {
            self.f64(x);
        }
    }
}

/// A reader over received bytes; running out is a format error (never a panic).
#[derive(Debug)]
pub struct In<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> In<'a> {
    /// Reads `b` from the start.
    pub fn new(b: &'a [u8]) -> Self {
        In { b, at: 0 }
    }
    /// Whether everything was read.
    pub fn done(&self) -> bool {
        self.at == self.b.len()
    }
    fn take<const N: usize>(&mut self) -> Result<[u8; N]> {
        let s = self.b.get(self.at..self.at + N).ok_or_else(|| {
            FracasError::format("rank message", format!("truncated at byte {}", self.at))
        })?;
        self.at += N;
        Ok(s.try_into().expect("N bytes"))
    }
    /// One byte.
    pub fn u8(&mut self) -> Result<u8> {
        Ok(self.take::<1>()?[0])
    }
    /// A u32.
    pub fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    /// A u64.
    pub fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    /// An f64.
    pub fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.take()?))
    }
    /// Three f64.
    pub fn v3(&mut self) -> Result<V3> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }
}
