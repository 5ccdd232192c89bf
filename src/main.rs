//! The `rbdgen` command line: inspect and evaluate robots.

use clap::{Parser, Subcommand};
use rbdgen::ddp_cli::{GaitChoice, ModeChoice};
use rbdgen::eval::{evaluate, evaluate_generated, parse_state};
use rbdgen_codegen::model::JointKind;
use rbdgen_codegen::{LoadOptions, MimicPolicy, Model, SidecarSource, load_with};
use rbdgen_ddp::SecondOrder;
use rbdgen_runtime::RootKind;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "rbdgen",
    version,
    about = "Rigid-body dynamics derivatives compiler: inspect and evaluate robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct ModelArgs {
    /// The URDF file (its sidecar NAME.toml beside it is used if present).
    urdf: PathBuf,
    /// Root joint kind, overriding the sidecar's.
    #[arg(long, value_parser = parse_root)]
    root: Option<RootKind>,
    /// Sidecar file to use instead of the one beside the URDF.
    #[arg(long)]
    sidecar: Option<PathBuf>,
    /// `<mimic>` joints: `reject` (default) or `independent` (load them as
    /// free coordinates, as Pinocchio does), overriding the sidecar.
    #[arg(long, value_parser = parse_mimic)]
    mimic: Option<MimicPolicy>,
}

#[derive(Subcommand)]
enum Command {
    /// What a user checks first: bodies, coordinates, masses, contacts.
    Info {
        #[command(flatten)]
        model: ModelArgs,
    },
    /// Evaluates RNEA, the mass matrix, contact Jacobian/drift, mRNEAc, the
    /// forward contact dynamics and the impact map at a state, with their
    /// first and (contracted) second derivatives; prints one JSON object.
    Eval {
        /// The URDF file (its sidecar NAME.toml beside it is used if present).
        #[arg(required_unless_present = "robot", conflicts_with = "robot")]
        urdf: Option<PathBuf>,
        /// Root joint kind, overriding the sidecar's.
        #[arg(long, value_parser = parse_root, conflicts_with = "robot")]
        root: Option<RootKind>,
        /// Sidecar file to use instead of the one beside the URDF.
        #[arg(long, conflicts_with = "robot")]
        sidecar: Option<PathBuf>,
        /// `<mimic>` joints: `reject` (default) or `independent`.
        #[arg(long, value_parser = parse_mimic, conflicts_with = "robot")]
        mimic: Option<MimicPolicy>,
        /// Evaluate with the generated robot NAME compiled from models/
        /// instead of the generic backend (its contacts are the sidecar's;
        /// the input's contacts must name a subset).
        #[arg(long)]
        robot: Option<String>,
        /// The state: JSON with "q", "v", "a", "tau", "mu" (name -> number),
        /// optional "contacts", "lambda", "pi", "gamma" {"qdd", "lambda"}.
        /// `-` reads standard input.
        #[arg(long, short)]
        input: PathBuf,
        /// Pretty-print the JSON.
        #[arg(long)]
        pretty: bool,
    },
    /// Prints the generated Rust module of a URDF, with per-function
    /// operation counts.
    Gen {
        #[command(flatten)]
        model: ModelArgs,
        /// Write the module to this file instead of standard output.
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// Times every function of a generated robot and of the generic backend
    /// on the same model (median ns per call, side by side).
    Bench {
        /// A robot compiled from models/ (e.g. mini_cheetah).
        #[arg(long)]
        robot: String,
        /// Print JSON: {"robot", "results": [{"function", "backend", "ns"}]}.
        #[arg(long)]
        json: bool,
        /// Only these functions (comma-separated).
        #[arg(long, value_delimiter = ',')]
        function: Vec<String>,
        /// Samples per function (the median is reported).
        #[arg(long, default_value_t = 21)]
        samples: usize,
        /// Milliseconds per sample.
        #[arg(long, default_value_t = 20)]
        sample_ms: u64,
    },
    /// Optimizes the planar quadruped's bound (the seed paper's Fig. 3
    /// problem) with hybrid DDP: prints the iteration table, writes the
    /// trajectory (JSON, CSV) and figures (SVG) into --out.
    Ddp {
        /// The problem: planar (the planar quadruped's bound, the seed
        /// paper's Fig. 3), cheetah (the Mini Cheetah's 3D bound) or
        /// cheetah-crocoddyl (Crocoddyl's bounding phases on the Mini
        /// Cheetah).
        #[arg(long, value_enum, default_value_t = GaitChoice::Planar)]
        problem: GaitChoice,
        /// Second-order dynamics information: mrneac (the paper), tensor
        /// (the baseline) or none (iLQR).
        #[arg(long, value_enum, default_value_t = ModeChoice::Mrneac)]
        mode: ModeChoice,
        /// Iterations per augmented-Lagrangian inner solve.
        #[arg(long, default_value_t = 200)]
        max_iterations: usize,
        /// Output directory (default: results/planar_bounding,
        /// results/cheetah_bounding or results/cheetah_crocoddyl).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No per-iteration table.
        #[arg(long)]
        quiet: bool,
    },
    /// The seed paper's Fig. 3 protocol: a nominal bound, then K noisy
    /// initial trajectories, a fixed number of iterations each, per mode.
    BenchDdp {
        /// planar: the Fig. 3 noise protocol; cheetah-crocoddyl or cheetah:
        /// the Mini Cheetah's cold solve and one iteration's parts per mode.
        #[arg(long, value_enum, default_value_t = GaitChoice::Planar)]
        problem: GaitChoice,
        /// A Crocoddyl anchor's results (`bench_bounding.py --json`) to
        /// compare with (Mini Cheetah problems).
        #[arg(long)]
        anchor: Option<PathBuf>,
        /// Repetitions of each timed part (Mini Cheetah problems).
        #[arg(long, default_value_t = 30)]
        reps: usize,
        /// Noise realizations K.
        #[arg(long, default_value_t = 50)]
        runs: usize,
        /// Iterations per run.
        #[arg(long, default_value_t = 50)]
        iterations: usize,
        /// Seed of the first realization.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Wiener-noise scale on the controls (N m per sqrt(s)).
        #[arg(long, default_value_t = 10.0)]
        u_noise: f64,
        /// Wiener-noise scale on the states (per sqrt(s)).
        #[arg(long, default_value_t = 0.05)]
        x_noise: f64,
        /// Modes (comma-separated).
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "mrneac,tensor,none"
        )]
        modes: Vec<ModeChoice>,
        /// Output directory (default: results/bench_ddp, or
        /// results/bench_cheetah for the Mini Cheetah problems).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Writes the n-link pinned pendubot (URDF + sidecar) into a directory.
    Pendubot {
        /// Number of links (at least 2).
        #[arg(value_parser = clap::value_parser!(u16).range(2..=1000))]
        n: u16,
        /// Directory to write pendubot_N.urdf and pendubot_N.toml into.
        #[arg(long, short, default_value = "models")]
        out_dir: PathBuf,
    },
}

