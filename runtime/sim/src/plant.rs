//! [`Plant`]: the state, its settings, construction and the accessors.
//! The step is in `step.rs`, fall detection in `watch.rs`.

use crate::modes::{Layout, Mode, all_modes};
use crate::record::{Event, EventKind, Log, SlipStats, Status};
use crate::watch::FrameWatch;
use crate::{PlantError, PlantOptions, Push};
use rbdgen_runtime::util::Normal;
use rbdgen_runtime::{Contact, Robot, RootKind};

/// Feet at most this far above the ground (m) start active.
pub const INITIAL_CONTACT_TOL: f64 = 1e-6;

/// A robot's true dynamics, integrated at a fine step under a controller's
/// torques: semi-implicit Euler over the KKT contact dynamics of the
/// active contacts, touchdowns through the plastic impact map when a foot
/// reaches the ground, lift-off when its normal force would pull. See the
/// crate docs for what it models and what not.
pub struct Plant<R> {
    pub(crate) full: R,
    pub(crate) modes: Vec<Mode<R>>,
    pub(crate) layout: Layout,
    pub(crate) root: RootKind,
    pub(crate) dt: f64,
    pub(crate) ground: f64,
    pub(crate) mu: f64,
    pub(crate) fall: crate::FallOptions,
    pub(crate) watch: Option<FrameWatch<R>>,
    pub(crate) q: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) t: f64,
    pub(crate) steps: u64,
    /// Active contacts, bit `k` = contact `k`.
    pub(crate) mask: usize,
    pub(crate) tau: Vec<f64>,
    pub(crate) u: Vec<f64>,
    /// Contact positions (all rows) at `q`, and at the step's new `q`.
    pub(crate) pos: Vec<f64>,
    pub(crate) pos_next: Vec<f64>,
    /// Contact forces of the last step, all rows.
    pub(crate) forces: Vec<f64>,
    pub(crate) kkt_b: Vec<f64>,
    pub(crate) jc_full: nalgebra::DMatrix<f64>,
    pub(crate) drift_full: Vec<f64>,
    pub(crate) saved_q: Vec<f64>,
    pub(crate) saved_v: Vec<f64>,
    pub(crate) kkt_c: Vec<f64>,
    pub(crate) active_flags: Vec<bool>,
    pub(crate) slipping: Vec<bool>,
    pub(crate) slip: Vec<SlipStats>,
    pub(crate) pushes: Vec<Push>,
    pub(crate) next_push: usize,
    pub(crate) noise: Option<(Normal, Vec<f64>, Vec<f64>)>,
    pub(crate) x_meas: Vec<f64>,
    pub(crate) u_policy: Vec<f64>,
    pub(crate) events: Vec<Event>,
    pub(crate) max_events: usize,
    pub(crate) events_dropped: usize,
    pub(crate) log: Log,
    pub(crate) status: Status,
}

/// The root kind a robot's coordinate names spell.
fn root_kind<R: Robot>(r: &R) -> RootKind {
    let name = |i: usize| (i < r.nv()).then(|| r.coordinate_name(i));
    match (name(0), name(1)) {
        (Some("root_x"), Some("root_y")) => RootKind::Floating,
        (Some("root_x"), Some("root_z")) => RootKind::Planar,
        _ => RootKind::Fixed,
    }
}

