//! Six-axis force–torque sensing on a serial chain's tip: where the sensor sits
//! ([`SensorMount`]), the weight of the tool it carries ([`Tool`]) and its removal.
//!
//! Frames. The tip frame is the chain's (`base_R_tip` from the kinematics); the sensor frame is
//! fixed on the tip at `tip_R_sensor` with its origin at `offset` (tip axes). A wrench
//! `w = [f; m]` is a force \[N\] and a moment [N·m] about a stated point: the sensor reads the
//! wrench the tool side exerts on it, in sensor axes, about the sensor origin; the laws want the
//! external wrench on the tip, in base axes, about the tip origin.
//!
//! The tool's weight rotates with the tip, so it cannot be tared once: with the tool's mass
//! `m_t` and centre of mass `c` (sensor axes), its weight adds `f_g = R_sᵀ m_t g` and
//! `m_g = c × f_g` to every reading, `R_s = base_R_sensor`; [`Tool::gravity_wrench`] gives
//! exactly that, to subtract each cycle (tool gravity compensation).

use crate::robot::so3;
use crate::{Error, Matrix, Result, Vector};

/// A wrench `[f; m]`: force \[N\] then moment [N·m].
pub type Wrench = Vector<6>;

fn split(w: &Wrench) -> (Vector<3>, Vector<3>) {
    (
        Vector::<3>::new(w[0], w[1], w[2]),
        Vector::<3>::new(w[3], w[4], w[5]),
    )
}

fn join(f: &Vector<3>, m: &Vector<3>) -> Wrench {
    Wrench::new(f[0], f[1], f[2], m[0], m[1], m[2])
}

/// The sensor's placement on the tip: `rotation = tip_R_sensor` (orthonormal, `det = +1`) and
/// the sensor origin `offset` in tip axes \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorMount {
    /// `tip_R_sensor`: the sensor's axes as columns in tip axes.
    pub rotation: Matrix<3, 3>,
    /// The sensor origin in tip axes \[m\].
    pub offset: Vector<3>,
}

impl Default for SensorMount {
    /// The sensor at the tip origin with the tip's axes.
    fn default() -> Self {
        Self {
            rotation: Matrix::identity(),
            offset: Vector::zeros(),
        }
    }
}

impl SensorMount {
    /// Checks the rotation (orthonormal to 1e-9, `det = +1`) and that every number is finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `rotation` or `offset` (a sensor
    /// configuration puts `mount.` in front).
    pub fn validate(&self) -> Result<()> {
        if self.rotation.iter().any(|v| !v.is_finite())
            || so3::orthonormality_error(&self.rotation) > 1e-9
            || self.rotation.determinant() < 0.0
        {
            return Err(Error::InvalidParameter {
                field: "rotation".into(),
                reason: "must be a rotation matrix (orthonormal, determinant +1)".into(),
            });
        }
        if self.offset.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "offset".into(),
                reason: "must be finite [m]".into(),
            });
        }
        Ok(())
    }

    /// `base_R_sensor` for the tip orientation `base_r_tip`.
    #[must_use]
    pub fn sensor_rotation(&self, base_r_tip: &Matrix<3, 3>) -> Matrix<3, 3> {
        base_r_tip * self.rotation
    }

    /// A sensor reading `w_s` (sensor axes, about the sensor origin) as the wrench at the tip
    /// origin in base axes: `f = R_s f_s`, `m = R_s m_s + r × f` with `r = base_R_tip offset`.
    #[must_use]
    pub fn to_tip_in_base(&self, w_s: &Wrench, base_r_tip: &Matrix<3, 3>) -> Wrench {
        let (fs, ms) = split(w_s);
        let rs = self.sensor_rotation(base_r_tip);
        let f = rs * fs;
        let r = base_r_tip * self.offset;
        join(&f, &(rs * ms + r.cross(&f)))
    }

    /// The inverse of [`SensorMount::to_tip_in_base`]: the reading the sensor gives for the
    /// wrench `w` at the tip origin in base axes.
    #[must_use]
    pub fn from_tip_in_base(&self, w: &Wrench, base_r_tip: &Matrix<3, 3>) -> Wrench {
        let (f, m) = split(w);
        let rs = self.sensor_rotation(base_r_tip);
        let r = base_r_tip * self.offset;
        let rst = rs.transpose();
        join(&(rst * f), &(rst * (m - r.cross(&f))))
    }
}

/// A tool carried by the sensor: `mass` \[kg\] and its centre of mass `com` in sensor axes \[m\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tool {
    /// Mass \[kg\], `≥ 0`.
    pub mass: f64,
    /// Centre of mass in sensor axes \[m\].
    pub com: Vector<3>,
}

impl Tool {
    /// Checks that the mass is finite and `≥ 0` and the centre of mass finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `mass` or `com` (a sensor configuration
    /// puts `tool.` in front).
    pub fn validate(&self) -> Result<()> {
        if !(self.mass.is_finite() && self.mass >= 0.0) {
            return Err(Error::InvalidParameter {
                field: "mass".into(),
                reason: format!("{} must be finite and >= 0 [kg]", self.mass),
            });
        }
        if self.com.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "com".into(),
                reason: "must be finite [m]".into(),
            });
        }
        Ok(())
    }

    /// The wrench the tool's weight exerts on the sensor, sensor axes, about its origin, when
    /// the sensor's orientation is `base_r_sensor` and gravity is `gravity` (base axes,
    /// [m/s²]): `f = R_sᵀ m g`, `m = c × f`.
    #[must_use]
    pub fn gravity_wrench(&self, base_r_sensor: &Matrix<3, 3>, gravity: &Vector<3>) -> Wrench {
        let f = base_r_sensor.transpose() * (gravity * self.mass);
        join(&f, &self.com.cross(&f))
    }

    /// A bias-free reading `w_s` with the tool's weight removed (tool gravity compensation).
    #[must_use]
    pub fn compensate(&self, w_s: &Wrench, base_r_sensor: &Matrix<3, 3>, gravity: &Vector<3>) -> Wrench {
        w_s - self.gravity_wrench(base_r_sensor, gravity)
    }
}
