//! A refusal of the validity test: why a configuration or a motion is not one the arm can do
//! ([`Invalid`]), and that in words (the chain's joint names, which singularity and the joints
//! that lose a direction there).

use super::self_collision::SelfCollision;
use super::swept::Collision;
use crate::kinematics::{Chain, JointVector, DOF};

/// Why a configuration or a motion is not one the arm can do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Invalid {
    /// A joint value is not finite.
    NonFinite,
    /// `joint` at `q_rad[joint]` is past its range in force (`limit_rad`: the URDF limit less
    /// the margin and the pad, `upper` or lower).
    JointRange { joint: usize, limit_rad: f64, upper: bool, q_rad: JointVector },
    /// σ of the Jacobian at `q_rad` is below `threshold` (the loop's halt threshold, padded for a plan).
    Singular { sigma: f64, threshold: f64, q_rad: JointVector },
    /// det J changes sign between the motion's first configuration and `q_rad`: the motion crosses
    /// a singularity (σ = 0), where the loop halts and cannot go on.
    SingularityCrossing { q_rad: JointVector },
    /// A link comes within the margin of a sphere (or cannot be certified clear).
    Collision(Collision),
    /// Two checked link volumes come within the margin of each other (rule 4).
    SelfCollision(SelfCollision),
    /// The tracker's tool line has no continuous solution at fraction `s` of the segment
    /// (a branch flip, out of reach, or it lands on another configuration than q1).
    ToolLine { s: f64, q_rad: JointVector },
}

/// The joints that move along the direction σ_min loses at `q` (right singular vector).
pub fn lost_direction_joints(chain: &Chain, q: &JointVector) -> Vec<usize> {
    let svd = chain.jacobian(q).svd(false, true);
    let Some(v_t) = svd.v_t else { return Vec::new() };
    let k = svd.singular_values.imin();
    let v = v_t.row(k);
    let largest = v.amax();
    (0..DOF).filter(|&i| v[i].abs() >= 0.5 * largest).collect()
}

/// Which singularity the configuration `q` is at or near, in words (the MotoMINI's three:
/// wrist, joint_5_b at ±π/2 lining up joint_4_r and joint_6_t; elbow stretched; wrist centre
/// over the base axis).
pub fn name_singularity(chain: &Chain, q: &JointVector) -> String {
    let names = chain.joint_names();
    let joints = lost_direction_joints(chain, q);
    let list = joints.iter().map(|&j| format!("`{}`", names[j])).collect::<Vec<_>>().join(", ");
    let wrist = q[4].cos().abs() < 0.2;
    let kind = if wrist {
        format!(
            "the wrist singularity (`{}` = {:.3} rad, near π/2: `{}` and `{}` line up)",
            names[4], q[4], names[3], names[5]
        )
    } else {
        "a singularity".to_string()
    };
    format!("{kind}; joints {list} lose a direction")
}

/// [`Validity::explain`] for any chain.
pub fn explain(chain: &Chain, why: &Invalid) -> String {
    let names = chain.joint_names();
    let q_text =
        |q: &JointVector| format!("q = [{}] rad", q.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(", "));
    match why {
        Invalid::NonFinite => "a joint value is not finite".into(),
        Invalid::JointRange { joint, limit_rad, upper, q_rad } => format!(
            "joint `{}` at {:.4} rad is past its {} bound {:.4} rad (the URDF limit less the tracker's margin, and for a plan the interpolation pad) at {}",
            names[*joint],
            q_rad[*joint],
            if *upper { "upper" } else { "lower" },
            limit_rad,
            q_text(q_rad)
        ),
        Invalid::Singular { sigma, threshold, q_rad } => format!(
            "σ of the Jacobian is {sigma:.4}, below {threshold:.4} (the loop halts below its ~singularity_halt), at {}: {}",
            q_text(q_rad),
            name_singularity(chain, q_rad)
        ),
        Invalid::SingularityCrossing { q_rad } => format!(
            "det J changes sign by {}: the motion crosses a singularity (σ = 0), where the loop halts and cannot go on; near {}",
            q_text(q_rad),
            name_singularity(chain, q_rad)
        ),
        Invalid::Collision(c) => c.to_string(),
        Invalid::SelfCollision(c) => c.to_string(),
        Invalid::ToolLine { s, q_rad } => format!(
            "the tool line the tracker follows has no continuous joint solution at s = {s:.3} of the segment (from {}): a branch flip, a limit or out of reach",
            q_text(q_rad)
        ),
    }
}
