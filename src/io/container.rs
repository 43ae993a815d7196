//! The fracas file container, version 1, used for scenes (`.fracas`) and checkpoints.
//!
//! Layout (all integers little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `\x89FRACAS\n` |
//! | 4 | format version (u32, = 1) |
//! | 4 | kind (u32): 1 scene, 2 checkpoint |
//! | 8 | header length H (u64) |
//! | 8 | payload length P (u64) |
//! | 8 | payload checksum (u64, FNV-1a over 8-byte words, see [`checksum`]) |
//! | H | header: UTF-8 JSON (materials, walls, settings, run counters, array table) |
//! | 0–7 | zero padding to a multiple of 8 |
//! | P | payload: the arrays, raw little-endian, each at the offset its table entry gives |
//!
//! Each array entry is `{"name", "dtype" ("f64"|"u64"|"u32"|"u8"), "shape" [rows, cols],
//! "offset"}` (offset from the payload start, 8-aligned). Readers check the magic, version,
//! kind, lengths against the file size (truncation), the checksum (corruption), and every
//! array's dtype, shape and bounds, and name what is wrong. A million DEs (~90 MB) load in
//! well under a second: the payload is read in one call and decoded with `from_le_bytes`.

use crate::core::error::{FracasError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Magic bytes opening every fracas file.
pub const MAGIC: &[u8; 8] = b"\x89FRACAS\n";
/// Current format version.
pub const VERSION: u32 = 2;
const FIXED: usize = 40;

/// What a file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A scene description.
    Scene = 1,
    /// A checkpoint (scene + run state).
    Checkpoint = 2,
}

/// Element type of an array.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dtype {
    /// IEEE double.
    F64,
    /// Unsigned 64-bit.
    U64,
    /// Unsigned 32-bit.
    U32,
    /// Byte.
    U8,
}

impl Dtype {
    fn size(self) -> usize {
        match self {
            Dtype::F64 | Dtype::U64 => 8,
            Dtype::U32 => 4,
            Dtype::U8 => 1,
        }
    }
}

/// One entry of the array table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArrayDesc {
    /// Array name.
    pub name: String,
    /// Element type.
    pub dtype: Dtype,
    /// Rows, columns.
    pub shape: [u64; 2],
    /// Byte offset in the payload.
    pub offset: u64,
}

