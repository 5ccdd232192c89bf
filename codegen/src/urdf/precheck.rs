//! The XML pre-check, before urdf-rs sees the text: a linear pre-scan that
//! bounds size, nesting depth and element count (so no parser recursion can
//! overflow the stack on hostile input), a line index for O(log n) line
//! numbers, the blanking of the elements dynamics never reads (`<visual>`,
//! `<collision>`, `<material>`, `<gazebo>`, `<transmission>`, line numbers
//! kept) and the element checks urdf-rs would get wrong or report without a
//! line.

use crate::model::error::{Diagnostic, DiagnosticKind, Warning};
use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;

/// Largest URDF file accepted, in bytes (64 MiB; real URDFs are below a few
/// MB, and the loader holds a few copies of the text).
pub const MAX_BYTES: u64 = 64 << 20;
/// Deepest element nesting accepted. URDFs nest fewer than 20 levels;
/// roxmltree and urdf-rs recurse once per level, and 64 levels stay far below what a
/// build script's or test's thread stack holds.
pub const MAX_DEPTH: usize = 64;
/// Most XML elements accepted in one file (a 10 000-link URDF has about
/// 70 000).
pub const MAX_ELEMENTS: usize = 1_000_000;

/// Elements that carry no dynamics and are removed before urdf-rs parses.
const IGNORED_ELEMENTS: [&str; 5] = ["visual", "collision", "material", "gazebo", "transmission"];

/// Start offsets of every line, for line numbers by binary search.
#[derive(Clone, Debug)]
pub(crate) struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    /// Indexes `text` (one linear pass).
    pub(crate) fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(
            text.bytes()
                .enumerate()
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i + 1),
        );
        LineIndex { starts }
    }

    /// 1-based line of byte offset `pos`.
    pub(crate) fn line(&self, pos: usize) -> u32 {
        self.starts.partition_point(|&s| s <= pos) as u32
    }
}

