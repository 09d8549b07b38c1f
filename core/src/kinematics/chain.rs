use nalgebra::{Matrix3, Rotation3, Translation3, Unit, Vector3};

use super::{Jacobian, JointVector, Pose, DOF};

/// The controller's robot frame: the frame the paper's coordinates are given in.
pub const DEFAULT_BASE_FRAME: &str = "base";
/// The tool flange frame.
pub const DEFAULT_TIP_FRAME: &str = "tool0";
/// The project's MotoMINI URDF (`urdf/motomini.urdf`), bundled for tests, benches and tools.
pub const MOTOMINI_URDF: &str = include_str!("../../../urdf/motomini.urdf");

/// Position and velocity limits of one joint, from the URDF `<limit>` element.
#[derive(Clone, Debug, PartialEq)]
pub struct JointLimit {
    pub lower_rad: f64,
    pub upper_rad: f64,
    pub velocity_rad_s: f64,
}

impl JointLimit {
    /// True when `q_rad` is inside `[lower_rad, upper_rad]`.
    pub fn contains(&self, q_rad: f64) -> bool {
        q_rad >= self.lower_rad && q_rad <= self.upper_rad
    }
}

/// One revolute joint, with the fixed transforms before it folded into its origin.
#[derive(Clone, Debug)]
pub(super) struct Revolute {
    pub(super) name: String,
    /// Rotation of the joint frame in its parent frame (fixed joints before it folded in).
    origin_rotation: Matrix3<f64>,
    /// True when `origin_rotation` is the identity: its product is skipped on the hot path.
    origin_rotation_is_identity: bool,
    /// Origin of the joint frame in its parent frame (m).
    origin_translation: Vector3<f64>,
    /// Unit rotation axis in the joint frame.
    axis: Unit<Vector3<f64>>,
    /// `Some((k, sign))` when the axis is `sign * e_k` (a coordinate axis, as in every
    /// industrial URDF): the hot path then turns two columns instead of multiplying matrices.
    coordinate_axis: Option<(usize, f64)>,
    limit: JointLimit,
}

impl Revolute {
    /// The joint `name` at `origin` turning about `axis` (non-zero, in the joint frame), with
    /// the hot path's shortcuts: an identity origin rotation, a coordinate axis.
    pub(super) fn new(name: String, origin: &Pose, axis: Vector3<f64>, limit: JointLimit) -> Revolute {
        let origin_rotation = *origin.rotation.matrix();
        let unit = axis.normalize();
        let coordinate_axis = (0..3).find_map(|k| {
            let others_zero = (0..3).filter(|&j| j != k).all(|j| unit[j].abs() < 1e-12);
            (others_zero && (unit[k].abs() - 1.0).abs() < 1e-12).then(|| (k, unit[k].signum()))
        });
        Revolute {
            coordinate_axis,
            name,
            origin_rotation_is_identity: (origin_rotation - Matrix3::identity()).abs().max() < 1e-15,
            origin_rotation,
            origin_translation: origin.translation.vector,
            axis: Unit::new_normalize(axis),
            limit,
        }
    }
}

/// A 6-DOF serial chain read from a URDF, from a base frame to a tip frame.
#[derive(Clone, Debug)]
pub struct Chain {
    base_frame: String,
    tip_frame: String,
    /// Transform from the base frame to the parent frame of the first joint.
    base_to_first: Pose,
    joints: [Revolute; DOF],
    /// Transform from the child frame of the last joint to the tip frame.
    last_to_tip: Pose,
    limits: [JointLimit; DOF],
}

impl Chain {
    /// The chain of `joints` between the frames (`base_to_first`: from the base frame to the
    /// first joint's parent frame; `last_to_tip`: from the last joint's child frame to the tip).
    pub(super) fn from_parts(
        base_frame: &str,
        tip_frame: &str,
        base_to_first: Pose,
        joints: [Revolute; DOF],
        last_to_tip: Pose,
    ) -> Chain {
        let limits = std::array::from_fn(|i| joints[i].limit.clone());
        Chain {
            base_frame: base_frame.to_string(),
            tip_frame: tip_frame.to_string(),
            base_to_first,
            joints,
            last_to_tip,
            limits,
        }
    }

