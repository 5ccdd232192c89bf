//! The sidecar `NAME.toml` beside a URDF: what URDF cannot say.
//!
//! ```toml
//! root = "planar"                      # "fixed" | "planar" | "floating" (default "fixed")
//! actuated = ["front_hip", "front_knee"] # optional; default: every non-root joint
//! [[contacts]]
//! name = "front_foot"                   # optional; default: the link name
//! link = "front_shank"                  # any URDF link, merged ones included
//! point = [0.0, 0.0, -0.195]            # in the link frame; default [0, 0, 0]
//! axes = "xz"                           # world axes constrained; default "xz" for a planar root, else "xyz"
//! [[frames]]                            # extra task-space points (after the contacts)
//! name = "hip_marker"                   # optional; default: the link name
//! link = "front_thigh"                  # any URDF link, merged ones included
//! point = [0.0, 0.0, 0.0]               # in the link frame; default [0, 0, 0]
//! ```
//!
//! Contact and frame names are 1 to [`NAME_MAX`] characters from
//! `[A-Za-z0-9_-]` (they head trajectory columns, `f.NAME.x`), unique among
//! frames and contacts; at most [`MAX_FRAMES`] frames. A key that is not
//! one of [`TOP_KEYS`], [`CONTACT_KEYS`], [`FRAME_KEYS`] is refused with a
//! did-you-mean.
//!
//! An optional `mimic = "independent"` loads `<mimic>` joints as independent
//! coordinates (Pinocchio's default); `mimic = "coupled"` makes each follow
//! its leader (`q = multiplier · q_leader + offset`, no coordinate of its
//! own, its torque projected onto the leader: Pinocchio's `mimic=True`); the
//! default `"reject"` refuses them.
//!
//! Rotor inertia (Pinocchio's `model.armature`: `H += diag(armature)`, so
//! `tau += armature .* a`), in kg·m² (kg on a prismatic joint), either for
//! every actuated joint or per coordinate:
//!
//! ```toml
//! armature = 0.01                       # every actuated joint
//! # or
//! [armature]
//! "*" = 0.01                            # every actuated joint not named below
//! fr_knee = 0.02                        # any coordinate, root_* included
//! ```
//!
//! `inertia = "strict" | "keep" | "project"` (default `"strict"`): what to do
//! with an `<inertia>` that is not positive semi-definite: refuse it, keep it
//! as given (Pinocchio's behaviour), or replace it by the nearest positive
//! semi-definite tensor (negative eigenvalues clipped to 0); the last two
//! warn, naming the link and the smallest eigenvalue.
//!
//! `massless = "reject" | "allow"` (default `"reject"`): a coordinate whose
//! subtree carries no mass (and that has no armature) makes `H` singular.
//! `"allow"` loads it with a warning ([`crate::Model::singular`] lists
//! them): inverse dynamics and their derivatives work, the functions that
//! invert `H` (forward dynamics, the impact map, DDP) refuse, naming it.

use crate::model::bounds::{LENGTH_MAX, range_rule};
use crate::model::error::{Diagnostic, DiagnosticKind};
use rbdgen_runtime::{Axes, Contact, Frame, RootKind};
use serde::Deserialize;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

mod keys;

pub use keys::{CONTACT_KEYS, FRAME_KEYS, NAME_MAX, TOP_KEYS};
use keys::{find_line, tables, top_key_line};
pub(crate) use keys::{name_rule, shown};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSidecar {
    root: Option<String>,
    mimic: Option<String>,
    actuated: Option<Vec<String>>,
    #[serde(default)]
    contacts: Vec<RawContact>,
    #[serde(default)]
    frames: Vec<RawFrame>,
    armature: Option<RawArmature>,
    inertia: Option<String>,
    massless: Option<String>,
}

