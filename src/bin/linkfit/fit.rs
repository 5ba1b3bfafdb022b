//! `linkfit fit`: read trials, rename their labels to the model's, fit, write the output folders
//! and print the summary.
//!
//! One trial file: its outputs go straight into `--out`, and its summary is printed. Several
//! trials (several paths, a folder, or `@LIST`): each goes into `--out/<file stem>/` (see
//! [`linkfit::batch`]), in parallel, with a progress bar on a terminal, and `--out/batch.json`
//! says what happened to each; one failed trial never stops the others, and the command then
//! exits with 1.
//!
//! Outputs are safe: `--out` may not be an input nor contain one, and an output folder that
//! already holds files is refused unless `--force` (which removes only linkfit's own outputs of
//! an earlier run). Every file is written to a temporary file and renamed into place.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use linkfit::batch::{self, BatchOptions};
use linkfit::estimate::FrameChoice;
use linkfit::model::labels::LabelMap;
use linkfit::pipeline::{AngleSequence, FitRequest, MarkerSource, SolverChoice};
use linkfit::request::EventChoice;

/// Joint-angle sequence on the command line.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Angles {
    /// x-y-z (the paper's): ab/adduction, rotation, flexion.
    Xyz,
    /// ISB joint coordinate system, z-x-y: flexion, ab/adduction, rotation.
    Isb,
}

/// Step-1 method on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Frames {
    /// The paper's triad (centroid, incenter, normal).
    Triad,
    /// Least-squares rigid fit of all the segment's markers.
    Cluster,
}

/// Where gait events come from, on the command line.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Events {
    /// The file's events; when it has none or they make no cycle, the force platforms for the
    /// steps on them and the kinematics for the rest; no cycles (with a note) when none of
    /// them gives any.
    Auto,
    /// The file's events (C3D EVENT group, header events) only.
    File,
    /// The force platforms only (vertical force through --event-threshold, 20 N).
    Plates,
    /// The kinematics only (heel and toe relative to the pelvis, Zeni et al. 2008).
    Kinematics,
    /// No gait cycles.
    None,
}

/// Solver on the command line.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Solver {
    /// The paper's: each segment's frame on its own, connected by Step 2's joint vectors.
    PerSegment,
    /// The whole chain fitted to all markers at once per frame, with the model's joint types.
    Global,
}

/// Marker positions on the command line.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MarkerPositions {
    /// The trial's means (Eq. 8's v-markers).
    Trial,
    /// The static trial's cluster shapes.
    Static,
}

