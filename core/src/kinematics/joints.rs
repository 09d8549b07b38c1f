//! Joint vectors from named values (`sensor_msgs/JointState`-style `name[]` + `position[]`):
//! the one place the nodes map a message's joint order onto the chain's.

use super::{JointVector, DOF};

/// Why [`joint_vector_by_name`] cannot pick the chain's joints from a message.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum JointNamesError {
    /// The caller asked for `wanted` joints, not [`DOF`].
    #[error("{wanted} joints wanted, the chain has {DOF}")]
    Count { wanted: usize },
    /// Joint `joint` is `name[index]` but `position[]` has only `values` values.
    #[error("joint `{joint}` is name {index} but there are only {values} values")]
    NoValue { joint: String, index: usize, values: usize },
    /// No `name[]` entry is `joint`; `names` is the message's `name[]`.
    #[error("no joint `{joint}` (the message has {names:?})")]
    Missing { joint: String, names: Vec<String> },
}

/// The chain's joints `wanted` (in chain order) picked by name from `names` / `values` (any
/// order, extra joints ignored). Errors name the missing joint and list what the message has.
pub fn joint_vector_by_name<S: AsRef<str>>(
    wanted: &[S],
    names: &[String],
    values: &[f64],
) -> Result<JointVector, JointNamesError> {
    if wanted.len() != DOF {
        return Err(JointNamesError::Count { wanted: wanted.len() });
    }
    let mut q = JointVector::zeros();
    for (i, w) in wanted.iter().enumerate() {
        let w = w.as_ref();
        match names.iter().position(|n| n == w) {
            Some(k) if k < values.len() => q[i] = values[k],
            Some(index) => return Err(JointNamesError::NoValue { joint: w.to_string(), index, values: values.len() }),
            None => return Err(JointNamesError::Missing { joint: w.to_string(), names: names.to_vec() }),
        }
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_by_name_in_any_order_and_names_what_is_missing() {
        let wanted = ["a", "b", "c", "d", "e", "f"];
        let names: Vec<String> = ["f", "e", "x", "d", "c", "b", "a"].iter().map(|s| s.to_string()).collect();
        let q = joint_vector_by_name(&wanted, &names, &[6.0, 5.0, 99.0, 4.0, 3.0, 2.0, 1.0]).unwrap();
        assert_eq!(q.as_slice(), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let e = joint_vector_by_name(&wanted, &names[..6], &[0.0; 6]).unwrap_err();
        assert_eq!(e, JointNamesError::Missing { joint: "a".into(), names: names[..6].to_vec() });
        assert_eq!(e.to_string(), r#"no joint `a` (the message has ["f", "e", "x", "d", "c", "b"])"#);
        let e = joint_vector_by_name(&wanted, &names, &[0.0; 3]).unwrap_err();
        assert_eq!(e, JointNamesError::NoValue { joint: "a".into(), index: 6, values: 3 });
        assert_eq!(e.to_string(), "joint `a` is name 6 but there are only 3 values");
        let e = joint_vector_by_name(&wanted[..5], &names, &[0.0; 7]).unwrap_err();
        assert_eq!(e.to_string(), "5 joints wanted, the chain has 6");
    }
}
