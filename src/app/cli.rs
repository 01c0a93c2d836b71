//! Command-line definitions only (clap derive). Validation beyond parsing happens in the
//! command modules and in the core, where parameters enter.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Control-design toolbox for the pneumatic constant-force grinding end-effector.
#[derive(Debug, Parser)]
#[command(name = "pumpgrind", version, about, long_about = None)]
pub struct Cli {
    /// What to compute.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the effective parameter set (Tables 1 and 2) with units and provenance.
    Params(ParamsArgs),
    /// Transfer functions of the plant (Eq. 24–27) for one cylinder or all of Table 2.
    Tf(TfArgs),
    /// Valve flow functions and the balance-point linearisation K1..K4 (Eq. 12–18).
    Linearize(LinearizeArgs),
    /// The valve under both flow laws, Sanville (Eq. 12–16) and ISO 6358: the flow curve
    /// q_m(P_d/P_u), the regimes and the gains K1..K4 at the operating point.
    Valve(ValveCmdArgs),
    /// Grinding-force setpoint from the grinding conditions (Eq. 1).
    Force(ForceArgs),
    /// Stability: Hurwitz minors, Routh array, f_min, K_crit and steady-state errors
    /// (Eq. 28–42), for the cylinders' loops or any polynomial / open loop.
    Hurwitz(HurwitzArgs),
    /// Step responses with exact step metrics (rise, settling, overshoot, peak), plots and CSV.
    Step(StepArgs),
    /// Frequency response and stability margins (gain, phase, delay) of an open loop.
    Bode(BodeArgs),
    /// Tune P/PI/PD/PID gains to a settling-time target under overshoot and margin limits
    /// (Section 6, Table 3); `--paper` evaluates the paper's gains instead.
    Tune(TuneArgs),
    /// Rejection of a pulse-train disturbance by the force loop (Fig. 19, Table 4).
    Disturb(DisturbArgs),
    /// The linear design against the physical system: the loop simulated on the nonlinear
    /// plant (valve limit, anti-windup, sampled controller) beside its linearisation, with an
    /// amplitude sweep showing where the linear design stops holding.
    Simulate(SimulateArgs),
    /// The design report: the paper's figures and tables regenerated and compared, as
    /// Markdown and self-contained HTML with PNG/SVG figures and the data behind them.
    Report(ReportArgs),
    /// Choose the cylinder for a grinding force: theoretical force, load factor, operating
    /// pressures, the force loop tuned there through the contact, air use, and a verdict.
    Size(SizeArgs),
}

/// A signal of the closed loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum OutputArg {
    /// The plant output (position or force).
    #[default]
    Y,
    /// The error e = r − y.
    E,
    /// The controller output u, the valve voltage.
    U,
}

/// Where a disturbance enters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum AtArg {
    /// At the plant input (added to the valve voltage).
    Input,
    /// At the plant output (added to the force).
    #[default]
    Output,
}

/// Controller structure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum FormArg {
    /// Proportional.
    P,
    /// Proportional-integral.
    #[default]
    Pi,
    /// Proportional-derivative (filtered).
    Pd,
    /// Proportional-integral-derivative (filtered).
    Pid,
}

/// Which feedback loop of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum LoopArg {
    /// Displacement feedback around Y/U (Fig. 7–8).
    #[default]
    Position,
    /// Force feedback around F/U (Fig. 9–10).
    Force,
}

