//! URDF (+ sidecar) → [`Model`], with validation that reports every problem.
//!
//! Pipeline, one file per stage: [`precheck`] bounds the text (size,
//! nesting depth, element count) in a linear pre-scan, then roxmltree parses
//! it (well-formedness, line numbers), the elements dynamics never reads
//! (`<visual>`, `<collision>`, `<material>`, `<gazebo>`, `<transmission>`)
//! are blanked out keeping line numbers, so odd meshes never stop a robot
//! from loading, and the `<link>`/`<joint>` elements are checked; urdf-rs
//! then reads the kinematics and inertias; [`validate`] checks them and
//! `tree` builds the kinematic tree.

use crate::model::Model;
use crate::model::error::{Diagnostic, DiagnosticKind, ModelError};
use crate::model::sidecar::{MimicPolicy, Sidecar, read_sidecar, sidecar_path};
use rbdgen_runtime::RootKind;
use std::path::{Path, PathBuf};

pub mod mimic;
pub mod precheck;
mod tree;
pub mod validate;

use precheck::{ElementLines, LineIndex};

/// Where the sidecar comes from.
#[derive(Clone, Debug, Default)]
pub enum SidecarSource {
    /// `NAME.toml` beside `NAME.urdf` if it exists, else defaults.
    #[default]
    Beside,
    /// This file (it must exist).
    File(PathBuf),
    /// Already parsed.
    Parsed(Sidecar),
    /// No sidecar: fixed root, no contacts, every joint actuated.
    None,
}

/// Options for [`load_with`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Where the sidecar comes from.
    pub sidecar: SidecarSource,
    /// Overrides the sidecar's root kind.
    pub root: Option<RootKind>,
    /// Overrides the sidecar's mimic policy.
    pub mimic: Option<MimicPolicy>,
}

/// Loads `urdf` with the sidecar beside it (if any).
pub fn load(urdf: impl AsRef<Path>) -> Result<Model, ModelError> {
    load_with(urdf, &LoadOptions::default())
}

/// Loads `urdf` with explicit options.
pub fn load_with(urdf: impl AsRef<Path>, opts: &LoadOptions) -> Result<Model, ModelError> {
    let path = urdf.as_ref();
    let io = |e: std::io::Error| {
        ModelError::single(Diagnostic {
            file: path.to_path_buf(),
            line: None,
            kind: DiagnosticKind::Io {
                message: e.to_string(),
            },
        })
    };
    let bytes = std::fs::metadata(path).map_err(io)?.len();
    if bytes > precheck::MAX_BYTES {
        return Err(ModelError::single(Diagnostic {
            file: path.to_path_buf(),
            line: None,
            kind: DiagnosticKind::TooLarge {
                bytes,
                limit: precheck::MAX_BYTES,
            },
        }));
    }
    let text = std::fs::read_to_string(path).map_err(|e| {
        ModelError::single(Diagnostic {
            file: path.to_path_buf(),
            line: None,
            kind: DiagnosticKind::Io {
                message: e.to_string(),
            },
        })
    })?;
    let sidecar = match &opts.sidecar {
        SidecarSource::Beside => {
            let sp = sidecar_path(path);
            if sp.is_file() {
                read_sidecar(&sp).map_err(|problems| ModelError { problems })?
            } else {
                Sidecar::default()
            }
        }
        SidecarSource::File(f) => read_sidecar(f).map_err(|problems| ModelError { problems })?,
        SidecarSource::Parsed(s) => s.clone(),
        SidecarSource::None => Sidecar::default(),
    };
    let mut sidecar = sidecar;
    if let Some(m) = opts.mimic {
        sidecar.mimic = m;
    }
    load_str(&text, path, &sidecar, opts.root)
}

/// Builds a model from URDF text (`file` names it in errors) and a sidecar.
pub fn load_str(
    text: &str,
    file: &Path,
    sidecar: &Sidecar,
    root_override: Option<RootKind>,
) -> Result<Model, ModelError> {
    let err = |line, kind| Diagnostic {
        file: file.to_path_buf(),
        line,
        kind,
    };
    // 1. bounded, well-formed XML, with positions
    let index = LineIndex::new(text);
    precheck::scan(text, file, &index).map_err(ModelError::single)?;
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let line = match e {
            // roxmltree places these at 1:1; they happen at the end
            roxmltree::Error::UnexpectedEndOfStream | roxmltree::Error::UnclosedRootNode => {
                index.line(text.trim_end().len())
            }
            _ => e.pos().row,
        };
        ModelError::single(err(
            Some(line),
            DiagnosticKind::Xml {
                message: e.to_string(),
            },
        ))
    })?;
    let root_el = doc.root_element();
    if root_el.tag_name().name() != "robot" {
        return Err(ModelError::single(err(
            Some(index.line(root_el.range().start)),
            DiagnosticKind::NotRobot {
                found: root_el.tag_name().name().to_string(),
            },
        )));
    }
    let lines = ElementLines::new(&doc, &index);
    let pre = precheck::check_elements(&doc, &index, file);
    if !pre.problems.is_empty() {
        return Err(ModelError {
            problems: pre.problems,
        });
    }
    // 2. blank what dynamics never reads and the repeated elements dropped,
    // keeping line numbers; urdf-rs
    let stripped = precheck::strip(&doc, text, &pre.dropped);
    let mut robot = urdf_rs::read_from_string(&stripped).map_err(|e| {
        ModelError::single(err(
            None,
            DiagnosticKind::Urdf {
                message: e.to_string(),
            },
        ))
    })?;
    // 3. validate, 4. build the tree
    let mut ck = validate::Checker {
        file,
        lines: &lines,
        problems: Vec::new(),
        warnings: pre.warnings,
        projected: Vec::new(),
    };
    let root = validate::validate(&robot, sidecar, &mut ck).map(str::to_string);
    for (name, t) in std::mem::take(&mut ck.projected) {
        if let Some(l) = robot.links.iter_mut().find(|l| l.name == name) {
            let it = &mut l.inertial.inertia;
            (it.ixx, it.ixy, it.ixz) = (t[0][0], t[0][1], t[0][2]);
            (it.iyy, it.iyz, it.izz) = (t[1][1], t[1][2], t[2][2]);
        }
    }
    let model = root.and_then(|root| {
        tree::build(
            &robot,
            &root,
            root_override.unwrap_or(sidecar.root),
            sidecar,
            &mut ck,
        )
    });
    match model {
        Some(mut m) if ck.problems.is_empty() => {
            m.warnings = std::mem::take(&mut ck.warnings);
            Ok(m)
        }
        _ => Err(ModelError {
            problems: ck.problems,
        }),
    }
}
