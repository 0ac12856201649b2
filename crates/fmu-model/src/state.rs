//! The serialized FMU state: a versioned, self-checking byte format.
//!
//! ```text
//! offset  size  field
//! 0       8     magic  b"JDFSTATE"
//! 8       4     format version (u32 LE) = FORMAT_VERSION
//! 12      2     n = length of the model identifier (u16 LE), then n bytes
//! ..      2     m = length of the GUID (u16 LE), then m bytes
//! ..      8     p = payload length (u64 LE), then p bytes: postcard encoding of the
//!               export layer's snapshot (the model and the state machine's state)
//! ..      8     FNV-1a 64 checksum (u64 LE) of every byte before it
//! ```
//! A blob of another model, another GUID (another variable table), another format
//! version, with a wrong length or checksum, whose payload does not decode, or which
//! decodes to a state no instance can be in (the layer's `validate`: the checksum only
//! catches accidents), is refused with a message saying which check failed; nothing is
//! read blindly. Each FMI version's layer has its own payload type: the GUID (or
//! instantiation token) tells them apart.

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::model::Model;

pub const MAGIC: &[u8; 8] = b"JDFSTATE";
/// 2: the snapshot carries the interface (Model Exchange or Co-Simulation) and the
/// phases of Model Exchange.
pub const FORMAT_VERSION: u32 = 2;

/// FNV-1a, 64 bit: the checksum of the format (the one of `jointdf-util`).
pub use jointdf_util::fnv1a64;

/// Encodes a snapshot of model `M` whose GUID is `guid`.
pub fn encode<M: Model, S: Serialize>(snapshot: &S, guid: &str) -> Result<Vec<u8>, String> {
    let payload =
        postcard::to_allocvec(snapshot).map_err(|e| format!("cannot encode state: {e}"))?;
    let id = M::info().model_identifier.as_bytes();
    let mut out = Vec::with_capacity(payload.len() + id.len() + guid.len() + 40);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    for field in [id, guid.as_bytes()] {
        let n = u16::try_from(field.len()).map_err(|_| "identifier too long".to_owned())?;
        out.extend_from_slice(&n.to_le_bytes());
        out.extend_from_slice(field);
    }
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let sum = fnv1a64(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    Ok(out)
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| {
                format!(
                    "truncated state: {what} needs {n} bytes at offset {}, only {} left",
                    self.pos,
                    self.bytes.len() - self.pos
                )
            })?;
        let s = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn u16(&mut self, what: &str) -> Result<usize, String> {
        let b = self.take(2, what)?;
        Ok(usize::from(u16::from_le_bytes([b[0], b[1]])))
    }
}

/// Decodes a blob made by [`encode`] for model `M` with GUID `guid`; `validate` checks
/// the decoded snapshot.
pub fn decode<M: Model, S: DeserializeOwned>(
    bytes: &[u8],
    guid: &str,
    validate: impl FnOnce(&S) -> Result<(), String>,
) -> Result<S, String> {
    let mut r = Reader { bytes, pos: 0 };
    if r.take(8, "the magic number")? != MAGIC {
        return Err("not a jointdf FMU state (bad magic number)".into());
    }
    let v = r.take(4, "the format version")?;
    let version = u32::from_le_bytes([v[0], v[1], v[2], v[3]]);
    if version != FORMAT_VERSION {
        return Err(format!(
            "FMU state format version {version} is not supported (this FMU reads version {FORMAT_VERSION})"
        ));
    }
    let n = r.u16("the model identifier length")?;
    let id = r.take(n, "the model identifier")?;
    let expected = M::info().model_identifier;
    if id != expected.as_bytes() {
        return Err(format!(
            "the state belongs to model \"{}\", not {expected}",
            String::from_utf8_lossy(id)
        ));
    }
    let m = r.u16("the GUID length")?;
    let g = r.take(m, "the GUID")?;
    if g != guid.as_bytes() {
        return Err(format!(
            "the state was saved by another version of {expected} (GUID {}, expected {guid})",
            String::from_utf8_lossy(g)
        ));
    }
    let p = r.take(8, "the payload length")?;
    let p = u64::from_le_bytes(p.try_into().map_err(|_| "bad payload length".to_owned())?);
    let p = usize::try_from(p).map_err(|_| format!("payload length {p} is too large"))?;
    let payload = r.take(p, "the payload")?;
    let body_end = r.pos;
    let sum = r.take(8, "the checksum")?;
    if r.pos != bytes.len() {
        return Err(format!(
            "{} unexpected bytes after the checksum",
            bytes.len() - r.pos
        ));
    }
    let sum = u64::from_le_bytes(sum.try_into().map_err(|_| "bad checksum".to_owned())?);
    if sum != fnv1a64(&bytes[..body_end]) {
        return Err("corrupt FMU state: checksum mismatch".into());
    }
    let (snapshot, rest): (S, &[u8]) = postcard::take_from_bytes(payload)
        .map_err(|e| format!("corrupt FMU state: payload does not decode ({e})"))?;
    if !rest.is_empty() {
        return Err(format!(
            "corrupt FMU state: {} trailing payload bytes",
            rest.len()
        ));
    }
    validate(&snapshot).map_err(|m| format!("corrupt FMU state: {m}"))?;
    Ok(snapshot)
}

/// The times of a saved state, as every layer's snapshot holds them.
pub struct SavedTimes {
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
}

/// The checks every layer makes of a snapshot decoded from bytes, after its own of the
/// phase and interface: times finite and in order (`before_initialization`: the time
/// still the start time; `check_stop`: not after stopTime, Co-Simulation), every
/// settable variable finite and in its declared range, and the model's own
/// ([`Model::validate_restored`], `initialized`: saved after initialization ended).
pub fn check_restored<M: Model>(
    model: &M,
    t: &SavedTimes,
    before_initialization: bool,
    check_stop: bool,
    initialized: bool,
) -> Result<(), String> {
    let (time, t0, last) = (t.time, t.start_time, t.last_successful_time);
    if !(time.is_finite() && t0.is_finite() && last.is_finite()) {
        return Err(format!(
            "time = {time}, startTime = {t0}, lastSuccessfulTime = {last} must be finite"
        ));
    }
    if !(t0 <= time && last <= time) {
        return Err(format!(
            "time = {time} is before startTime = {t0} or lastSuccessfulTime = {last}"
        ));
    }
    if before_initialization && time != t0 {
        return Err(format!(
            "time = {time} differs from startTime = {t0} before initialization"
        ));
    }
    if let Some(stop) = t.stop_time
        && check_stop
        && !(stop.is_finite() && time <= stop + 1e-9 * (1.0 + stop.abs()))
    {
        return Err(format!("time = {time} is after stopTime = {stop}"));
    }
    crate::values::check_settable_values(model)?;
    model.validate_restored(initialized)
}
