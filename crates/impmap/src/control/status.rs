//! The per-cycle status of the controller: a small set of flags.

use std::fmt;
use std::ops::{BitOr, BitOrAssign};

/// Flags reported by every [`Controller::update`](super::Controller::update).
///
/// `HELD_*` flags mean the cycle's command is the last safe command, held: stopped at once, or,
/// with [`Limits::max_acceleration`](super::Limits::max_acceleration) set, decelerating to rest
/// at that limit (see [`Controller::update`](super::Controller::update)); the other flags are
/// warnings about a command that was sent. An empty status
/// ([`Status::OK`]) is a nominal cycle. Combine and test with `|` and [`Status::contains`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Status(u16);

impl Status {
    /// Nominal cycle: no flag.
    pub const OK: Status = Status(0);
    /// Held: the measured wrench had a NaN or infinite component.
    pub const HELD_WRENCH_NON_FINITE: Status = Status(1 << 0);
    /// Held: the bias-removed wrench magnitude exceeded `sensor.max_force`.
    pub const HELD_WRENCH_OVER_LIMIT: Status = Status(1 << 1);
    /// Held: `q_measured` was given and had a NaN or infinite component.
    pub const HELD_Q_MEASURED_NON_FINITE: Status = Status(1 << 2);
    /// Held: `dt` was not finite, `≤ 0` or above `max_dt`; time did not advance.
    pub const HELD_DT_INVALID: Status = Status(1 << 3);
    /// Held: the step would have reached the singularity stop threshold.
    pub const HELD_SINGULAR: Status = Status(1 << 4);
    /// Held: CIC mode's task-space target was outside the workspace (no inverse kinematics).
    pub const HELD_UNREACHABLE: Status = Status(1 << 5);
    /// Held: the integration produced a non-finite state or a non-invertible joint mass.
    pub const HELD_NUMERICAL: Status = Status(1 << 6);
    /// Warning: the command's singularity measure is below the warning threshold (but above
    /// the stop threshold).
    pub const SINGULARITY_WARNING: Status = Status(1 << 7);
    /// Warning: at least one joint velocity command was saturated at `max_velocity`.
    pub const VELOCITY_LIMITED: Status = Status(1 << 8);
    /// Warning: at least one joint acceleration (velocity change per cycle, or the commanded
    /// acceleration) was saturated at `max_acceleration`. On a held cycle: the command is
    /// still braking at `max_acceleration` and not yet at rest.
    pub const ACCELERATION_LIMITED: Status = Status(1 << 9);
    /// Information: the gains are still being blended toward the last `set_gains` target.
    pub const BLENDING_GAINS: Status = Status(1 << 10);
    /// Held: CIC mode's iterative inverse kinematics did not converge within its iteration
    /// budget (see [`IkError::NotConverged`](super::IkError::NotConverged)); the command stays
    /// where it was rather than jumping to a partial solution.
    pub const HELD_IK_NOT_CONVERGED: Status = Status(1 << 11);

    /// Every `HELD_*` flag.
    pub const HELD_ANY: Status = Status(0x7f | (1 << 11));

    const NAMES: [(Status, &'static str); 12] = [
        (Status::HELD_WRENCH_NON_FINITE, "held_wrench_non_finite"),
        (Status::HELD_WRENCH_OVER_LIMIT, "held_wrench_over_limit"),
        (Status::HELD_Q_MEASURED_NON_FINITE, "held_q_measured_non_finite"),
        (Status::HELD_DT_INVALID, "held_dt_invalid"),
        (Status::HELD_SINGULAR, "held_singular"),
        (Status::HELD_UNREACHABLE, "held_unreachable"),
        (Status::HELD_NUMERICAL, "held_numerical"),
        (Status::SINGULARITY_WARNING, "singularity_warning"),
        (Status::VELOCITY_LIMITED, "velocity_limited"),
        (Status::ACCELERATION_LIMITED, "acceleration_limited"),
        (Status::BLENDING_GAINS, "blending_gains"),
        (Status::HELD_IK_NOT_CONVERGED, "held_ik_not_converged"),
    ];

    /// The raw bits (stable: bit `i` is the `i`-th constant above, in declaration order).
    #[must_use]
    pub const fn bits(self) -> u16 {
        self.0
    }

    /// `true` when every flag of `other` is set in `self`.
    #[must_use]
    pub const fn contains(self, other: Status) -> bool {
        self.0 & other.0 == other.0
    }

    /// `true` when any flag of `other` is set in `self`.
    #[must_use]
    pub const fn intersects(self, other: Status) -> bool {
        self.0 & other.0 != 0
    }

    /// `true` when the cycle held the last safe command (any `HELD_*` flag).
    #[must_use]
    pub const fn is_held(self) -> bool {
        self.intersects(Status::HELD_ANY)
    }

    /// `true` when no flag at all is set.
    #[must_use]
    pub const fn is_ok(self) -> bool {
        self.0 == 0
    }

    /// The snake-case names of the set flags (for logs written outside the control thread).
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        Status::NAMES
            .into_iter()
            .filter(move |(s, _)| self.contains(*s))
            .map(|(_, n)| n)
    }
}

impl BitOr for Status {
    type Output = Status;
    fn bitor(self, o: Status) -> Status {
        Status(self.0 | o.0)
    }
}

impl BitOrAssign for Status {
    fn bitor_assign(&mut self, o: Status) {
        self.0 |= o.0;
    }
}

impl fmt::Debug for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_ok() {
            return f.write_str("Status(ok)");
        }
        f.write_str("Status(")?;
        for (i, n) in self.names().enumerate() {
            if i > 0 {
                f.write_str(" | ")?;
            }
            f.write_str(n)?;
        }
        f.write_str(")")
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}