impl<R: Robot + Clone> Plant<R> {
    /// A plant of `robot` (its own contacts are the ones that can touch the
    /// ground) at state `(q0, v0)`, time 0. Contacts at most
    /// [`INITIAL_CONTACT_TOL`] above the ground start active and `v0` is
    /// projected through their impact map (touchdown events at t = 0).
    /// Allocates everything the steps need.
    pub fn new(
        robot: R,
        q0: &[f64],
        v0: &[f64],
        options: PlantOptions,
    ) -> Result<Self, PlantError> {
        let nv = robot.nv();
        for (what, x) in [("q0", q0), ("v0", v0)] {
            if x.len() != nv {
                return Err(PlantError::Size {
                    what,
                    expected: nv,
                    got: x.len(),
                });
            }
        }
        let root = root_kind(&robot);
        check_options(&options, root, nv)?;
        let layout = Layout::new(robot.contacts())?;
        let modes = all_modes(&robot, &layout)?;
        let (n, rows, nu) = (layout.n(), layout.rows, robot.actuated().len());
        let noise = options
            .noise
            .as_ref()
            .map(|s| (Normal::new(s.seed), s.q_std.clone(), s.v_std.clone()));
        let mut pushes = options.pushes.clone();
        pushes.sort_by(|a, b| a.time.total_cmp(&b.time));
        let mut plant = Plant {
            full: robot,
            modes,
            root,
            dt: options.dt,
            ground: options.ground_height,
            mu: options.friction,
            fall: options.fall.clone(),
            watch: None,
            q: q0.to_vec(),
            v: v0.to_vec(),
            t: 0.0,
            steps: 0,
            mask: 0,
            tau: vec![0.0; nv],
            u: vec![0.0; nu],
            pos: vec![0.0; rows],
            pos_next: vec![0.0; rows],
            forces: vec![0.0; rows],
            kkt_b: vec![0.0; nv],
            jc_full: nalgebra::DMatrix::zeros(rows, nv),
            drift_full: vec![0.0; rows],
            saved_q: vec![0.0; nv],
            saved_v: vec![0.0; nv],
            kkt_c: vec![0.0; rows],
            active_flags: vec![false; n],
            slipping: vec![false; n],
            slip: vec![SlipStats::default(); n],
            pushes,
            next_push: 0,
            noise,
            x_meas: vec![0.0; 2 * nv],
            u_policy: vec![0.0; nu],
            events: Vec::with_capacity(options.max_events),
            max_events: options.max_events,
            events_dropped: 0,
            log: Log::new(options.log.every, options.log.capacity, [nv, nu, n, rows]),
            status: Status::Running,
            layout,
        };
        plant.check_finite("q0", "v0")?;
        plant.initial_contacts()?;
        Ok(plant)
    }

    /// Activates the feet on the ground at `q0` (impact map on `v0`).
    fn initial_contacts(&mut self) -> Result<(), PlantError> {
        self.full.contact_positions(&self.q, &mut self.pos);
        let mut new = 0;
        for (k, &z) in self.layout.z.iter().enumerate() {
            if self.pos[z] <= self.ground + INITIAL_CONTACT_TOL {
                new |= 1 << k;
            }
        }
        self.touch_down(new)
    }
}

impl<R: Robot> Plant<R> {
    /// Records an event (counted, not kept, past `max_events`).
    pub(crate) fn event(&mut self, time: f64, kind: EventKind) {
        if self.events.len() < self.max_events {
            self.events.push(Event { time, kind });
        } else {
            self.events_dropped += 1;
        }
    }

    /// Index of the root's height coordinate and of its pitch and roll.
    pub(crate) fn root_indices(&self) -> Option<(usize, usize, Option<usize>)> {
        match self.root {
            RootKind::Fixed => None,
            RootKind::Planar => Some((1, 2, None)),
            RootKind::Floating => Some((2, 4, Some(5))),
        }
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.t
    }
    /// Fine steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// The fine step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The true coordinates.
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// The true velocities.
    pub fn v(&self) -> &[f64] {
        &self.v
    }
    /// The robot the plant integrates (the "true" robot).
    pub fn robot(&self) -> &R {
        &self.full
    }
    /// The robot's contacts (the indices events and masks use).
    pub fn contacts(&self) -> &[Contact] {
        self.full.contacts()
    }
    /// Whether contact `k` is active.
    pub fn is_active(&self, k: usize) -> bool {
        self.mask & (1 << k) != 0
    }
    /// The active contacts as a bit mask (bit `k` = contact `k`).
    pub fn active_mask(&self) -> usize {
        self.mask
    }
    /// Contact forces of the last step (N, world axes), all contact rows in
    /// contact-then-axis order, zero for inactive contacts.
    pub fn contact_forces(&self) -> &[f64] {
        &self.forces
    }
    /// Each contact's normal (z) force of the last step (N).
    pub fn normal_force(&self, k: usize) -> f64 {
        self.forces[self.layout.z[k]]
    }
    /// The control applied over the last step.
    pub fn last_control(&self) -> &[f64] {
        &self.u
    }
    /// Running, or fallen (why, when).
    pub fn status(&self) -> Status {
        self.status
    }
    /// The events kept so far, in time order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }
    /// Events not kept because `max_events` were.
    pub fn events_dropped(&self) -> usize {
        self.events_dropped
    }
    /// Per contact, its friction-cone statistics.
    pub fn slip_stats(&self) -> &[SlipStats] {
        &self.slip
    }
    /// The log.
    pub fn log(&self) -> &Log {
        &self.log
    }

