//! Fall detection: the trunk's height and tilt from the root coordinates,
//! and watched task-space frames (knees, trunk corners: any non-foot frame
//! of the robot's [`TaskSpace`]) against the ground.

use crate::record::FallReason;
use crate::{Plant, PlantError};
use nalgebra::DMatrix;
use rbdgen_runtime::{Robot, TaskKinematics, TaskSpace};

/// The frames watched and the buffers [`TaskSpace::task_kinematics`] fills.
pub(crate) struct FrameWatch<R> {
    /// Fills `buf.pos` at `q` (monomorphized where `R: TaskSpace` is known).
    probe: fn(&mut R, &[f64], &mut FrameBuf),
    buf: FrameBuf,
    /// Watched frame indices.
    frames: Vec<usize>,
    /// Every frame's name.
    names: Vec<String>,
}

pub(crate) struct FrameBuf {
    pos: Vec<f64>,
    vel: Vec<f64>,
    com: [f64; 3],
    pos_dq: DMatrix<f64>,
    vel_dq: DMatrix<f64>,
    com_dq: DMatrix<f64>,
    zero_v: Vec<f64>,
}

fn probe<R: TaskSpace>(r: &mut R, q: &[f64], b: &mut FrameBuf) {
    r.task_kinematics(
        q,
        &b.zero_v,
        TaskKinematics {
            pos: &mut b.pos,
            vel: &mut b.vel,
            com: &mut b.com,
            pos_dq: b.pos_dq.as_view_mut(),
            vel_dq: b.vel_dq.as_view_mut(),
            com_dq: b.com_dq.as_view_mut(),
        },
    );
}

impl<R: TaskSpace> Plant<R> {
    /// Watches task-space frames: the robot has fallen when one is below
    /// the ground. `None` watches every frame that is not a contact (the
    /// sidecar's `[[frames]]`); returns how many are watched. Each step
    /// then evaluates the robot's task kinematics once. Allocates (call it
    /// before stepping).
    pub fn watch_frames(&mut self, names: Option<&[&str]>) -> Result<usize, PlantError> {
        let all = self.full.frames();
        let frames: Vec<usize> = match names {
            None => (self.full.contacts().len()..all.len()).collect(),
            Some(names) => names
                .iter()
                .map(|n| {
                    self.full
                        .frame_index(n)
                        .ok_or_else(|| PlantError::UnknownFrame {
                            name: n.to_string(),
                        })
                })
                .collect::<Result<_, _>>()?,
        };
        let (nf, nv) = (all.len(), self.full.nv());
        let mut watch = FrameWatch {
            probe: probe::<R>,
            buf: FrameBuf {
                pos: vec![0.0; 3 * nf],
                vel: vec![0.0; 3 * nf],
                com: [0.0; 3],
                pos_dq: DMatrix::zeros(3 * nf, nv),
                vel_dq: DMatrix::zeros(3 * nf, nv),
                com_dq: DMatrix::zeros(3, nv),
                zero_v: vec![0.0; nv],
            },
            frames,
            names: all.iter().map(|f| f.name.clone()).collect(),
        };
        // the first call may prepare the robot (the generic backend traces
        // its program): here, not inside a step
        (watch.probe)(&mut self.full, &self.q, &mut watch.buf);
        let n = watch.frames.len();
        self.watch = (n > 0).then_some(watch);
        Ok(n)
    }
}

impl<R: Robot> Plant<R> {
    /// The name of task-space frame `i` (of a [`FallReason::FrameBelowGround`]),
    /// once frames are watched.
    pub fn frame_name(&self, i: usize) -> Option<&str> {
        self.watch.as_ref()?.names.get(i).map(String::as_str)
    }

    /// The first fall test that fires at the current state.
    pub(crate) fn fallen(&mut self) -> Option<FallReason> {
        if let Some((z, pitch, roll)) = self.root_indices() {
            let height = self.q[z];
            if self.fall.min_trunk_height.is_some_and(|m| height < m) {
                return Some(FallReason::TrunkLow { height });
            }
            // the trunk z axis' world z component: cos(pitch) cos(roll) for
            // R = Rz Ry Rx, cos(pitch) in the plane
            let c = self.q[pitch].cos() * roll.map_or(1.0, |r| self.q[r].cos());
            let tilt = c.clamp(-1.0, 1.0).acos();
            if self.fall.max_tilt.is_some_and(|m| tilt > m) {
                return Some(FallReason::TrunkTilt { tilt });
            }
        }
        let w = self.watch.as_mut()?;
        (w.probe)(&mut self.full, &self.q, &mut w.buf);
        w.frames.iter().find_map(|&f| {
            let height = w.buf.pos[3 * f + 2];
            (height < self.ground).then_some(FallReason::FrameBelowGround { frame: f, height })
        })
    }
}
