//! Typed errors for URDF and sidecar input. Each [`Diagnostic`] names the file,
//! the element (with its line when known) and how to fix it; a
//! [`ModelError`] carries every problem found, not just the first.

use std::fmt;
use std::path::PathBuf;

/// Everything wrong with a model's input files.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError {
    /// The problems, in the order found (at least one).
    pub problems: Vec<Diagnostic>,
}

impl ModelError {
    /// A single-problem error.
    pub fn single(problem: Diagnostic) -> Self {
        ModelError {
            problems: vec![problem],
        }
    }

    /// Whether any problem matches `pred` (handy in tests).
    pub fn has(&self, pred: impl Fn(&DiagnosticKind) -> bool) -> bool {
        self.problems.iter().any(|p| pred(&p.kind))
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, p) in self.problems.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            write!(f, "{p}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ModelError {}

/// One problem in one file.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// The file at fault (URDF or sidecar).
    pub file: PathBuf,
    /// 1-based line of the element, when known.
    pub line: Option<u32>,
    /// What is wrong.
    pub kind: DiagnosticKind,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "error: {}", self.file.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": {}", self.kind)
    }
}

/// Something the loader accepted but changed or could not check, in one file.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// The file (URDF or sidecar).
    pub file: PathBuf,
    /// 1-based line of the element, when known.
    pub line: Option<u32>,
    /// What was accepted and what it means.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "warning: {}", self.file.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// The kinds of problem, each with the element it concerns and a fix.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DiagnosticKind {
    /// The file could not be read.
    #[error("cannot read the file: {message}")]
    Io {
        /// The OS error.
        message: String,
    },
    /// Not well-formed XML.
    #[error("malformed XML: {message}; fix the markup at that position")]
    Xml {
        /// The parser's message.
        message: String,
    },
    /// Well-formed XML that is not a URDF urdf-rs can read.
    #[error(
        "not a valid URDF: {message}; check that element against the URDF specification (numbers as space-separated lists, required attributes present)"
    )]
    Urdf {
        /// The parser's message.
        message: String,
    },
    /// The root element is not `<robot>`.
    #[error("the root element is <{found}>, not <robot>; a URDF file holds one <robot> element")]
    NotRobot {
        /// The element found.
        found: String,
    },
    /// Two links share a name.
    #[error("link '{link}' is defined more than once; give each <link> a unique name")]
    DuplicateLink {
        /// The name.
        link: String,
    },
    /// Two joints share a name.
    #[error("joint '{joint}' is defined more than once; give each <joint> a unique name")]
    DuplicateJoint {
        /// The name.
        joint: String,
    },
    /// A URDF joint type rbdgen does not model.
    #[error(
        "joint '{joint}' has type '{joint_type}', which rbdgen does not support; use revolute, continuous, prismatic or fixed joints (a free or planar base is set by the sidecar's root = \"floating\" | \"planar\", not by a URDF joint)"
    )]
    UnsupportedJointType {
        /// The joint.
        joint: String,
        /// Its type.
        joint_type: String,
    },
    /// A `<mimic>` joint.
    #[error(
        "joint '{joint}' mimics joint '{mimicked}'; <mimic> joints are refused by default: set mimic = \"coupled\" in the sidecar (the joint follows '{mimicked}') or mimic = \"independent\" (its own coordinate), or remove the <mimic> element, or make the joint fixed"
    )]
    Mimic {
        /// The mimicking joint.
        joint: String,
        /// The joint it follows.
        mimicked: String,
    },
    /// A joint names a link that does not exist.
    #[error(
        "joint '{joint}' names {role} link '{link}', but no <link name=\"{link}\"> exists; add the link or correct the name"
    )]
    MissingLink {
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
        /// `parent` or `child`.
        role: &'static str,
    },
    /// A link is the child of several joints.
    #[error(
        "link '{link}' is the child of several joints ({joints}); a URDF is a tree, so each link has at most one parent joint"
    )]
    MultipleParents {
        /// The link.
        link: String,
        /// The joints, comma-separated.
        joints: String,
    },
    /// More than one link has no parent.
    #[error(
        "the URDF has several root links ({roots}); connect every link to one root by joints, or remove the unconnected links"
    )]
    MultipleRoots {
        /// The roots, comma-separated.
        roots: String,
    },
    /// The joints form a cycle.
    #[error(
        "the joints form a cycle through links {links}; a URDF must be a tree: remove one joint of the loop"
    )]
    Cycle {
        /// The links in or below the cycle, comma-separated.
        links: String,
    },
    /// The file has no links.
    #[error("the URDF has no <link>; a robot needs at least a root link")]
    NoLinks,
    /// A moving joint's axis is zero.
    #[error(
        "joint '{joint}' has a zero <axis>; give a nonzero direction, e.g. <axis xyz=\"0 0 1\"/>"
    )]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// A NaN or infinite number.
    #[error("{element}: {what} is not a finite number; write a finite value")]
    NonFinite {
        /// The element, e.g. `joint 'knee' <origin>`.
        element: String,
        /// Which number, e.g. `xyz`.
        what: String,
    },
    /// A negative mass.
    #[error("link '{link}' has negative mass {mass}; masses must be >= 0")]
    NegativeMass {
        /// The link.
        link: String,
        /// The mass given.
        mass: f64,
    },
    /// A rotational inertia that is not positive semi-definite.
    ///
    /// The rule: the tensor is rejected when its smallest eigenvalue is below
    /// `-(1e-9 × scale + 1e-12)` kg·m², where `scale` is the largest |entry|
    /// of the six URDF numbers. The relative part absorbs round-off on a real
    /// tensor; the absolute floor accepts rounding noise on negligible
    /// tensors (e.g. iCub's all-but-zero inertias with eigenvalues of -1e-20).
    #[error(
        "link '{link}' has an <inertia> that is not positive semi-definite (smallest eigenvalue {min_eigenvalue:e} < -(1e-9 x largest |entry| + 1e-12) kg m^2); give a physical inertia tensor (ixx, iyy, izz >= 0 and products small enough)"
    )]
    BadInertia {
        /// The link.
        link: String,
        /// The offending eigenvalue.
        min_eigenvalue: f64,
    },
    /// A coordinate moves no mass: the mass matrix would be singular.
    #[error(
        "joint '{joint}' moves no mass (the links below it carry no mass, or no inertia about its axis), so the mass matrix is singular; give the child links an <inertial>, or make the joint fixed"
    )]
    SingularMass {
        /// The coordinate.
        joint: String,
    },
    /// The robot has no coordinates: every joint is fixed and the root is fixed.
    #[error(
        "the robot has no moving joints (every joint is fixed and the root is fixed), so it has no coordinates to evaluate; make a joint revolute, continuous or prismatic, or give it a moving root (sidecar root = \"planar\" or \"floating\", or --root)"
    )]
    NoCoordinates,
    /// The XML nests deeper than the loader accepts.
    #[error(
        "the XML nests elements more than {limit} levels deep (a URDF needs fewer than 20); remove the deep nesting (it is often generated or hostile), e.g. the element starting here"
    )]
    TooDeep {
        /// The limit.
        limit: usize,
    },
    /// The XML has more elements than the loader accepts.
    #[error(
        "the file has more than {limit} XML elements; a URDF needs far fewer: remove the bulk (generated markup, inlined meshes), e.g. from the element starting here"
    )]
    TooManyElements {
        /// The limit.
        limit: usize,
    },
    /// The file is larger than the loader accepts.
    #[error(
        "the file is {bytes} bytes, more than the {limit} a URDF or sidecar can be; strip inlined meshes and generated markup"
    )]
    TooLarge {
        /// The file's size.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// A finite number whose dynamics cannot be represented (too large, or
    /// too small to be anything but zero).
    #[error("{element}: {what} = {value:e} is out of range: {rule}")]
    OutOfRange {
        /// The element, e.g. `link 'arm' <inertial>`.
        element: String,
        /// Which number, e.g. `<mass> value`.
        what: String,
        /// The value given.
        value: f64,
        /// The accepted range and the fix.
        rule: String,
    },
    /// A URDF joint has the name of a root-chain coordinate.
    #[error(
        "joint '{joint}' has the name of the {root} root's coordinate '{joint}', so two coordinates would share it; rename the joint (coordinate names are joint names, and the {root} root adds {chain})"
    )]
    DuplicateCoordinate {
        /// The joint.
        joint: String,
        /// The root kind.
        root: &'static str,
        /// The root chain's coordinate names, comma-separated.
        chain: String,
    },
    /// A `<limit>` that contradicts itself.
    #[error("joint '{joint}' <limit>: {message}")]
    BadLimit {
        /// The joint.
        joint: String,
        /// What is wrong and the fix.
        message: String,
    },
    /// The sidecar is not valid TOML or has unknown keys.
    #[error(
        "invalid sidecar: {message}; the sidecar holds root, mimic, inertia, massless (strings), actuated (a list of joint names), armature (a number or a table by joint name), [[contacts]] tables with name, link, point, axes, and [[frames]] tables with name, link, point (README.md, \"Models and sidecars\")"
    )]
    Sidecar {
        /// The parser's message.
        message: String,
    },
    /// A key that is not a sidecar key.
    #[error("`{key}` is not a sidecar key; {fix}")]
    SidecarKey {
        /// The key, with its table (`contacts[0].pont`).
        key: String,
        /// The closest key (or "remove it") and the keys of its table.
        fix: String,
    },
    /// A contact or frame name outside the documented character set.
    #[error(
        "{what} name {name} is not a valid name ({reason}): names are 1 to 64 characters from A-Z, a-z, 0-9, '_' and '-', as they head trajectory columns (f.NAME.x); {fix}"
    )]
    SidecarName {
        /// `contact` or `frame`.
        what: &'static str,
        /// The name, quoted and escaped.
        name: String,
        /// What breaks the rule, then how to fix it.
        reason: String,
        /// How to fix it (a `name = ...` when the name defaulted to the link's).
        fix: &'static str,
    },
    /// The sidecar's root kind is unknown.
    #[error("root = \"{given}\" is not a root kind; use \"fixed\", \"planar\" or \"floating\"")]
    SidecarRoot {
        /// The value given.
        given: String,
    },
    /// The sidecar's mimic policy is unknown.
    #[error(
        "mimic = \"{given}\" is not a mimic policy; use \"reject\", \"independent\" or \"coupled\""
    )]
    SidecarMimic {
        /// The value given.
        given: String,
    },
    /// The sidecar's inertia policy is unknown.
    #[error(
        "inertia = \"{given}\" is not an inertia policy; use \"strict\" (refuse non-physical tensors), \"keep\" (use them as given) or \"project\" (nearest positive semi-definite tensor)"
    )]
    SidecarInertia {
        /// The value given.
        given: String,
    },
    /// The sidecar's massless-subtree policy is unknown.
    #[error(
        "massless = \"{given}\" is not a policy; use \"reject\" (refuse joints that move no mass) or \"allow\" (load them: inverse dynamics work, what inverts the mass matrix refuses)"
    )]
    SidecarMassless {
        /// The value given.
        given: String,
    },
    /// An armature that is negative, not finite or out of range.
    #[error(
        "armature of '{joint}' is {value:e}; give a finite rotor inertia in [0, 1e12] (kg m^2, or kg on a prismatic joint; '*' is the default for every actuated joint)"
    )]
    SidecarArmature {
        /// The joint (`*` for the default).
        joint: String,
        /// The value given.
        value: f64,
    },
    /// The sidecar's armature names a joint that is not a coordinate.
    #[error(
        "[armature] names joint '{joint}', which is not a coordinate of this model (coordinates: {known}); {fix}"
    )]
    UnknownArmatureJoint {
        /// The name.
        joint: String,
        /// The coordinate names, comma-separated.
        known: String,
        /// The closest coordinate name, or what to write.
        fix: String,
    },
    /// A coupled `<mimic>` that cannot be resolved.
    #[error("joint '{joint}' <mimic joint=\"{leader}\">: {message}")]
    BadMimic {
        /// The mimic joint.
        joint: String,
        /// The joint it names.
        leader: String,
        /// What is wrong and the fix.
        message: String,
    },
    /// A contact names a link the URDF does not have.
    #[error("contact '{contact}' names link '{link}', which the URDF does not have; {hint}")]
    UnknownContactLink {
        /// The contact.
        contact: String,
        /// The link.
        link: String,
        /// The closest link name and the URDF's links.
        hint: String,
    },
    /// Invalid contact axes.
    #[error(
        "contact '{contact}': axes \"{given}\" is not valid; write letters from x, y, z in order, e.g. \"xyz\" or \"xz\""
    )]
    ContactAxes {
        /// The contact.
        contact: String,
        /// The value given.
        given: String,
    },
    /// A contact point with NaN/inf.
    #[error("contact '{contact}': point is not finite; write three finite numbers")]
    ContactPoint {
        /// The contact.
        contact: String,
    },
    /// Two contacts share a name.
    #[error("contact '{contact}' is declared more than once; give each contact a unique name")]
    DuplicateContact {
        /// The contact.
        contact: String,
    },
    /// A frame names a link the URDF does not have.
    #[error("frame '{frame}' names link '{link}', which the URDF does not have; {hint}")]
    UnknownFrameLink {
        /// The frame.
        frame: String,
        /// The link.
        link: String,
        /// The closest link name and the URDF's links.
        hint: String,
    },
    /// A frame point with NaN/inf.
    #[error("frame '{frame}': point is not finite; write three finite numbers")]
    FramePoint {
        /// The frame.
        frame: String,
    },
    /// A frame shares its name with another frame or a contact.
    #[error(
        "frame '{frame}' has the name of another frame or of a contact; give each frame a name no contact or other frame has"
    )]
    DuplicateFrame {
        /// The frame.
        frame: String,
    },
    /// More frames than the loader accepts.
    #[error(
        "the sidecar declares {count} [[frames]], more than the {limit} accepted; keep the frames your costs use"
    )]
    TooManyFrames {
        /// Frames declared.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// `actuated` names a joint that is not a coordinate.
    #[error(
        "actuated joint '{joint}' is not a moving joint of this model (coordinates: {known}); {fix}"
    )]
    UnknownActuatedJoint {
        /// The name.
        joint: String,
        /// The coordinate names, comma-separated.
        known: String,
        /// The closest coordinate name, or what to write.
        fix: String,
    },
}
