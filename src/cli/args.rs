//! The command line, documented once here; clap generates the help from it.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(name = "vilcap", version, about = "Robotic virtual-illumination capture: plan, run, resume and inspect captures")]
pub struct Cli {
    #[command(flatten)]
    pub global: Global,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Args)]
pub struct Global {
    /// Where run folders are written.
    #[arg(long, global = true, env = "VILCAP_RUNS_ROOT", default_value = "runs")]
    pub runs_root: PathBuf,
    /// Where rig files and calibrations live (`<root>/<rig>/rig.toml`).
    #[arg(long, global = true, env = "VILCAP_CALIBRATION_ROOT", default_value = "calibration")]
    pub calibration_root: PathBuf,
    /// Worker threads for image work (the results do not depend on it); all cores by default.
    #[arg(long, global = true, env = "VILCAP_THREADS")]
    pub threads: Option<usize>,
    /// More log output (debug).
    #[arg(short, long, global = true)]
    pub verbose: bool,
    /// Only warnings and errors, and no progress bars.
    #[arg(short, long, global = true)]
    pub quiet: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Compile a sequence to its plan and print it: counts, ETA, disk needed. Touches no device.
    Plan(PlanArgs),
    /// Run a sequence against the simulated rig on a virtual clock (the embedded demo by default).
    DryRun(RunArgs),
    /// Run a sequence on the rig's devices, in real time.
    Capture(CaptureArgs),
    /// Continue a run: a live one is told to resume; a stopped, paused or crashed one is continued here.
    Resume(ResumeArgs),
    /// Close a crashed run's records (torn line, partial pose, orphaned files) and make the rig safe.
    Recover(RunRef),
    /// Pause a running capture at its next checkpoint.
    Pause(ControlArgs),
    /// Stop a running capture: clean up; the run is not complete (resumable).
    Stop(ControlArgs),
    /// Abort a running capture: clean up; the run failed (resumable).
    Abort(ControlArgs),
    /// Halt a running capture now: make safe without any cleanup motion.
    Halt(ControlArgs),
    /// Summarise a run: steps, frames, timings, errors; optional PNG plots.
    Report(ReportArgs),
    /// List the devices a rig file names and whether each answers.
    Devices(DevicesArgs),
    /// Print the figures every issue asks for, each measured now.
    Bench(BenchArgs),
    /// Write the twin's scene (object, material, probe, cameras, screen, light paths,
    /// the board's pose per planned view) for an independent renderer: docs/scene-export.md.
    ExportScene(ExportArgs),
    /// Run a device simulator on its own, on wall time (for trying a driver or another program against it).
    Sim(SimArgs),
    /// Render an SLF (a run's `slf/` folder, docs/slf-format.md) from given views, headless, to EXR and PNG.
    Render(RenderArgs),
    /// Open the SLF viewer on a run (or its `slf/`): live while a capture writes it; or,
    /// with --screenshot, draw one frame offscreen to a PNG.
    View(ViewArgs),
    /// The calibration wizard: each step explained, measured, previewed and checked, with
    /// a redo offered; then one calibration saved in the rig's folder and the rig file
    /// pointed at it. Interactive on a terminal, or --non-interactive from a steps file.
    Calibrate(CalibrateArgs),
}

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The rig: a name under the calibration root (`<root>/<rig>/rig.toml`) or a rig file.
    #[arg(default_value = "twin")]
    pub rig: String,
    /// A steps file: which steps, their parameters, the noise seed, attempts (TOML; see
    /// docs/calibration-wizard.md). Every step with its defaults otherwise.
    #[arg(long, value_name = "FILE")]
    pub steps: Option<PathBuf>,
    /// Ask nothing: accept each step whose checks pass, redo one that fails (up to the
    /// steps file's max_attempts), then save. Needs no terminal.
    #[arg(long)]
    pub non_interactive: bool,
    /// The camera the camera steps calibrate (the steps file's, else the rig's first).
    #[arg(long)]
    pub camera: Option<String>,
    /// Where previews and printable targets go (default: `wizard/` in the rig's folder).
    #[arg(long, value_name = "DIR")]
    pub work_dir: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// The run folder, or its `slf/` folder (the one holding `slf.json`).
    pub run: PathBuf,
    /// The first view as `AZIMUTH_DEG,ELEVATION_DEG` in the object's frame (z up).
    #[arg(long, value_name = "AZ_DEG,EL_DEG", default_value = "30,35", allow_hyphen_values = true)]
    pub view: String,
    /// The window's (or screenshot's) size in pixels, `WIDTHxHEIGHT`.
    #[arg(long, value_name = "WxH", default_value = "960x720")]
    pub size: String,
    /// The camera's distance from the object's centre, in bounding radii.
    #[arg(long, default_value_t = 4.0)]
    pub distance_rel: f64,
    /// A fixed exposure; by default the median radiance of the vertices facing the
    /// camera maps to mid-grey (`vilcap render`'s rule).
    #[arg(long)]
    pub exposure: Option<f64>,
    /// Start with the overlay on: ψ from the file, or the sampling density where it holds none (`p` toggles it).
    #[arg(long)]
    pub overlay: bool,
    /// Draw one frame offscreen through the viewer's pipeline into this PNG and exit,
    /// opening no window.
    #[arg(long, value_name = "FILE.png")]
    pub screenshot: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The SLF folder (the one holding `slf.json`), or a run folder with an `slf/` in it.
    pub slf: PathBuf,
    /// A view as `AZIMUTH_DEG,ELEVATION_DEG` in the object's frame (z up); repeat for more.
    #[arg(long = "view", value_name = "AZ_DEG,EL_DEG", default_value = "30,35", allow_hyphen_values = true)]
    pub views: Vec<String>,
    /// Image width and height.
    #[arg(long, default_value_t = 512)]
    pub size_px: u32,
    /// The camera's distance from the object's centre, in bounding radii.
    #[arg(long, default_value_t = 4.0)]
    pub distance_rel: f64,
    /// Exposure for the PNG preview (the EXR is linear and unscaled); by default the
    /// object's median radiance maps to mid-grey.
    #[arg(long)]
    pub png_exposure: Option<f64>,
    /// The folder to write `view-<k>.exr` and `view-<k>.png` into (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The sequence file (TOML) whose views are exported; the embedded demo when absent.
    pub sequence: Option<PathBuf>,
    /// The folder to write (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// A lat-long EXR probe in the project's convention; a built-in sky and sun when absent.
    #[arg(long)]
    pub probe: Option<PathBuf>,
    /// The probe is in Blender's convention (flipped left-right): convert it.
    #[arg(long, requires = "probe")]
    pub blender_probe: bool,
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The sequence file (TOML); the embedded demo when absent.
    pub sequence: Option<PathBuf>,
    /// Plan for a real capture (raw frames kept by default) rather than a dry run.
    #[arg(long)]
    pub capture: bool,
    /// Print every step, not only the poses.
    #[arg(long)]
    pub steps: bool,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The sequence file (TOML); the embedded demo when absent.
    pub sequence: Option<PathBuf>,
    /// Name of the run folder (`<name>-<id>`); the sequence's name by default.
    #[arg(long)]
    pub name: Option<String>,
    /// Run on the plain simulators (no rendering: a fast schedule check) instead of
    /// the digital twin, which renders the rig's `[world]` when it has one.
    #[arg(long)]
    pub plain_sim: bool,
}

