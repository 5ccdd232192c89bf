//! One fine step of the [`Plant`] (semi-implicit Euler over the active
//! contacts' KKT dynamics), lift-off, touchdown, slip reports and pushes.

use crate::record::{EventKind, Record, Status};
use crate::{Plant, PlantError};
use rbdgen_runtime::{Robot, RootKind};

impl<R: Robot> Plant<R> {
    /// One fine step under control `u` (the actuated coordinates' forces,
    /// in [`Robot::actuated`] order), from `t` to `t + dt`:
    ///
    /// 1. pushes due at this step ([`crate::Push`]) are applied;
    /// 2. forward contact dynamics with the active contacts; while an active
    ///    contact's normal force is negative, the most negative one lifts
    ///    off and the step is re-solved;
    /// 3. `v ← v + dt q̈`, projected so the active feet's velocities are zero
    ///    (the impact map of the active set at `q`, from the same
    ///    factorization: the acceleration constraint alone lets them drift),
    ///    then `q ← q + dt v`;
    /// 4. every inactive foot that is now at or below the ground and moved
    ///    down this step touches down: the plastic impact map of the new
    ///    active set at the new `q` (a foot whose normal impulse would pull
    ///    is released instead);
    /// 5. slip is reported, the fall detector runs, the log records.
    ///
    /// Allocation-free. Once the robot has fallen, a step does nothing and
    /// returns the fall. On an error the state is that before the step.
    pub fn step(&mut self, u: &[f64]) -> Result<Status, PlantError> {
        if let Status::Fallen { .. } = self.status {
            return Ok(self.status);
        }
        if u.len() != self.u.len() {
            return Err(PlantError::Size {
                what: "u",
                expected: self.u.len(),
                got: u.len(),
            });
        }
        if let Some(k) = u.iter().position(|x| !x.is_finite()) {
            let i = self.full.actuated()[k];
            return Err(PlantError::NonFinite {
                quantity: format!("u[{}]", self.full.coordinate_name(i)),
                time: self.t,
            });
        }
        let (mask, t) = (self.mask, self.t);
        self.saved_q.copy_from_slice(&self.q);
        self.saved_v.copy_from_slice(&self.v);
        let result = self.advance_state(u);
        if result.is_err() {
            // restore the state before the step
            self.q.copy_from_slice(&self.saved_q);
            self.v.copy_from_slice(&self.saved_v);
            (self.mask, self.t) = (mask, t);
        }
        result?;
        self.steps += 1;
        self.t = self.steps as f64 * self.dt;
        std::mem::swap(&mut self.pos, &mut self.pos_next);
        self.slip_report();
        if let Some(reason) = self.fallen() {
            self.status = Status::Fallen {
                reason,
                time: self.t,
            };
            self.event(self.t, EventKind::Fall(reason));
        }
        self.record();
        Ok(self.status)
    }

    /// Steps 1–4 of [`Plant::step`].
    fn advance_state(&mut self, u: &[f64]) -> Result<(), PlantError> {
        self.u.copy_from_slice(u);
        self.tau.iter_mut().for_each(|x| *x = 0.0);
        for (k, &i) in self.full.actuated().iter().enumerate() {
            self.tau[i] = u[k];
        }
        while let Some(p) = self.pushes.get(self.next_push).copied() {
            if self.t + 0.5 * self.dt <= p.time {
                break;
            }
            self.next_push += 1;
            self.apply_push(p.dv)?;
        }
        self.forward()?;
        self.integrate();
        self.check_finite("q", "v")?;
        // touchdowns at the new q
        self.full.contact_positions(&self.q, &mut self.pos_next);
        let mut new = 0;
        for (k, &z) in self.layout.z.iter().enumerate() {
            let (before, after) = (self.pos[z], self.pos_next[z]);
            if self.mask & (1 << k) == 0 && after <= self.ground && after < before {
                new |= 1 << k;
            }
        }
        let t_end = (self.steps + 1) as f64 * self.dt;
        self.touch_down_at(new, t_end)?;
        self.check_finite("q", "v")
    }

