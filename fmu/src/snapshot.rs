//! FMU state: a copy of an instance's model and time, and its self-contained byte form.
//!
//! Serialized states are
//! `b"QFMUST"`, format version (u16 LE), payload length (u64 LE), then the payload:
//! postcard of (GUID, layout tag), then postcard of the snapshot (read only when the
//! first two match). The GUID ties the bytes to one FMU (its
//! interface and start values); the layout tag to one memory layout of the model's
//! data, which can change while the GUID does not. The length lets a master hand back a
//! larger vector than the state needs.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::Model;
use crate::instance::{Instance, State};

const MAGIC: &[u8; 6] = b"QFMUST";
const FORMAT: u16 = 2;
const HEADER: usize = MAGIC.len() + 2 + 8;

#[derive(Clone, Serialize, Deserialize)]
pub struct Snapshot<M> {
    model: M,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    state: State,
    outputs_stale: bool,
}

/// A tag of the layout of `M`'s serialized data: a digest of the structure serde sees
/// (type and field names, field types, array lengths), traced from `sample`.
pub fn layout_of<M: Model>(sample: &M) -> Result<String, String> {
    use serde_reflection::{Samples, Tracer, TracerConfig};
    let snapshot = Snapshot {
        model: sample.clone(),
        time: 0.0,
        start_time: 0.0,
        stop_time: Some(0.0),
        state: State::Instantiated,
        outputs_stale: false,
    };
    let mut tracer = Tracer::new(TracerConfig::default());
    let mut samples = Samples::new();
    let (format, _) = tracer
        .trace_value(&mut samples, &snapshot)
        .map_err(|e| format!("cannot trace the layout of the FMU state: {e}"))?;
    let text = format!("{format:?} {:?}", tracer.registry_unchecked());
    let digest = Sha256::digest(text.as_bytes());
    Ok(digest.iter().take(8).map(|b| format!("{b:02x}")).collect())
}

impl<M: Model> Snapshot<M> {
    /// The instance's data; its deferred outputs must be complete (see
    /// [`Instance::complete_outputs`]), as a restored instance has them.
    pub fn take(instance: &Instance<M>) -> Self {
        debug_assert!(!instance.deferred_pending);
        Snapshot {
            model: instance.model.clone(),
            time: instance.time,
            start_time: instance.start_time,
            stop_time: instance.stop_time,
            state: instance.state,
            outputs_stale: instance.outputs_stale,
        }
    }

    pub fn restore(&self, instance: &mut Instance<M>) {
        instance.model = self.model.clone();
        instance.time = self.time;
        instance.start_time = self.start_time;
        instance.stop_time = self.stop_time;
        instance.state = self.state;
        instance.outputs_stale = self.outputs_stale;
        instance.deferred_pending = false;
    }

    pub fn to_bytes(&self, guid: &str, layout: &str) -> Result<Vec<u8>, String> {
        let cannot = |e: postcard::Error| format!("cannot serialize the FMU state: {e}");
        let mut payload = postcard::to_allocvec(&(guid, layout)).map_err(cannot)?;
        payload.extend(postcard::to_allocvec(self).map_err(cannot)?);
        let mut bytes = Vec::with_capacity(HEADER + payload.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&FORMAT.to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&payload);
        Ok(bytes)
    }

    pub fn from_bytes(bytes: &[u8], guid: &str, layout: &str) -> Result<Self, String> {
        let rest = bytes
            .strip_prefix(MAGIC.as_slice())
            .ok_or("these bytes are not a serialized quadfmu FMU state")?;
        if rest.len() < 10 {
            return Err("the serialized FMU state is corrupt: it ends in its header".into());
        }
        let format = u16::from_le_bytes([rest[0], rest[1]]);
        if format != FORMAT {
            return Err(format!(
                "the serialized FMU state has format {format}; this FMU reads format {FORMAT}"
            ));
        }
        let mut length = [0u8; 8];
        length.copy_from_slice(&rest[2..10]);
        let length = u64::from_le_bytes(length);
        let payload = &rest[10..];
        if length > payload.len() as u64 {
            return Err(format!(
                "the serialized FMU state is corrupt: {} bytes of {length} are there",
                payload.len()
            ));
        }
        let corrupt = |e: postcard::Error| format!("the serialized FMU state is corrupt: {e}");
        let ((their_guid, their_layout), data): ((String, String), _) =
            postcard::take_from_bytes(&payload[..length as usize]).map_err(corrupt)?;
        if their_guid != guid {
            return Err(format!(
                "the serialized FMU state belongs to the FMU with GUID {their_guid}, not {guid}"
            ));
        }
        if their_layout != layout {
            return Err(format!(
                "the serialized FMU state was written by a build of {} whose data layout \
                 ({their_layout}) differs from this binary's ({layout}); it cannot be read",
                M::INFO.model_identifier
            ));
        }
        postcard::from_bytes(data).map_err(corrupt)
    }
}
