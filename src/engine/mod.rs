//! The capture engine: a state machine that executes a plan over the device contracts.

pub mod accumulate;
pub mod chooser;
pub mod compose_hook;
pub mod control;
pub mod devices;
pub mod frame_sync;
pub mod lamp;
pub mod latency;
pub mod pose_sink;
pub mod replay;
pub mod session;
pub mod state;

pub use compose_hook::PatternComposer;
pub use pose_sink::{CommittedPose, PoseSink};
pub use control::{send_to_file, ControlAction, ControlInbox, ControlRequest};
pub use devices::DeviceSet;
pub use session::{
    EngineError, Observation, Observer, ObserverAction, PauseBehavior, Session, SessionOutcome, SessionSetup, Software,
    SuspendPolicy,
};
pub use state::{next_state, EngineEvent, EngineState, IllegalTransition, StateMachine};
