//! The guard among moving obstacles: the live set placed where it can be over a window (the
//! commands' certification) or is at a time (the measured arm's contact check), and the note a
//! halt by an obstacle of unknown motion carries ([`super::motion`] has the model).

use std::sync::Arc;

use super::law::Guard;
use super::motion::{place_obstacle, place_sphere, ObstacleMotion, Placement};
use super::verdict::Contact;
use crate::kinematics::JointVector;

impl Guard {
    /// Whether a live obstacle moves (placing the live set changes it).
    pub fn has_moving_live(&self) -> bool {
        self.live.iter().any(|l| l.motion.is_moving()) || self.live_shapes.iter().any(|l| l.motion.is_moving())
    }

    /// The motion of obstacle index `i` ([`Guard::obstacle_id`]): a scene obstacle stands still.
    pub fn obstacle_motion(&self, i: usize) -> ObstacleMotion {
        let spheres = self.validity.spheres().len();
        if i < spheres {
            return i.checked_sub(self.scene_count).map_or(ObstacleMotion::STILL, |k| self.live[k].motion);
        }
        (i - spheres).checked_sub(self.scene_shape_count).map_or(ObstacleMotion::STILL, |k| self.live_shapes[k].motion)
    }

    /// Places every live obstacle at the bound of where it can be over `[from_s, to_s]`
    /// ([`ObstacleMotion::over`]): the window the next command is certified over. Every check
    /// after it judges against these places. No allocation.
    pub fn place_live_over(&mut self, from_s: f64, to_s: f64) {
        let limits = self.config.motion_limits();
        self.place_live(|m| m.over(from_s, to_s, &limits));
        let spheres = self.validity.spheres().len();
        let first_stale =
            (self.live.iter().position(|l| l.motion.is_stale(from_s, &limits)).map(|k| self.scene_count + k)).or_else(
                || {
                    let k = self.live_shapes.iter().position(|l| l.motion.is_stale(from_s, &limits))?;
                    Some(spheres + self.scene_shape_count + k)
                },
            );
        self.stale = match (first_stale, self.stale.take()) {
            (Some(i), Some((j, note))) if i == j => Some((j, note)),
            (Some(i), _) => {
                let m = self.obstacle_motion(i);
                let note = format!(
                    "{}, last seen moving at {:.3} m/s, has had no pose for more than ~obstacle_timeout_s ({} s): its motion is unknown (it may be anywhere within ~max_obstacle_speed_m_s {} m/s times its age of its last pose), holding the arm until it is updated or deleted",
                    self.obstacle_id(i),
                    m.speed_m_s(),
                    limits.timeout_s,
                    limits.max_speed_m_s
                );
                Some((i, Arc::from(note)))
            }
            (None, _) => None,
        };
    }

    /// What a stop by obstacle index `i` says when `i` is the live obstacle of unknown motion at
    /// the last [`Guard::place_live_over`] (its note, as a halt by it carries).
    pub fn unknown_motion_of(&self, i: usize) -> Option<&str> {
        self.stale.as_ref().filter(|(j, _)| *j == i).map(|(_, note)| &**note)
    }

    /// Places every live obstacle where it is estimated to be at `t_s` ([`ObstacleMotion::at`]).
    pub fn place_live_at(&mut self, t_s: f64) {
        let limits = self.config.motion_limits();
        self.place_live(|m| m.at(t_s, &limits));
    }

    fn place_live(&mut self, place: impl Fn(&ObstacleMotion) -> Placement) {
        let spheres = &mut self.validity.spheres_mut()[self.scene_count..];
        for (placed, l) in spheres.iter_mut().zip(&self.live) {
            *placed = place_sphere(&l.sphere, &place(&l.motion));
        }
        let shapes = &mut self.validity.shapes_mut()[self.scene_shape_count..];
        for (placed, l) in shapes.iter_mut().zip(&self.live_shapes) {
            *placed = place_obstacle(&l.obstacle, &place(&l.motion));
        }
    }

    /// The measured arm `q_rad` at `stamp_s` against every obstacle where it is estimated to be
    /// then ([`Guard::place_live_at`]): `Some` when a link is within the margin, the contact
    /// that was not prevented, naming the link, the obstacle and its speed. Leaves the live set
    /// placed at `stamp_s`.
    pub fn contact(&mut self, q_rad: &JointVector, stamp_s: f64) -> Option<Contact> {
        if !self.has_obstacles() {
            return None;
        }
        self.place_live_at(stamp_s);
        let nearest = self.clearance(q_rad);
        (nearest.clearance_m < self.validity.margin_m()).then(|| Contact {
            obstacle: self.obstacle_id(nearest.obstacle),
            speed_m_s: self.obstacle_motion(nearest.obstacle).speed_m_s(),
            margin_m: self.validity.margin_m(),
            nearest,
        })
    }
}
