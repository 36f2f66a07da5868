//! The robot's own joint position controller: PD on the joint error plus model-based
//! feedforward, evaluated once per control tick and held (zero-order hold) until the next.
//!
//! Gains are given per joint as a natural frequency `ω_n` [rad/s] and a damping ratio `ζ`;
//! they act in the acceleration domain, `Kp = ω_n²`, `Kd = 2 ζ ω_n`, and are multiplied by
//! the model's mass matrix, so a perfect model and continuous control give the decoupled
//! error dynamics `ë + 2ζω_n ė + ω_n² e = 0` on each joint (`e = θ_cmd − θ`).

use super::dynamics::{bias_torque, friction_torque, mass_matrix, PlantParams};
use crate::{Error, Result, Vector};

/// Joint command `(θ_cmd, θ̇_cmd, θ̈_cmd)` sent to the position controller every control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointCommand {
    /// Commanded joint positions \[rad\].
    pub pos: Vector<2>,
    /// Commanded joint velocities [rad/s].
    pub vel: Vector<2>,
    /// Commanded joint accelerations [rad/s²] (used by the feedforward laws).
    pub acc: Vector<2>,
}

impl JointCommand {
    /// Hold still at `pos` \[rad\].
    #[must_use]
    pub fn hold(pos: Vector<2>) -> Self {
        Self {
            pos,
            vel: Vector::zeros(),
            acc: Vector::zeros(),
        }
    }

    /// `true` when every element is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.pos
            .iter()
            .chain(self.vel.iter())
            .chain(self.acc.iter())
            .all(|v| v.is_finite())
    }
}

/// The control law of the joint position controller. `M̂`, `Ĉ`, `τ̂_f` are the controller's
/// model (which may differ from the plant), `e = θ_cmd − θ`, `ė = θ̇_cmd − θ̇`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum PositionLaw {
    /// Computed torque on the measured state:
    /// `τ = M̂(θ) (θ̈_cmd + Kp e + Kd ė) + Ĉ(θ, θ̇) θ̇ + τ̂_f(θ̇)`. With a perfect model it
    /// linearises and decouples the arm exactly; the only tracking error left is that of the
    /// sampled (held) torque. The default.
    #[default]
    ComputedTorque,
    /// PD plus inverse-dynamics feedforward of the command:
    /// `τ = M̂(θ_cmd) (θ̈_cmd + Kp e + Kd ė) + Ĉ(θ_cmd, θ̇_cmd) θ̇_cmd + τ̂_f(θ̇_cmd)`. The
    /// nonlinear terms see only the (noise-free) command.
    PdFeedforward,
    /// Inertia-scaled PD without any feedforward: `τ = M̂(θ) (Kp e + Kd ė)`. The arm lags a
    /// moving command by roughly `(θ̈_cmd + M̂⁻¹(C θ̇ + τ_f)) / ω_n²`.
    Pd,
}

impl PositionLaw {
    /// Every law, the default first.
    pub const ALL: [PositionLaw; 3] = [
        PositionLaw::ComputedTorque,
        PositionLaw::PdFeedforward,
        PositionLaw::Pd,
    ];

    /// The name in experiment files and summaries (`"computed_torque"`, `"pd_feedforward"`,
    /// `"pd"`); serde reads and writes the same.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            PositionLaw::ComputedTorque => "computed_torque",
            PositionLaw::PdFeedforward => "pd_feedforward",
            PositionLaw::Pd => "pd",
        }
    }
}

/// Gains of the joint position controller, per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PositionGains {
    /// Closed-loop natural frequency `ω_n` of joints 1 and 2 [rad/s]; finite and `> 0`.
    pub natural_frequency: [f64; 2],
    /// Damping ratio `ζ` of joints 1 and 2 (1 = critically damped); finite and `> 0`.
    pub damping_ratio: [f64; 2],
}

impl PositionGains {
    /// The same `ω_n` [rad/s] and `ζ` on both joints.
    #[must_use]
    pub const fn uniform(natural_frequency: f64, damping_ratio: f64) -> Self {
        Self {
            natural_frequency: [natural_frequency; 2],
            damping_ratio: [damping_ratio; 2],
        }
    }

    /// Checks that every `ω_n` and `ζ` is finite and `> 0`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `natural_frequency` or `damping_ratio`.
    pub fn validate(&self) -> Result<()> {
        for i in 0..2 {
            let w = self.natural_frequency[i];
            if !(w.is_finite() && w > 0.0) {
                return Err(Error::InvalidParameter {
                    field: "natural_frequency".into(),
                    reason: format!("joint {} has {w}; must be finite and > 0 [rad/s]", i + 1),
                });
            }
            let z = self.damping_ratio[i];
            if !(z.is_finite() && z > 0.0) {
                return Err(Error::InvalidParameter {
                    field: "damping_ratio".into(),
                    reason: format!("joint {} has {z}; must be finite and > 0", i + 1),
                });
            }
        }
        Ok(())
    }

