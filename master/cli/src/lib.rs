//! `quadfmu`: the command line as a library (the binary and the Python package call it).
//! Each command is a thin layer over the libraries: `cosim` (the master), `metrics`,
//! `sweep`, `compare`, `viewer` and `cad-import`.
//!
//! Exit codes: 0 done, 1 a failed run (or command), 2 a usage error, 130 interrupted.

pub mod arrivals;
mod bench;
pub mod checks;
pub mod compare;
pub mod files;
pub mod flight;
mod linearize;
mod live;
mod new;
mod propeller;
pub mod run;
mod sweep;

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};

/// Writes a line to stdout; a closed pipe (`quadfmu run | head -1`) ends the program
/// quietly instead of with a panic.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::print_line(format_args!($($arg)*))
    };
}

pub fn print_line(text: std::fmt::Arguments) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{text}").and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("quadfmu: error: stdout: {e}");
        std::process::exit(1);
    }
}

/// Co-simulation of FMI 2.0 and FMI 3.0 FMUs (Co-Simulation, and Model Exchange integrated
/// here) wired by SSP 1.0 systems, with a 3D viewer and CAD import: the quadfmu quadrotor
/// simulator.
#[derive(Parser)]
#[command(name = "quadfmu", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a system (an SSP file; by default the bundled seed scenario), write its results
    /// and print the tracking metrics.
    Run(RunArgs),
    /// Time the native master against fmpy on the same system, in one run.
    Bench(BenchArgs),
    /// Every controller on every trajectory under every plant condition, in parallel:
    /// one table per trajectory, results/compare.md, a CSV and plots.
    Compare(CompareArgs),
    /// A campaign: parameter grids and Monte Carlo samples over any SSP (a TOML file),
    /// run in parallel in this process; one table (CSV, Parquet), a summary, plots.
    Sweep(SweepArgs),
    /// The 3D viewer in the browser: replay a results CSV, or show live telemetry.
    View(ViewArgs),
    /// A Quadrotor FMU of a CAD vehicle (Simscape Multibody XML or URDF).
    Import(ImportArgs),
    /// A propeller file's thrust and power coefficients against advance ratio by
    /// blade-element momentum theory, and its hover kb, kd (docs/propulsion.md).
    Propeller(PropellerArgs),
    /// A, B, C, D of a Model Exchange FMU at an operating point, its eigenvalues and
    /// controllability (results/linearize_<FMU>.json).
    Linearize(LinearizeArgs),
    /// Start a project of your own: `new controller NAME` writes a drop-in controller
    /// (a Rust crate, or with --python a pythonfmu class) that builds into NAME.fmu.
    New {
        #[command(subcommand)]
        what: NewCommand,
    },
    /// Print a shell completion script (e.g. `quadfmu completions bash > ~/.local/share/bash-completion/completions/quadfmu`).
    Completions {
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
}

#[derive(Subcommand)]
enum NewCommand {
    /// A drop-in controller: the ports of quadfmu's controllers declared, a law to
    /// replace, a README, a test that flies the seed circle (docs/your-controller.md).
    Controller(NewControllerArgs),
}