fn parse_root(s: &str) -> Result<RootKind, String> {
    RootKind::parse(s)
        .ok_or_else(|| format!("unknown root kind '{s}': use fixed, planar or floating"))
}

fn parse_mimic(s: &str) -> Result<MimicPolicy, String> {
    MimicPolicy::parse(s)
        .ok_or_else(|| format!("unknown mimic policy '{s}': use reject or independent"))
}

fn load(args: &ModelArgs) -> Result<Model, String> {
    let opts = LoadOptions {
        sidecar: match &args.sidecar {
            Some(f) => SidecarSource::File(f.clone()),
            None => SidecarSource::Beside,
        },
        root: args.root,
        mimic: args.mimic,
    };
    load_with(&args.urdf, &opts).map_err(|e| e.to_string())
}

fn read_input(path: &Path) -> Result<String, String> {
    if path == Path::new("-") {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .map_err(|e| format!("error: standard input: {e}"))?;
        Ok(s)
    } else {
        std::fs::read_to_string(path).map_err(|e| format!("error: {}: {e}", path.display()))
    }
}

fn fmt_v3(v: [f64; 3]) -> String {
    format!("[{:.6}, {:.6}, {:.6}]", v[0], v[1], v[2])
}

fn info(model: &Model) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "robot      {}", model.name);
    let _ = writeln!(s, "root       {}", model.root);
    let _ = writeln!(s, "coords     {}", model.nv());
    let _ = writeln!(s, "total mass {:.6} kg", model.total_mass());
    let _ = writeln!(
        s,
        "\ncoordinates (index, name, joint, axis, parent body, actuated, limits):"
    );
    for (i, b) in model.bodies.iter().enumerate() {
        let (kind, axis) = match b.joint {
            JointKind::Revolute { axis } => ("revolute", axis),
            JointKind::Prismatic { axis } => ("prismatic", axis),
        };
        let parent = b
            .parent
            .map_or("world".to_string(), |p| model.bodies[p].name.clone());
        let limits = b
            .limits
            .map_or("-".to_string(), |[lo, hi]| format!("[{lo}, {hi}]"));
        let _ = writeln!(
            s,
            "  {i:>3}  {:<28} {kind:<9} {} parent {:<20} {} {limits}",
            b.joint_name,
            fmt_v3(axis),
            parent,
            if b.actuated { "actuated" } else { "passive " },
        );
    }
    let _ = writeln!(
        s,
        "\nbodies (name, mass incl. merged links, centre of mass in body frame):"
    );
    for b in &model.bodies {
        let m = b.inertia.m;
        let com = if m > 0.0 {
            b.inertia.h.map(|x| x / m)
        } else {
            [0.0; 3]
        };
        let _ = writeln!(s, "  {:<28} {:>10.6} kg  com {}", b.name, m, fmt_v3(com));
    }
    let _ = writeln!(s, "\nlinks (name, carried by body, own mass):");
    for l in &model.links {
        let body = l
            .body
            .map_or("world".to_string(), |b| model.bodies[b].name.clone());
        let _ = writeln!(s, "  {:<28} on {:<28} {:>10.6} kg", l.name, body, l.mass);
    }
    let _ = writeln!(s, "\ncontacts (name, link, point in link frame, axes):");
    if model.contacts.is_empty() {
        let _ = writeln!(s, "  (none declared)");
    }
    for c in &model.contacts {
        let _ = writeln!(
            s,
            "  {:<20} {:<24} {} {}",
            c.name,
            c.link,
            fmt_v3(c.point),
            c.axes
        );
    }
    s
}