/// `armature = 0.01` (every actuated joint) or a `[armature]` table of
/// joint names (`"*"`: every actuated joint not named).
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawArmature {
    All(f64),
    Table(std::collections::BTreeMap<String, f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFrame {
    name: Option<String>,
    link: String,
    point: Option<[f64; 3]>,
}

/// Most `[[frames]]` a sidecar may declare.
pub const MAX_FRAMES: usize = 256;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContact {
    name: Option<String>,
    link: String,
    point: Option<[f64; 3]>,
    axes: Option<String>,
}

/// What to do with URDF `<mimic>` joints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MimicPolicy {
    /// Refuse them with [`DiagnosticKind::Mimic`] (the default).
    #[default]
    Reject,
    /// Load them as independent coordinates, ignoring the coupling
    /// (what Pinocchio's URDF parser does by default).
    Independent,
    /// Couple them to their leader: `q = multiplier · q_leader + offset`,
    /// no coordinate of their own, torques projected onto the leader
    /// (Pinocchio's `buildModelFromUrdf(..., mimic=True)`).
    Coupled,
}

impl MimicPolicy {
    /// Parses `"reject"` / `"independent"` / `"coupled"`.
    pub fn parse(s: &str) -> Option<MimicPolicy> {
        match s {
            "reject" => Some(MimicPolicy::Reject),
            "independent" => Some(MimicPolicy::Independent),
            "coupled" => Some(MimicPolicy::Coupled),
            _ => None,
        }
    }
}

/// What to do with a rotational inertia that is not positive semi-definite.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InertiaPolicy {
    /// Refuse it with [`DiagnosticKind::BadInertia`] (the default).
    #[default]
    Strict,
    /// Keep it as given, with a warning (what Pinocchio does).
    Keep,
    /// Replace it by the nearest positive semi-definite tensor (negative
    /// eigenvalues clipped to zero), with a warning.
    Project,
}

impl InertiaPolicy {
    /// Parses `"strict"` / `"keep"` / `"project"`.
    pub fn parse(s: &str) -> Option<InertiaPolicy> {
        match s {
            "strict" => Some(InertiaPolicy::Strict),
            "keep" => Some(InertiaPolicy::Keep),
            "project" => Some(InertiaPolicy::Project),
            _ => None,
        }
    }
}

/// Rotor inertias (Pinocchio's `model.armature`), added to `H`'s diagonal.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Armature {
    /// For every actuated joint not in `joints` (`armature = x` or `"*" = x`).
    pub default: Option<f64>,
    /// Per coordinate, by name (URDF joint or root-chain name).
    pub joints: Vec<(String, f64)>,
}

impl Armature {
    /// The armature of coordinate `name` (`actuated`: whether `S` selects it).
    pub fn of(&self, name: &str, actuated: bool) -> f64 {
        self.joints
            .iter()
            .find(|(j, _)| j == name)
            .map(|(_, a)| *a)
            .or(if actuated { self.default } else { None })
            .unwrap_or(0.0)
    }
}

/// Largest armature accepted, in kg·m² (or kg on a prismatic joint).
pub const ARMATURE_MAX: f64 = 1e12;

/// A parsed sidecar. Link and joint names are checked later, against the URDF.
#[derive(Clone, Debug, PartialEq)]
pub struct Sidecar {
    /// The file it came from.
    pub file: PathBuf,
    /// Root kind (`fixed` when absent).
    pub root: RootKind,
    /// What to do with `<mimic>` joints.
    pub mimic: MimicPolicy,
    /// Actuated joint names; `None` = every non-root joint.
    pub actuated: Option<Vec<String>>,
    /// 1-based line of the `actuated` key.
    pub actuated_line: Option<u32>,
    /// Declared contacts, in order.
    pub contacts: Vec<Contact>,
    /// 1-based line of each contact's table (for later error messages).
    pub contact_lines: Vec<Option<u32>>,
    /// Declared extra task-space frames, in order.
    pub frames: Vec<Frame>,
    /// 1-based line of each frame's table.
    pub frame_lines: Vec<Option<u32>>,
    /// Rotor inertias.
    pub armature: Armature,
    /// 1-based line of the `armature` key or table.
    pub armature_line: Option<u32>,
    /// What to do with a non-physical inertia tensor.
    pub inertia: InertiaPolicy,
    /// Whether coordinates that move no mass are loaded (`massless = "allow"`).
    pub allow_massless: bool,
}