#[derive(Args)]
pub struct NewControllerArgs {
    /// The controller's name: its FMU's model identifier (NAME.fmu), the Rust type or
    /// Python class (a letter, then letters, digits or _).
    name: String,
    /// The folder to write (new, or empty) [default: ./NAME]
    #[arg(long, short, value_name = "DIR")]
    out: Option<PathBuf>,
    /// A pythonfmu class instead of a Rust crate.
    #[arg(long)]
    python: bool,
    /// The quadfmu checkout the Rust crate depends on by path [default: the one in or
    /// above the working directory or this binary, else the one it was built from]
    #[arg(long, value_name = "CHECKOUT", conflicts_with = "python")]
    quadfmu: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum AlgorithmArg {
    /// Every FMU steps from the same point; there, outputs that depend directly on inputs
    /// are brought up to date in dependency order (no step of delay; loops iterated).
    JacobiFeedthrough,
    /// Plain Jacobi, as libcosim and fmpy.ssp: all outputs are read, then all inputs set,
    /// so an output that depends on an input sees it one step late.
    Jacobi,
    /// Sequential stepping: each FMU steps on the newest outputs of those before it.
    GaussSeidel,
}

impl From<AlgorithmArg> for cosim::Algorithm {
    fn from(a: AlgorithmArg) -> Self {
        match a {
            AlgorithmArg::JacobiFeedthrough => cosim::Algorithm::JacobiFeedthrough,
            AlgorithmArg::Jacobi => cosim::Algorithm::Jacobi,
            AlgorithmArg::GaussSeidel => cosim::Algorithm::GaussSeidel,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum SolverArg {
    /// Classical RK4 in sub-steps of at most 1 ms; events at the end of their sub-step.
    Rk4,
    /// Dormand–Prince 5(4), adaptive to --tolerance; events located by bisection.
    Dopri5,
}

/// Which interface of an FMU run alone is instantiated.
#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub enum InterfaceArg {
    /// Co-Simulation: the FMU steps itself.
    Cs,
    /// Model Exchange: the master integrates it (--solver).
    Me,
}

#[derive(Args)]
pub struct ViewServerArgs {
    /// The viewer's HTTP port (0: any free port).
    #[arg(long, default_value_t = viewer::DEFAULT_PORT)]
    pub port: u16,
    /// The address the viewer listens on.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
}

/// A finite number (a time).
fn finite(text: &str) -> Result<f64, String> {
    let x: f64 = text
        .parse()
        .map_err(|_| format!("\"{text}\" is not a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("{text} is not a finite number"))
    }
}

/// A finite number, zero or above.
fn non_negative(text: &str) -> Result<f64, String> {
    let x = finite(text)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(format!("{text} must not be negative"))
    }
}

/// `INSTANCE.VARIABLE=VALUE` (for a single FMU `VARIABLE=VALUE`), checked for its `=`;
/// the instance is checked when the system is known.
fn assignment(text: &str) -> Result<String, String> {
    match text.split_once('=') {
        Some((name, _)) if !name.is_empty() => Ok(text.to_string()),
        _ => Err(format!(
            "--set {text}: expected INSTANCE.VARIABLE=VALUE (VARIABLE=VALUE for a single FMU)"
        )),
    }
}

/// A finite number above zero (a step, an interval, a factor, a tolerance).
fn positive(text: &str) -> Result<f64, String> {
    let x = finite(text)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(format!("{text} must be above 0"))
    }
}

#[derive(Args)]
pub struct RunArgs {
    /// The system (.ssp), or one FMU (.fmu) run alone with its own default experiment;
    /// without it, the bundled seed scenario.
    pub system: Option<PathBuf>,
    /// Results file: .csv, or .parquet [default: results/<system>.csv]
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Start time [default: the system's, else 0]
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub start: Option<f64>,
    /// Stop time [default: the system's, else 10]
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    pub stop: Option<f64>,
    /// Communication step [default: the system's, else 0.001]
    #[arg(long, value_parser = positive, allow_hyphen_values = true)]
    pub step: Option<f64>,
    /// Write a row every DT seconds (a multiple of the step) [default: every step]
    #[arg(long, value_name = "DT", value_parser = positive, allow_hyphen_values = true)]
    pub output_interval: Option<f64>,
    /// Record only the outputs matching a wildcard (`plant.*`, `*.omega[?]`); repeatable.
    #[arg(long, value_name = "PATTERN")]
    pub record: Vec<String>,
    /// A start value: INSTANCE.VARIABLE=VALUE (`*.VARIABLE` for every FMU that has it;
    /// VARIABLE=VALUE for a single FMU; an array's elements space-separated).
    #[arg(long, value_name = "INSTANCE.VARIABLE=VALUE", value_parser = assignment)]
    pub set: Vec<String>,
    /// A single FMU: the interface to run [default: Co-Simulation where the FMU has it,
    /// else Model Exchange]. In a system, implementation="ModelExchange" chooses.
    #[arg(long, value_enum)]
    pub interface: Option<InterfaceArg>,
    /// Record every variable (parameters, locals, inputs), not only the outputs.
    #[arg(long)]
    pub all_variables: bool,
    /// How the FMUs are stepped and their values exchanged.
    #[arg(long, value_enum, default_value = "jacobi-feedthrough")]
    pub algorithm: AlgorithmArg,
    /// Fly the system around this plant FMU (e.g. from `quadfmu import`): it replaces the
    /// component `plant`, and the other components' vehicle constants follow it.
    #[arg(long, value_name = "PLANT.fmu")]
    pub plant: Option<PathBuf>,
    /// Fly the system with this controller FMU (from anywhere, with the drop-in ports:
    /// docs/your-controller.md): it replaces the component `controller`.
    #[arg(long, value_name = "PATH.fmu")]
    pub controller: Option<PathBuf>,
    /// Relative tolerance of the fixed-point iteration of algebraic loops.
    #[arg(long, default_value_t = 1e-10, value_parser = positive, allow_hyphen_values = true)]
    pub loop_tolerance: f64,
    /// How Model Exchange components (implementation="ModelExchange") are integrated: rk4
    /// (fixed 1 ms sub-steps, the Co-Simulation plant's integrator) or dopri5 (adaptive
    /// Dormand–Prince 5(4), events located to 1e-10 s).
    #[arg(long, value_enum, default_value = "rk4")]
    pub solver: SolverArg,
    /// Relative tolerance of the dopri5 solver (absolute: a hundredth of it).
    #[arg(long, default_value_t = 1e-8, value_parser = positive, allow_hyphen_values = true)]
    pub tolerance: f64,
    /// The most fixed-point iterations per communication point.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..))]
    pub loop_iterations: u32,
    /// Treat warnings (unconnected inputs, disagreeing parameters, …) as errors.
    #[arg(long)]
    pub strict: bool,
    /// End the run when a vehicle crashes (a World's crashed_k rises; its `contact`
    /// must be on, e.g. --set world.contact=true). The results up to the crash are kept.
    #[arg(long)]
    pub stop_on_crash: bool,
    /// Write the results even when they would take more than 10 GB.
    #[arg(long)]
    pub force: bool,
    /// Print only errors and the results.
    #[arg(long, short)]
    pub quiet: bool,
    /// Watch the run live in the 3D viewer.
    #[arg(long)]
    pub view: bool,
    /// With --view: start stepping when the first viewer has connected.
    #[arg(long, requires = "view")]
    pub wait: bool,
    /// Pace the run: simulated seconds per wall-clock second (1 = real time, 0 = as fast
    /// as possible).
    #[arg(long, value_name = "FACTOR", value_parser = non_negative, allow_hyphen_values = true)]
    pub realtime: Option<f64>,
    #[command(flatten)]
    pub server: ViewServerArgs,
}

impl RunArgs {
    /// The run `quadfmu bench` times: the system's own experiment, every output to `out`.
    pub fn for_bench(system: &std::path::Path, out: &std::path::Path) -> Self {
        RunArgs {
            system: Some(system.to_path_buf()),
            out: Some(out.to_path_buf()),
            start: None,
            stop: None,
            step: None,
            output_interval: None,
            record: Vec::new(),
            set: Vec::new(),
            interface: None,
            all_variables: false,
            algorithm: AlgorithmArg::JacobiFeedthrough,
            plant: None,
            controller: None,
            loop_tolerance: 1e-10,
            solver: SolverArg::Rk4,
            tolerance: 1e-8,
            loop_iterations: 100,
            strict: false,
            stop_on_crash: false,
            force: false,
            quiet: true,
            view: false,
            wait: false,
            realtime: None,
            server: ViewServerArgs {
                port: 0,
                host: "127.0.0.1".into(),
            },
        }
    }
}

#[derive(Args)]
pub struct BenchArgs {
    /// The system (.ssp); without it, the bundled seed scenario.
    system: Option<PathBuf>,
    /// The Python with fmpy [default: the checkout's .venv, else python3]
    #[arg(long)]
    python: Option<PathBuf>,
    /// Native runs (the best counts).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    /// Runs of the campaign measurement (drone-steps per second in `quadfmu sweep`).
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..))]
    campaign_runs: u64,
}

