//! The one cleanup path every exit takes, the rig-state it leaves, and the closing
//! records.

use super::*;

impl Session {
    /// The cleanup path and the closing records.
    pub(super) fn finish(mut self, mut rig: ActiveRig) -> Flow<SessionOutcome> {
        let state = self.machine.state();
        let park = match state {
            EngineState::Halting => None,
            _ => self.park_command(),
        };
        // Where the unit will be left: parked, or wherever the halt stops it.
        let left_at = match &park {
            Some(p) => Ok(PanTiltPosition { pan_rad: p.pan_rad, tilt_rad: p.tilt_rad }),
            None => rig.pan_tilt.halt().and_then(|()| rig.pan_tilt.position()),
        };
        let opts = CleanupOptions { park, torque_after: self.rig.pan_tilt.torque_after_run };
        let cleaned = cleanup(rig, &opts, &self.clock);
        if let Ok(position) = left_at {
            self.remember(position, ApproachDirection::Unknown);
        }
        match cleaned {
            Ok(_) => self.event(EngineEvent::CleanupSucceeded),
            Err(e) => {
                self.reason = format!("{}; {e}", self.reason);
                self.event(EngineEvent::CleanupFailed);
            }
        }
        let exit = match self.machine.state() {
            EngineState::Done => ExitStatus::Done,
            EngineState::Stopped => ExitStatus::Stopped,
            EngineState::Halted => ExitStatus::Halted,
            EngineState::Failed => ExitStatus::Failed,
            _ => ExitStatus::Broken,
        };
        self.close(exit)
    }

    /// Record where the unit is, for the next session on this rig. Not captured data:
    /// a failure is logged as an error and the capture goes on.
    pub(super) fn remember(&self, position: PanTiltPosition, approach: ApproachDirection) {
        let Some(root) = self.run.path.parent() else { return };
        let store = RigStateStore::new(root, &self.plan.rig_name);
        if let Err(e) = store.save(&*self.storage, &self.plan.rig_name, &self.run.id, position, approach) {
            tracing::error!("cannot remember where the pan/tilt is: {e}");
        }
    }

    pub(super) fn park_command(&self) -> Option<MoveCommand> {
        let pt = &self.rig.pan_tilt;
        Some(MoveCommand {
            pan_rad: pt.park_pan_deg?.to_radians(),
            tilt_rad: pt.park_tilt_deg?.to_radians(),
            speed_rad_per_sec: self.plan.template.speed_rad_per_sec,
            accel_rad_per_sec2: self.plan.template.accel_rad_per_sec2,
        })
    }

    pub(super) fn close(&mut self, exit: ExitStatus) -> Flow<SessionOutcome> {
        let stop = Document::Stop(StopDoc {
            exit_status: exit,
            reason: self.reason.clone(),
            poses_done: self.p.committed_poses.len(),
            events_per_stream: self.p.events_per_stream.clone(),
            wall_utc: utc_now_string(),
        });
        if self.journal.is_some() {
            self.append(vec![stop])?;
        }
        self.manifest(run_state(self.machine.state()), Some(exit))?;
        if let Some(pb) = &self.progress {
            pb.finish_and_clear();
        }
        Ok(SessionOutcome { exit, state: self.machine.state(), poses_done: self.p.committed_poses.len(), reason: self.reason.clone() })
    }
}
