//! One function per subcommand but `ddp` and `bench-ddp` (those are
//! `ddp::command`'s): `info`, `eval`, `gen`, `bench`, `pendubot`. Each
//! writes its files before it prints, and prints through `cli::emit`.

use crate::cli::{CliError, checked_json, emit, load, note, read_input};
use crate::eval::{evaluate, evaluate_generated, parse_state};
use rbdgen_codegen::{FunctionSet, Model};
use std::path::{Path, PathBuf};

/// `rbdgen info`: the model of a URDF, or the shipped robot `robot`, as
/// text or JSON.
pub fn info(
    model: Option<crate::args::ModelArgs>,
    robot: Option<&str>,
    json: bool,
) -> Result<(), CliError> {
    let model = match (robot, model) {
        (Some(name), _) => shipped_model(name)?,
        (None, Some(m)) => load(&m)?,
        (None, None) => unreachable!("clap requires a URDF or --robot"),
    };
    let not_finite = |e: crate::finite::NotFinite| CliError::NotFinite {
        what: "info",
        path: e.0,
    };
    let text = if json {
        let doc = crate::info_json::info_json(&model).map_err(not_finite)?;
        let mut text = serde_json::to_string_pretty(&doc)?;
        text.push('\n');
        text
    } else {
        crate::info::info(&model).map_err(not_finite)?
    };
    emit(&text)
}

/// The kinematic model of the shipped robot `name`.
fn shipped_model(name: &str) -> Result<Model, CliError> {
    let m = crate::robots::find(name).ok_or_else(|| CliError::UnknownRobot {
        name: name.to_string(),
        known: crate::robots::names(),
    })?;
    Ok(crate::robots::model(m))
}

/// `rbdgen eval`: every quantity at the state `input` (a file or `-`), with
/// the generic backend on a URDF or the generated robot `robot`.
pub fn eval(
    model: Option<crate::args::ModelArgs>,
    robot: Option<&str>,
    input: &str,
    pretty: bool,
) -> Result<(), CliError> {
    let text = read_input(input)?;
    let eval_err = |source| CliError::Eval {
        input: input.to_string(),
        source,
    };
    let state = parse_state(&text).map_err(eval_err)?;
    let out = match (robot, model) {
        (Some(name), _) => evaluate_generated(name, &state),
        (None, Some(m)) => evaluate(&load(&m)?, &state),
        (None, None) => unreachable!("clap requires a URDF or --robot"),
    }
    .map_err(eval_err)?;
    emit(&checked_json("eval", &out, pretty)?)?;
    note(&crate::eval::notes(&out));
    Ok(())
}

/// `rbdgen gen`: the robot's Rust module, to `out` or standard output
/// (the operation counts on standard error then).
pub fn gen_module(
    model: &crate::args::ModelArgs,
    out: Option<PathBuf>,
    functions: &FunctionSet,
    lanes: rbdgen_codegen::LaneWidth,
) -> Result<(), CliError> {
    let m = load(model)?;
    if m.nv() == 0 {
        return Err(CliError::NoCoordinates {
            path: model.urdf.clone(),
        });
    }
    let max = crate::eval::MAX_CONTACTS;
    if m.contacts.len() > max {
        return Err(CliError::TooManyContacts {
            path: model.urdf.clone(),
            got: m.contacts.len(),
            max,
        });
    }
    let g = rbdgen_codegen::emit::generate_opts(&m, functions, lanes)?;
    if let Some(line) = crate::finite::non_finite_literal(&g.source) {
        return Err(CliError::GeneratedNotFinite {
            path: model.urdf.clone(),
            line,
        });
    }
    let mut summary = format!(
        "{}: {} bytes of Rust\n",
        model.urdf.display(),
        g.source.len()
    );
    for (((f, c), (_, stmts)), (_, e)) in g.counts.iter().zip(&g.statements).zip(&g.emitted) {
        summary.push_str(&format!(
            "  {:<18} {c}, {stmts} statements ({} folded, {} shared while tracing); {e}\n",
            f.name(),
            c.folded,
            c.shared
        ));
    }
    let total: usize = g.counts.iter().map(|(_, c)| c.total()).sum();
    summary.push_str(&format!(
        "  {:<18} {total} ops in {} functions\n",
        "total",
        g.counts.len()
    ));
    if !functions.is_all() {
        summary.push_str(&format!("  not emitted: {}\n", functions.missing()));
    }
    let Some(path) = out else {
        note(&summary);
        return emit(&g.source);
    };
    let same =
        |a: &Path| matches!((a.canonicalize(), path.canonicalize()), (Ok(x), Ok(y)) if x == y);
    let sidecar = model
        .sidecar
        .clone()
        .unwrap_or_else(|| rbdgen_codegen::sidecar_path(&model.urdf));
    if same(&model.urdf) || same(&sidecar) {
        return Err(CliError::OutIsInput { path });
    }
    std::fs::write(&path, &g.source).map_err(|source| CliError::Io {
        path: path.clone(),
        source,
    })?;
    emit(&format!("{summary}wrote {}\n", path.display()))
}

/// `rbdgen bench`: the generated and generic functions of `robot` timed,
/// as a table or JSON.
pub fn bench(
    robot: &str,
    json: bool,
    function: &[String],
    samples: u32,
    sample_ms: u64,
) -> Result<(), CliError> {
    let funcs: Vec<&str> = if function.is_empty() {
        crate::bench::FUNCTIONS.to_vec()
    } else {
        function.iter().map(String::as_str).collect()
    };
    let report = crate::bench::bench(
        robot,
        &funcs,
        samples as usize,
        std::time::Duration::from_millis(sample_ms),
    )?;
    if json {
        emit(&checked_json("bench", &report, false)?)
    } else {
        // the table prints the same numbers (and their ratios)
        checked_json("bench", &report, false)?;
        emit(&crate::bench::table(&report))
    }
}

/// `rbdgen pendubot`: the n-link pendubot's URDF and sidecar into
/// `out_dir`.
pub fn pendubot(n: usize, out_dir: &Path) -> Result<(), CliError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| CliError::Io { path, source }
    };
    std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
    // every file is written before anything is printed
    let mut report = String::new();
    for (ext, text) in [
        ("urdf", rbdgen_codegen::pendubot::pendubot_urdf(n)),
        ("toml", rbdgen_codegen::pendubot::pendubot_sidecar(n)),
    ] {
        let path = out_dir.join(format!("pendubot_{n}.{ext}"));
        std::fs::write(&path, text).map_err(io(&path))?;
        report.push_str(&format!("wrote {}\n", path.display()));
    }
    emit(&report)
}
