//! ROS parameter readers shared by the nodes (ROS code, so not part of the ROS-free core). A
//! parameter that is not set takes the caller's documented default; a parameter that is set with the wrong type, or a non-finite number, is an error naming it.

/// Reads one parameter: `None` when it is not set, an error naming it when its type is wrong.
pub fn param<T: serde::de::DeserializeOwned>(name: &str) -> Result<Option<T>, String> {
    let p = rosrust::param(name).ok_or_else(|| format!("parameter {name}: invalid name"))?;
    if !p.exists().unwrap_or(false) {
        return Ok(None);
    }
    p.get::<T>().map(Some).map_err(|e| format!("parameter {name}: wrong type: {e}"))
}

/// A finite number (an integer is accepted: YAML writes `1` for 1.0), or `default` when not set.
pub fn param_f64(name: &str, default: f64) -> Result<f64, String> {
    let value = match param::<f64>(name) {
        Ok(v) => v,
        Err(_) => {
            param::<i32>(name).map(|v| v.map(f64::from)).map_err(|_| format!("parameter {name}: expected a number"))?
        }
    };
    match value {
        None => Ok(default),
        Some(v) if v.is_finite() => Ok(v),
        Some(v) => Err(format!("parameter {name}: {v} is not finite")),
    }
}

/// `true` or `false`, or `default` when not set.
pub fn param_bool(name: &str, default: bool) -> Result<bool, String> {
    Ok(param::<bool>(name).map_err(|_| format!("parameter {name}: expected true or false"))?.unwrap_or(default))
}

/// A string, or `None` when not set. A number is taken as its text, since a value like
/// `latency_compensation: 0.2` arrives as a number.
pub fn param_string(name: &str) -> Result<Option<String>, String> {
    match param::<String>(name) {
        Ok(s) => Ok(s),
        Err(_) => param::<f64>(name)
            .map(|v| v.map(|v| v.to_string()))
            .map_err(|_| format!("parameter {name}: expected a string")),
    }
}

/// The kinematic chain `base` -> `tip` of the URDF in parameter `name` (a string holding the
/// URDF's XML), and whether it came from there: the bundled MotoMINI URDF when the parameter
/// is not set. Set with another type, or not a URDF with those frames: an error naming it.
pub fn robot_chain(name: &str, base: &str, tip: &str) -> Result<(motomini_dik::kinematics::Chain, bool), String> {
    use motomini_dik::kinematics::{Chain, MOTOMINI_URDF};
    let xml = param::<String>(name).map_err(|e| {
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