/// Refuses text too large, too deep or with too many elements for the
/// parsers, in one linear pass that needs no recursion. Comments, CDATA,
/// processing instructions, declarations and quoted attribute values are
/// skipped; anything malformed is left for roxmltree to report.
pub(super) fn scan(text: &str, file: &Path, lines: &LineIndex) -> Result<(), Diagnostic> {
    let at = |pos: usize, kind| Diagnostic {
        file: file.to_path_buf(),
        line: Some(lines.line(pos)),
        kind,
    };
    if text.len() as u64 > MAX_BYTES {
        return Err(Diagnostic {
            file: file.to_path_buf(),
            line: None,
            kind: DiagnosticKind::TooLarge {
                bytes: text.len() as u64,
                limit: MAX_BYTES,
            },
        });
    }
    let b = text.as_bytes();
    let find = |from: usize, pat: &[u8]| {
        b[from.min(b.len())..]
            .windows(pat.len())
            .position(|w| w == pat)
            .map(|k| from + k + pat.len())
    };
    let (mut i, mut depth, mut count) = (0usize, 0usize, 0usize);
    while let Some(k) = b[i..].iter().position(|&c| c == b'<') {
        let p = i + k;
        let rest = &b[p..];
        let end = if rest.starts_with(b"<!--") {
            find(p + 4, b"-->")
        } else if rest.starts_with(b"<![CDATA[") {
            find(p + 9, b"]]>")
        } else if rest.starts_with(b"<?") {
            find(p + 2, b"?>")
        } else if rest.starts_with(b"<!") || rest.starts_with(b"</") {
            if rest.starts_with(b"</") {
                depth = depth.saturating_sub(1);
            }
            find(p + 1, b">")
        } else {
            // a start tag: to its '>' outside quoted attribute values
            let mut j = p + 1;
            let mut quote = None;
            while j < b.len() {
                match (quote, b[j]) {
                    (None, b'"' | b'\'') => quote = Some(b[j]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            count += 1;
            if count > MAX_ELEMENTS {
                return Err(at(
                    p,
                    DiagnosticKind::TooManyElements {
                        limit: MAX_ELEMENTS,
                    },
                ));
            }
            if j < b.len() && b[j - 1] != b'/' {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(at(p, DiagnosticKind::TooDeep { limit: MAX_DEPTH }));
                }
            }
            (j < b.len()).then_some(j + 1)
        };
        match end {
            Some(e) => i = e,
            None => break,
        }
    }
    Ok(())
}

/// `text` with the elements dynamics never reads and the `dropped` ranges
/// (repeated elements) blanked out (every byte but newlines becomes a space),
/// so line numbers stay true.
pub(super) fn strip(doc: &roxmltree::Document<'_>, text: &str, dropped: &[Range<usize>]) -> String {
    let mut stripped = text.as_bytes().to_vec();
    for r in dropped {
        for b in &mut stripped[r.clone()] {
            if *b != b'\n' {
                *b = b' ';
            }
        }
    }
    let mut blank_until = 0;
    for node in doc.descendants().filter(|n| n.is_element()) {
        let r = node.range();
        if r.start < blank_until {
            continue; // inside an element already blanked
        }
        if IGNORED_ELEMENTS.contains(&node.tag_name().name()) && node.parent() != Some(doc.root()) {
            for b in &mut stripped[r.clone()] {
                if *b != b'\n' {
                    *b = b' ';
                }
            }
            blank_until = r.end;
        }
    }
    // only ASCII bytes inside whole elements were replaced by ASCII spaces
    String::from_utf8(stripped).unwrap_or_else(|_| text.to_string())
}

/// Line numbers of `<robot>`, `<link>` and `<joint>` elements by name.
pub(super) struct ElementLines {
    robot: u32,
    links: HashMap<String, Vec<u32>>,
    joints: HashMap<String, Vec<u32>>,
    limits: HashMap<String, u32>,
}

impl ElementLines {
    pub(super) fn new(doc: &roxmltree::Document<'_>, lines: &LineIndex) -> Self {
        let mut links: HashMap<String, Vec<u32>> = HashMap::new();
        let mut joints: HashMap<String, Vec<u32>> = HashMap::new();
        let mut limits: HashMap<String, u32> = HashMap::new();
        for n in doc.root_element().children().filter(|n| n.is_element()) {
            let map = match n.tag_name().name() {
                "link" => &mut links,
                "joint" => &mut joints,
                _ => continue,
            };
            let Some(name) = n.attribute("name") else {
                continue;
            };
            if let Some(l) = n
                .children()
                .find(|c| c.is_element() && c.tag_name().name() == "limit")
            {
                limits
                    .entry(name.to_string())
                    .or_insert_with(|| lines.line(l.range().start));
            }
            map.entry(name.to_string())
                .or_default()
                .push(lines.line(n.range().start));
        }
        ElementLines {
            robot: lines.line(doc.root_element().range().start),
            links,
            joints,
            limits,
        }
    }
    /// Line of the `<robot>` element.
    pub(super) fn robot(&self) -> Option<u32> {
        Some(self.robot)
    }
    pub(super) fn link(&self, n: &str) -> Option<u32> {
        self.nth_link(n, 0)
    }
    pub(super) fn joint(&self, n: &str) -> Option<u32> {
        self.nth_joint(n, 0)
    }
    /// Line of the `<limit>` of the first `<joint>` named `n`.
    pub(super) fn limit(&self, n: &str) -> Option<u32> {
        self.limits.get(n).copied()
    }
    /// Line of the `k`-th (0-based) `<link>` named `n`.
    pub(super) fn nth_link(&self, n: &str, k: usize) -> Option<u32> {
        self.links
            .get(n)
            .and_then(|v| v.get(k).or(v.first()))
            .copied()
    }
    /// Line of the `k`-th (0-based) `<joint>` named `n`.
    pub(super) fn nth_joint(&self, n: &str, k: usize) -> Option<u32> {
        self.joints
            .get(n)
            .and_then(|v| v.get(k).or(v.first()))
            .copied()
    }
}

/// What [`check_elements`] found: problems, warnings and the repeated
/// elements dropped (byte ranges, blanked by [`strip`]).
pub(super) struct Precheck<'t> {
    file: &'t Path,
    lines: &'t LineIndex,
    /// The problems, each with the line of its element.
    pub(super) problems: Vec<Diagnostic>,
    /// What was accepted with a change (repeated elements dropped).
    pub(super) warnings: Vec<Warning>,
    /// Byte ranges of the repeated elements urdf-rs must not see.
    pub(super) dropped: Vec<Range<usize>>,
}

type XmlNode<'a, 'i> = roxmltree::Node<'a, 'i>;

impl Precheck<'_> {
    fn push(&mut self, n: XmlNode, kind: DiagnosticKind) {
        self.problems.push(Diagnostic {
            file: self.file.to_path_buf(),
            line: Some(self.lines.line(n.range().start)),
            kind,
        });
    }
    fn bad(&mut self, n: XmlNode, message: String) {
        self.push(n, DiagnosticKind::Urdf { message });
    }
    /// The first `<tag>` child of `n`, if any. urdfdom reads only the first
    /// (`FirstChildElement`) of every child it parses, so a repeated one is
    /// dropped as there, with a warning naming what was taken.
    fn once<'a, 'i>(
        &mut self,
        n: XmlNode<'a, 'i>,
        who: &str,
        tag: &str,
    ) -> Option<XmlNode<'a, 'i>> {
        let mut v = n
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == tag);
        let first = v.next()?;
        let first_line = self.lines.line(first.range().start);
        for extra in v {
            self.warnings.push(Warning {
                file: self.file.to_path_buf(),
                line: Some(self.lines.line(extra.range().start)),
                message: format!(
                    "{who} has more than one <{tag}>; the first (line {first_line}) is used and this one ignored, as urdfdom does; remove the extra <{tag}>"
                ),
            });
            self.dropped.push(extra.range());
        }
        Some(first)
    }
    /// Attribute `attr` of `n` as `count` numbers (`count == 1`: a scalar).
    fn number(
        &mut self,
        n: XmlNode,
        who: &str,
        attr: &str,
        count: usize,
        required: bool,
    ) -> Option<Vec<f64>> {
        let tag = n.tag_name().name();
        let Some(v) = n.attribute(attr) else {
            if required {
                self.bad(
                    n,
                    format!("{who} <{tag}> has no {attr} attribute; add {attr}=\"...\""),
                );
            }
            return None;
        };
        let parsed: Result<Vec<f64>, _> = if count == 1 {
            v.trim().parse::<f64>().map(|x| vec![x])
        } else {
            v.split_whitespace().map(str::parse::<f64>).collect()
        };
        match parsed {
            Ok(x) if x.len() == count => Some(x),
            _ => {
                let want = if count == 1 {
                    "a number".to_string()
                } else {
                    format!("{count} space-separated numbers")
                };
                self.bad(n, format!("{who} <{tag}> {attr}=\"{v}\" is not {want}"));
                None
            }
        }
    }
}