    /// Proportional gains `Kp = ω_n²` [1/s²] (acceleration per radian of error).
    #[must_use]
    pub fn kp(&self) -> Vector<2> {
        Vector::<2>::from_fn(|i, _| self.natural_frequency[i] * self.natural_frequency[i])
    }

    /// Derivative gains `Kd = 2 ζ ω_n` [1/s] (acceleration per rad/s of error).
    #[must_use]
    pub fn kd(&self) -> Vector<2> {
        Vector::<2>::from_fn(|i, _| 2.0 * self.damping_ratio[i] * self.natural_frequency[i])
    }

    /// Checks that the sampled loop is stable at control period `period` \[s\]: with a perfect
    /// model each joint is a double integrator driven by an acceleration held over the period,
    /// `e_{k+1} = A e_k`, whose eigenvalues lie inside the unit circle iff
    /// `Kp T / 2 < Kd < 2 / T` (Jury's test on `A`), i.e. `ω_n T < 4ζ` and `ζ ω_n T < 1`.
    /// A necessary condition, not a robustness margin: keep `ω_n T` well below these bounds.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `natural_frequency` when the loop would be unstable.
    pub fn check_sampled_stability(&self, period: f64) -> Result<()> {
        let (kp, kd) = (self.kp(), self.kd());
        for i in 0..2 {
            if !(kd[i] > 0.5 * kp[i] * period && kd[i] * period < 2.0) {
                return Err(Error::InvalidParameter {
                    field: "natural_frequency".into(),
                    reason: format!(
                        "joint {}: ω_n = {} rad/s with ζ = {} is unstable when sampled every {period} s \
                         (need ω_n T < 4ζ and ζ ω_n T < 1)",
                        i + 1,
                        self.natural_frequency[i],
                        self.damping_ratio[i]
                    ),
                });
            }
        }
        Ok(())
    }
}

impl Default for PositionGains {
    /// `ω_n = 50 rad/s` (about 8 Hz, a stiff but realistic servo bandwidth for an arm of this
    /// size), `ζ = 1` on both joints.
    fn default() -> Self {
        Self::uniform(50.0, 1.0)
    }
}

/// Law and gains of a position controller, as plain (serialisable) data.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PositionControllerConfig {
    /// The control law.
    pub law: PositionLaw,
    /// Its gains.
    pub gains: PositionGains,
}

/// A validated joint position controller: its own model of the arm, a law and gains.
///
/// [`PositionController::torque`] is a pure function of the measured state and the command;
/// the zero-order hold between ticks is the caller's (see [`super::RobotSim`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionController {
    model: PlantParams,
    law: PositionLaw,
    gains: PositionGains,
    kp: Vector<2>,
    kd: Vector<2>,
}

impl PositionController {
    /// A controller whose feedforward uses `model` (pass the plant's own parameters for a
    /// perfect model, or perturbed ones to study model error).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] from [`PlantParams::validate`] or
    /// [`PositionGains::validate`].
    pub fn new(model: PlantParams, config: PositionControllerConfig) -> Result<Self> {
        model.validate()?;
        config.gains.validate()?;
        Ok(Self {
            model,
            law: config.law,
            gains: config.gains,
            kp: config.gains.kp(),
            kd: config.gains.kd(),
        })
    }

    /// The controller's model of the arm.
    #[must_use]
    pub fn model(&self) -> &PlantParams {
        &self.model
    }

    /// The control law.
    #[must_use]
    pub fn law(&self) -> PositionLaw {
        self.law
    }

    /// The gains.
    #[must_use]
    pub fn gains(&self) -> &PositionGains {
        &self.gains
    }

    /// Motor torque command [N·m] (before saturation) for measured joint positions `q` \[rad\]
    /// and velocities `qd` [rad/s] and the command `cmd`. Allocation-free.
    #[inline]
    #[must_use]
    pub fn torque(&self, q: &Vector<2>, qd: &Vector<2>, cmd: &JointCommand) -> Vector<2> {
        let e = cmd.pos - q;
        let ed = cmd.vel - qd;
        let feedback = self.kp.component_mul(&e) + self.kd.component_mul(&ed);
        let m = &self.model;
        match self.law {
            PositionLaw::ComputedTorque => {
                mass_matrix(m, q) * (cmd.acc + feedback) + bias_torque(m, q, qd) + friction_torque(m, qd)
            }
            PositionLaw::PdFeedforward => {
                mass_matrix(m, &cmd.pos) * (cmd.acc + feedback)
                    + bias_torque(m, &cmd.pos, &cmd.vel)
                    + friction_torque(m, &cmd.vel)
            }
            PositionLaw::Pd => mass_matrix(m, q) * feedback,
        }
    }
}
