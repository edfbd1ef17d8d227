//! A pause at a checkpoint: wait for `vilcap resume` at a terminal, or close the
//! session with the paused status.

use super::*;

impl Session {
    /// At a checkpoint with a pause pending. Returns an outcome when the session ends
    /// here (paused, exiting), `None` when it goes on.
    pub(super) fn paused(&mut self, rig: &mut Option<ActiveRig>, next_pose: usize) -> Flow<Option<SessionOutcome>> {
        let reason = self.reason.clone();
        self.interruption(InterruptionKind::Pause, &reason, Some(next_pose))?;
        self.manifest(RunState::Paused, None)?;
        if let Some(active) = rig.as_mut() {
            // A paused rig emits no light.
            if let Err(e) = active.projector.blank() {
                tracing::error!("blanking the projector for the pause: {e}");
            }
        }
        match self.pause {
            PauseBehavior::Exit => {
                let active = rig.take().ok_or_else(|| EngineError::Internal("rig gone".into()))?;
                let cleaned = cleanup(active, &CleanupOptions { park: None, torque_after: self.rig.pan_tilt.torque_after_run }, &self.clock);
                if let Err(e) = cleaned {
                    self.reason = format!("cleanup on pause failed: {e}");
                    self.event(EngineEvent::RequestStop);
                    self.event(EngineEvent::CleanupFailed);
                    return self.close(ExitStatus::Broken).map(Some);
                }
                tracing::info!("paused; `vilcap resume {}` continues", self.run.path.display());
                self.close(ExitStatus::Paused).map(Some)
            }
            PauseBehavior::WaitForResume => {
                eprintln!("paused; run `vilcap resume {}` in another terminal to continue", self.run.path.display());
                while self.machine.state() == EngineState::Paused {
                    std::thread::sleep(std::time::Duration::from_millis(100));
                    self.take_requests(None)?;
                }
                if self.machine.state() == EngineState::Running {
                    self.interruption(InterruptionKind::Resume, "resumed from another terminal", Some(next_pose))?;
                    self.manifest(RunState::Running, None)?;
                }
                Ok(None)
            }
        }
    }
}
