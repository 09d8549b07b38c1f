//! ROS parameter readers shared by the nodes (ROS code, so not part of the ROS-free core). A
//! parameter that is not set takes the caller's documented default; a parameter that is set with the wrong type, or a non-finite number, is an error naming it.
//!
//! Every reader takes the parameter's meaning along with its name and default: the one place a
//! node reads a parameter is also where it is documented. `--help` ([`crate::node::help`])
//! runs a node's own reading code in *describing* mode ([`describing`]): each reader then
//! records (name, type, default, meaning) and returns the default, without a master.

use std::sync::Mutex;

/// One parameter as a node reads it: what `--help` prints.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDoc {
    pub name: String,
    pub kind: String,
    pub default: String,
    pub meaning: String,
}

/// `Some` while a node's readers are being described (`--help`): the parameters recorded so far.
static DESCRIBED: Mutex<Option<Vec<ParamDoc>>> = Mutex::new(None);

/// Runs `read` (a node's parameter reading) in describing mode and returns what it read, in
/// the order read (each name once), with `read`'s result.
pub fn describing<R>(read: impl FnOnce() -> R) -> (Vec<ParamDoc>, R) {
    *DESCRIBED.lock().unwrap_or_else(|p| p.into_inner()) = Some(Vec::new());
    let result = read();
    let docs = DESCRIBED.lock().unwrap_or_else(|p| p.into_inner()).take().unwrap_or_default();
    (docs, result)
}

/// True inside [`describing`] (`--help`): a required parameter may then be left empty.
pub fn describing_now() -> bool {
    DESCRIBED.lock().unwrap_or_else(|p| p.into_inner()).is_some()
}

/// A reader's first step: in describing mode, records the parameter and returns true (the
/// reader then returns its default without asking the master); else false. Readers of their own
/// kind (a node's custom reader) call it too.
pub fn describe(name: &str, kind: &str, default: &str, meaning: &str) -> bool {
    let mut described = DESCRIBED.lock().unwrap_or_else(|p| p.into_inner());
    let Some(list) = described.as_mut() else { return false };
    if !list.iter().any(|p| p.name == name) {
        list.push(ParamDoc { name: name.into(), kind: kind.into(), default: default.into(), meaning: meaning.into() });
    }
    true
}

/// Reads one parameter: `None` when it is not set, an error naming it when its type is wrong.
fn raw<T: serde::de::DeserializeOwned>(name: &str) -> Result<Option<T>, String> {
    let p = rosrust::param(name).ok_or_else(|| format!("parameter {name}: invalid name"))?;
    if !p.exists().unwrap_or(false) {
        return Ok(None);
    }
    p.get::<T>().map(Some).map_err(|e| format!("parameter {name}: wrong type: {e}"))
}

/// A parameter of type `T` (named `kind` in `--help`): `None` when it is not set (the caller's
/// default, described as `default`), an error naming it when its type is wrong.
pub fn param<T: serde::de::DeserializeOwned>(
    name: &str,
    kind: &str,
    default: &str,
    meaning: &str,
) -> Result<Option<T>, String> {
    if describe(name, kind, default, meaning) {
        return Ok(None);
    }
    raw(name)
}

/// A finite number (an integer is accepted: YAML writes `1` for 1.0), or `default` when not set.
pub fn param_f64(name: &str, default: f64, meaning: &str) -> Result<f64, String> {
    if describe(name, "number", &default.to_string(), meaning) {
        return Ok(default);
    }
    let value = match raw::<f64>(name) {
        Ok(v) => v,
        Err(_) => {
            raw::<i32>(name).map(|v| v.map(f64::from)).map_err(|_| format!("parameter {name}: expected a number"))?
        }
    };
    match value {
        None => Ok(default),
        Some(v) if v.is_finite() => Ok(v),
        Some(v) => Err(format!("parameter {name}: {v} is not finite")),
    }
}

/// One number per joint (chain order): a number (the same for every joint) or a list of
/// `DOF` numbers, or `default` for every joint when not set. Each must be finite; the caller's
/// library rule checks the values.
pub fn param_per_joint(
    name: &str,
    default: f64,
    meaning: &str,
) -> Result<motomini_dik::kinematics::JointVector, String> {
    use motomini_dik::kinematics::{JointVector, DOF};
    let kind = format!("number, or list of {DOF} numbers (one per joint)");
    if describe(name, &kind, &default.to_string(), meaning) {
        return Ok(JointVector::from_element(default));
    }
    if let Ok(v) = param_f64(name, default, meaning) {
        return Ok(JointVector::from_element(v));
    }
    let list = raw::<Vec<f64>>(name)
        .or_else(|_| raw::<Vec<i32>>(name).map(|v| v.map(|v| v.into_iter().map(f64::from).collect())))
        .map_err(|_| format!("parameter {name}: expected a number or a list of {DOF} numbers"))?
        .unwrap_or_else(|| vec![default; DOF]);
    if list.len() != DOF {
        return Err(format!("parameter {name}: {} values, expected {DOF} (one per joint)", list.len()));
    }
    if let Some((joint, v)) = list.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(format!("parameter {name}: joint {joint}'s value {v} is not finite"));
    }
    Ok(JointVector::from_row_slice(&list))
}

