//! What a plant reports: its [`Status`], [`Event`]s, per-contact
//! [`SlipStats`] and the decimated [`Log`].

/// Why the plant says the robot fell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FallReason {
    /// The root's height coordinate went below `min_trunk_height`.
    TrunkLow {
        /// `root_z` (m).
        height: f64,
    },
    /// The trunk tilted beyond `max_tilt`.
    TrunkTilt {
        /// The tilt (rad).
        tilt: f64,
    },
    /// A watched non-foot frame went below the ground.
    FrameBelowGround {
        /// Its index among the robot's task-space frames ([`crate::Plant::frame_name`]).
        frame: usize,
        /// Its height (m).
        height: f64,
    },
}

/// Whether the plant still runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Running.
    Running,
    /// Stopped: the robot fell at `time` (s). Further steps do nothing.
    Fallen {
        /// Why.
        reason: FallReason,
        /// When (s).
        time: f64,
    },
}

/// What happened, with the contact's index in the robot's contact order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventKind {
    /// A foot reached the ground and became active through the impact map
    /// (or rejoined at rest, on the ground, with zero impulse).
    Touchdown {
        /// The contact.
        contact: usize,
        /// Its normal impulse `Λ_z` (N·s).
        impulse: f64,
    },
    /// An active foot left the contact set: its normal force (or impulse)
    /// would have pulled.
    LiftOff {
        /// The contact.
        contact: usize,
    },
    /// An active foot's force left the friction cone (`|f_t| > μ f_n`).
    SlipStart {
        /// The contact.
        contact: usize,
        /// `|f_t| / (μ f_n)` at that step.
        ratio: f64,
    },
    /// Its force came back inside the cone (or the foot lifted off).
    SlipEnd {
        /// The contact.
        contact: usize,
    },
    /// A push was applied.
    Push {
        /// The requested trunk velocity change (m/s).
        requested: [f64; 3],
        /// The root's translational velocity change after the stance feet's
        /// projection (m/s; equal to `requested` in flight).
        applied: [f64; 3],
    },
    /// The robot fell; the plant stopped.
    Fall(FallReason),
}

/// An event at a time (s: the end of the step it happened in; a push's the
/// start of its step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    /// When (s).
    pub time: f64,
    /// What.
    pub kind: EventKind,
}

/// Friction-cone use of one contact over the run: how many steps its
/// force was outside the cone, and the largest `|f_t| / (μ f_n)` seen.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlipStats {
    /// Active steps with `|f_t| > μ f_n`.
    pub steps_outside: u64,
    /// Active steps.
    pub steps_active: u64,
    /// The largest `|f_t| / (μ f_n)` over active steps.
    pub max_ratio: f64,
}

/// The decimated log, allocated at construction. Record `i` holds the
/// state at its time, the control and contact forces that acted over the
/// step ending there, and the active set after that step (touchdowns
/// included).
#[derive(Clone, Debug)]
pub struct Log {
    pub(crate) every: usize,
    pub(crate) capacity: usize,
    nv: usize,
    nu: usize,
    contacts: usize,
    rows: usize,
    time: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    u: Vec<f64>,
    active: Vec<bool>,
    forces: Vec<f64>,
    /// Records not kept because the log was full.
    pub dropped: usize,
}

/// One log record, borrowed.
#[derive(Clone, Copy, Debug)]
pub struct Record<'a> {
    /// Time (s).
    pub time: f64,
    /// Coordinates.
    pub q: &'a [f64],
    /// Velocities.
    pub v: &'a [f64],
    /// The control applied over the step (actuated coordinates' order).
    pub u: &'a [f64],
    /// Per contact, whether it is active.
    pub active: &'a [bool],
    /// Contact forces over the step, all contact rows (contact-then-axis,
    /// world axes, N), zero for inactive contacts.
    pub forces: &'a [f64],
}

impl Log {
    pub(crate) fn new(
        every: usize,
        capacity: usize,
        sizes: [usize; 4], // nv, nu, contacts, rows
    ) -> Self {
        let [nv, nu, contacts, rows] = sizes;
        let cap = if every == 0 { 0 } else { capacity };
        Log {
            every,
            capacity: cap,
            nv,
            nu,
            contacts,
            rows,
            time: Vec::with_capacity(cap),
            q: Vec::with_capacity(cap * nv),
            v: Vec::with_capacity(cap * nv),
            u: Vec::with_capacity(cap * nu),
            active: Vec::with_capacity(cap * contacts),
            forces: Vec::with_capacity(cap * rows),
            dropped: 0,
        }
    }

    /// Appends a record (never past the capacity: no allocation).
    pub(crate) fn push(&mut self, r: Record<'_>) {
        if self.time.len() >= self.capacity {
            self.dropped += 1;
            return;
        }
        self.time.push(r.time);
        self.q.extend_from_slice(r.q);
        self.v.extend_from_slice(r.v);
        self.u.extend_from_slice(r.u);
        self.active.extend_from_slice(r.active);
        self.forces.extend_from_slice(r.forces);
    }

    /// Records kept.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether no record is kept.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Fine steps per record.
    pub fn every(&self) -> usize {
        self.every
    }

    /// Record `i` (panics past [`Log::len`]).
    pub fn record(&self, i: usize) -> Record<'_> {
        let (nv, nu, nc, nr) = (self.nv, self.nu, self.contacts, self.rows);
        Record {
            time: self.time[i],
            q: &self.q[i * nv..(i + 1) * nv],
            v: &self.v[i * nv..(i + 1) * nv],
            u: &self.u[i * nu..(i + 1) * nu],
            active: &self.active[i * nc..(i + 1) * nc],
            forces: &self.forces[i * nr..(i + 1) * nr],
        }
    }

    /// Every record, in time order.
    pub fn records(&self) -> impl Iterator<Item = Record<'_>> {
        (0..self.len()).map(|i| self.record(i))
    }
}