/// Arguments of `linkfit fit`.
#[derive(clap::Args)]
pub struct Args {
    /// Trials: C3D or TRC files, folders (searched recursively for *.c3d and *.trc), or @LIST
    /// (a text file naming one trial per line).
    #[arg(required = true, value_name = "TRIAL")]
    pub trials: Vec<PathBuf>,
    /// A built-in model name (see `linkfit models`) or a model file (TOML).
    #[arg(long)]
    pub model: String,
    /// A label map (TOML) renaming the file's labels to the model's marker names.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Override the model's tentative-frame method for every segment.
    #[arg(long, value_enum)]
    pub frames: Option<Frames>,
    /// A static (standing) trial in which the model's landmarks are calibrated against their
    /// segments' markers and then reconstructed in the trial (CAST).
    #[arg(long = "static", value_name = "STATIC")]
    pub static_trial: Option<PathBuf>,
    /// A subject file (`linkfit calibrate`): segments framed by its clusters, landmarks and the
    /// calibrated joint centres taken from it (Step 2 is not re-run for those joints).
    #[arg(long, value_name = "SUBJECT.toml", conflicts_with = "static_trial")]
    pub subject: Option<PathBuf>,
    /// With --subject: refine the calibrated centres with this trial's Step 2, the file's values
    /// as the prior, weighted by their uncertainties.
    #[arg(long, requires = "subject")]
    pub refit: bool,
    /// Combine a weakly determined Step 2 of a joint with the model's hip regression, weighted
    /// by their uncertainties (the trial's from its residual and conditioning, the regression's
    /// 1 cm per axis): the weak directions follow the regression, the others the trial.
    #[arg(long)]
    pub regression_prior: bool,
    /// With --static: how much (mm) a cluster may differ from the static trial (distance between
    /// two of its markers, one marker's fit residual) before the fit refuses. Default 10 mm.
    #[arg(long, value_name = "MM")]
    pub cluster_tolerance_mm: Option<f64>,
    /// Joint-angle sequence of angles.csv.
    #[arg(long, value_enum, default_value = "xyz")]
    pub angles: Angles,
    /// Keep the tentative (link) frames even when the model has anatomical frames.
    #[arg(long)]
    pub tentative: bool,
    /// Which solver makes the link poses: `per-segment` (the paper's Steps 1-2, the default) or
    /// `global` (all markers at once, with the model's joint types; starts from per-segment).
    #[arg(long, value_enum, default_value = "per-segment")]
    pub solver: Solver,
    /// Also run the other solver: the report shows both side by side (residuals, angles) and
    /// summary.json gets `compared_solver`.
    #[arg(long)]
    pub compare_solvers: bool,
    /// The global solver's limit of Levenberg-Marquardt steps per frame (default 50); a frame
    /// that does not converge within it has no pose, and the outputs say so.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub max_iterations: Option<u32>,
    /// Where the global solver takes the markers' positions in their segments from: `trial`
    /// (their mean over the trial, the v-markers of Eq. 8) or `static` (each segment's cluster
    /// as it is in the --static trial).
    #[arg(long, value_enum, default_value = "trial", requires = "static_trial")]
    pub marker_positions: MarkerPositions,
    /// A subject measurement for a conventional model (`cgm1-lower-body`), over the C3D's
    /// PROCESSING values: `NAME=VALUE` with Plug-in Gait's names, lengths in mm, angles in
    /// degrees, mass in kg (e.g. `LLegLength=880`, `MarkerDiameter=16`, `FlatFoot=1`).
    /// Repeat for several.
    #[arg(long = "subject-param", value_name = "NAME=VALUE")]
    pub subject_params: Vec<String>,
    /// Output folder (created if needed).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace linkfit's own output files of an earlier run in the output folder (other files
    /// are left alone). Without it, a non-empty output folder is refused.
    #[arg(long)]
    pub force: bool,
    /// No progress bar (it is also hidden when standard error is not a terminal).
    #[arg(long, short)]
    pub quiet: bool,
    /// Trials fitted at once in a batch (default: one per core).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Signal conditioning: --fill-gaps, --lowpass.
    #[command(flatten)]
    pub conditioning: crate::condition_args::ConditionArgs,
    /// Inverse dynamics: --dynamics, --mass, --grf, --grf-setup, --plate, --moments-in.
    #[command(flatten)]
    pub dynamics: crate::dynamics_args::DynamicsArgs,
    /// Where the gait events of the gait cycles (`cycles.csv`, `cycles.json`) come from. With
    /// `file`, `plates` or `kinematics`, a trial whose events make no cycle is an error.
    #[arg(long, value_enum, default_value = "auto")]
    pub events: Events,
    /// Vertical force (N) through which a force platform's contact starts and ends, for gait
    /// events from the plates (default 20 N).
    #[arg(long, value_name = "N")]
    pub event_threshold: Option<f64>,
    /// Also write `OUT/report.html`, the self-contained HTML report.
    #[arg(long)]
    pub report: bool,
    /// With `--report`: also show the skin-motion sensitivity grid (paper Fig. 4) of this
    /// segment, as `linkfit skin` computes it by default (1 cm slips along the local axes).
    #[arg(long, value_name = "SEGMENT", requires = "report")]
    pub skin: Option<String>,
    /// Also write exports, comma separated: `mot` (`OUT/angles.mot`), `c3d` (`OUT/fit.c3d`),
    /// `bvh` (`OUT/fit.bvh`), `sto` (with --dynamics: `OUT/inverse_dynamics.sto`), or `all`.
    #[arg(long, value_parser = crate::export::parse_formats)]
    pub export: Option<crate::export::Formats>,
}