/// Options every subcommand takes.
#[derive(Debug, Args)]
pub struct Common {
    /// JSON file overriding any subset of the parameters (see `pumpgrind params --json`).
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub params: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Model variant (see docs/model.md and docs/paper.md, errata 6–7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum VariantArg {
    /// The equations as printed in the paper.
    #[default]
    Paper,
    /// Errata 6 (sign of the K3 term in b0) and 7 (asymmetric air spring) applied.
    Corrected,
}

/// The load the force loop sees (docs/model.md, "Contact").
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ContactArg {
    /// The contact spring-damper F_c = Ke·δ + Ce·δ̇ and the force-sensor gain K_s.
    #[default]
    SpringDamper,
    /// No contact model: the paper's Eq. 27, F/U = b0/(V1·V2·s), with 1 V/N feedback.
    None,
}

/// The valve's flow law (docs/model.md, "ISO 6358 valve").
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ValveModelArg {
    /// The paper's Eq. 12–16 (Sanville's isentropic nozzle, μ·π·d_v·K_u).
    #[default]
    Sanville,
    /// ISO 6358: the parameter set's sonic conductance C, critical ratio b, subsonic index m.
    Iso6358,
}

/// `--valve-model`, on every command that builds the plant.
#[derive(Debug, Args)]
pub struct ValveArgs {
    /// Flow law of the valve: sanville (Eq. 12–16) or iso6358 (C, b, m of the parameters).
    #[arg(long, value_enum, default_value_t = ValveModelArg::Sanville)]
    pub valve_model: ValveModelArg,
}

/// One cylinder: `--bore`, `--stroke` and optionally `--rod`, in mm.
#[derive(Debug, Args)]
pub struct CylinderArgs {
    /// Cylinder bore D, mm.
    #[arg(value_parser = literal_f64,
        long,
        value_name = "MM",
        requires = "stroke",
        allow_hyphen_values = true
    )]
    pub bore: Option<f64>,
    /// Stroke L, mm.
    #[arg(value_parser = literal_f64, long, value_name = "MM", requires = "bore", allow_hyphen_values = true)]
    pub stroke: Option<f64>,
    /// Piston-rod diameter d, mm (default: Table 2's rod for a standard bore).
    #[arg(value_parser = literal_f64, long, value_name = "MM", requires = "bore", allow_hyphen_values = true)]
    pub rod: Option<f64>,
}

/// Options of every subcommand that builds the plant.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Model variant.
    #[arg(long, value_enum, default_value_t = VariantArg::Paper)]
    pub variant: VariantArg,
    /// Contact model of the force loop (`none`: the paper's Eq. 27).
    #[arg(long, value_enum, default_value_t = ContactArg::SpringDamper)]
    pub contact: ContactArg,
    #[command(flatten)]
    pub operating: OperatingArgs,
    #[command(flatten)]
    pub valve: ValveArgs,
}

/// Where the plant is linearised: the parameter set's balance point, or the one that holds a
/// static load.
#[derive(Debug, Args)]
pub struct OperatingArgs {
    /// Linearise where the balance pressures hold this static load (e.g. 373N, 0.4kN; the
    /// paper's equal drops, Δp = ((Ps − Pa)·A1 − F)/(A1 + A2)) instead of at the set's Δp.
    #[arg(long, value_name = "FORCE", allow_hyphen_values = true)]
    pub load: Option<String>,
}

/// `pumpgrind params`.
#[derive(Debug, Args)]
pub struct ParamsArgs {
    #[command(flatten)]
    pub common: Common,
}

/// `pumpgrind tf`.
#[derive(Debug, Args)]
pub struct TfArgs {
    #[command(flatten)]
    pub cyl: CylinderArgs,
    /// All cylinders of Table 2, as one table.
    #[arg(long, conflicts_with = "bore")]
    pub all: bool,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub common: Common,
}

/// `pumpgrind linearize`.
#[derive(Debug, Args)]
pub struct LinearizeArgs {
    /// The cylinder whose load sets the operating point (with `--load`).
    #[command(flatten)]
    pub cyl: CylinderArgs,
    #[command(flatten)]
    pub operating: OperatingArgs,
    #[command(flatten)]
    pub valve: ValveArgs,
    #[command(flatten)]
    pub common: Common,
}