impl Default for Sidecar {
    fn default() -> Self {
        Sidecar {
            file: PathBuf::new(),
            root: RootKind::Fixed,
            mimic: MimicPolicy::Reject,
            actuated: None,
            actuated_line: None,
            contacts: Vec::new(),
            contact_lines: Vec::new(),
            frames: Vec::new(),
            frame_lines: Vec::new(),
            armature: Armature::default(),
            armature_line: None,
            inertia: InertiaPolicy::Strict,
            allow_massless: false,
        }
    }
}

/// 1-based line of byte offset `pos` in `text`.
pub(crate) fn line_of(text: &str, pos: usize) -> u32 {
    text[..pos.min(text.len())].matches('\n').count() as u32 + 1
}

/// The sidecar path beside `urdf`: same stem, `.toml`.
pub fn sidecar_path(urdf: &Path) -> PathBuf {
    urdf.with_extension("toml")
}

/// Reads and checks a sidecar file.
pub fn read_sidecar(path: &Path) -> Result<Sidecar, Vec<Diagnostic>> {
    let limit = crate::urdf::precheck::MAX_BYTES;
    if let Ok(m) = std::fs::metadata(path)
        && m.len() > limit
    {
        return Err(vec![Diagnostic {
            file: path.to_path_buf(),
            line: None,
            kind: DiagnosticKind::TooLarge {
                bytes: m.len(),
                limit,
            },
        }]);
    }
    let text = std::fs::read_to_string(path).map_err(|e| {
        vec![Diagnostic {
            file: path.to_path_buf(),
            line: None,
            kind: DiagnosticKind::Io {
                message: e.to_string(),
            },
        }]
    })?;
    parse_sidecar(&text, path)
}

/// Parses sidecar text (`file` is used in error messages): the unknown keys
/// first (all of them, each with a did-you-mean), then the types, then every
/// value's rule.
pub fn parse_sidecar(text: &str, file: &Path) -> Result<Sidecar, Vec<Diagnostic>> {
    let raw = parse_raw(text, file)?;
    let mut p = Problems {
        file,
        text,
        list: Vec::new(),
    };
    let root = p.policy(
        raw.root.as_deref(),
        ("root", RootKind::Fixed),
        RootKind::parse,
        |given| DiagnosticKind::SidecarRoot { given },
    );
    let mimic = p.policy(
        raw.mimic.as_deref(),
        ("mimic", MimicPolicy::Reject),
        MimicPolicy::parse,
        |given| DiagnosticKind::SidecarMimic { given },
    );
    let inertia = p.policy(
        raw.inertia.as_deref(),
        ("inertia", InertiaPolicy::Strict),
        InertiaPolicy::parse,
        |given| DiagnosticKind::SidecarInertia { given },
    );
    let massless = |m: &str| match m {
        "reject" => Some(false),
        "allow" => Some(true),
        _ => None,
    };
    let allow_massless = p.policy(
        raw.massless.as_deref(),
        ("massless", false),
        massless,
        |given| DiagnosticKind::SidecarMassless { given },
    );
    let armature_line =
        find_line(text, "armature").or_else(|| tables(text, "[armature]").first().copied());
    let armature = p.armature(raw.armature, armature_line);
    // names seen so far: a set, so many contacts check in linear time
    let mut seen: HashSet<String> = HashSet::new();
    let (contacts, contact_lines) = p.contacts(raw.contacts, root, &mut seen);
    let (frames, frame_lines) = p.frames(raw.frames, &mut seen);
    if !p.list.is_empty() {
        return Err(p.list);
    }
    Ok(Sidecar {
        file: file.to_path_buf(),
        root,
        mimic,
        actuated: raw.actuated,
        actuated_line: top_key_line(text, "actuated"),
        contacts,
        contact_lines,
        frames,
        frame_lines,
        armature,
        armature_line,
        inertia,
        allow_massless,
    })
}

