//! The serialized FMU state of an FMI 2.0 instance: its [`Snapshot`] in the byte format
//! of [`fmu_model::state`] (magic, version, model identifier, GUID, payload, checksum),
//! checked by [`Snapshot::validate`] on the way in.

use crate::instance::Snapshot;
use crate::model::Model;

pub use fmu_model::state::{FORMAT_VERSION, MAGIC, fnv1a64};

/// Encodes a snapshot of model `M` whose GUID is `guid`.
pub fn encode<M: Model>(snapshot: &Snapshot<M>, guid: &str) -> Result<Vec<u8>, String> {
    fmu_model::state::encode::<M, _>(snapshot, guid)
}

/// Decodes a blob made by [`encode`] for model `M` with GUID `guid`.
pub fn decode<M: Model>(bytes: &[u8], guid: &str) -> Result<Snapshot<M>, String> {
    fmu_model::state::decode::<M, Snapshot<M>>(bytes, guid, Snapshot::validate)
}