    /// Name of the base frame poses are expressed in.
    pub fn base_frame(&self) -> &str {
        &self.base_frame
    }

    /// Name of the tip frame.
    pub fn tip_frame(&self) -> &str {
        &self.tip_frame
    }

    /// Joint names in chain order (the order of every [`JointVector`]).
    pub fn joint_names(&self) -> [&str; DOF] {
        std::array::from_fn(|i| self.joints[i].name.as_str())
    }

    /// Position and velocity limits of each joint, in chain order.
    pub fn limits(&self) -> &[JointLimit; DOF] {
        &self.limits
    }

    /// Velocity limit of each joint (rad/s).
    pub fn velocity_limits_rad_s(&self) -> JointVector {
        JointVector::from_fn(|i, _| self.limits[i].velocity_rad_s)
    }

    /// True when every joint of `q_rad` is inside its position limits.
    pub fn within_limits(&self, q_rad: &JointVector) -> bool {
        q_rad.iter().zip(self.limits.iter()).all(|(q, l)| l.contains(*q))
    }

    /// A sphere (centre in the base frame, m; radius, m) that contains every reachable tip
    /// position: centred on the first joint's origin (which no joint moves), with radius the
    /// sum of the lengths of every offset after it (triangle inequality). Used by
    /// [`super::ik`] to call a target unreachable before iterating.
    pub fn reach_bound(&self) -> (Vector3<f64>, f64) {
        let centre =
            self.base_to_first.translation.vector + self.base_to_first.rotation * self.joints[0].origin_translation;
        let radius = self.joints[1..].iter().map(|j| j.origin_translation.norm()).sum::<f64>()
            + self.last_to_tip.translation.vector.norm();
        (centre, radius)
    }

    /// Walks the chain: calls `visit(i, rotation_columns, origin, world_axis)` with the world
    /// rotation (as its three columns) and origin of joint `i`'s frame after its rotation and
    /// the joint's world axis, and returns the tip pose.
    #[inline(always)]
    fn walk(
        &self,
        q_rad: &JointVector,
        mut visit: impl FnMut(usize, &[Vector3<f64>; 3], &Vector3<f64>, &Vector3<f64>),
    ) -> Pose {
        // All sines and cosines first: no library call in the middle of the chain product,
        // so its state stays in registers.
        let sin_cos: [(f64, f64); DOF] = std::array::from_fn(|i| q_rad[i].sin_cos());
        let mut r = columns(self.base_to_first.rotation.matrix());
        let mut position = self.base_to_first.translation.vector;
        for (i, joint) in self.joints.iter().enumerate() {
            position += rotate(&r, &joint.origin_translation);
            if !joint.origin_rotation_is_identity {
                r = multiply(&r, &joint.origin_rotation);
            }
            let (s, c) = sin_cos[i];
            let world_axis = match joint.coordinate_axis {
                Some((k, sign)) => {
                    // R * Rot(sign * e_k, q): the two columns after k (cyclic) turn by
                    // sign * q; constant indices keep the columns in registers.
                    let s = sign * s;
                    let [r0, r1, r2] = r;
                    match k {
                        0 => {
                            r = [r0, r1 * c + r2 * s, r2 * c - r1 * s];
                            r0 * sign
                        }
                        1 => {
                            r = [r0 * c - r2 * s, r1, r2 * c + r0 * s];
                            r1 * sign
                        }
                        _ => {
                            r = [r0 * c + r1 * s, r1 * c - r0 * s, r2];
                            r2 * sign
                        }
                    }
                }
                None => {
                    r = multiply(&r, &axis_rotation(&joint.axis, s, c));
                    rotate(&r, joint.axis.as_ref())
                }
            };
            visit(i, &r, &position, &world_axis);
        }
        let tip_position = position + rotate(&r, &self.last_to_tip.translation.vector);
        let tip_rotation = multiply(&r, self.last_to_tip.rotation.matrix());
        Pose::from_parts(
            Translation3::from(tip_position),
            Rotation3::from_matrix_unchecked(Matrix3::from_columns(&tip_rotation)),
        )
    }

