//! How a run ended and what it cost.

use serde::{Deserialize, Serialize};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    Ok,
    /// The loop did not close by `t_max`, or the start is a stagnation point.
    NoReturn,
    StepUnderflow,
    MaxSteps,
    Stiffness,
    /// Locating a crossing gave no finite state (the event function's rate vanished on the way).
    EventFailed,
    /// A loop that, by the closed form of its start, must pass through the wave came back
    /// without being seen in it (or one that must not, was): a grazing excursion stepped over.
    MissedWave,
    /// The loop came back further from its start than its tolerance allows.
    OpenLoop,
    /// A period that is not a positive finite number.
    BadPeriod,
    /// The exact reference does not cover this start (see `reference`).
    OutOfReach,
    /// A loop so small that rounding alone (of its start and of the field next to a fan centre)
    /// may put its period beyond the tolerance asked for (see `loops::conditioning`).
    IllConditioned,
    /// A path that left the cell (or stopped being finite): the method's steps are too coarse
    /// or its tolerance too loose for this flow.
    LeftCell,
    /// A loop that passed every check but whose error bar is too wide for the tolerance asked
    /// (or whose check run failed): its period comes with the bar, not as `ok`.
    Uncertain,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NoReturn => "no-return",
            Status::StepUnderflow => "step-underflow",
            Status::MaxSteps => "max-steps",
            Status::Stiffness => "stiffness",
            Status::EventFailed => "event-failed",
            Status::MissedWave => "missed-wave",
            Status::OpenLoop => "open-loop",
            Status::BadPeriod => "bad-period",
            Status::OutOfReach => "out-of-reach",
            Status::IllConditioned => "ill-conditioned",
            Status::LeftCell => "left-cell",
            Status::Uncertain => "uncertain",
        }
    }

    /// What the status means, for a person (`None` for `ok`): the reason a result carries when
    /// its check has nothing more particular to say.
    pub fn reason(self) -> Option<&'static str> {
        Some(match self {
            Status::Ok => return None,
            Status::NoReturn => "no loop closed by t_max, or the start is a stagnation point",
            Status::StepUnderflow => {
                "the step size fell below what the integrator can take (or a crossing was retried 40 times)"
            }
            Status::MaxSteps => "the integrator took its most steps (max_steps) without ending",
            Status::Stiffness => "the integrator's stiffness test fired",
            Status::EventFailed => {
                "a crossing of a boundary or of the midline could not be located"
            }
            Status::MissedWave => {
                "the loop was not seen in the wave as the closed form of its start says it should be"
            }
            Status::OpenLoop => "the loop came back further from its start than closure_bound",
            Status::BadPeriod => "the period is not a positive finite number",
            Status::OutOfReach => {
                "a start the closed-form paths of appendices A and B do not cover"
            }
            Status::IllConditioned => {
                "rounding alone may put the period beyond 1e4 rtol (next to a fan centre or a wall)"
            }
            Status::LeftCell => {
                "the path left the cell 0 <= y <= W, 0 <= z <= 1 (or stopped being finite): \
                 steps too coarse or tolerance too loose"
            }
            Status::Uncertain => {
                "every check passed, but the error bar is wider than 1e4 rtol of the period (or the check run failed)"
            }
        })
    }

    pub(crate) fn of(e: &ode_solvers::dop_shared::IntegrationError) -> Status {
        use ode_solvers::dop_shared::IntegrationError as E;
        match e {
            E::MaxNumStepReached { .. } => Status::MaxSteps,
            E::StepSizeUnderflow { .. } => Status::StepUnderflow,
            E::StiffnessDetected { .. } => Status::Stiffness,
        }
    }
}

/// Work done.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stats {
    pub rhs_evals: u64,
    /// Accepted steps, including those of the event-location integrations.
    pub steps: u64,
    pub rejected: u64,
    /// Boundaries located and restarted at (region methods), plus the loop end.
    pub events: u64,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.rhs_evals += o.rhs_evals;
        self.steps += o.steps;
        self.rejected += o.rejected;
        self.events += o.events;
    }
}

impl std::iter::Sum for Stats {
    fn sum<I: Iterator<Item = Stats>>(iter: I) -> Stats {
        iter.fold(Stats::default(), |mut a, s| {
            a += s;
            a
        })
    }
}

impl From<ode_solvers::dop_shared::Stats> for Stats {
    fn from(s: ode_solvers::dop_shared::Stats) -> Stats {
        Stats {
            rhs_evals: s.num_eval as u64,
            steps: s.accepted_steps as u64,
            rejected: s.rejected_steps as u64,
            events: 0,
        }
    }
}
