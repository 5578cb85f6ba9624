//! The checks of a TOML scene file's values that every part of the file shares (numbers,
//! vectors, positions, directions, colours, the field of view): each error names the
//! file and the field (`camera.eye`, `path.camera[2].t`, …).

use super::obj::unit;
use super::{check_position, SceneError};
use glam::Vec3;
use std::path::Path;

/// Widest image aspect ratio the renderer may be asked for (maxImageDimension2D × 1).
pub(super) const MAX_ASPECT: f32 = 16384.0;

/// Checks of a scene file's values; each error names the file and the field.
pub(super) struct Validator<'a> {
    pub(super) path: &'a Path,
}

impl Validator<'_> {
    pub(super) fn invalid(&self, field: &str, message: String) -> SceneError {
        SceneError::Invalid {
            path: self.path.to_owned(),
            field: field.to_owned(),
            message,
        }
    }

    pub(super) fn number(&self, field: &str, x: f64) -> Result<f32, SceneError> {
        let f = x as f32;
        if f.is_finite() {
            Ok(f)
        } else {
            Err(self.invalid(field, format!("must be a finite number, got {x}")))
        }
    }

    pub(super) fn vec3(&self, field: &str, v: &[f64]) -> Result<Vec3, SceneError> {
        if v.len() != 3 {
            return Err(self.invalid(
                field,
                format!("expected exactly 3 numbers [x, y, z], got {}", v.len()),
            ));
        }
        let mut out = [0.0f32; 3];
        for (o, &x) in out.iter_mut().zip(v) {
            *o = x as f32;
        }
        if out.iter().all(|x| x.is_finite()) {
            Ok(Vec3::from(out))
        } else {
            Err(self.invalid(field, format!("all components must be finite, got {v:?}")))
        }
    }

    /// A point: 3 finite components, at most `MAX_COORDINATE` from the origin.
    pub(super) fn position(&self, field: &str, v: &[f64]) -> Result<Vec3, SceneError> {
        let p = self.vec3(field, v)?;
        check_position(p).map_err(|m| self.invalid(field, m))?;
        Ok(p)
    }

    /// A direction: 3 finite components, not all zero; normalized (in f64, so that huge
    /// or tiny components normalize too).
    pub(super) fn direction(&self, field: &str, v: &[f64]) -> Result<Vec3, SceneError> {
        let d = self.vec3(field, v)?;
        unit(d.as_dvec3()).ok_or_else(|| self.invalid(field, "must not be zero".to_owned()))
    }

    /// A colour / albedo: 3 finite components >= 0 (and <= 1 when `at_most_one`).
    pub(super) fn color(
        &self,
        field: &str,
        v: &[f64],
        at_most_one: bool,
    ) -> Result<Vec3, SceneError> {
        let c = self.vec3(field, v)?;
        if c.min_element() < 0.0 || (at_most_one && c.max_element() > 1.0) {
            let range = if at_most_one { "in [0, 1]" } else { ">= 0" };
            return Err(self.invalid(field, format!("components must be {range}, got {v:?}")));
        }
        Ok(c)
    }

    /// A vertical field of view: degrees in (0, 180) exclusive.
    pub(super) fn fov(&self, field: &str, x: f64) -> Result<f32, SceneError> {
        let fov = self.number(field, x)?;
        if !(fov > 0.0 && fov < 180.0) {
            return Err(self.invalid(
                field,
                format!("must be in (0, 180) degrees exclusive, got {x}"),
            ));
        }
        Ok(fov)
    }
}