    /// The state the controller reads, `x = [q; v]` plus the sensor noise
    /// (a new draw per call; the true state without noise options).
    pub fn measure(&mut self) -> &[f64] {
        let nv = self.q.len();
        let (xq, xv) = self.x_meas.split_at_mut(nv);
        xq.copy_from_slice(&self.q);
        xv.copy_from_slice(&self.v);
        if let Some((normal, sq, sv)) = &mut self.noise {
            for (x, s) in xq
                .iter_mut()
                .zip(sq.iter())
                .chain(xv.iter_mut().zip(sv.iter()))
            {
                *x += s * normal.sample();
            }
        }
        &self.x_meas
    }

    /// `"q[name]"` / `"v[name]"` of the first non-finite entry.
    pub(crate) fn check_finite(&self, q: &str, v: &str) -> Result<(), PlantError> {
        for (label, x) in [(q, &self.q), (v, &self.v)] {
            if let Some(i) = x.iter().position(|e| !e.is_finite()) {
                return Err(PlantError::NonFinite {
                    quantity: format!("{label}[{}]", self.full.coordinate_name(i)),
                    time: self.t,
                });
            }
        }
        Ok(())
    }
}

fn bad(option: &'static str, why: String) -> PlantError {
    PlantError::Option { option, why }
}

/// Every option in its range.
fn check_options(o: &PlantOptions, root: RootKind, nv: usize) -> Result<(), PlantError> {
    if !(o.dt.is_finite() && o.dt > 0.0) {
        return Err(bad("dt", format!("{} is not a positive step (s)", o.dt)));
    }
    if !o.ground_height.is_finite() {
        return Err(bad("ground_height", "must be finite".into()));
    }
    if !(o.friction.is_finite() && o.friction >= 0.0) {
        return Err(bad(
            "friction",
            format!("{} is not a friction coefficient ≥ 0", o.friction),
        ));
    }
    let trunk = o.fall.min_trunk_height.is_some() || o.fall.max_tilt.is_some();
    if root == RootKind::Fixed && (trunk || !o.pushes.is_empty()) {
        return Err(bad(
            "fall / pushes",
            "a fixed-root robot has no trunk to watch or push: leave min_trunk_height, max_tilt and pushes empty".into(),
        ));
    }
    let finite = |x: Option<f64>| x.is_none_or(f64::is_finite);
    if !finite(o.fall.min_trunk_height) || !finite(o.fall.max_tilt) {
        return Err(bad("fall", "thresholds must be finite".into()));
    }
    for p in &o.pushes {
        if !(p.time.is_finite() && p.dv.iter().all(|x| x.is_finite())) {
            return Err(bad("pushes", format!("{p:?} is not finite")));
        }
        if root == RootKind::Planar && p.dv[1] != 0.0 {
            return Err(bad(
                "pushes",
                format!("{p:?}: a planar root has no y velocity; give dv[1] = 0"),
            ));
        }
    }
    if let Some(s) = &o.noise {
        for (what, std) in [("noise.q_std", &s.q_std), ("noise.v_std", &s.v_std)] {
            if std.len() != nv {
                return Err(PlantError::Size {
                    what,
                    expected: nv,
                    got: std.len(),
                });
            }
            if std.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(bad(
                    "noise",
                    "standard deviations must be finite and ≥ 0".into(),
                ));
            }
        }
    }
    Ok(())
}