    /// Forward dynamics with the active set, releasing pulling contacts;
    /// the forces into `self.forces`.
    fn forward(&mut self) -> Result<(), PlantError> {
        loop {
            let mode = &mut self.modes[self.mask];
            mode.dynamics
                .forward(&mut mode.robot, &self.q, &self.v, &self.tau)
                .map_err(|source| PlantError::Dynamics {
                    during: "forward dynamics",
                    time: self.t,
                    source,
                })?;
            let Some(k) = mode.most_negative(mode.dynamics.lambda.as_slice()) else {
                break;
            };
            self.mask &= !(1 << k);
            self.event(self.t, EventKind::LiftOff { contact: k });
        }
        let mode = &self.modes[self.mask];
        self.forces.iter_mut().for_each(|x| *x = 0.0);
        for (&r, &f) in mode.full_row.iter().zip(mode.dynamics.lambda.iter()) {
            self.forces[r] = f;
        }
        Ok(())
    }

    /// `v ← v + dt q̈`, projected onto the active feet's null velocity; `q ← q + dt v`.
    fn integrate(&mut self) {
        let mode = &self.modes[self.mask];
        let dyn_ = &mode.dynamics;
        for (v, a) in self.v.iter_mut().zip(dyn_.qdd.iter()) {
            *v += self.dt * a;
        }
        let nc = dyn_.nc();
        if nc > 0 {
            // K [x; y] = [0; Jc v] gives x = -H⁻¹Jcᵀ (Jc H⁻¹ Jcᵀ)⁻¹ Jc v:
            // v + x is v's H-metric projection onto Jc v = 0
            let jc = dyn_.contact_jacobian();
            let c = &mut self.kkt_c[..nc];
            for (r, cr) in c.iter_mut().enumerate() {
                *cr = (0..self.v.len()).map(|k| jc[(r, k)] * self.v[k]).sum();
            }
            let b = &mut self.kkt_b;
            b.iter_mut().for_each(|x| *x = 0.0);
            dyn_.solve_kkt_in_place(b, c);
            for (v, x) in self.v.iter_mut().zip(b.iter()) {
                *v += x;
            }
        }
        for (q, v) in self.q.iter_mut().zip(&self.v) {
            *q += self.dt * v;
        }
    }

    /// Touchdown of the contacts in `new` at the current state (time 0 for
    /// the initial state).
    pub(crate) fn touch_down(&mut self, new: usize) -> Result<(), PlantError> {
        self.touch_down_at(new, self.t)
    }

    fn touch_down_at(&mut self, mut new: usize, time: f64) -> Result<(), PlantError> {
        if new == 0 {
            return Ok(());
        }
        self.mask |= new;
        loop {
            let mode = &mut self.modes[self.mask];
            mode.dynamics
                .impact(&mut mode.robot, &self.q, &self.v)
                .map_err(|source| PlantError::Dynamics {
                    during: "touchdown impact",
                    time,
                    source,
                })?;
            let Some(k) = mode.most_negative(mode.dynamics.impulse.as_slice()) else {
                break;
            };
            self.mask &= !(1 << k);
            if new & (1 << k) != 0 {
                new &= !(1 << k);
            } else {
                self.event(time, EventKind::LiftOff { contact: k });
            }
        }
        let mode = &self.modes[self.mask];
        self.v.copy_from_slice(mode.dynamics.v_plus.as_slice());
        for k in 0..self.layout.n() {
            if new & (1 << k) != 0 {
                let mode = &self.modes[self.mask];
                let impulse = mode.normal_of(mode.dynamics.impulse.as_slice(), k);
                self.event(
                    time,
                    EventKind::Touchdown {
                        contact: k,
                        impulse,
                    },
                );
            }
        }
        Ok(())
    }