/// Checks the `<link>` and `<joint>` elements for what urdf-rs would refuse
/// without naming the element or its line, or would silently misread (it
/// drops the words of a vector that are not numbers, so `xyz="0 abc 0 1"`
/// reads as `0 0 1`): missing names, required elements and attributes,
/// unknown joint types, numbers that do not parse, vectors that are not
/// exactly three numbers, NaN joint limits. A repeated child element is
/// dropped with a warning (the first is used, as urdfdom does).
pub(super) fn check_elements<'t>(
    doc: &roxmltree::Document<'_>,
    lines: &'t LineIndex,
    file: &'t Path,
) -> Precheck<'t> {
    let mut pc = Precheck {
        file,
        lines,
        problems: Vec::new(),
        warnings: Vec::new(),
        dropped: Vec::new(),
    };
    let robot = doc.root_element();
    // urdf-rs: `velocity` has a default (infinity) only from URDF 1.2 on
    let version_1_2 = robot
        .attribute("version")
        .and_then(|v| {
            let (major, minor) = v.trim().split_once('.')?;
            Some((major.parse::<u32>().ok()?, minor.parse::<u32>().ok()?))
        })
        .is_some_and(|v| v >= (1, 2));
    for el in robot.children().filter(|n| n.is_element()) {
        let tag = el.tag_name().name();
        if tag != "link" && tag != "joint" {
            continue;
        }
        let Some(name) = el.attribute("name") else {
            pc.bad(
                el,
                format!("a <{tag}> has no name attribute; add name=\"...\""),
            );
            continue;
        };
        let who = format!("{tag} '{name}'");
        if tag == "link" {
            check_link(&mut pc, el, &who);
        } else {
            check_joint(&mut pc, el, &who, name, version_1_2);
        }
    }
    pc
}

