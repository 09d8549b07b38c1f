//! Joint vectors from named values (`sensor_msgs/JointState`-style `name[]` + `position[]`):
//! the one place the nodes map a message's joint order onto the chain's.

use super::{JointVector, DOF};

/// The chain's joints `wanted` (in chain order) picked by name from `names` / `values` (any
/// order, extra joints ignored). Errors name the missing joint and list what the message has.
pub fn joint_vector_by_name<S: AsRef<str>>(
    wanted: &[S],
    names: &[String],
    values: &[f64],
) -> Result<JointVector, String> {
    if wanted.len() != DOF {
        return Err(format!("{} joints wanted, the chain has {DOF}", wanted.len()));
    }
    let mut q = JointVector::zeros();
    for (i, w) in wanted.iter().enumerate() {
        let w = w.as_ref();
        match names.iter().position(|n| n == w) {
            Some(k) if k < values.len() => q[i] = values[k],
            Some(k) => return Err(format!("joint `{w}` is name {k} but there are only {} values", values.len())),
            None => return Err(format!("no joint `{w}` (the message has {names:?})")),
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
        assert!(e.starts_with("no joint `a`"), "{e}");
        let e = joint_vector_by_name(&wanted, &names, &[0.0; 3]).unwrap_err();
        assert!(e.contains("only 3 values"), "{e}");
    }
}
