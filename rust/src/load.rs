//! The load on the object: an external wrench `w` (SPEC §2: force in N and moment in N·mm about
//! the object centre, world frame). The contact forces balance it, `Gc λ0 = −w` with
//! `λ0 = −Kc Gcᵀ A⁻¹ w` (SPEC §3 step 6, [`crate::quasistatic`]). The weight of a mass `m` (kg)
//! under gravity `g` (m/s², world frame) whose centre of mass is `r` (mm) from the object
//! centre is `w = (m g, r × m g)`.

use crate::error::FieldError;
use crate::grasp::GraspParts;
use crate::objects::Object;
use nalgebra::Vector3;

/// Standard gravity along world −z, m/s².
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// A weight: mass, gravity and the centre of mass's offset from the object centre (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weight {
    pub mass_kg: f64,
    pub gravity: [f64; 3],
    pub com_offset_mm: [f64; 3],
}

impl Default for Weight {
    fn default() -> Self {
        Weight { mass_kg: 0.0, gravity: DEFAULT_GRAVITY, com_offset_mm: [0.0; 3] }
    }
}

impl Weight {
    /// A finite mass >= 0, finite gravity and offset.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.mass_kg >= 0.0 && self.mass_kg.is_finite()) {
            return Err(FieldError::new("mass_kg", format!("{} (a mass is finite and >= 0)", self.mass_kg)));
        }
        if self.gravity.iter().any(|v| !v.is_finite()) {
            return Err(FieldError::new("gravity", "three finite components (m/s²)"));
        }
        if self.com_offset_mm.iter().any(|v| !v.is_finite()) {
            return Err(FieldError::new("com_offset_mm", "three finite coordinates (mm)"));
        }
        Ok(())
    }

    /// The wrench (N, N·mm) of this weight, the offset already in the world frame.
    pub fn wrench(&self) -> [f64; 6] {
        let f = Vector3::from(self.gravity) * self.mass_kg;
        let m = Vector3::from(self.com_offset_mm).cross(&f);
        [f.x, f.y, f.z, m.x, m.y, m.z]
    }

    /// The same weight with its offset given in an object frame of orientation `rot`.
    pub fn rotated(&self, rot: &nalgebra::Matrix3<f64>) -> Weight {
        let r = rot * Vector3::from(self.com_offset_mm);
        Weight { com_offset_mm: [r.x, r.y, r.z], ..*self }
    }
}

/// Load the grasp of an object with this weight (the offset in the object's frame): its wrench
/// replaces the parts' (none for a zero mass, so unloaded grasps stay as they were).
pub fn load_grasp(parts: &mut GraspParts, weight: &Weight, object: &Object) {
    if weight.mass_kg > 0.0 {
        parts.wrench = Some(weight.rotated(&object.rot).wrench().to_vec());
    }
}