    /// Friction-cone use of the active contacts; slip start / end events.
    fn slip_report(&mut self) {
        for k in 0..self.layout.n() {
            let active = self.mask & (1 << k) != 0;
            let mut outside = false;
            if active {
                let (r0, len) = self.layout.span[k];
                let z = self.layout.z[k];
                let fn_ = self.forces[z];
                let ft = (r0..r0 + len)
                    .filter(|&r| r != z)
                    .map(|r| self.forces[r] * self.forces[r])
                    .sum::<f64>()
                    .sqrt();
                let ratio = if ft == 0.0 { 0.0 } else { ft / (self.mu * fn_) };
                let s = &mut self.slip[k];
                s.steps_active += 1;
                s.max_ratio = s.max_ratio.max(ratio);
                outside = ratio > 1.0;
                if outside {
                    s.steps_outside += 1;
                    if !self.slipping[k] {
                        self.event(self.t, EventKind::SlipStart { contact: k, ratio });
                    }
                }
            }
            if self.slipping[k] && !outside {
                self.event(self.t, EventKind::SlipEnd { contact: k });
            }
            self.slipping[k] = outside;
        }
    }

    /// Changes the trunk's linear velocity by `dv` (m/s, world axes) now:
    /// `dv` is added to the velocities of the root's translational
    /// coordinates (`root_x, root_y, root_z`; `root_x, root_z` on a planar
    /// root, where `dv[1]` must be 0), which are the trunk origin's world
    /// linear velocity, with the trunk's angular and the joints' velocities
    /// unchanged; then, if feet are active, the velocity is projected
    /// through their impact map (the plastic impulse that keeps stance feet
    /// still), which takes part of the change back. Returns the root's
    /// velocity change after that projection (= `dv` in flight) and records
    /// a push event.
    pub fn apply_push(&mut self, dv: [f64; 3]) -> Result<[f64; 3], PlantError> {
        let coords: &[(usize, usize)] = match self.root {
            RootKind::Floating => &[(0, 0), (1, 1), (2, 2)],
            RootKind::Planar if dv[1] == 0.0 => &[(0, 0), (1, 2)],
            RootKind::Planar | RootKind::Fixed => {
                return Err(PlantError::Option {
                    option: "pushes",
                    why: format!("cannot push a {} root by {dv:?}", self.root),
                });
            }
        };
        if !dv.iter().all(|x| x.is_finite()) {
            return Err(PlantError::NonFinite {
                quantity: "push dv".into(),
                time: self.t,
            });
        }
        let mut before = [0.0; 3];
        for &(i, a) in coords {
            before[a] = self.v[i];
            self.v[i] += dv[a];
        }
        if self.mask != 0 {
            let mode = &mut self.modes[self.mask];
            mode.dynamics
                .impact(&mut mode.robot, &self.q, &self.v)
                .map_err(|source| PlantError::Dynamics {
                    during: "push projection",
                    time: self.t,
                    source,
                })?;
            self.v.copy_from_slice(mode.dynamics.v_plus.as_slice());
        }
        let mut applied = [0.0; 3];
        for &(i, a) in coords {
            applied[a] = self.v[i] - before[a];
        }
        self.event(
            self.t,
            EventKind::Push {
                requested: dv,
                applied,
            },
        );
        Ok(applied)
    }

    /// Appends a log record when the step count is a multiple of `every`.
    fn record(&mut self) {
        let every = self.log.every;
        if every == 0 || self.steps % every as u64 != 0 {
            return;
        }
        for (k, f) in self.active_flags.iter_mut().enumerate() {
            *f = self.mask & (1 << k) != 0;
        }
        self.log.push(Record {
            time: self.t,
            q: &self.q,
            v: &self.v,
            u: &self.u,
            active: &self.active_flags,
            forces: &self.forces,
        });
    }
}