/// A `<link>`'s `<inertial>`: each part once, its numbers finite.
fn check_link(pc: &mut Precheck<'_>, el: roxmltree::Node<'_, '_>, who: &str) {
    let Some(inertial) = pc.once(el, who, "inertial") else {
        return;
    };
    let who = format!("{who} <inertial>");
    if let Some(o) = pc.once(inertial, &who, "origin") {
        pc.number(o, &who, "xyz", 3, false);
        pc.number(o, &who, "rpy", 3, false);
    }
    match pc.once(inertial, &who, "mass") {
        Some(m) => {
            pc.number(m, &who, "value", 1, true);
        }
        None => pc.bad(
            inertial,
            format!("{who} has no <mass>; add <mass value=\"...\"/>"),
        ),
    }
    match pc.once(inertial, &who, "inertia") {
        Some(i) => {
            for a in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
                pc.number(i, &who, a, 1, true);
            }
        }
        None => pc.bad(
            inertial,
            format!("{who} has no <inertia>; add <inertia ixx=\"..\" ixy=\"..\" ixz=\"..\" iyy=\"..\" iyz=\"..\" izz=\"..\"/>"),
        ),
    }
}

/// A `<joint>`: a known type, one parent and child link, and each child
/// element once with its numbers finite.
fn check_joint(
    pc: &mut Precheck<'_>,
    el: roxmltree::Node<'_, '_>,
    who: &str,
    name: &str,
    version_1_2: bool,
) {
    const JOINT_TYPES: [&str; 7] = [
        "revolute",
        "continuous",
        "prismatic",
        "fixed",
        "floating",
        "planar",
        "spherical",
    ];
    match el.attribute("type") {
        None => pc.bad(
            el,
            format!("{who} has no type attribute; add type=\"revolute\" (or continuous, prismatic, fixed)"),
        ),
        Some(t) if !JOINT_TYPES.contains(&t) => pc.push(
            el,
            DiagnosticKind::UnsupportedJointType {
                joint: name.to_string(),
                joint_type: t.to_string(),
            },
        ),
        Some(_) => {}
    }
    for link in ["parent", "child"] {
        match pc.once(el, who, link) {
            Some(n) if n.attribute("link").is_none() => pc.bad(
                n,
                format!("{who} <{link}> has no link attribute; add link=\"...\""),
            ),
            Some(_) => {}
            None => pc.bad(
                el,
                format!("{who} has no <{link}>; add <{link} link=\"...\"/>"),
            ),
        }
    }
    if let Some(o) = pc.once(el, who, "origin") {
        pc.number(o, who, "xyz", 3, false);
        pc.number(o, who, "rpy", 3, false);
    }
    if let Some(a) = pc.once(el, who, "axis") {
        pc.number(a, who, "xyz", 3, true);
    }
    if let Some(l) = pc.once(el, who, "limit") {
        for (a, required) in [
            ("lower", false),
            ("upper", false),
            ("effort", false),
            ("velocity", !version_1_2),
        ] {
            if pc
                .number(l, who, a, 1, required)
                .is_some_and(|x| x[0].is_nan())
            {
                pc.push(
                    l,
                    DiagnosticKind::NonFinite {
                        element: format!("{who} <limit>"),
                        what: a.to_string(),
                    },
                );
            }
        }
    }
    for (tag, attrs) in [
        ("dynamics", &[("damping", false), ("friction", false)][..]),
        ("calibration", &[("rising", false), ("falling", false)][..]),
        ("mimic", &[("multiplier", false), ("offset", false)][..]),
        (
            "safety_controller",
            &[
                ("soft_lower_limit", false),
                ("soft_upper_limit", false),
                ("k_position", false),
                ("k_velocity", true),
            ][..],
        ),
    ] {
        if let Some(n) = pc.once(el, who, tag) {
            for &(a, required) in attrs {
                pc.number(n, who, a, 1, required);
            }
            if tag == "mimic" && n.attribute("joint").is_none() {
                pc.bad(
                    n,
                    format!("{who} <mimic> has no joint attribute; add joint=\"...\""),
                );
            }
        }
    }
}