/// Runs `linkfit fit`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(f) = &args.export {
        // `all` includes sto, which a fit without dynamics skips; naming it alone is a mistake.
        if f.0 == [linkfit::export::ExportFormat::Sto] && !args.dynamics.dynamics {
            anyhow::bail!("--export sto writes the joint moments of inverse dynamics: add --dynamics (and --mass KG)");
        }
    }
    // The model and the map first: their errors do not depend on the output folder.
    let model = linkfit::model::load(&args.model)?;
    let map = args
        .map
        .as_deref()
        .map(linkfit::model::labels::LabelMap::load)
        .transpose()?;
    let single = args.trials.len() == 1
        && !args.trials[0].is_dir()
        && !args.trials[0].to_string_lossy().starts_with('@');
    let (inputs, repeated) = batch::collect_inputs_with_repeats(&args.trials)?;
    for r in &repeated {
        eprintln!(
            "note: {} is named more than once among the trials; it is fitted once",
            r.display()
        );
    }
    let mut all_inputs = inputs.clone();
    all_inputs.extend(args.static_trial.iter().cloned());
    all_inputs.extend(args.subject.iter().cloned());
    if let Some(m) = args.map.as_ref() {
        all_inputs.push(m.clone());
    }
    all_inputs.extend(args.dynamics.inputs());
    batch::prepare_output(&args.out, &all_inputs, args.force)?;
    // The static trial's C3D parameters hold a conventional model's measurements.
    let static_rec = args
        .static_trial
        .as_deref()
        .map(linkfit::pipeline::read_recording)
        .transpose()?;
    if single {
        run_single(&args, &inputs[0], model, map, static_rec)
    } else {
        run_batch(&args, &inputs, model, map, static_rec.map(|r| r.trial))
    }
}

fn run_single(
    args: &Args,
    trial_path: &Path,
    model: linkfit::Model,
    map: Option<LabelMap>,
    static_rec: Option<linkfit::io::Recording>,
) -> anyhow::Result<()> {
    let rec = linkfit::pipeline::read_recording(trial_path)?;
    // What the reader had to resolve is said first, whether or not the fit succeeds.
    for w in &rec.warnings {
        eprintln!("warning: {}: {w}", trial_path.display());
    }
    let req = request(args, trial_path);
    let (static_trial, static_c3d) = match static_rec {
        Some(r) => (Some(r.trial), r.c3d),
        None => (None, None),
    };
    let mut fitted = linkfit::pipeline::run_trial_full(
        &req,
        model,
        map.as_ref(),
        rec.trial,
        static_trial,
        rec.c3d.as_ref(),
        static_c3d,
    )?;
    fitted.read_warnings = rec.warnings;
    fitted.input_files = linkfit::pipeline::input_files(&req)?;
    if !fitted.renamed_labels.is_empty() {
        let pairs: Vec<String> = fitted
            .renamed_labels
            .iter()
            .map(|(from, to)| format!("{from} → {to}"))
            .collect();
        outln!("renamed labels: {}", pairs.join(", "));
    }
    let fitted = linkfit::pipeline::FittedTrial {
        fitted,
        c3d_parameters: rec.c3d,
    };
    for n in &fitted.notes {
        outln!(
            "{}",
            crate::advice::with_flag(n, crate::advice::for_note(n).as_deref())
        );
    }
    let written = linkfit::pipeline::write_outputs(&args.out, &fitted)
        .with_context(|| format!("writing the fit into {}", args.out.display()))?;
    out!(
        "{}",
        linkfit::output::summary_text_noting(&fitted.fit, &crate::advice::for_warning)
    );
    if let Some(k) = &fitted.kinematics {
        out!("{}", linkfit::output::clinical_text(k));
    }
    if let Some(g) = &fitted.global {
        out!("{}", linkfit::output::global_text(&fitted.fit, g));
    }
    out!(
        "{}",
        linkfit::output::conditioning_text(&fitted.conditioning, &fitted.model)
    );
    if let Some(d) = &fitted.dynamics {
        out!(
            "{}",
            linkfit::output::dynamics::dynamics_text(&fitted.model, d, &fitted.fit)
        );
    }
    if let Some(c) = &fitted.cycles {
        out!("{}", linkfit::output::cycles::cycles_text(c));
    }
    outln!("\nwrote:");
    for p in written {
        outln!("  {}", p.display());
    }
    if args.report {
        let page = args.out.join(linkfit::output::names::REPORT);
        crate::report::write(&page, &fitted, args.skin.as_deref())?;
        outln!("  {}", page.display());
    }
    if let Some(formats) = &args.export {
        crate::export::write(&args.out, &fitted, &formats.0)?;
    }
    Ok(())
}

