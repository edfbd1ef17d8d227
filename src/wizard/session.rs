//! The wizard's conversation: each step explained, run, shown and checked, then
//! accepted, redone, skipped or the wizard quit; at the end one save. The same loop runs
//! unattended (a steps file, no questions): a step whose checks fail is redone up to the
//! file's `max_attempts`, then the wizard fails and saves nothing.
//!
//! Input and output are any reader and writer, so the loop is tested in memory; the
//! command gives it the terminal.

use super::preview::{ascii_thumbnail, write_png};
use super::save::{merged_provenance, save, starting_set, AcceptedStep, SavedWizard};
use super::step::{StepContext, StepId, StepOutcome};
use super::steps_file::StepsFile;
use super::{run_step, WizardError};
#[cfg(test)]
#[path = "session_tests.rs"]
mod tests;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;
use vilcap_scene::LoadedRig;

/// Characters a row of the terminal preview.
pub const PREVIEW_COLUMNS: usize = 64;

pub struct WizardConfig {
    pub rig: LoadedRig,
    pub rig_path: PathBuf,
    pub steps: StepsFile,
    /// The camera the camera steps calibrate.
    pub camera: String,
    /// No questions: accept what passes, redo what fails, save at the end.
    pub unattended: bool,
    /// Where previews and printable targets go.
    pub work_dir: PathBuf,
    pub threads: usize,
    /// What runs a step: [`run_step`] (tests give a synthetic one to exercise the
    /// conversation quickly).
    pub runner: StepRunner,
}

pub type StepRunner = fn(StepId, &StepContext) -> Result<StepOutcome, String>;

impl WizardConfig {
    /// The real steps.
    pub const STEPS: StepRunner = run_step;
}

/// How the wizard ended.
#[derive(Debug)]
pub enum WizardEnd {
    Saved(SavedWizard),
    /// Quit (or nothing accepted, or the save declined): nothing written to the rig.
    NothingSaved { reason: String },
}

enum Answer {
    Accept,
    Redo,
    Skip,
    Quit,
}

pub struct Wizard<'a, R: BufRead, W: Write> {
    cfg: &'a WizardConfig,
    input: R,
    out: W,
}

impl<'a, R: BufRead, W: Write> Wizard<'a, R, W> {
    pub fn new(cfg: &'a WizardConfig, input: R, out: W) -> Self {
        Wizard { cfg, input, out }
    }

    fn say(&mut self, text: &str) -> Result<(), WizardError> {
        writeln!(self.out, "{text}").and_then(|_| self.out.flush()).map_err(WizardError::Terminal)
    }

    /// Ask, and read one line (lower-cased, trimmed). The end of input is a quit: a
    /// closed terminal must not accept anything.
    fn ask(&mut self, prompt: &str) -> Result<Option<String>, WizardError> {
        write!(self.out, "{prompt} > ").and_then(|_| self.out.flush()).map_err(WizardError::Terminal)?;
        let mut line = String::new();
        let n = self.input.read_line(&mut line).map_err(WizardError::Terminal)?;
        if n == 0 {
            self.say("")?;
            return Ok(None);
        }
        Ok(Some(line.trim().to_ascii_lowercase()))
    }