/// `pumpgrind valve`.
#[derive(Debug, Args)]
pub struct ValveCmdArgs {
    /// The cylinder whose load sets the operating point (with `--load`).
    #[command(flatten)]
    pub cyl: CylinderArgs,
    #[command(flatten)]
    pub operating: OperatingArgs,
    #[command(flatten)]
    pub valve: ValveArgs,
    /// ISO 6358 sonic conductance C at full opening, m³/(s·Pa) ANR (1 l/(s·bar) = 1e-8).
    #[arg(value_parser = literal_f64, long, value_name = "M3_PER_S_PA", allow_hyphen_values = true)]
    pub conductance: Option<f64>,
    /// The datasheet's nominal flow, l/min ANR from 6 to 5 bar gauge: sets C for b and m.
    #[arg(value_parser = literal_f64,
        long,
        value_name = "L_PER_MIN",
        allow_hyphen_values = true,
        conflicts_with = "conductance"
    )]
    pub nominal_flow: Option<f64>,
    /// ISO 6358 critical pressure ratio b, in (0, 1).
    #[arg(value_parser = literal_f64, long, value_name = "B", allow_hyphen_values = true)]
    pub critical_ratio: Option<f64>,
    /// ISO 6358 subsonic index m, in (0, 10].
    #[arg(value_parser = literal_f64, long, value_name = "M", allow_hyphen_values = true)]
    pub subsonic_index: Option<f64>,
    /// Number of points of the flow curve, r = P_d/P_u from 0 to 1 in equal steps.
    #[arg(long, default_value_t = 101, allow_hyphen_values = true, value_parser = curve_points)]
    pub points: usize,
    /// Write the flow curves: .svg or .png.
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub plot: Option<PathBuf>,
    /// Write the flow curves as CSV.
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub csv: Option<PathBuf>,
    #[command(flatten)]
    pub common: Common,
}

/// `pumpgrind force`.
#[derive(Debug, Args)]
pub struct ForceArgs {
    /// Grinding (radial) depth f_r, mm.
    #[arg(value_parser = literal_f64, long, value_name = "MM", allow_hyphen_values = true)]
    pub depth_mm: f64,
    /// Axial feed speed f_av, m/min.
    #[arg(value_parser = literal_f64, long, value_name = "M_PER_MIN", allow_hyphen_values = true)]
    pub feed_m_min: f64,
    /// Linear speed of workpiece rotation v_w, m/min.
    #[arg(value_parser = literal_f64, long, value_name = "M_PER_MIN", allow_hyphen_values = true)]
    pub speed_m_min: f64,
    /// Grinding ratio F_n/F_t in [1.5, 3]; without it, the whole range is printed.
    #[arg(value_parser = literal_f64, long, allow_hyphen_values = true)]
    pub ratio: Option<f64>,
    #[command(flatten)]
    pub common: Common,
}

/// `pumpgrind hurwitz`.
#[derive(Debug, Args)]
pub struct HurwitzArgs {
    #[command(flatten)]
    pub cyl: CylinderArgs,
    /// Which loop of the cylinder is closed with unity feedback.
    #[arg(long = "loop", value_enum, default_value_t = LoopArg::Position)]
    pub loop_: LoopArg,
    /// Any polynomial, coefficients in descending powers: --poly "1 2 8 12 20 16 16".
    #[arg(long, value_name = "COEFFS", allow_hyphen_values = true, conflicts_with_all = ["bore", "num", "den"])]
    pub poly: Option<String>,
    /// Numerator of any open loop G, closed with unity feedback (descending powers).
    #[arg(
        long,
        value_name = "COEFFS",
        allow_hyphen_values = true,
        requires = "den",
        conflicts_with = "bore"
    )]
    pub num: Option<String>,
    /// Denominator of that open loop.
    #[arg(
        long,
        value_name = "COEFFS",
        allow_hyphen_values = true,
        requires = "num",
        conflicts_with = "bore"
    )]
    pub den: Option<String>,
    /// Amplitude A of the step, ramp and parabola inputs for the steady-state errors.
    #[arg(value_parser = literal_f64, long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub amplitude: f64,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub common: Common,
}