/// FNV-1a over 8-byte little-endian words (the tail zero-padded): fast, and any flipped or
/// missing byte changes it.
pub fn checksum(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut chunks = data.chunks_exact(8);
    for c in &mut chunks {
        h ^= u64::from_le_bytes(c.try_into().expect("8 bytes"));
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    let rest = chunks.remainder();
    if !rest.is_empty() {
        let mut w = [0u8; 8];
        w[..rest.len()].copy_from_slice(rest);
        h ^= u64::from_le_bytes(w);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h ^ data.len() as u64
}

/// Builds a file: header metadata plus arrays.
#[derive(Default)]
pub struct Writer {
    arrays: Vec<ArrayDesc>,
    payload: Vec<u8>,
}

impl Writer {
    fn push(
        &mut self,
        name: &str,
        dtype: Dtype,
        rows: usize,
        cols: usize,
        bytes: impl Iterator<Item = u8>,
    ) {
        while self.payload.len() % 8 != 0 {
            self.payload.push(0);
        }
        let offset = self.payload.len() as u64;
        self.payload.extend(bytes);
        self.arrays.push(ArrayDesc {
            name: name.into(),
            dtype,
            shape: [rows as u64, cols as u64],
            offset,
        });
    }
    /// Adds an (n, 3) f64 array.
    pub fn v3(&mut self, name: &str, a: &[[f64; 3]]) {
        self.f64_rows(name, a);
    }
    /// Adds an (n, K) f64 array from rows.
    pub fn f64_rows<const K: usize>(&mut self, name: &str, a: &[[f64; K]]) {
        self.push(
            name,
            Dtype::F64,
            a.len(),
            K,
            a.iter()
                .flat_map(|v| v.iter().flat_map(|x| x.to_le_bytes())),
        );
    }
    /// Adds an (n, cols) f64 array from its rows laid end to end.
    pub fn f64_matrix(&mut self, name: &str, cols: usize, a: &[f64]) {
        debug_assert!(cols > 0 && a.len() % cols == 0);
        self.push(
            name,
            Dtype::F64,
            a.len() / cols,
            cols,
            a.iter().flat_map(|x| x.to_le_bytes()),
        );
    }
    /// Adds an (n, 1) f64 array.
    pub fn f64s(&mut self, name: &str, a: &[f64]) {
        self.push(
            name,
            Dtype::F64,
            a.len(),
            1,
            a.iter().flat_map(|x| x.to_le_bytes()),
        );
    }
    /// Adds an (n, 1) u64 array.
    pub fn u64s(&mut self, name: &str, a: &[u64]) {
        self.push(
            name,
            Dtype::U64,
            a.len(),
            1,
            a.iter().flat_map(|x| x.to_le_bytes()),
        );
    }
    /// Adds an (n, k) u32 array from rows.
    pub fn u32s<const K: usize>(&mut self, name: &str, a: &[[u32; K]]) {
        self.push(
            name,
            Dtype::U32,
            a.len(),
            K,
            a.iter()
                .flat_map(|v| v.iter().flat_map(|x| x.to_le_bytes())),
        );
    }
    /// Adds an (n, 1) u8 array.
    pub fn u8s(&mut self, name: &str, a: &[u8]) {
        self.push(name, Dtype::U8, a.len(), 1, a.iter().copied());
    }

    /// Writes the file atomically (temporary file, then rename). `meta` is the JSON header
    /// without the array table, which is added under "arrays".
    pub fn write(self, path: &Path, kind: Kind, mut meta: serde_json::Value) -> Result<()> {
        meta["arrays"] = serde_json::to_value(&self.arrays).expect("array table serialises");
        let header = serde_json::to_vec(&meta).expect("header serialises");
        let mut out = Vec::with_capacity(FIXED + header.len() + 8 + self.payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(kind as u32).to_le_bytes());
        out.extend_from_slice(&(header.len() as u64).to_le_bytes());
        out.extend_from_slice(&(self.payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&checksum(&self.payload).to_le_bytes());
        out.extend_from_slice(&header);
        while out.len() % 8 != 0 {
            out.push(0);
        }
        out.extend_from_slice(&self.payload);
        let tmp = path.with_extension("partial");
        std::fs::write(&tmp, &out).map_err(|e| FracasError::io(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| FracasError::io(path, e))
    }
}

/// A file read into memory and checked.
pub struct Reader {
    path: String,
    /// The JSON header.
    pub meta: serde_json::Value,
    /// The file kind.
    pub kind: Kind,
    arrays: Vec<ArrayDesc>,
    payload: Vec<u8>,
}

impl Reader {
    /// Reads and checks `path` (magic, version, lengths, checksum, array table).
    pub fn open(path: &Path) -> Result<Reader> {
        let p = path.display().to_string();
        let bad = |why: String| FracasError::format(p.clone(), why);
        let data = std::fs::read(path).map_err(|e| FracasError::io(path, e))?;
        if data.len() < FIXED {
            return Err(bad(format!(
                "file is {} bytes, shorter than the {FIXED}-byte preamble (truncated?)",
                data.len()
            )));
        }
        if &data[..8] != MAGIC {
            return Err(bad("not a fracas file (bad magic bytes)".into()));
        }
        let u32_at = |o: usize| u32::from_le_bytes(data[o..o + 4].try_into().expect("4 bytes"));
        let u64_at = |o: usize| u64::from_le_bytes(data[o..o + 8].try_into().expect("8 bytes"));
        let version = u32_at(8);
        if version != VERSION {
            return Err(bad(format!(
                "format version {version}, this fracas reads version {VERSION}"
            )));
        }
        let kind = match u32_at(12) {
            1 => Kind::Scene,
            2 => Kind::Checkpoint,
            k => {
                return Err(bad(format!(
                    "unknown file kind {k}, expected 1 (scene) or 2 (checkpoint)"
                )))
            }
        };
        let (hlen, plen, sum) = (u64_at(16), u64_at(24), u64_at(32));
        let start = (FIXED as u64).checked_add(hlen).map(|s| s.div_ceil(8) * 8);
        let expected = start.and_then(|s| s.checked_add(plen));
        if expected != Some(data.len() as u64) {
            return Err(bad(format!(
                "file is {} bytes but its preamble announces {} (truncated or corrupt)",
                data.len(),
                expected.map_or("an impossible size".to_string(), |e| e.to_string())
            )));
        }
        let start = start.expect("checked above") as usize;
        let payload = data[start..].to_vec();
        if checksum(&payload) != sum {
            return Err(bad("payload checksum mismatch (corrupt file)".into()));
        }
        let meta: serde_json::Value = serde_json::from_slice(&data[FIXED..FIXED + hlen as usize])
            .map_err(|e| bad(format!("header is not valid JSON: {e}")))?;
        let arrays: Vec<ArrayDesc> =
            serde_json::from_value(meta.get("arrays").cloned().unwrap_or_default())
                .map_err(|e| bad(format!("header field arrays: {e}")))?;
        for a in &arrays {
            let n = a.shape[0]
                .checked_mul(a.shape[1])
                .and_then(|n| n.checked_mul(a.dtype.size() as u64));
            let end = n.and_then(|n| n.checked_add(a.offset));
            if end.is_none_or(|e| e > payload.len() as u64) {
                return Err(bad(format!(
                    "array {} (shape {:?}) runs past the payload",
                    a.name, a.shape
                )));
            }
        }
        Ok(Reader {
            path: p,
            meta,
            kind,
            arrays,
            payload,
        })
    }

    /// Error about this file.
    pub fn error(&self, why: impl Into<String>) -> FracasError {
        FracasError::format(self.path.clone(), why)
    }

    /// Whether the file holds array `name`.
    pub fn has(&self, name: &str) -> bool {
        self.arrays.iter().any(|a| a.name == name)
    }

    /// Deserialises header field `key`.
    pub fn field<T: serde::de::DeserializeOwned>(&self, key: &str) -> Result<T> {
        let v = self
            .meta
            .get(key)
            .cloned()
            .ok_or_else(|| self.error(format!("header has no field {key}")))?;
        serde_json::from_value(v).map_err(|e| self.error(format!("header field {key}: {e}")))
    }

    fn raw(
        &self,
        name: &str,
        dtype: Dtype,
        rows: Option<usize>,
        cols: usize,
    ) -> Result<(&[u8], usize)> {
        let a = self
            .arrays
            .iter()
            .find(|a| a.name == name)
            .ok_or_else(|| self.error(format!("array {name} is missing")))?;
        if a.dtype != dtype
            || a.shape[1] != cols as u64
            || rows.is_some_and(|r| a.shape[0] != r as u64)
        {
            return Err(self.error(format!(
                "array {name} is {:?} with shape {:?}, expected {:?} with shape [{}, {cols}]",
                a.dtype,
                a.shape,
                dtype,
                rows.map_or("any".to_string(), |r| r.to_string())
            )));
        }
        let len = a.shape[0] as usize * cols * dtype.size();
        Ok((
            &self.payload[a.offset as usize..a.offset as usize + len],
            a.shape[0] as usize,
        ))
    }

    /// An (n, 3) f64 array; `rows` is the expected n, when known.
    pub fn v3(&self, name: &str, rows: Option<usize>) -> Result<Vec<[f64; 3]>> {
        self.f64_rows::<3>(name, rows)
    }
    /// An (n, K) f64 array.
    pub fn f64_rows<const K: usize>(
        &self,
        name: &str,
        rows: Option<usize>,
    ) -> Result<Vec<[f64; K]>> {
        let (b, _) = self.raw(name, Dtype::F64, rows, K)?;
        Ok(b.chunks_exact(8 * K)
            .map(|c| {
                std::array::from_fn(|k| {
                    f64::from_le_bytes(c[8 * k..8 * k + 8].try_into().expect("8 bytes"))
                })
            })
            .collect())
    }
    /// An (n, cols) f64 array, its rows laid end to end.
    pub fn f64_matrix(&self, name: &str, cols: usize, rows: Option<usize>) -> Result<Vec<f64>> {
        let (b, _) = self.raw(name, Dtype::F64, rows, cols)?;
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }
    /// An (n, 1) f64 array.
    pub fn f64s(&self, name: &str, rows: Option<usize>) -> Result<Vec<f64>> {
        let (b, _) = self.raw(name, Dtype::F64, rows, 1)?;
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }
    /// An (n, 1) u64 array.
    pub fn u64s(&self, name: &str, rows: Option<usize>) -> Result<Vec<u64>> {
        let (b, _) = self.raw(name, Dtype::U64, rows, 1)?;
        Ok(b.chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }
    /// An (n, K) u32 array.
    pub fn u32s<const K: usize>(&self, name: &str, rows: Option<usize>) -> Result<Vec<[u32; K]>> {
        let (b, _) = self.raw(name, Dtype::U32, rows, K)?;
        Ok(b.chunks_exact(4 * K)
            .map(|c| {
                std::array::from_fn(|k| {
                    u32::from_le_bytes(c[4 * k..4 * k + 4].try_into().expect("4 bytes"))
                })
            })
            .collect())
    }
    /// An (n, 1) u8 array.
    pub fn u8s(&self, name: &str, rows: Option<usize>) -> Result<Vec<u8>> {
        Ok(self.raw(name, Dtype::U8, rows, 1)?.0.to_vec())
    }
}
