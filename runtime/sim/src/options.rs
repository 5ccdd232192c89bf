//! [`PlantOptions`]: the plant's settings, and the disturbances it applies
//! (pushes, sensor noise).

/// The plant's settings. `Default` gives a 1 ms step, the ground at
/// `z = 0`, μ = 0.7, no fall detection, no noise, no push, a log of every
/// step (up to 20 000 records).
#[derive(Clone, Debug, PartialEq)]
pub struct PlantOptions {
    /// Fine step (s), > 0.
    pub dt: f64,
    /// Height of the (flat, horizontal) ground, world z (m).
    pub ground_height: f64,
    /// Friction coefficient μ: only for slip reports, the model never slides.
    pub friction: f64,
    /// When the robot counts as fallen.
    pub fall: FallOptions,
    /// Noise on the state the controller reads ([`crate::Plant::measure`]).
    pub noise: Option<SensorNoise>,
    /// Pushes, applied at the first step starting at or after their time.
    pub pushes: Vec<Push>,
    /// What the log keeps.
    pub log: LogOptions,
    /// Events kept ([`crate::Plant::events`]); later ones are counted, not kept.
    pub max_events: usize,
}

impl Default for PlantOptions {
    fn default() -> Self {
        PlantOptions {
            dt: 1e-3,
            ground_height: 0.0,
            friction: 0.7,
            fall: FallOptions::default(),
            noise: None,
            pushes: Vec::new(),
            log: LogOptions::default(),
            max_events: 4096,
        }
    }
}

/// Fall detection, checked after every step; each test is off when `None`
/// (the default). The trunk is the root body (floating or planar roots).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FallOptions {
    /// Fallen when the root's height coordinate (`root_z`) is below this (m).
    pub min_trunk_height: Option<f64>,
    /// Fallen when the trunk's tilt, the angle between its z axis and the
    /// world's (roll and pitch together: `acos(cos root_ry · cos root_rx)`;
    /// `|root_ry|` for a planar root), exceeds this (rad).
    pub max_tilt: Option<f64>,
}

/// A push: at `time`, the trunk's linear velocity changes by `dv` (m/s,
/// world axes). See [`crate::Plant::apply_push`] for exactly what is applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Push {
    /// When (s).
    pub time: f64,
    /// The velocity change (m/s, world x, y, z; y must be 0 on a planar root).
    pub dv: [f64; 3],
}

/// Seeded Gaussian noise on the measured state: `q_meas = q + σ_q ⊙ n`,
/// `v_meas = v + σ_v ⊙ n`, `n` standard normal ([`rbdgen_runtime::util::Normal`]),
/// a new draw at every [`crate::Plant::measure`]. The same seed gives the
/// same draws.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorNoise {
    /// Standard deviation per coordinate of `q` (length nv).
    pub q_std: Vec<f64>,
    /// Standard deviation per coordinate of `v` (length nv).
    pub v_std: Vec<f64>,
    /// The generator's seed.
    pub seed: u64,
}

impl SensorNoise {
    /// The same deviations on every coordinate.
    pub fn uniform(nv: usize, q_std: f64, v_std: f64, seed: u64) -> Self {
        SensorNoise {
            q_std: vec![q_std; nv],
            v_std: vec![v_std; nv],
            seed,
        }
    }
}

/// What the log keeps: a record every `every` fine steps (0: no log), at
/// most `capacity` records (allocated at construction; later records are
/// counted in [`crate::Log::dropped`], not kept).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogOptions {
    /// Fine steps per record (1: every step; e.g. 10 for a 100 Hz tick at 1 ms).
    pub every: usize,
    /// Records kept at most.
    pub capacity: usize,
}

impl Default for LogOptions {
    fn default() -> Self {
        LogOptions {
            every: 1,
            capacity: 20_000,
        }
    }
}