/// Writes to standard output; a closed pipe (`| head`) is not an error.
fn emit(s: &str) -> Result<(), String> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(s.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(format!("error: standard output: {e}"))
        }
        _ => Ok(()),
    }
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Info { model } => {
            emit(&info(&load(&model)?))?;
        }
        Command::Eval {
            urdf,
            root,
            sidecar,
            mimic,
            robot,
            input,
            pretty,
        } => {
            let text = read_input(&input)?;
            let state =
                parse_state(&text).map_err(|e| format!("error: {}: {e}", input.display()))?;
            let out = match (&robot, urdf) {
                (Some(name), _) => evaluate_generated(name, &state),
                (None, Some(urdf)) => {
                    let m = load(&ModelArgs {
                        urdf,
                        root,
                        sidecar,
                        mimic,
                    })?;
                    evaluate(&m, &state)
                }
                (None, None) => unreachable!("clap requires a URDF or --robot"),
            }
            .map_err(|e| format!("error: {}: {e}", input.display()))?;
            let json = if pretty {
                serde_json::to_string_pretty(&out)
            } else {
                serde_json::to_string(&out)
            };
            emit(&(json.map_err(|e| format!("error: {e}"))? + "\n"))?;
        }
        Command::Gen { model, out } => {
            let m = load(&model)?;
            let g = rbdgen_codegen::emit::generate(&m);
            let mut summary = format!(
                "{}: {} bytes of Rust\n",
                model.urdf.display(),
                g.source.len()
            );
            for ((f, c), (_, stmts)) in g.counts.iter().zip(&g.statements) {
                summary.push_str(&format!("  {:<18} {c}, {stmts} statements\n", f.name()));
            }
            match out {
                Some(path) => {
                    std::fs::write(&path, &g.source)
                        .map_err(|e| format!("error: {}: {e}", path.display()))?;
                    emit(&format!("{summary}wrote {}\n", path.display()))?;
                }
                None => {
                    eprint!("{summary}");
                    emit(&g.source)?;
                }
            }
        }
        Command::Bench {
            robot,
            json,
            function,
            samples,
            sample_ms,
        } => {
            let funcs: Vec<&str> = if function.is_empty() {
                rbdgen::bench::FUNCTIONS.to_vec()
            } else {
                function.iter().map(String::as_str).collect()
            };
            let report = rbdgen::bench::bench(
                &robot,
                &funcs,
                samples,
                std::time::Duration::from_millis(sample_ms.max(1)),
            )
            .map_err(|e| format!("error: {e}"))?;
            if json {
                let text = serde_json::to_string(&report).map_err(|e| format!("error: {e}"))?;
                emit(&(text + "\n"))?;
            } else {
                emit(&rbdgen::bench::table(&report))?;
            }
        }
        Command::Ddp {
            problem,
            mode,
            max_iterations,
            out,
            quiet,
        } => {
            let out = out.unwrap_or_else(|| problem.default_out());
            rbdgen::ddp_cli::run(problem, mode.into(), max_iterations, &out, quiet)
                .map_err(|e| format!("error: {e}"))?;
        }
        Command::BenchDdp {
            problem,
            anchor,
            reps,
            runs,
            iterations,
            seed,
            u_noise,
            x_noise,
            modes,
            out,
        } => {
            let modes: Vec<SecondOrder> = modes.into_iter().map(Into::into).collect();
            if problem == GaitChoice::Planar {
                let out = out.unwrap_or_else(|| PathBuf::from("results/bench_ddp"));
                let b = rbdgen::ddp_bench::PlanarBench {
                    runs,
                    iterations,
                    seed,
                    u_noise,
                    x_noise,
                    modes,
                };
                rbdgen::ddp_bench::bench_planar(&b, &out).map_err(|e| format!("error: {e}"))?;
            } else {
                let out = out.unwrap_or_else(|| PathBuf::from("results/bench_cheetah"));
                rbdgen::ddp_bench::bench_cheetah(problem, reps, &modes, anchor.as_deref(), &out)
                    .map_err(|e| format!("error: {e}"))?;
            }
        }
        Command::Pendubot { n, out_dir } => {
            let n = n as usize;
            std::fs::create_dir_all(&out_dir)
                .map_err(|e| format!("error: {}: {e}", out_dir.display()))?;
            for (ext, text) in [
                ("urdf", rbdgen_codegen::pendubot::pendubot_urdf(n)),
                ("toml", rbdgen_codegen::pendubot::pendubot_sidecar(n)),
            ] {
                let path = out_dir.join(format!("pendubot_{n}.{ext}"));
                std::fs::write(&path, text)
                    .map_err(|e| format!("error: {}: {e}", path.display()))?;
                emit(&format!("wrote {}\n", path.display()))?;
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}