    /// Forward kinematics: pose of the tip frame in the base frame at joint positions `q_rad`.
    pub fn forward(&self, q_rad: &JointVector) -> Pose {
        self.walk(q_rad, |_, _, _, _| {})
    }

    /// Pose of every joint frame (after its rotation) in the base frame, in chain order.
    pub fn joint_frames(&self, q_rad: &JointVector) -> [Pose; DOF] {
        let mut frames = [Pose::identity(); DOF];
        self.walk(q_rad, |i, r, p, _| {
            frames[i] =
                Pose::from_parts(Translation3::from(*p), Rotation3::from_matrix_unchecked(Matrix3::from_columns(r)));
        });
        frames
    }

    /// Forward kinematics and the geometric Jacobian of the tip origin, in one pass.
    ///
    /// Column i: `[z_i x (p_tip - p_i); z_i]` with `z_i` the world axis of joint i and `p_i`
    /// its origin (linear rows first, as in the paper's eq. 14).
    pub fn forward_and_jacobian(&self, q_rad: &JointVector) -> (Pose, Jacobian) {
        let mut axes = [Vector3::zeros(); DOF];
        let mut origins = [Vector3::zeros(); DOF];
        let tip = self.walk(q_rad, |i, _, p, axis| {
            axes[i] = *axis;
            origins[i] = *p;
        });
        let tip_position = tip.translation.vector;
        let mut jacobian = Jacobian::zeros();
        // Column-major storage: column i is the 6 values [linear; angular] of joint i.
        for ((column, z), p) in jacobian.as_mut_slice().chunks_exact_mut(6).zip(axes.iter()).zip(origins.iter()) {
            let d = tip_position - p;
            column.copy_from_slice(&[
                z.y * d.z - z.z * d.y,
                z.z * d.x - z.x * d.z,
                z.x * d.y - z.y * d.x,
                z.x,
                z.y,
                z.z,
            ]);
        }
        (tip, jacobian)
    }

    /// The geometric Jacobian (see [`Chain::forward_and_jacobian`]).
    pub fn jacobian(&self, q_rad: &JointVector) -> Jacobian {
        self.forward_and_jacobian(q_rad).1
    }
}

/// The three columns of `m`.
#[inline(always)]
fn columns(m: &Matrix3<f64>) -> [Vector3<f64>; 3] {
    [m.column(0).into_owned(), m.column(1).into_owned(), m.column(2).into_owned()]
}

/// `R v` with `R` given by its columns.
#[inline(always)]
fn rotate(r: &[Vector3<f64>; 3], v: &Vector3<f64>) -> Vector3<f64> {
    r[0] * v.x + r[1] * v.y + r[2] * v.z
}

/// Columns of `R M` with `R` given by its columns.
#[inline(always)]
fn multiply(r: &[Vector3<f64>; 3], m: &Matrix3<f64>) -> [Vector3<f64>; 3] {
    let column = |j: usize| Vector3::new(m[(0, j)], m[(1, j)], m[(2, j)]);
    [rotate(r, &column(0)), rotate(r, &column(1)), rotate(r, &column(2))]
}

/// Rotation by the angle of sine `s` and cosine `c` about the unit `axis` (Rodrigues).
#[inline(always)]
fn axis_rotation(axis: &Unit<Vector3<f64>>, s: f64, c: f64) -> Matrix3<f64> {
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}
