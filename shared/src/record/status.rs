//! The `/status` channel (`lsc.Status`): a [`StatusFrame`] with `state` and `steady_state` by
//! name.

use super::codec::DecodeError;
use crate::protocol::{RunState, StatusFrame};
use serde_json::{Value, json};

/// Encode a status frame: its fields, with `state` and `steady_state` by name.
pub fn encode_status(frame: &StatusFrame) -> Vec<u8> {
    let mut value = serde_json::to_value(frame).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut value {
        m.insert("state".into(), json!(frame.run_state().name()));
        m.insert("steady_state".into(), json!(frame.steady_state_name()));
    }
    serde_json::to_vec(&value).unwrap_or_default()
}

/// Decode a status frame (checks the version). `state` and `steady_state` are read by name, or
/// as the codes that recordings made before held.
pub fn decode_status(bytes: &[u8]) -> Result<StatusFrame, DecodeError> {
    let mut value: Value = serde_json::from_slice(bytes)?;
    let bad = |field: &str, name: &str, allowed: String| {
        DecodeError::Json(<serde_json::Error as serde::de::Error>::custom(format!(
            "status {field} = {name:?}: allowed {allowed}"
        )))
    };
    if let Some(Value::String(name)) = value.get("state").cloned() {
        let state = RunState::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| bad("state", &name, RunState::ALL.map(RunState::name).join(", ")))?;
        value["state"] = json!(state.code());
    }
    if let Some(Value::String(name)) = value.get("steady_state").cloned() {
        let verdict = |code| StatusFrame {
            steady_state: code,
            ..StatusFrame::default()
        };
        let code = (0..3)
            .find(|&c| verdict(c).steady_state_name() == name)
            .ok_or_else(|| {
                let names: Vec<_> = (0..3).map(|c| verdict(c).steady_state_name()).collect();
                bad("steady_state", &name, names.join(", "))
            })?;
        value["steady_state"] = json!(code);
    }
    let frame: StatusFrame = serde_json::from_value(value)?;
    frame.header.check_recorded()?;
    Ok(frame)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::FrameHeader;

    #[test]
    fn status_round_trips_with_states_by_name_and_null_for_non_finite() {
        let mut s = StatusFrame {
            header: FrameHeader::new(3, 400, 0.25),
            kinetic_energy_j: 1.5e-6,
            state: RunState::Paused.code(),
            steady_state: 2,
            ..StatusFrame::default()
        };
        s.eta_s = f64::INFINITY;
        let encoded = encode_status(&s);
        let json: Value = serde_json::from_slice(&encoded).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(json["state"], "paused");
        assert_eq!(json["steady_state"], "drifting");
        assert_eq!(
            json["eta_s"],
            Value::Null,
            "infinity is null, never \"inf\""
        );
        assert_eq!(json["wall_velocity_m_s"], Value::Null);
        let back = decode_status(&encoded).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.header, s.header);
        assert_eq!(back.kinetic_energy_j, 1.5e-6);
        assert!(back.wall_velocity_m_s.is_nan());
        assert!(back.eta_s.is_nan(), "null reads back as NaN");
        assert_eq!(back.run_state(), RunState::Paused);
        assert_eq!(back.steady_state, 2);
    }

    #[test]
    fn status_recorded_before_with_codes_and_inf_still_decodes() {
        let mut old: Value =
            serde_json::from_slice(&encode_status(&StatusFrame::default())).unwrap_or_default();
        old["state"] = json!(RunState::Halted.code());
        old["steady_state"] = json!(1);
        old["eta_s"] = json!("inf");
        let bytes = serde_json::to_vec(&old).unwrap_or_default();
        let back = decode_status(&bytes).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.run_state(), RunState::Halted);
        assert_eq!(back.steady_state_name(), "steady");
        assert_eq!(back.eta_s, f64::INFINITY);
        old["state"] = json!("sleeping");
        let e = decode_status(&serde_json::to_vec(&old).unwrap_or_default())
            .expect_err("unknown state");
        assert!(
            e.to_string()
                .contains("state = \"sleeping\": allowed filling, running, paused"),
            "{e}"
        );
    }
}
