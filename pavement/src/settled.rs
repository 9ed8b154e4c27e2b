//! On-disk cache of the settled DEM state ([`crate::model::Pavement::settle_cached`]).
//!
//! Settling a specimen under gravity with damping (`Pavement::settle`) is a DEM run of its
//! own; its result depends only on the state it starts from and on the engine and contact
//! parameters, so it is cached: a file `settled-<key>.bin` in the cache folder holds the
//! settled state, keyed by a 64-bit hash of
//! - [`SETTLED_FORMAT`];
//! - the settling duration and damping α (bit patterns);
//! - the engine parameters (`dem_engine::Params`: gravity, `dt_safety`, the step in use,
//!   threads and chunks — the results are bitwise reproducible per thread count, not across
//!   counts —, damping, sleeping, …) and the contact law (`CohesiveBurgers`: Burgers
//!   constants, ν, friction, bond reach, strengths, the per-layer materials that
//!   `aggregate_ratio` sets, the clumps' critical stiffness), both by their exact `Debug`
//!   text (Rust prints every `f64` so that it reads back to the same bits);
//! - the whole DEM state before settling (every particle, clump, wall, bond flag and
//!   material of the contact history), serialised: whatever built it — the specimen and
//!   its cache key, the pruning of loose chips, the bonding gap, rigid or bonded
//!   aggregates — is in the key through its result.
//!
//! The grid and the loads are not in it (settling is unloaded), so FMUs that differ only
//! in those share one file.
//!
//! File layout (little-endian): magic `TPSETTLD`, format `u32`, key `u64`, payload length
//! `u64`, payload checksum `u64`, unpacked length `u64`, then the payload: postcard of
//! (largest speed at the end of the damped run, bottom force, the settled
//! `dem_engine::State`) with its runs of zero bytes packed ([`pack`]: zero loads, open
//! pairs' histories, zero velocities are 41 % of the seed-000 layer's state and 74 % of a
//! bonded lattice's). A file with another
//! magic, format or key, a wrong length (truncated) or checksum, or a payload that does not
//! decode or does not fit the model is rejected with the reason, and the state is settled
//! again and the file rewritten (through a temporary name and a rename, so a crash never
//! leaves half a file under the final name).
//!
//! The key covers the inputs of the settling, not the engine's code: a change of the
//! integrator or of a contact law's arithmetic must bump [`SETTLED_FORMAT`].

use std::path::{Path, PathBuf};

use dem_engine::Vector3;
use serde::{Deserialize, Serialize};

use crate::model::DemState;

/// Version of the settled-state file and of the settling procedure: files of another
/// version are rebuilt.
/// 1 (2026-12-20): first version (zero runs packed).
pub const SETTLED_FORMAT: u32 = 1;

const MAGIC: [u8; 8] = *b"TPSETTLD";
/// magic, format, key, payload length, checksum, unpacked length
pub const HEADER: usize = 8 + 4 + 8 + 8 + 8 + 8;

/// Shortest run of zero bytes that [`pack`] encodes as a run.
const ZERO_RUN: usize = 8;

fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn get_varint(src: &[u8], at: &mut usize) -> Option<u64> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let b = *src.get(*at)?;
        *at += 1;
        v |= u64::from(b & 0x7f) << shift;
        if b < 0x80 {
            return Some(v);
        }
    }
    None
}

/// Packs the runs of at least 8 zero bytes of `src`: a sequence of (literal length as a
/// LEB128 varint, the literal bytes, length of the zero run that follows as a varint).
pub fn pack(src: &[u8]) -> Vec<u8> {
    let n = src.len();
    let mut out = Vec::with_capacity(n / 2 + 16);
    let mut i = 0;
    while i < n {
        // the literal runs up to the next zero run of ZERO_RUN bytes or more
        let (mut j, mut zeros) = (i, 0);
        while j < n {
            if src[j] != 0 {
                j += 1;
                continue;
            }
            let end = j + src[j..].iter().take_while(|&&b| b == 0).count();
            if end - j >= ZERO_RUN {
                zeros = end - j;
                break;
            }
            j = end;
        }
        put_varint(&mut out, (j - i) as u64);
        out.extend_from_slice(&src[i..j]);
        put_varint(&mut out, zeros as u64);
        i = j + zeros;
    }
    out
}

/// Inverse of [`pack`] for an unpacked length `len`; the error says what is malformed.
pub fn unpack(src: &[u8], len: usize) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(len);
    let mut at = 0;
    let bad = |what: &str, at: usize| format!("packed payload malformed at byte {at}: {what}");
    while at < src.len() {
        let lit = get_varint(src, &mut at).ok_or_else(|| bad("literal length", at))?;
        let lit = usize::try_from(lit).map_err(|_| bad("literal length", at))?;
        let bytes = src
            .get(at..at.saturating_add(lit))
            .ok_or_else(|| bad("literal past the end", at))?;
        at += lit;
        let zeros = get_varint(src, &mut at).ok_or_else(|| bad("zero-run length", at))?;
        let zeros = usize::try_from(zeros).map_err(|_| bad("zero-run length", at))?;
        if out.len().saturating_add(lit).saturating_add(zeros) > len {
            return Err(bad("longer than the unpacked length", at));
        }
        out.extend_from_slice(bytes);
        out.resize(out.len() + zeros, 0);
    }
    if out.len() != len {
        return Err(format!(
            "packed payload unpacks to {} bytes, the header says {len}",
            out.len()
        ));
    }
    Ok(out)
}

