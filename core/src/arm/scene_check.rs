//! The scene file's value checks, each refusal naming the file and the YAML key
//! ([`SceneError`]), for the scene ([`super::scene`]) and its shapes ([`super::shape_file`]).

use nalgebra::Vector3;
use thiserror::Error;

use super::sphere::{check_coordinate, Sphere, SpherePart, Unfit, MAX_COORDINATE_M};

/// A scene-file error. `key` is the YAML path of the offending value.
#[derive(Debug, Error)]
pub enum SceneError {
    #[error("{file}: cannot read: {message}")]
    Io { file: String, message: String },
    #[error("{file}: {message}")]
    Syntax { file: String, message: String },
    #[error("{file}: key `{key}`: {message}")]
    Invalid { file: String, key: String, message: String },
}

pub(super) struct Checker<'a> {
    pub(super) file: &'a str,
}

impl Checker<'_> {
    pub(super) fn err(&self, key: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Invalid { file: self.file.to_string(), key: key.into(), message: message.into() }
    }
    pub(super) fn finite(&self, key: &str, v: f64) -> Result<f64, SceneError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, format!("{v} is not a finite number")))
        }
    }
    pub(super) fn positive(&self, key: &str, v: f64) -> Result<f64, SceneError> {
        self.finite(key, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("{v} must be > 0")))
        }
    }
    pub(super) fn non_negative(&self, key: &str, v: f64) -> Result<f64, SceneError> {
        self.finite(key, v)?;
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("{v} must be >= 0")))
        }
    }
    pub(super) fn vector(&self, key: &str, v: [f64; 3]) -> Result<Vector3<f64>, SceneError> {
        for (i, x) in v.iter().enumerate() {
            self.coordinate(&format!("{key}[{i}]"), *x)?;
        }
        Ok(Vector3::from(v))
    }
    /// A finite length within [`MAX_COORDINATE_M`] ([`check_coordinate`]).
    pub(super) fn coordinate(&self, key: &str, v: f64) -> Result<f64, SceneError> {
        check_coordinate(v).map(|()| v).map_err(|unfit| self.unfit(key, v, unfit))
    }
    /// `obstacles[i]` as a sphere that passes [`Sphere::check`].
    pub(super) fn sphere(&self, i: usize, center: [f64; 3], radius: f64) -> Result<Sphere, SceneError> {
        let sphere = Sphere { center_m: Vector3::from(center), radius_m: radius };
        sphere.check().map_err(|fault| {
            let key = match fault.part {
                SpherePart::Center(k) => format!("obstacles[{i}].center[{k}]"),
                SpherePart::Radius => format!("obstacles[{i}].radius"),
            };
            self.unfit(&key, fault.value, fault.unfit)
        })?;
        Ok(sphere)
    }
    /// The error of `key`'s unfit value `v`.
    fn unfit(&self, key: &str, v: f64, unfit: Unfit) -> SceneError {
        match unfit {
            Unfit::NotFinite => self.err(key, format!("{v} is not a finite number")),
            Unfit::NotPositive => self.err(key, format!("{v} must be > 0")),
            Unfit::Beyond => self.err(key, format!("{v:e} m is beyond {MAX_COORDINATE_M} m from the frame's origin: not a position in the arm's workspace (units are metres)")),
        }
    }
}