#[derive(Debug, Args)]
pub struct CaptureArgs {
    /// The sequence file (TOML).
    pub sequence: PathBuf,
    /// Name of the run folder (`<name>-<id>`); the sequence's name by default.
    #[arg(long)]
    pub name: Option<String>,
}

#[derive(Debug, Args)]
pub struct RunRef {
    /// The run folder.
    pub run: PathBuf,
}

#[derive(Debug, Args)]
pub struct ResumeArgs {
    /// The run folder.
    pub run: PathBuf,
    /// Why (recorded in the journal).
    #[arg(long, default_value = "resumed by operator")]
    pub reason: String,
}

#[derive(Debug, Args)]
pub struct ControlArgs {
    /// The run folder of a running capture.
    pub run: PathBuf,
    /// Why (recorded in the journal).
    #[arg(long, default_value = "requested by operator")]
    pub reason: String,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The run folder.
    pub run: PathBuf,
    /// Also write PNG plots into this folder.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct DevicesArgs {
    /// A rig name (`<calibration root>/<name>/rig.toml`) or a rig file path; the embedded sim rig when absent.
    #[arg(long)]
    pub rig: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchArea {
    All,
    Engine,
    Twin,
    Slf,
    Illumination,
    Drivers,
    Calibration,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Which area's figures.
    #[arg(value_enum)]
    pub area: BenchArea,
    /// Only the accuracy figures (what CI judges).
    #[arg(long, conflicts_with = "timing")]
    pub accuracy: bool,
    /// Only the timing figures.
    #[arg(long)]
    pub timing: bool,
}

#[derive(Debug, Args)]
pub struct SimArgs {
    #[command(subcommand)]
    pub device: SimDevice,
}

#[derive(Debug, Subcommand)]
pub enum SimDevice {
    /// A pan/tilt protocol simulator on a pseudo-terminal: prints its path, serves until stopped (wall clock).
    PanTilt(SimPanTiltArgs),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PanTiltProtocol {
    /// FLIR / Directed Perception PTU ASCII protocol (a D46 by default).
    Flir,
    /// ROBOTIS Dynamixel Protocol 2.0, two X-series servos (IDs 1 and 2).
    Dynamixel,
}

#[derive(Debug, Args)]
pub struct SimPanTiltArgs {
    #[arg(long, value_enum)]
    pub protocol: PanTiltProtocol,
    /// Baud rate the simulated unit talks at (9600 for FLIR, 57600 for Dynamixel by default).
    #[arg(long)]
    pub baud: Option<u32>,
}