/// How [`crate::model::Pavement::settle_cached`] obtained the settled state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SettleSource {
    /// Read from a valid cache file.
    Loaded,
    /// Settled: there was no cache file.
    Settled,
    /// Settled again: the cache file was rejected for this reason.
    Rebuilt(String),
}

/// What [`crate::model::Pavement::settle_cached`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleReport {
    /// Largest speed at the end of the damped run [m/s] (as [`crate::model::Pavement::settle`]).
    pub vmax: f64,
    /// Bottom force at the end of the damped run [N].
    pub bottom: Vector3<f64>,
    /// Loaded, settled or settled again.
    pub source: SettleSource,
    /// The cache file.
    pub path: PathBuf,
    /// Size of the cache file [bytes] (read or written; 0 if it could not be written).
    pub bytes: usize,
    /// The cache file could not be written (the settled state is valid; the next run
    /// settles again): what failed, naming the path.
    pub write_error: Option<String>,
}

impl SettleReport {
    /// One line for a log: where the settled state came from and any problem with the file.
    pub fn message(&self) -> String {
        let p = self.path.display();
        let how = match &self.source {
            SettleSource::Loaded => format!("settled state loaded from {p} ({} bytes)", self.bytes),
            SettleSource::Settled => format!("specimen settled (no cache file {p})"),
            SettleSource::Rebuilt(why) => {
                format!("settled-state cache {p} rejected ({why}): specimen settled again")
            }
        };
        match (&self.source, &self.write_error) {
            (_, Some(e)) => format!("{how}; {e}"),
            (SettleSource::Loaded, None) => how,
            (_, None) => format!("{how}; written ({} bytes)", self.bytes),
        }
    }

    /// The message is a warning (a rejected file, a file not written), not information.
    pub fn is_warning(&self) -> bool {
        self.write_error.is_some() || matches!(self.source, SettleSource::Rebuilt(_))
    }
}

/// The cache file of a key in `dir`.
pub fn cache_path(dir: &Path, key: u64) -> PathBuf {
    dir.join(format!("settled-{key:016x}.bin"))
}

/// 64-bit hash of `bytes` continuing from `h` (multiply–xorshift over 8-byte words, the
/// length folded in; not cryptographic). Every step is a bijection of the running value,
/// so two inputs of equal length that differ in one word always hash differently.
pub fn hash_bytes(mut h: u64, bytes: &[u8]) -> u64 {
    let mut mix = |w: u64| {
        h = (h ^ w).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        h ^= h >> 29;
    };
    let mut words = bytes.chunks_exact(8);
    for w in &mut words {
        let mut b = [0u8; 8];
        b.copy_from_slice(w);
        mix(u64::from_le_bytes(b));
    }
    let mut tail = [0u8; 8];
    tail[..words.remainder().len()].copy_from_slice(words.remainder());
    mix(u64::from_le_bytes(tail));
    mix(bytes.len() as u64);
    h
}

/// Starting value of [`hash_bytes`].
pub const HASH_SEED: u64 = 0xcbf2_9ce4_8422_2325;

#[derive(Serialize)]
struct PayloadRef<'a> {
    vmax: f64,
    bottom: [f64; 3],
    state: &'a DemState,
}

/// A decoded cache file.
#[derive(Deserialize)]
pub(crate) struct Payload {
    pub vmax: f64,
    pub bottom: [f64; 3],
    pub state: DemState,
}

/// The file's bytes.
pub(crate) fn encode(
    key: u64,
    vmax: f64,
    bottom: Vector3<f64>,
    state: &DemState,
) -> Result<Vec<u8>, String> {
    let payload = postcard::to_stdvec(&PayloadRef {
        vmax,
        bottom: [bottom.x, bottom.y, bottom.z],
        state,
    })
    .map_err(|e| format!("the settled state could not be serialised: {e}"))?;
    let packed = pack(&payload);
    let mut out = Vec::with_capacity(HEADER + packed.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&SETTLED_FORMAT.to_le_bytes());
    out.extend_from_slice(&key.to_le_bytes());
    out.extend_from_slice(&(packed.len() as u64).to_le_bytes());
    out.extend_from_slice(&hash_bytes(HASH_SEED, &packed).to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&packed);
    Ok(out)
}