/// `pumpgrind step`.
#[derive(Debug, Args)]
pub struct StepArgs {
    #[command(flatten)]
    pub cyl: CylinderArgs,
    /// All cylinders of Table 2 (plots: one panel per bore with its strokes, one per stroke
    /// with its bores, as Fig. 7–8 / 9–10).
    #[arg(long, conflicts_with_all = ["num", "bore"])]
    pub all: bool,
    /// Which loop of the cylinder.
    #[arg(long = "loop", value_enum, default_value_t = LoopArg::Position)]
    pub loop_: LoopArg,
    /// The open loop (the plant alone) instead of the unity-feedback loop.
    #[arg(long)]
    pub open: bool,
    /// Which signal of the closed loop to record: the plant output y, the error e = r − y,
    /// or the controller output u (the valve voltage).
    #[arg(long, value_enum, default_value_t = OutputArg::Y, conflicts_with = "open")]
    pub output: OutputArg,
    /// Numerator of any transfer function (descending powers), simulated as given.
    #[arg(
        long,
        value_name = "COEFFS",
        allow_hyphen_values = true,
        requires = "den"
    )]
    pub num: Option<String>,
    /// Denominator of that transfer function.
    #[arg(
        long,
        value_name = "COEFFS",
        allow_hyphen_values = true,
        requires = "num"
    )]
    pub den: Option<String>,
    /// Simulated horizon, e.g. 20s, 500ms, 1.5min (default: chosen from the poles).
    #[arg(long, value_name = "DURATION", allow_hyphen_values = true)]
    pub t_final: Option<String>,
    /// Number of samples (default: chosen from the fastest pole).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub samples: Option<String>,
    /// Settling band, e.g. 2% or 0.02, in [1e-12, 0.5).
    #[arg(
        long,
        value_name = "BAND",
        default_value = "2%",
        allow_hyphen_values = true
    )]
    pub settle_band: String,
    /// Step amplitude.
    #[arg(value_parser = literal_f64, long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub amplitude: f64,
    /// Write a plot: .svg or .png by the extension.
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub plot: Option<PathBuf>,
    /// Write the response as CSV (t, y, u).
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub csv: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub common: Common,
}

/// `pumpgrind bode`.
#[derive(Debug, Args)]
pub struct BodeArgs {
    #[command(flatten)]
    pub cyl: CylinderArgs,
    /// Which loop of the cylinder.
    #[arg(long = "loop", value_enum, default_value_t = LoopArg::Position)]
    pub loop_: LoopArg,
    /// A controller in series with the plant: KP,KI,KD,TF (parallel form, Tf the
    /// derivative filter time constant in s).
    #[arg(long, value_name = "KP,KI,KD,TF", allow_hyphen_values = true)]
    pub pid: Option<String>,
    /// Numerator of any open loop (descending powers).
    #[arg(
        long,
        value_name = "COEFFS",
        allow_hyphen_values = true,
        requires = "den"
    )]
    pub num: Option<String>,
    /// Denominator of that open loop.
    #[arg(
        long,
        value_name = "COEFFS",
        allow_hyphen_values = true,
        requires = "num"
    )]
    pub den: Option<String>,
    /// Number of frequency points.
    #[arg(long, default_value_t = 400, allow_hyphen_values = true, value_parser = points)]
    pub points: usize,
    /// Write a Bode plot: .svg or .png.
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub common: Common,
}

/// `pumpgrind tune`.
#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Target settling time (2 % band by default), e.g. 2s.
    #[arg(
        long,
        value_name = "DURATION",
        default_value = "2s",
        allow_hyphen_values = true
    )]
    pub target_settle: String,
    /// Largest overshoot, e.g. 2%.
    #[arg(long, default_value = "2%", allow_hyphen_values = true)]
    pub overshoot: String,
    /// Smallest phase margin, degrees.
    #[arg(value_parser = literal_f64, long, default_value_t = 45.0, allow_hyphen_values = true)]
    pub phase_margin: f64,
    /// Smallest gain margin, e.g. 6dB.
    #[arg(long, default_value = "6dB", allow_hyphen_values = true)]
    pub gain_margin: String,
    /// Settling band, e.g. 2%.
    #[arg(long, default_value = "2%", allow_hyphen_values = true)]
    pub settle_band: String,
    /// Which loop.
    #[arg(long = "loop", value_enum, default_value_t = LoopArg::Position)]
    pub loop_: LoopArg,
    /// Controller structure.
    #[arg(long, value_enum, default_value_t = FormArg::Pi)]
    pub form: FormArg,
    #[command(flatten)]
    pub cyl: CylinderArgs,
    /// All cylinders of Table 2 (the default without --bore).
    #[arg(long, conflicts_with = "bore")]
    pub all: bool,
    /// Evaluate the paper's controllers (Table 3, Fig. 13, Fig. 16–17) instead of tuning.
    #[arg(long)]
    pub paper: bool,
    /// Step for the peak valve voltage: a length for the position loop (10mm, 0.01m, 500um;
    /// a bare number is m), inside the stroke (|step| < L/2), or a force for the force loop
    /// (373N, 0.4kN; a bare number is N); default 10 mm, or the Eq. 1 setpoint
    /// F_n = 2·F_t at f_r = 0.02 mm, f_av = 1.5 m/min, v_w = 30 m/min (373.5 N).
    #[arg(long, allow_hyphen_values = true)]
    pub step_amplitude: Option<String>,
    /// Write the step responses of the tuned loops: .svg or .png.
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub common: Common,
}

