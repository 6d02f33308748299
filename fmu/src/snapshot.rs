//! FMU state: a copy of an instance's model and time, and its self-contained byte form.

use serde::{Deserialize, Serialize};

use crate::Model;
use crate::instance::{Instance, State};

const MAGIC: &[u8; 8] = b"QFMUSTv1";

#[derive(Clone, Serialize, Deserialize)]
pub struct Snapshot<M> {
    model: M,
    time: f64,
    start_time: f64,
    state: State,
    outputs_stale: bool,
}

impl<M: Model> Snapshot<M> {
    pub fn take(instance: &Instance<M>) -> Self {
        Snapshot {
            model: instance.model.clone(),
            time: instance.time,
            start_time: instance.start_time,
            state: instance.state,
            outputs_stale: instance.outputs_stale,
        }
    }

    pub fn restore(&self, instance: &mut Instance<M>) {
        instance.model = self.model.clone();
        instance.time = self.time;
        instance.start_time = self.start_time;
        instance.state = self.state;
        instance.outputs_stale = self.outputs_stale;
    }

    /// Bytes that carry the model's GUID, so that a state is never restored into a
    /// different model.
    pub fn to_bytes(&self, guid: &str) -> Result<Vec<u8>, String> {
        let mut bytes = MAGIC.to_vec();
        bincode::serialize_into(&mut bytes, &(guid, self))
            .map_err(|e| format!("cannot serialize the FMU state: {e}"))?;
        Ok(bytes)
    }

    pub fn from_bytes(bytes: &[u8], guid: &str) -> Result<Self, String> {
        let body = bytes
            .strip_prefix(MAGIC.as_slice())
            .ok_or("these bytes are not a serialized quadfmu FMU state")?;
        let (their_guid, snapshot): (String, Snapshot<M>) = bincode::deserialize(body)
            .map_err(|e| format!("the serialized FMU state is corrupt: {e}"))?;
        if their_guid != guid {
            return Err(format!(
                "the serialized FMU state belongs to the FMU with GUID {their_guid}, not {guid}"
            ));
        }
        Ok(snapshot)
    }
}