#[derive(Args)]
pub struct CompareArgs {
    /// Controller FMUs by model name, comma-separated, or `all` (every one quadfmu
    /// ships; a name it does not know lists them), or `none`.
    #[arg(long, default_value = "all")]
    pub controllers: String,
    /// A controller FMU from anywhere, with the drop-in ports (docs/your-controller.md),
    /// flown beside --controllers and named by its file name; repeatable.
    #[arg(long, value_name = "PATH.fmu")]
    pub controller: Vec<PathBuf>,
    /// Trajectories, comma-separated, or `all`: circle, figure_eight (alias figure8),
    /// helix, waypoints, step.
    #[arg(long, default_value = "circle,figure_eight,waypoints,step")]
    pub trajectories: String,
    /// Plant conditions, comma-separated: nominal, mass+30%, inertia-20%, thrust-10%,
    /// motor-lag-40ms, battery-15% (propellers by BEMT, motors and a battery at that charge:
    /// docs/propulsion.md), PARAMETER=VALUE, or several joined by & (the plant changes, the
    /// controllers keep their nominal constants). The first is the one plotted.
    #[arg(long, default_value = "nominal,mass+30%,motor-lag-40ms")]
    pub conditions: String,
    /// A start value in every run: INSTANCE.VARIABLE=VALUE, the instance trajectory,
    /// controller (every controller) or plant (e.g. controller.m=1.56: a heavier vehicle the
    /// controllers know about; trajectory.radius=2), with --world also world (e.g.
    /// world.contact=true for crashes) and with --avoid avoidance; repeatable.
    #[arg(long, value_name = "INSTANCE.VARIABLE=VALUE", value_parser = assignment)]
    pub set: Vec<String>,
    /// An obstacle course every run flies through: a World description, TOML or JSON
    /// (docs/world.md). Each system gets World.fmu; the tables add each run's collisions,
    /// smallest clearance and crashes.
    #[arg(long, value_name = "COURSE")]
    pub world: Option<PathBuf>,
    /// With --world: the Avoidance filter (Avoidance.fmu) between the trajectory and the
    /// controller; the errors stay measured against the trajectory's reference.
    #[arg(long, requires = "world")]
    pub avoid: bool,
    /// Length of each run.
    #[arg(long, default_value_t = 10.0, value_parser = positive, allow_hyphen_values = true)]
    pub stop: f64,
    /// Communication step.
    #[arg(long, default_value_t = 1e-3, value_parser = positive, allow_hyphen_values = true)]
    pub step: f64,
    /// The folder with Quadrotor.fmu, Trajectory.fmu and the controllers' FMUs
    /// [default: target/fmu of the checkout]
    #[arg(long, value_name = "DIR")]
    pub fmus: Option<PathBuf>,
    /// Where compare.md, compare.csv and the plots go.
    #[arg(long, short, default_value = "results")]
    pub out: PathBuf,
    /// Exit with status 1 when a run failed (its row says why either way).
    #[arg(long)]
    pub strict: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct SweepArgs {
    /// The campaign file (TOML; see docs/sweep.md).
    campaign: PathBuf,
    /// Parallel workers [default: one per core].
    #[arg(long, short = 'j', value_parser = clap::value_parser!(u32).range(1..))]
    workers: Option<u32>,
    /// Where CAMPAIGN.csv, .parquet, .md, the plots and the progress file go.
    #[arg(long, short, default_value = "results")]
    out: PathBuf,
    /// Run only runs A..B (B excluded) into --table, nothing else: a shard of the
    /// campaign (what the Ray runner gives each task).
    #[arg(long, value_name = "A..B")]
    runs: Option<String>,
    /// The shard's table (CSV, or Parquet for .parquet).
    #[arg(long, value_name = "FILE")]
    table: Option<PathBuf>,
    /// Print the number of runs and exit.
    #[arg(long)]
    count: bool,
    /// Exit with status 1 when a run failed (its row says why either way; when every run
    /// failed, the status is 1 without it).
    #[arg(long)]
    strict: bool,
    /// Write time series even when they would take more than 10 GB.
    #[arg(long)]
    force: bool,
    /// No progress bar, no summary.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Args)]
pub struct LinearizeArgs {
    /// A Model Exchange FMU (e.g. target/fmu/Quadrotor.fmu).
    fmu: PathBuf,
    /// An operating point: `hover` (the Quadrotor at z0 = 1 m, each rotor at sqrt(m g / 4 kb),
    /// everything else the FMU's own start values).
    #[arg(long)]
    at: Option<String>,
    /// A start value NAME=VALUE before initialization (repeatable; after --at's).
    #[arg(long, value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// Where A, B, C, D go (JSON) [default: results/linearize_<FMU>.json].
    #[arg(long, short)]
    out: Option<PathBuf>,
}

#[derive(Args)]
pub struct PropellerArgs {
    /// A propeller file (TOML; e.g. propulsion/propellers/apc-10x4.7sf.toml).
    file: PathBuf,
    /// Rotor speed (rpm).
    #[arg(long, default_value_t = 5000.0)]
    rpm: f64,
    /// Advance ratios J = V/(n D): START:STOP:STEP or a comma list.
    #[arg(long, value_name = "J", default_value = "0:0.6:0.05")]
    advance_ratio: String,
    /// Air density (kg/m^3).
    #[arg(long, default_value_t = 1.225)]
    rho: f64,
    /// Equal annuli from hub to tip in the sums (the plant's default: 40).
    #[arg(long, default_value_t = propulsion::bemt::ANNULI)]
    annuli: usize,
    /// Also write the table as CSV.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
}

#[derive(Args)]
pub struct ViewArgs {
    /// A results CSV to replay (from quadfmu run, fmpy, or any tool).
    results: Option<PathBuf>,
    /// Show live telemetry arriving on this UDP port (the Quadrotor's telemetry_port).
    #[arg(long, value_name = "PORT", conflicts_with = "results")]
    listen: Option<u16>,
    /// Draw the vehicle as this plant FMU describes it (arm, CAD meshes).
    #[arg(long, value_name = "PLANT.fmu")]
    fmu: Option<PathBuf>,
    #[command(flatten)]
    server: ViewServerArgs,
}

#[derive(Args)]
pub struct ImportArgs {
    /// A Simscape Multibody XML (ASSEMBLY.xml) or a URDF (ROBOT.urdf).
    input: PathBuf,
    /// The FMU to write [default: <name>.fmu]
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// The vehicle's name [default: the input's file name]
    #[arg(long)]
    name: Option<String>,
    /// The stock Quadrotor FMU whose binary the new FMU carries [default: the bundled one]
    #[arg(long, value_name = "Quadrotor.fmu")]
    base: Option<PathBuf>,
}

/// A command's failure, with the exit code it asks for.
pub struct Failure {
    pub code: u8,
    pub error: anyhow::Error,
}

impl From<anyhow::Error> for Failure {
    /// Exit 1, or 2 when the error is a refusal of what the user asked
    /// ([`::sweep::Refused`]: names, values, a plan or a result the system cannot take).
    fn from(error: anyhow::Error) -> Self {
        let refused = error.chain().any(|e| e.is::<::sweep::Refused>());
        Failure {
            code: if refused { 2 } else { 1 },
            error,
        }
    }
}

impl From<::sweep::Refused> for Failure {
    fn from(refused: ::sweep::Refused) -> Self {
        Failure::usage(refused.into())
    }
}

impl Failure {
    /// A usage error (exit code 2): arguments that make no sense for this system.
    pub fn usage(error: anyhow::Error) -> Self {
        Failure { code: 2, error }
    }
}

pub type Outcome = Result<ExitCode, Failure>;

/// The command line `args` (the program's name first) run as `quadfmu` runs it: its exit
/// status.
pub fn main_from<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = Cli::parse_from(args);
    let result = match cli.command {
        None => {
            let mut help = Cli::command();
            say!("{}", help.render_long_help());
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Run(args)) => run::command(args),
        Some(Command::Bench(args)) => bench::command(args),
        Some(Command::Compare(args)) => compare::command(args),
        Some(Command::Sweep(args)) => sweep::command(args),
        Some(Command::View(args)) => view(args),
        Some(Command::Import(args)) => import(args),
        Some(Command::Linearize(args)) => linearize::command(args),
        Some(Command::Propeller(args)) => propeller::command(args),
        Some(Command::New {
            what: NewCommand::Controller(args),
        }) => new::command(args),
        Some(Command::Completions { shell }) => {
            clap_complete::generate(
                shell,
                &mut Cli::command(),
                "quadfmu",
                &mut std::io::stdout(),
            );
            Ok(ExitCode::SUCCESS)
        }
    };
    match result {
        // The commands' statuses are 0, 1 and 130: found among the bytes (ExitCode does
        // not give its number back).
        Ok(code) => (0..=u8::MAX)
            .find(|&k| ExitCode::from(k) == code)
            .unwrap_or(1),
        Err(Failure { code, error }) => {
            eprintln!("quadfmu: error: {error:#}");
            code
        }
    }
}

/// The options of `quadfmu COMMAND` from its arguments (without `quadfmu COMMAND`): how
/// the Python package reads its keyword arguments, so that both take the same values.
fn command_args<A, I, T>(command: &'static str, args: I) -> Result<A, String>
where
    A: Args + FromArgMatches,
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let argv = [command.into()]
        .into_iter()
        .chain(args.into_iter().map(Into::into));
    A::augment_args(clap::Command::new(command).bin_name(format!("quadfmu {command}")))
        .try_get_matches_from(argv)
        .and_then(|m| A::from_arg_matches(&m))
        .map_err(|e| e.render().to_string().trim_end().to_string())
}

/// The options of `quadfmu run`, from its arguments.
pub fn run_args<I, T>(args: I) -> Result<RunArgs, String>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    command_args("run", args)
}