/// `pumpgrind disturb`.
#[derive(Debug, Args)]
pub struct DisturbArgs {
    /// Cylinder bore D, mm.
    #[arg(value_parser = literal_f64,
        long,
        value_name = "MM",
        default_value_t = 80.0,
        allow_hyphen_values = true
    )]
    pub bore: f64,
    /// Stroke L, mm.
    #[arg(value_parser = literal_f64,
        long,
        value_name = "MM",
        default_value_t = 100.0,
        allow_hyphen_values = true
    )]
    pub stroke: f64,
    /// Piston-rod diameter d, mm (default: Table 2's rod for a standard bore).
    #[arg(value_parser = literal_f64, long, value_name = "MM", allow_hyphen_values = true)]
    pub rod: Option<f64>,
    /// The controller KP,KI,KD,TF (default: the paper's force PID of Fig. 16–17,
    /// 1e-4,1e-6,1e-6 with Tf = 0.01 s assumed).
    #[arg(long, value_name = "KP,KI,KD,TF", allow_hyphen_values = true)]
    pub pid: Option<String>,
    /// Force setpoint r, N.
    #[arg(value_parser = literal_f64, long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub reference: f64,
    /// Pulse amplitude.
    #[arg(value_parser = literal_f64, long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub amplitude: f64,
    /// Pulse period.
    #[arg(long, default_value = "20s", allow_hyphen_values = true)]
    pub period: String,
    /// Pulse width, % of the period.
    #[arg(long, default_value = "5%", allow_hyphen_values = true)]
    pub width: String,
    /// Start of the first pulse.
    #[arg(long, default_value = "100s", allow_hyphen_values = true)]
    pub delay: String,
    /// Simulated horizon [default: 200s].
    #[arg(long, allow_hyphen_values = true)]
    pub t_final: Option<String>,
    /// Where the pulses enter.
    #[arg(long, value_enum, default_value_t = AtArg::Output)]
    pub at: AtArg,
    /// Write a plot of the three responses: .svg or .png.
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub common: Common,
}

/// Which models `simulate` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ModelsArg {
    /// The linear loop of the corrected variant (no voltage limit: the linear design).
    Linear,
    /// The nonlinear plant under the controller as it runs on hardware.
    Nonlinear,
    /// Both, overlaid and compared, with the amplitude sweep.
    #[default]
    Both,
}

/// Integrator anti-windup of the nonlinear loop's controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum AntiWindupArg {
    /// None: the integral winds up while the voltage is limited.
    None,
    /// Conditional integration (the integral frozen while pushing into the limit).
    #[default]
    Clamping,
    /// Back-calculation with the tracking time √(Ti·Td) (Ti without a derivative).
    BackCalculation,
}