/// Checks a file's header, length and checksum against `key` and decodes it; the error
/// says what was wrong.
pub(crate) fn decode(bytes: &[u8], key: u64) -> Result<Payload, String> {
    if bytes.len() < HEADER {
        return Err(format!(
            "{} bytes, shorter than the {HEADER}-byte header",
            bytes.len()
        ));
    }
    let word = |at: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&bytes[at..at + 8]);
        u64::from_le_bytes(b)
    };
    if bytes[..8] != MAGIC {
        return Err("not a settled-state file (magic)".to_string());
    }
    let format = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if format != SETTLED_FORMAT {
        return Err(format!(
            "format {format}, this build reads {SETTLED_FORMAT}"
        ));
    }
    let file_key = word(12);
    if file_key != key {
        return Err(format!(
            "key {file_key:016x} in the file, {key:016x} expected (parameters differ)"
        ));
    }
    let len = word(20);
    let payload = &bytes[HEADER..];
    if payload.len() as u64 != len {
        return Err(format!(
            "payload of {} bytes, the header says {len} (truncated or extended)",
            payload.len()
        ));
    }
    let sum = hash_bytes(HASH_SEED, payload);
    if sum != word(28) {
        return Err(format!(
            "checksum {sum:016x}, the header says {:016x} (corrupt)",
            word(28)
        ));
    }
    let unpacked = usize::try_from(word(36))
        .map_err(|_| format!("unpacked length {} too large", word(36)))
        .and_then(|len| unpack(payload, len))?;
    postcard::from_bytes(&unpacked).map_err(|e| format!("payload does not decode: {e}"))
}

/// A temporary name next to `path` that no other writer uses at the same time (process id
/// and a per-process counter: two instances in one process may write the same file at
/// once, e.g. a master instantiating two equal FMUs on two threads).
pub(crate) fn unique_tmp(path: &Path) -> PathBuf {
    static COUNT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".{}-{k}.tmp", std::process::id()));
    path.with_file_name(name)
}

/// Writes `bytes` to `path` through a temporary file and a rename, creating the folder;
/// the error names the path and what failed.
pub(crate) fn write(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cache folder {} could not be created: {e}", dir.display()))?;
    }
    let tmp = unique_tmp(path);
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!("cache file {} could not be written: {e}", path.display())
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hash_sees_every_word_the_tail_and_the_length() {
        let a = vec![7u8; 45];
        let h = hash_bytes(HASH_SEED, &a);
        for k in [0, 8, 39, 44] {
            let mut b = a.clone();
            b[k] ^= 0x10;
            assert_ne!(hash_bytes(HASH_SEED, &b), h, "byte {k}");
        }
        // a zero tail byte more is a different input
        let mut c = a.clone();
        c.push(0);
        assert_ne!(hash_bytes(HASH_SEED, &c), h);
        assert_eq!(hash_bytes(HASH_SEED, &a), h);
    }

    #[test]
    fn packing_round_trips_and_shrinks_zero_runs() {
        let mut src = Vec::new();
        for k in 0..200u32 {
            src.extend_from_slice(&f64::from(k).to_le_bytes()); // a few zero bytes inside
            src.extend(std::iter::repeat_n(0u8, (k % 23) as usize)); // runs around 8
            src.push((k % 7) as u8);
        }
        src.extend(std::iter::repeat_n(0u8, 1000)); // a zero tail
        for s in [&src[..], &src[..1], &[][..], &[0u8; 7][..], &[0u8; 9][..]] {
            assert_eq!(unpack(&pack(s), s.len()).unwrap(), s);
        }
        let packed = pack(&src);
        assert!(
            packed.len() < src.len() / 2,
            "{} of {}",
            packed.len(),
            src.len()
        );
        // a wrong length or a cut stream is refused, not padded
        assert!(
            unpack(&packed, src.len() + 1)
                .unwrap_err()
                .contains("header says")
        );
        assert!(
            unpack(&packed, src.len() - 1)
                .unwrap_err()
                .contains("longer")
        );
        let cut = unpack(&packed[..packed.len() / 2], src.len()).unwrap_err();
        assert!(
            cut.contains("malformed") || cut.contains("header says"),
            "{cut}"
        );
    }

    #[test]
    fn temporary_names_are_unique_and_beside_the_file() {
        let p = Path::new("/some/dir/settled-00ff.bin");
        let (a, b) = (unique_tmp(p), unique_tmp(p));
        assert_ne!(a, b);
        assert_eq!(a.parent(), p.parent());
        let name = a.file_name().unwrap().to_string_lossy().to_string();
        assert!(
            name.starts_with("settled-00ff.bin.") && name.ends_with(".tmp"),
            "{name}"
        );
    }

    #[test]
    fn a_bad_header_is_refused_with_its_reason() {
        let short = decode(&[1, 2, 3], 5).err().unwrap();
        assert!(short.contains("header"), "{short}");
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&(SETTLED_FORMAT + 1).to_le_bytes());
        bytes.resize(HEADER, 0);
        let format = decode(&bytes, 0).err().unwrap();
        assert!(format.contains("format"), "{format}");
        bytes[..8].copy_from_slice(b"NOTMAGIC");
        let magic = decode(&bytes, 0).err().unwrap();
        assert!(magic.contains("magic"), "{magic}");
    }
}