    pub fn run(mut self) -> Result<WizardEnd, WizardError> {
        let cfg = self.cfg;
        let (mut set, warning) = starting_set(&cfg.rig);
        let previous_provenance = set.provenance.clone();
        let names: Vec<&str> = cfg.steps.steps.iter().map(|s| s.name()).collect();
        self.say(&format!("vilcap calibrate: rig `{}` ({}), camera `{}`", cfg.rig.rig.name, cfg.rig_path.display(), cfg.camera))?;
        self.say(&format!("{} steps: {}", names.len(), names.join(", ")))?;
        if let Some(w) = warning {
            self.say(&format!("note: {w}"))?;
        }
        let targets = super::targets::write_targets(&cfg.work_dir.join("targets"), &super::step::printed_boards()).map_err(WizardError::Save)?;
        for t in &targets {
            self.say(&format!("target to print at 100 % scale: {}", t.display()))?;
        }
        let mut accepted: Vec<AcceptedStep> = Vec::new();
        let total = cfg.steps.steps.len();
        'steps: for (i, &step) in cfg.steps.steps.iter().enumerate() {
            self.say("")?;
            self.say(&format!("[{}/{total}] {}", i + 1, step.name()))?;
            self.say(&format!("  {}", step.instructions()))?;
            if !cfg.unattended {
                let mut looks = 0usize;
                loop {
                    match self.ask("  Enter to start, p for a camera preview, s to skip, q to quit")?.as_deref() {
                        None | Some("q") => return self.quit("quit before saving"),
                        Some("s") => {
                            self.say(&format!("  {} skipped", step.name()))?;
                            continue 'steps;
                        }
                        Some("p") => {
                            self.look(step, looks, &set)?;
                            looks += 1;
                        }
                        _ => break,
                    }
                }
            }
            let mut attempt = 0u32;
            loop {
                let outcome = self.measure(step, attempt, &set)?;
                let answer = if cfg.unattended {
                    if outcome.passes() {
                        Answer::Accept
                    } else if attempt + 1 < cfg.steps.max_attempts {
                        self.say(&format!("  checks failed; redoing ({} of {} attempts)", attempt + 2, cfg.steps.max_attempts))?;
                        Answer::Redo
                    } else {
                        let failed: Vec<String> = outcome.checks.iter().filter(|c| !c.passes()).map(ToString::to_string).collect();
                        return Err(WizardError::StepFailed { step: step.name(), attempts: attempt + 1, failed });
                    }
                } else {
                    self.choose(&outcome)?
                };
                match answer {
                    Answer::Accept => {
                        (outcome.apply)(&mut set);
                        self.say(&format!("  {} accepted", step.name()))?;
                        accepted.push(AcceptedStep { step, attempt, inputs: outcome.inputs, residuals: outcome.residuals });
                        break;
                    }
                    Answer::Redo => attempt += 1,
                    Answer::Skip => {
                        self.say(&format!("  {} skipped", step.name()))?;
                        break;
                    }
                    Answer::Quit => return self.quit("quit before saving"),
                }
            }
        }
        self.say("")?;
        if accepted.is_empty() {
            return self.quit("no step accepted");
        }
        let done: Vec<&str> = accepted.iter().map(|a| a.step.name()).collect();
        let calibration_path = cfg.rig.folder.clone().unwrap_or_default().join(&cfg.rig.rig.calibration_file);
        self.say(&format!("accepted: {}", done.join(", ")))?;
        if !cfg.unattended {
            let q = format!("Save to {} and point {} at it? [Y/n]", calibration_path.display(), cfg.rig_path.display());
            match self.ask(&q)?.as_deref() {
                Some("" | "y" | "yes") => {}
                _ => return self.quit("not saved"),
            }
        }
        set.provenance = Some(merged_provenance(previous_provenance.as_ref(), &accepted));
        let saved = save(&cfg.rig, &cfg.rig_path, &set)?;
        self.say(&format!("saved {} ({})", saved.saved.toml_path.display(), saved.saved.content_hash))?;
        for s in &saved.saved.sidecar_paths {
            self.say(&format!("  with {}", s.display()))?;
        }
        if let Some(p) = &saved.previous {
            self.say(&format!("the previous calibration is kept as {}", p.display()))?;
        }
        self.say(&format!("{} now names it; the rig loads with it.", saved.rig_file.display()))?;
        Ok(WizardEnd::Saved(saved))
    }

    /// What a step runs with: the rig, the camera, the attempt, the file's seed and
    /// parameters, the set accepted so far.
    fn context<'s>(&self, step: StepId, attempt: u32, set: &'s vilcap_scene::calibration::CalibrationSet) -> StepContext<'s>
    where
        'a: 's,
    {
        let cfg = self.cfg;
        StepContext { rig: &cfg.rig, camera: &cfg.camera, attempt, seed: cfg.steps.seed, params: cfg.steps.params_of(step), so_far: set, threads: cfg.threads }
    }

    /// The live preview: the step's camera now (a fresh frame each time).
    fn look(&mut self, step: StepId, k: usize, set: &vilcap_scene::calibration::CalibrationSet) -> Result<(), WizardError> {
        let ctx = self.context(step, 0, set);
        match super::look::look(step, &ctx, k).map_err(|reason| WizardError::Step { step: step.name(), reason })? {
            super::look::Look::Frame(p) => self.show(&p, &format!("{}-live-{}", step.name(), k + 1)),
            super::look::Look::Nothing(why) => self.say(&format!("  no preview: {why}")),
        }
    }

    /// A frame as a terminal thumbnail, and as a PNG beside the rig.
    fn show(&mut self, p: &super::step::Preview, name: &str) -> Result<(), WizardError> {
        let png = write_png(p, &self.cfg.work_dir.join("preview"), name).map_err(WizardError::Save)?;
        self.say(&format!("  camera preview ({}; full frame: {}):", p.caption, png.display()))?;
        for line in ascii_thumbnail(p, PREVIEW_COLUMNS).lines() {
            self.say(&format!("  |{line}|"))?;
        }
        Ok(())
    }

    fn quit(&mut self, reason: &str) -> Result<WizardEnd, WizardError> {
        self.say(&format!("{reason}: nothing saved; the rig's calibration is unchanged"))?;
        Ok(WizardEnd::NothingSaved { reason: reason.to_string() })
    }

    /// Run the step once and show what it found.
    fn measure(&mut self, step: StepId, attempt: u32, set: &vilcap_scene::calibration::CalibrationSet) -> Result<StepOutcome, WizardError> {
        let cfg = self.cfg;
        let ctx = self.context(step, attempt, set);
        self.say(&format!("  measuring{} ...", if attempt > 0 { format!(" (attempt {})", attempt + 1) } else { String::new() }))?;
        let started = Instant::now();
        let outcome = (cfg.runner)(step, &ctx).map_err(|reason| WizardError::Step { step: step.name(), reason })?;
        self.say(&format!("  done in {:.1} s", started.elapsed().as_secs_f64()))?;
        if let Some(p) = &outcome.preview {
            self.show(p, &format!("{}-{}", step.name(), attempt + 1))?;
        }
        for c in &outcome.checks {
            self.say(&format!("  {c}"))?;
        }
        for n in &outcome.notes {
            self.say(&format!("  note: {n}"))?;
        }
        Ok(outcome)
    }

    fn choose(&mut self, outcome: &StepOutcome) -> Result<Answer, WizardError> {
        let passes = outcome.passes();
        let prompt = if passes { "  All checks pass. Enter/a to accept, r to redo, s to skip, q to quit" } else { "  Some checks FAIL. Enter/r to redo, a to accept anyway, s to skip, q to quit" };
        loop {
            let Some(line) = self.ask(prompt)? else { return Ok(Answer::Quit) };
            match (line.as_str(), passes) {
                ("", true) | ("a", _) => return Ok(Answer::Accept),
                ("", false) | ("r", _) => return Ok(Answer::Redo),
                ("s", _) => return Ok(Answer::Skip),
                ("q", _) => return Ok(Answer::Quit),
                (other, _) => self.say(&format!("  `{other}`: answer a, r, s or q"))?,
            }
        }
    }
}

/// The rig's folder's `wizard/` holds previews and targets by default.
pub fn default_work_dir(rig_path: &Path) -> PathBuf {
    rig_path.parent().map(Path::to_path_buf).unwrap_or_default().join("wizard")
}
