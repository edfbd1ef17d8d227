//! The end of a pose: its results written, then its events and checkpoint committed in
//! one journal append.

use super::*;

impl Session {
    /// Write the pose's results and commit its events with its checkpoint, in one
    /// journal append.
    pub(super) fn commit(
        &mut self,
        rig: &mut ActiveRig,
        pose: &PlannedPose,
        accumulators: BTreeMap<String, PoseAccumulator>,
        mut card_rates: BTreeMap<String, Vec<Option<f64>>>,
        mut events: Vec<EventDoc>,
        skipped_patterns: &std::collections::BTreeSet<usize>,
        design: Option<crate::records::PoseDesignDoc>,
    ) -> Flow<PoseEnd> {
        // Kept for the pose sink, which sees them only once they are committed.
        let mut results = Vec::new();
        for (camera, mut acc) in accumulators {
            let card_rates = card_rates.remove(&camera).unwrap_or_default();
            let lamp_factor = self.lamp_factor(&camera, &card_rates);
            if let Some(f) = lamp_factor {
                acc.divide_by(f);
            }
            if let Ok(Some(sync)) = &self.sync {
                let roi = rig.cameras.iter().find(|c| c.info().name == camera).map(|c| c.settings().roi);
                if let Some(card) = roi.and_then(|roi| sync.card_in_frame(&camera, (roi.x, roi.y))) {
                    acc.exclude(card);
                }
            }
            let result = acc.finish();
            let rel = self.run.pose_result_rel_path(pose.index, &camera);
            let sha = write_pose_result_exr(
                &*self.storage,
                &self.run.abs(&rel),
                result.width,
                result.height,
                &result.value,
                &result.valid,
                &result.variance,
            )?;
            // A picture to look at beside the record; not a record itself.
            let preview = self.run.abs(&self.run.preview_rel_path(pose.index, &camera));
            if let Err(e) = write_preview_png(&*self.storage, &preview, result.width, result.height, &result.value, &result.valid) {
                tracing::error!("pose {} preview: {e}", pose.index);
            }
            events.push(EventDoc {
                stream: "poses".into(),
                seq_num: self.p.next_seq + events.len() as u64,
                pose_index: pose.index,
                data: EventData::PoseResult {
                    camera: camera.clone(),
                    file: rel,
                    width: result.width,
                    height: result.height,
                    valid_pixels: result.valid_pixels,
                    mean_value: result.mean_value,
                    card_cell_rates_counts_per_sec: card_rates,
                    lamp_factor,
                    pixels_sha256: sha,
                    skipped_patterns: skipped_patterns.iter().copied().collect(),
                    multiplex: design.clone(),
                },
                timestamps: EventTimestamps {
                    wall_utc: utc_now_string(),
                    device_sequence_number: None,
                    device_timestamp_secs: None,
                    clock: self.clock.now(),
                },
            });
            if self.pose_sink.is_some() {
                results.push((camera, result));
            }
        }
        let pan_tilt = match rig.pan_tilt.position() {
            Ok(p) => p,
            Err(e) => return Ok(PoseEnd::Suspend(e)),
        };
        let next_seq = self.p.next_seq + events.len() as u64;
        let planned_end = pose.start.plus_secs(pose_body_secs(&self.plan.template, &self.plan.patterns, pose.view));
        let mut docs: Vec<Document> = Vec::with_capacity(events.len() + 1);
        for e in &events {
            *self.p.events_per_stream.entry(e.stream.clone()).or_insert(0) += 1;
        }
        docs.extend(events.into_iter().map(Document::Event));
        docs.push(Document::Checkpoint(CheckpointDoc {
            pose_index: pose.index,
            view: pose.view,
            next_seq_num: next_seq,
            planned_end,
            pan_tilt,
        }));
        crate::crash::point("engine.before-commit");
        self.append(docs)?;
        self.p.next_seq = next_seq;
        self.p.committed_poses.insert(pose.index);
        self.p.last_pan_tilt = Some(pan_tilt);
        self.remember(pan_tilt, ApproachDirection::FromBelow);
        crate::crash::point("engine.after-commit");
        if let Some(sink) = self.pose_sink.as_mut() {
            for (camera, r) in &results {
                let committed = crate::engine::CommittedPose {
                    pose_index: pose.index,
                    camera,
                    pan_tilt,
                    width: r.width,
                    height: r.height,
                    value: &r.value,
                    valid: &r.valid,
                    variance: &r.variance,
                };
                // Derived data: the records stand whatever the sink does; its failure is
                // reported, and the SLF says how many images it holds.
                if let Err(e) = sink.committed(&committed) {
                    tracing::error!("pose {} {camera}: not added to the SLF: {e}", pose.index);
                }
            }
        }
        self.manifest(run_state(self.machine.state()), None)?;
        Ok(PoseEnd::Committed)
    }
}