/// `pumpgrind simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Which models: linear, nonlinear or both.
    #[arg(long, value_enum, default_value_t = ModelsArg::Both)]
    pub model: ModelsArg,
    /// Which loop: position, or force (through the contact, from the preload of `--load`;
    /// `--step` is then a force, e.g. 10N).
    #[arg(long = "loop", value_enum, default_value_t = LoopArg::Position)]
    pub loop_: LoopArg,
    /// Cylinder bore D, mm.
    #[arg(value_parser = literal_f64,
        long,
        value_name = "MM",
        default_value_t = 80.0,
        allow_hyphen_values = true
    )]
    pub bore: f64,
    /// Stroke L, mm.
    #[arg(value_parser = literal_f64,
        long,
        value_name = "MM",
        default_value_t = 100.0,
        allow_hyphen_values = true
    )]
    pub stroke: f64,
    /// Piston-rod diameter d, mm (default: Table 2's rod for a standard bore).
    #[arg(value_parser = literal_f64, long, value_name = "MM", allow_hyphen_values = true)]
    pub rod: Option<f64>,
    /// Setpoint step from mid-stroke, e.g. 1mm, -2.5mm, 0.5cm, 200um (a bare number is mm);
    /// with `--loop force` a force step from the preload, e.g. 10N, -0.1kN (a bare number is N).
    #[arg(
        long,
        value_name = "LENGTH",
        default_value = "1mm",
        allow_hyphen_values = true
    )]
    pub step: String,
    /// The setpoint as Fig. 19's pulse train: the step at t = 0 plus pulses of the same
    /// height (period 20 s, width 5 %, first at 100 s; default horizon 200 s); with `--loop
    /// force` a force setpoint train from the preload.
    #[arg(long, conflicts_with = "profile")]
    pub pulses: bool,
    /// The setpoint from a CSV of time,setpoint rows (s, mm; an optional header), each value
    /// held until the next row's time; with `--loop force` (s, N), the force change from the
    /// preload.
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub profile: Option<PathBuf>,
    /// The controller KP,KI,KD[,TF] (default: --tuned).
    #[arg(
        long,
        value_name = "KP,KI,KD[,TF]",
        allow_hyphen_values = true,
        conflicts_with = "tuned"
    )]
    pub pid: Option<String>,
    /// Tune a PI on the corrected variant's linear loop first (Section 6's default target);
    /// the default without --pid.
    #[arg(long)]
    pub tuned: bool,
    /// Sample the nonlinear loop's controller with a zero-order hold at this rate, e.g.
    /// 1kHz, 500Hz, in (0, 1 MHz] (default: continuous).
    #[arg(long, value_name = "FREQ", allow_hyphen_values = true)]
    pub rate: Option<String>,
    /// Integrator anti-windup of the nonlinear loop.
    #[arg(long, value_enum, default_value_t = AntiWindupArg::Clamping)]
    pub anti_windup: AntiWindupArg,
    /// Relative tolerance of the nonlinear solver, in (0, 1e-2].
    #[arg(value_parser = literal_f64, long, default_value_t = 1e-9, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Simulated horizon, e.g. 5s (default: 4 linear settling times, at least 2 s; 200 s for
    /// --pulses; the last profile row plus that for --profile).
    #[arg(long, value_name = "DURATION", allow_hyphen_values = true)]
    pub t_final: Option<String>,
    /// Skip the amplitude sweep of --model both.
    #[arg(long)]
    pub no_sweep: bool,
    /// Write a plot (position, voltage and the sweep): .svg or .png.
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub plot: Option<PathBuf>,
    /// Write the trajectories on the common grid as CSV.
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub csv: Option<PathBuf>,
    #[command(flatten)]
    pub operating: OperatingArgs,
    #[command(flatten)]
    pub valve: ValveArgs,
    #[command(flatten)]
    pub common: Common,
}

/// `pumpgrind report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Output folder (replaced whole on success).
    #[arg(
        long,
        value_name = "DIR",
        default_value = "report",
        allow_hyphen_values = true
    )]
    pub out: PathBuf,
    /// Settling-time target of the tuned controllers.
    #[arg(
        long,
        value_name = "DURATION",
        default_value = "2s",
        allow_hyphen_values = true
    )]
    pub target_settle: String,
    /// Replace an existing folder that is not a previous report.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub model: ModelArgs,
    /// JSON file overriding any subset of the parameters.
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub params: Option<PathBuf>,
    /// Print a JSON summary (the files written) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `pumpgrind size`.