/// A number parameter > 0 (a node's own, no library rule checks it).
pub fn param_positive(name: &str, default: f64, meaning: &str) -> Result<f64, String> {
    let v = param_f64(name, default, meaning)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("parameter {name}: {v} must be > 0"))
    }
}

/// A whole number parameter in [lo, hi].
pub fn param_whole(name: &str, default: usize, lo: f64, hi: f64, meaning: &str) -> Result<usize, String> {
    let n = param_f64(name, default as f64, meaning)?;
    if (lo..=hi).contains(&n) && n.fract() == 0.0 {
        Ok(n as usize)
    } else {
        Err(format!("parameter {name}: {n} must be a whole number in [{lo}, {hi}]"))
    }
}

/// An integer, or `default` when not set.
pub fn param_i32(name: &str, default: i32, meaning: &str) -> Result<i32, String> {
    if describe(name, "integer", &default.to_string(), meaning) {
        return Ok(default);
    }
    Ok(raw::<i32>(name)?.unwrap_or(default))
}

/// `true` or `false`, or `default` when not set.
pub fn param_bool(name: &str, default: bool, meaning: &str) -> Result<bool, String> {
    if describe(name, "bool", &default.to_string(), meaning) {
        return Ok(default);
    }
    Ok(raw::<bool>(name).map_err(|_| format!("parameter {name}: expected true or false"))?.unwrap_or(default))
}

/// A string, or `None` when not set (`default` says what that means). A number is taken as its
/// text, since a value like `latency_compensation: 0.2` arrives as a number.
pub fn param_string(name: &str, default: &str, meaning: &str) -> Result<Option<String>, String> {
    if describe(name, "string", default, meaning) {
        return Ok(None);
    }
    match raw::<String>(name) {
        Ok(s) => Ok(s),
        Err(_) => raw::<f64>(name)
            .map(|v| v.map(|v| v.to_string()))
            .map_err(|_| format!("parameter {name}: expected a string")),
    }
}

/// A string, or `default` when not set.
pub fn param_string_or(name: &str, default: &str, meaning: &str) -> Result<String, String> {
    let shown = if default.is_empty() { "\"\"" } else { default };
    Ok(param_string(name, shown, meaning)?.unwrap_or_else(|| default.to_string()))
}

/// The kinematic chain `base` -> `tip` of the URDF in parameter `name` (a string holding the
/// URDF's XML), and whether it came from there: the bundled MotoMINI URDF when the parameter
/// is not set. Set with another type, or not a URDF with those frames: an error naming it.
pub fn robot_chain(name: &str, base: &str, tip: &str) -> Result<(motomini_dik::kinematics::Chain, bool), String> {
    use motomini_dik::kinematics::{Chain, MOTOMINI_URDF};
    let xml = param::<String>(
        name,
        "string (URDF XML)",
        "unset: the bundled urdf/motomini.urdf",
        "the robot's URDF: joint limits and kinematics",
    )
    .map_err(|e| {
        let detail = e.rsplit(": ").next().unwrap_or_default().to_string();
        format!("parameter {name}: set, but not a string: expected the URDF text ({detail})")
    })?;
    match xml {
        Some(xml) => {
            Chain::from_urdf_str(&xml, name, base, tip).map(|c| (c, true)).map_err(|e| format!("parameter {name}: {e}"))
        }
        None => Chain::from_urdf_str(MOTOMINI_URDF, "the bundled urdf/motomini.urdf", base, tip)
            .map(|c| (c, false))
            .map_err(|e| e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn describing_records_each_reader_once_and_returns_the_defaults_without_a_master() {
        let (docs, got) = describing(|| {
            let a = param_f64("~a", 0.5, "a number").unwrap();
            let b = param_bool("~b", true, "a flag").unwrap();
            let c = param_string_or("~c", "", "a text").unwrap();
            let again = param_f64("~a", 0.5, "a number").unwrap();
            (a, b, c, again)
        });
        assert_eq!(got, (0.5, true, String::new(), 0.5));
        let names: Vec<&str> = docs.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["~a", "~b", "~c"]);
        assert_eq!(
            (docs[0].kind.as_str(), docs[0].default.as_str(), docs[0].meaning.as_str()),
            ("number", "0.5", "a number")
        );
        assert_eq!(docs[2].default, "\"\"");
        // Describing ends with the call: a reader outside it is not recorded.
        assert!(!describe("~d", "number", "1", "not recorded"));
    }
}