/// The options of `quadfmu compare`, from its arguments.
pub fn compare_args<I, T>(args: I) -> Result<CompareArgs, String>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    command_args("compare", args)
}

fn view(args: ViewArgs) -> Outcome {
    let options = viewer::Options {
        host: args.server.host,
        port: args.server.port,
        ..Default::default()
    };
    let look = match &args.fmu {
        Some(fmu) => viewer::look_from_fmu(fmu)?,
        None => viewer::Look::default(),
    };
    let server = match (args.listen, &args.results) {
        (Some(port), _) => {
            let hub = std::sync::Arc::new(viewer::Hub::default());
            let bound = viewer::listen_udp(port, std::sync::Arc::clone(&hub)).map_err(|e| {
                anyhow::anyhow!("cannot listen for telemetry on 127.0.0.1:{port}: {e}")
            })?;
            let content = viewer::Content::Live {
                source: format!("telemetry on udp 127.0.0.1:{bound}"),
                hub,
            };
            let server = viewer::Server::start(&options, content, look)?;
            say!(
                "listening for telemetry on udp 127.0.0.1:{bound} (set the Quadrotor's telemetry_port = {bound})"
            );
            server
        }
        (None, Some(csv)) => viewer::Server::start(&options, viewer::Content::replay(csv)?, look)?,
        (None, None) => {
            return Err(Failure {
                code: 2,
                error: anyhow::anyhow!(
                    "view: give a results CSV to replay, or --listen PORT for live telemetry"
                ),
            });
        }
    };
    say!("quadfmu viewer: {}", server.url);
    run::wait_for_interrupt();
    Ok(ExitCode::SUCCESS)
}

fn import(args: ImportArgs) -> Outcome {
    let name = args.name.unwrap_or_else(|| {
        args.input
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or("Vehicle".into())
    });
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from(format!("{name}.fmu")));
    let (base, _keep) = match args.base {
        Some(b) => (b, None),
        None => {
            let (path, keep) = files::quadrotor_fmu()?;
            (path, keep)
        }
    };
    let report = cad_import::import(&args.input, &out, &name, &base)?;
    say!("{}", report.summary.trim_end());
    for w in &report.warnings {
        eprintln!("quadfmu import: warning: {w}");
    }
    say!("wrote {}", report.out.display());
    Ok(ExitCode::SUCCESS)
}
