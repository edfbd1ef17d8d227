//! The engine's one state enum and its explicit transition table (after Bluesky's
//! RunEngine). Every way out of a run goes through one of the cleanup states
//! (finishing, stopping, aborting, halting) and lands in a named terminal state;
//! `broken` is where a failed cleanup lands. An illegal event leaves the state as it
//! was and is reported as a value.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EngineState {
    Idle,
    Running,
    /// A pause was asked for; the current pose runs to its checkpoint.
    Pausing,
    Paused,
    /// A suspender fired; the rig is being made safe, the partial pose is dropped.
    Suspending,
    /// Waiting for the condition to clear (with hysteresis).
    Suspended,
    /// Clean up, the run is not complete (stop: the outcome is not a failure).
    Stopping,
    /// Clean up, the run failed.
    Aborting,
    /// Make safe without any cleanup motion.
    Halting,
    /// Every step done; clean up.
    Finishing,
    Done,
    Stopped,
    Halted,
    Failed,
    /// Cleanup itself failed: the rig may not be safe.
    Broken,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EngineEvent {
    Start,
    RequestPause,
    ReachCheckpoint,
    Resume,
    Suspend,
    SuspendComplete,
    ConditionCleared,
    RequestStop,
    RequestAbort,
    RequestHalt,
    Fault,
    PlanComplete,
    CleanupSucceeded,
    CleanupFailed,
}

impl EngineState {
    pub const ALL: [EngineState; 15] = [
        EngineState::Idle,
        EngineState::Running,
        EngineState::Pausing,
        EngineState::Paused,
        EngineState::Suspending,
        EngineState::Suspended,
        EngineState::Stopping,
        EngineState::Aborting,
        EngineState::Halting,
        EngineState::Finishing,
        EngineState::Done,
        EngineState::Stopped,
        EngineState::Halted,
        EngineState::Failed,
        EngineState::Broken,
    ];

    pub fn is_terminal(self) -> bool {
        matches!(self, EngineState::Done | EngineState::Stopped | EngineState::Halted | EngineState::Failed | EngineState::Broken)
    }

    pub fn is_cleaning_up(self) -> bool {
        matches!(self, EngineState::Stopping | EngineState::Aborting | EngineState::Halting | EngineState::Finishing)
    }

    pub fn name(self) -> &'static str {
        match self {
            EngineState::Idle => "idle",
            EngineState::Running => "running",
            EngineState::Pausing => "pausing",
            EngineState::Paused => "paused",
            EngineState::Suspending => "suspending",
            EngineState::Suspended => "suspended",
            EngineState::Stopping => "stopping",
            EngineState::Aborting => "aborting",
            EngineState::Halting => "halting",
            EngineState::Finishing => "finishing",
            EngineState::Done => "done",
            EngineState::Stopped => "stopped",
            EngineState::Halted => "halted",
            EngineState::Failed => "failed",
            EngineState::Broken => "broken",
        }
    }
}

impl EngineEvent {
    pub const ALL: [EngineEvent; 14] = [
        EngineEvent::Start,
        EngineEvent::RequestPause,
        EngineEvent::ReachCheckpoint,
        EngineEvent::Resume,
        EngineEvent::Suspend,
        EngineEvent::SuspendComplete,
        EngineEvent::ConditionCleared,
        EngineEvent::RequestStop,
        EngineEvent::RequestAbort,
        EngineEvent::RequestHalt,
        EngineEvent::Fault,
        EngineEvent::PlanComplete,
        EngineEvent::CleanupSucceeded,
        EngineEvent::CleanupFailed,
    ];
}

/// The transition table. `None`: the event is illegal in that state.
pub fn next_state(state: EngineState, event: EngineEvent) -> Option<EngineState> {
    use EngineEvent as E;
    use EngineState as S;
    let interrupt = |event: E| match event {
        E::RequestStop => Some(S::Stopping),
        E::RequestAbort | E::Fault => Some(S::Aborting),
        E::RequestHalt => Some(S::Halting),
        _ => None,
    };
    match (state, event) {
        (S::Idle, E::Start) => Some(S::Running),
        (S::Running, E::RequestPause) => Some(S::Pausing),
        (S::Running, E::Suspend) => Some(S::Suspending),
        (S::Running, E::PlanComplete) => Some(S::Finishing),
        (S::Pausing, E::ReachCheckpoint) => Some(S::Paused),
        (S::Pausing, E::Suspend) => Some(S::Suspending),
        // The last pose reached its checkpoint while a pause was pending: all done.
        (S::Pausing, E::PlanComplete) => Some(S::Finishing),
        (S::Paused, E::Resume) => Some(S::Running),
        (S::Suspending, E::SuspendComplete) => Some(S::Suspended),
        (S::Suspended, E::ConditionCleared) => Some(S::Running),
        (S::Running | S::Pausing | S::Suspending | S::Suspended, e) => interrupt(e),
        // A paused run has no fault source: only a person ends it.
        (S::Paused, e @ (E::RequestStop | E::RequestAbort | E::RequestHalt)) => interrupt(e),
        (S::Finishing, E::CleanupSucceeded) => Some(S::Done),
        (S::Stopping, E::CleanupSucceeded) => Some(S::Stopped),
        (S::Aborting, E::CleanupSucceeded) => Some(S::Failed),
        (S::Halting, E::CleanupSucceeded) => Some(S::Halted),
        (S::Finishing | S::Stopping | S::Aborting | S::Halting, E::CleanupFailed) => Some(S::Broken),
        // A second interrupt during cleanup: halt skips the cleanup motion, abort makes
        // a stop a failure. Either way it lands in a named terminal state.
        (S::Finishing | S::Stopping | S::Aborting, E::RequestHalt) => Some(S::Halting),
        (S::Stopping, E::RequestAbort) => Some(S::Aborting),
        _ => None,
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("event {event:?} is not allowed while {state:?}")]
pub struct IllegalTransition {
    pub state: EngineState,
    pub event: EngineEvent,
}

/// The engine's state, changed only through the table.
#[derive(Debug, Clone)]
pub struct StateMachine {
    state: EngineState,
    history: Vec<(EngineEvent, EngineState)>,
}

impl Default for StateMachine {
    fn default() -> Self {
        Self::new()
    }
}

impl StateMachine {
    pub fn new() -> Self {
        StateMachine { state: EngineState::Idle, history: Vec::new() }
    }
    pub fn state(&self) -> EngineState {
        self.state
    }
    /// Apply an event; an illegal one changes nothing and says so.
    pub fn apply(&mut self, event: EngineEvent) -> Result<EngineState, IllegalTransition> {
        let next = next_state(self.state, event).ok_or(IllegalTransition { state: self.state, event })?;
        tracing::debug!(from = self.state.name(), to = next.name(), ?event, "engine transition");
        self.history.push((event, next));
        self.state = next;
        Ok(next)
    }
    pub fn history(&self) -> &[(EngineEvent, EngineState)] {
        &self.history
    }
}