#[derive(Debug, Args)]
pub struct SizeArgs {
    /// The force the cylinder must give, e.g. 373N, 0.4kN (a bare number is N); or give the
    /// grinding conditions of Eq. 1 instead.
    #[arg(
        long,
        value_name = "FORCE",
        allow_hyphen_values = true,
        conflicts_with_all = ["depth_mm", "feed_m_min", "speed_m_min", "ratio"]
    )]
    pub force: Option<String>,
    /// Grinding (radial) depth f_r, mm (Eq. 1, with --feed-m-min and --speed-m-min).
    #[arg(value_parser = literal_f64, long, value_name = "MM", allow_hyphen_values = true, requires_all = ["feed_m_min", "speed_m_min"])]
    pub depth_mm: Option<f64>,
    /// Axial feed speed f_av, m/min (Eq. 1).
    #[arg(value_parser = literal_f64, long, value_name = "M_PER_MIN", allow_hyphen_values = true, requires_all = ["depth_mm", "speed_m_min"])]
    pub feed_m_min: Option<f64>,
    /// Linear speed of workpiece rotation v_w, m/min (Eq. 1).
    #[arg(value_parser = literal_f64, long, value_name = "M_PER_MIN", allow_hyphen_values = true, requires_all = ["depth_mm", "feed_m_min"])]
    pub speed_m_min: Option<f64>,
    /// Grinding ratio F_n/F_t in [1.5, 3] (default: 3, the largest force of the paper's range).
    #[arg(value_parser = literal_f64, long, allow_hyphen_values = true, requires = "depth_mm")]
    pub ratio: Option<f64>,
    /// Largest load factor F/F_th accepted, in (0, 1], e.g. 0.5 or 50%: 0.5 for a dynamic
    /// load (the vendors' rule), 0.7 for a static one.
    #[arg(long, default_value = "0.5", allow_hyphen_values = true)]
    pub load_factor: String,
    /// Settling target of the force loop (2 % band), e.g. 2s.
    #[arg(
        long,
        value_name = "DURATION",
        default_value = "2s",
        allow_hyphen_values = true
    )]
    pub target_settle: String,
    /// Double strokes per minute for the air use per minute, in (0, 10000].
    #[arg(value_parser = literal_f64, long, default_value_t = 10.0, allow_hyphen_values = true)]
    pub cycles_per_min: f64,
    /// Piston speed the valve must give, mm/s, in (0, 10000] (default: the stroke in the
    /// settling target, L/t_s).
    #[arg(value_parser = literal_f64, long, value_name = "MM_PER_S", allow_hyphen_values = true)]
    pub speed_mm_s: Option<f64>,
    /// The valve catalogue to choose from (JSON in the format of data/valves.json; default:
    /// the built-in generic catalogue).
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub catalogue: Option<PathBuf>,
    /// Model variant.
    #[arg(long, value_enum, default_value_t = VariantArg::Paper)]
    pub variant: VariantArg,
    #[command(flatten)]
    pub cyl: CylinderArgs,
    /// Write the table as CSV (one row per cylinder, the JSON's keys as columns).
    #[arg(long, value_name = "FILE", allow_hyphen_values = true)]
    pub csv: Option<PathBuf>,
    #[command(flatten)]
    pub common: Common,
}

/// A count given as a whole number, also in exponent form (`1e3`, `400.0`); its range is
/// checked by the command, so `--points 1e9` is refused with the range, not as "not a whole
/// number". `Err(true)`: a whole number beyond 1e15, out of every range (refused here, so the
/// message echoes what was typed: saturated, 1e308 was echoed as 1000000000000000).
fn whole_count(text: &str) -> Result<usize, bool> {
    let t = text.trim();
    if let Ok(n) = t.parse::<usize>()
        && n as f64 <= 1e15
    {
        return Ok(n);
    }
    let x: f64 = t.parse().map_err(|_| false)?;
    if !(x.is_finite() && x >= 0.0 && x.fract() == 0.0) {
        return Err(false);
    }
    if x > 1e15 {
        return Err(true);
    }
    Ok(x as usize)
}

/// A count flag's parser: [`whole_count`], refused with what `what` counts and its range.
fn count_of(text: &str, what: &str, example: u32, range: &str) -> Result<usize, String> {
    whole_count(text).map_err(|too_many| {
        if too_many {
            format!("must be in {range} ({what})")
        } else {
            format!(
                "{:?} is not a whole number of {what} (write e.g. {example}; accepted: {range})",
                text.trim()
            )
        }
    })
}

/// `--points N`: a whole number; its range is checked by `bode`. A negative or fractional
/// value is named with what was expected, instead of Rust's "invalid digit".
fn points(text: &str) -> Result<usize, String> {
    count_of(text, "frequency points", 400, "[2, 100000]")
}

/// `valve --points N`: a whole number; its range is checked by the study.
fn curve_points(text: &str) -> Result<usize, String> {
    count_of(text, "curve points", 101, "[2, 100001]")
}

/// An f64 option from its literal ([`super::units::literal`]).
fn literal_f64(s: &str) -> Result<f64, String> {
    super::units::literal(s)
}