/// The sidecar's TOML as [`RawSidecar`]: a syntax error, or every unknown
/// key, or a type error.
fn parse_raw(text: &str, file: &Path) -> Result<RawSidecar, Vec<Diagnostic>> {
    let problem = |line, kind| Diagnostic {
        file: file.to_path_buf(),
        line,
        kind,
    };
    let toml_error = |e: toml::de::Error| {
        let line = e.span().map(|s| line_of(text, s.start));
        vec![problem(
            line,
            DiagnosticKind::Sidecar {
                message: e.message().trim().to_string(),
            },
        )]
    };
    let table: toml::Table = toml::from_str(text).map_err(toml_error)?;
    let unknown = keys::unknown_keys(text, &table);
    if !unknown.is_empty() {
        return Err(unknown
            .into_iter()
            .map(|(line, kind)| problem(line, kind))
            .collect());
    }
    toml::from_str(text).map_err(toml_error)
}

/// The problems of one sidecar text, with the helpers that check its parts.
struct Problems<'t> {
    file: &'t Path,
    text: &'t str,
    list: Vec<Diagnostic>,
}

impl Problems<'_> {
    fn push(&mut self, line: Option<u32>, kind: DiagnosticKind) {
        self.list.push(Diagnostic {
            file: self.file.to_path_buf(),
            line,
            kind,
        });
    }

    /// A policy string `key = "..."` (absent: the default), reporting an
    /// unknown one with `bad`.
    fn policy<T: Copy>(
        &mut self,
        given: Option<&str>,
        (key, default): (&str, T),
        parse: impl Fn(&str) -> Option<T>,
        bad: impl Fn(String) -> DiagnosticKind,
    ) -> T {
        match given {
            None => default,
            Some(g) => parse(g).unwrap_or_else(|| {
                self.push(find_line(self.text, key), bad(g.to_string()));
                default
            }),
        }
    }

    /// `armature = x` or its table, each value in `[0, ARMATURE_MAX]`.
    fn armature(&mut self, raw: Option<RawArmature>, line: Option<u32>) -> Armature {
        let mut armature = Armature::default();
        let mut check = |joint: &str, value: f64| {
            // NaN fails the range too; subnormals are refused as in the URDF
            if !(0.0..=ARMATURE_MAX).contains(&value) || (value != 0.0 && value < f64::MIN_POSITIVE)
            {
                self.push(
                    line,
                    DiagnosticKind::SidecarArmature {
                        joint: joint.into(),
                        value,
                    },
                );
            }
        };
        match raw {
            None => {}
            Some(RawArmature::All(a)) => {
                check("*", a);
                armature.default = Some(a);
            }
            Some(RawArmature::Table(t)) => {
                for (j, a) in t {
                    check(&j, a);
                    if j == "*" {
                        armature.default = Some(a);
                    } else {
                        armature.joints.push((j, a));
                    }
                }
            }
        }
        armature
    }

    /// A contact's or frame's name (given, or the link's): the character
    /// set, then unique among contacts and frames (`seen`).
    fn name(
        &mut self,
        what: &'static str,
        given: Option<String>,
        link: &str,
        line: Option<u32>,
        seen: &mut HashSet<String>,
    ) -> String {
        let defaulted = given.is_none();
        let name = given.unwrap_or_else(|| link.to_string());
        if let Some(reason) = keys::name_rule(&name) {
            let fix = if defaulted {
                "the name defaults to the link's: give this table a valid name = \"...\""
            } else {
                "rename it, e.g. with '_' for spaces and dots"
            };
            self.push(
                line,
                DiagnosticKind::SidecarName {
                    what,
                    name: keys::shown(&name),
                    reason,
                    fix,
                },
            );
        } else if !seen.insert(name.clone()) {
            let kind = if what == "contact" {
                DiagnosticKind::DuplicateContact {
                    contact: name.clone(),
                }
            } else {
                DiagnosticKind::DuplicateFrame {
                    frame: name.clone(),
                }
            };
            self.push(line, kind);
        }
        name
    }

    /// A contact's or frame's point: finite and in range.
    fn point(
        &mut self,
        point: [f64; 3],
        line: Option<u32>,
        nonfinite: DiagnosticKind,
        element: String,
    ) {
        if point.iter().any(|x| !x.is_finite()) {
            self.push(line, nonfinite);
        } else if let Some(kind) = point_range(&point, element) {
            self.push(line, kind);
        }
    }

    /// The `[[contacts]]`, each with its table's line.
    fn contacts(
        &mut self,
        raw: Vec<RawContact>,
        root: RootKind,
        seen: &mut HashSet<String>,
    ) -> (Vec<Contact>, Vec<Option<u32>>) {
        let table_lines = tables(self.text, "[[contacts]]");
        let mut contacts = Vec::new();
        let mut lines = Vec::new();
        for (k, c) in raw.into_iter().enumerate() {
            let line = table_lines.get(k).copied();
            let name = self.name("contact", c.name, &c.link, line, seen);
            let default_axes = if root == RootKind::Planar {
                "xz"
            } else {
                "xyz"
            };
            let axes_str = c.axes.unwrap_or_else(|| default_axes.into());
            let axes = Axes::parse(&axes_str).unwrap_or_else(|_| {
                self.push(
                    line,
                    DiagnosticKind::ContactAxes {
                        contact: name.clone(),
                        given: axes_str,
                    },
                );
                Axes::XYZ
            });
            let point = c.point.unwrap_or([0.0; 3]);
            let nonfinite = DiagnosticKind::ContactPoint {
                contact: name.clone(),
            };
            self.point(point, line, nonfinite, format!("contact '{name}'"));
            contacts.push(Contact {
                name,
                link: c.link,
                point,
                axes,
            });
            lines.push(line);
        }
        (contacts, lines)
    }

    /// The `[[frames]]` (at most [`MAX_FRAMES`]), each with its table's line.
    fn frames(
        &mut self,
        raw: Vec<RawFrame>,
        seen: &mut HashSet<String>,
    ) -> (Vec<Frame>, Vec<Option<u32>>) {
        let frame_tables = tables(self.text, "[[frames]]");
        if raw.len() > MAX_FRAMES {
            self.push(
                frame_tables.get(MAX_FRAMES).copied(),
                DiagnosticKind::TooManyFrames {
                    count: raw.len(),
                    limit: MAX_FRAMES,
                },
            );
        }
        let mut frames = Vec::new();
        let mut lines = Vec::new();
        for (k, f) in raw.into_iter().enumerate().take(MAX_FRAMES) {
            let line = frame_tables.get(k).copied();
            let name = self.name("frame", f.name, &f.link, line, seen);
            let point = f.point.unwrap_or([0.0; 3]);
            let nonfinite = DiagnosticKind::FramePoint {
                frame: name.clone(),
            };
            self.point(point, line, nonfinite, format!("frame '{name}'"));
            frames.push(Frame {
                name,
                link: f.link,
                point,
            });
            lines.push(line);
        }
        (frames, lines)
    }
}

/// An out-of-range coordinate of a (finite) point of `element`.
fn point_range(point: &[f64; 3], element: String) -> Option<DiagnosticKind> {
    point.iter().find_map(|&x| {
        range_rule(x, 0.0, LENGTH_MAX, "m").map(|rule| DiagnosticKind::OutOfRange {
            element: element.clone(),
            what: "point".into(),
            value: x,
            rule,
        })
    })
}
