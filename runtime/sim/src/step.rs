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
    /// 2. forward contact dynamics: among the active feet and the inactive
    ///    ones at or below the ground, the contact set where every active
    ///    foot pushes and every other one separates (enumerated, current
    ///    set first); feet that leave it lift off, feet that join it touch
    ///    down with zero impulse (they rejoin at rest);
    /// 3. `v ← v + dt q̈`, projected so the active feet's velocities are zero
    ///    (the impact map of the active set at `q`, from the same
    ///    factorization: the acceleration constraint alone lets them drift),
    ///    then `q ← q + dt v`;
    /// 4. every inactive foot that is now at or below the ground and moved
    ///    down this step touches down: the plastic impact map at the new
    ///    `q`, on the set (of the active and touching feet) where every
    ///    impulse pushes and every released foot separates;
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

    /// Forward dynamics with the active set, releasing pulling contacts
    /// (the set found by [`Plant::consistent_set`]); the forces into
    /// `self.forces`.
    fn forward(&mut self) -> Result<(), PlantError> {
        // candidates: the active feet and the inactive ones at or below
        // the ground (released earlier at the touchdown's penetration)
        let before = self.mask;
        let mut resting = 0;
        for (k, &z) in self.layout.z.iter().enumerate() {
            if before & (1 << k) == 0 && self.pos[z] <= self.ground {
                resting |= 1 << k;
            }
        }
        self.mask = self.consistent_set(before, resting, false)?;
        for k in 0..self.layout.n() {
            let bit = 1 << k;
            if before & !self.mask & bit != 0 {
                self.event(self.t, EventKind::LiftOff { contact: k });
            }
            if resting & self.mask & bit != 0 {
                let kind = EventKind::Touchdown {
                    contact: k,
                    impulse: 0.0,
                };
                self.event(self.t, kind);
            }
        }
        let mode = &self.modes[self.mask];
        self.forces.iter_mut().for_each(|x| *x = 0.0);
        for (&r, &f) in mode.full_row.iter().zip(mode.dynamics.lambda.iter()) {
            self.forces[r] = f;
        }
        Ok(())
    }

    /// The contact set among the candidates `keep | maybe` that the rigid
    /// unilateral model allows (a linear complementarity problem, solved by
    /// enumeration, largest sets first, the current one first): every
    /// active foot pushes (normal force, or impulse when `impact`, ≥ 0)
    /// and every released candidate separates (normal acceleration, or
    /// post-impact velocity, ≥ 0). Leaves that set's solve in its mode's
    /// workspace. When no set is consistent (not seen), the first one whose
    /// forces all push, else none.
    fn consistent_set(
        &mut self,
        keep: usize,
        maybe: usize,
        impact: bool,
    ) -> Result<usize, PlantError> {
        let cand = keep | maybe;
        let n = cand.count_ones();
        let mut fallback = None;
        for size in (0..=n).rev() {
            let mut sub = cand;
            loop {
                if sub.count_ones() == size {
                    self.solve_mode(sub, impact)?;
                    let mode = &self.modes[sub];
                    let out = if impact {
                        &mode.dynamics.impulse
                    } else {
                        &mode.dynamics.lambda
                    };
                    if mode.most_negative(out.as_slice()).is_none() {
                        if self.separating(cand & !sub, sub, impact) {
                            return Ok(sub);
                        }
                        fallback.get_or_insert(sub);
                    }
                }
                if sub == 0 {
                    break;
                }
                sub = (sub - 1) & cand;
            }
        }
        let set = fallback.unwrap_or(0);
        self.solve_mode(set, impact)?;
        Ok(set)
    }

    /// Forward dynamics (or the impact map) of mode `mask` at the state.
    fn solve_mode(&mut self, mask: usize, impact: bool) -> Result<(), PlantError> {
        let mode = &mut self.modes[mask];
        let result = if impact {
            mode.dynamics.impact(&mut mode.robot, &self.q, &self.v)
        } else {
            mode.dynamics
                .forward(&mut mode.robot, &self.q, &self.v, &self.tau)
        };
        result.map_err(|source| PlantError::Dynamics {
            during: if impact {
                "touchdown impact"
            } else {
                "forward dynamics"
            },
            time: self.t,
            source,
        })
    }

    /// Whether every contact in `released` moves away from the ground (or
    /// not into it) under mode `mask`'s last solve: normal acceleration
    /// `J q̈ + J̇ v` (or velocity `J v⁺` after an impact) ≥ 0.
    fn separating(&mut self, released: usize, mask: usize, impact: bool) -> bool {
        if released == 0 {
            return true;
        }
        let mode = &self.modes[mask];
        let x = if impact {
            &mode.dynamics.v_plus
        } else {
            &mode.dynamics.qdd
        };
        self.full
            .contact_jacobian(&self.q, self.jc_full.as_view_mut());
        if !impact {
            self.full
                .contact_drift(&self.q, &self.v, &mut self.drift_full);
        }
        (0..self.layout.n())
            .filter(|k| released & (1 << k) != 0)
            .all(|k| {
                let z = self.layout.z[k];
                let mut a: f64 = (0..self.v.len()).map(|i| self.jc_full[(z, i)] * x[i]).sum();
                if !impact {
                    a += self.drift_full[z];
                }
                a >= -1e-12
            })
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

    fn touch_down_at(&mut self, new: usize, time: f64) -> Result<(), PlantError> {
        if new == 0 {
            return Ok(());
        }
        let before = self.mask;
        self.mask = self.consistent_set(before, new, true)?;
        let mode = &self.modes[self.mask];
        self.v.copy_from_slice(mode.dynamics.v_plus.as_slice());
        for k in 0..self.layout.n() {
            let bit = 1 << k;
            if before & !self.mask & bit != 0 {
                self.event(time, EventKind::LiftOff { contact: k });
            }
            if new & self.mask & bit != 0 {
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
        if every == 0 || !self.steps.is_multiple_of(every as u64) {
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