/// The pipeline's request for these arguments and one trial.
fn request(args: &Args, trial: &Path) -> FitRequest {
    FitRequest {
        trial: trial.display().to_string(),
        model: args.model.clone(),
        map: args.map.as_deref().map(|p| p.display().to_string()),
        frames: args.frames.map(|f| match f {
            Frames::Triad => FrameChoice::Triad,
            Frames::Cluster => FrameChoice::Cluster,
        }),
        static_trial: args
            .static_trial
            .as_deref()
            .map(|p| p.display().to_string()),
        angles: match args.angles {
            Angles::Xyz => AngleSequence::Xyz,
            Angles::Isb => AngleSequence::Isb,
        },
        tentative: args.tentative,
        cluster_tolerance_m: args.cluster_tolerance_mm.map(|mm| mm * 1e-3),
        fill_gaps: args.conditioning.fill_gaps,
        lowpass_hz: args.conditioning.lowpass,
        solver: match args.solver {
            Solver::PerSegment => SolverChoice::PerSegment,
            Solver::Global => SolverChoice::Global,
        },
        compare_solvers: args.compare_solvers,
        max_iterations: args.max_iterations,
        marker_positions: match args.marker_positions {
            MarkerPositions::Trial => MarkerSource::Trial,
            MarkerPositions::Static => MarkerSource::Static,
        },
        dynamics: args.dynamics.request(),
        subject_params: args.subject_params.clone(),
        subject: args.subject.as_deref().map(|p| p.display().to_string()),
        refit: args.refit,
        regression_prior: args.regression_prior,
        events: match args.events {
            Events::Auto => EventChoice::Auto,
            Events::File => EventChoice::File,
            Events::Plates => EventChoice::Plates,
            Events::Kinematics => EventChoice::Kinematics,
            Events::None => EventChoice::None,
        },
        event_threshold_n: args.event_threshold,
    }
}

fn run_batch(
    args: &Args,
    inputs: &[PathBuf],
    model: linkfit::Model,
    map: Option<LabelMap>,
    static_trial: Option<linkfit::Trial>,
) -> anyhow::Result<()> {
    if args.report || args.export.is_some() {
        anyhow::bail!(
            "--report and --export apply to one trial: run `linkfit report DIR/<trial>` or \
             `linkfit export DIR/<trial> --to ...` on the batch's output folders"
        );
    }
    let bar = if args.quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        let b =
            ProgressBar::with_draw_target(Some(inputs.len() as u64), ProgressDrawTarget::stderr());
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {elapsed} (eta {eta}) {msg}")
        {
            b.set_style(style);
        }
        b
    };
    let opts = BatchOptions {
        request: request(args, Path::new("")),
        map,
        static_trial,
    };
    let progress = |r: &batch::TrialResult| {
        if let Some(e) = &r.error {
            let flag = r.cause.as_deref().and_then(crate::advice::for_pipeline);
            bar.suspend(|| eprintln!("failed: {}", crate::advice::with_flag(e, flag.as_deref())));
        }
        bar.inc(1);
    };
    let summary = match args.jobs {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .context("starting the worker threads")?
            .install(|| batch::fit_batch(inputs, &model, &opts, &args.out, progress)),
        None => batch::fit_batch(inputs, &model, &opts, &args.out, progress),
    }?;
    bar.finish_and_clear();
    let summary_path = args.out.join(batch::SUMMARY_FILE);
    outln!(
        "{} trial{}: {} fitted, {} failed, in {:.1} s; summary in {}",
        summary.trials.len(),
        if summary.trials.len() == 1 { "" } else { "s" },
        summary.ok,
        summary.failed,
        summary.seconds,
        summary_path.display()
    );
    for p in &summary.subjects {
        // Trials named without a folder are in the current one.
        let folder = if p.folder.as_os_str().is_empty() {
            "the current folder".to_string()
        } else {
            p.folder.display().to_string()
        };
        outln!(
            "gait cycles of {folder} pooled: {} trial{}, {} left and {} right cycles; {}",
            p.trials.len(),
            if p.trials.len() == 1 { "" } else { "s" },
            p.left.cycles,
            p.right.cycles,
            p.report.display()
        );
    }
    if summary.failed > 0 {
        anyhow::bail!(
            "{} of {} trials failed (their errors are above and in {})",
            summary.failed,
            summary.trials.len(),
            summary_path.display()
        );
    }
    Ok(())
}
