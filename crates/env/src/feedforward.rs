//! Feedforward terms a residual teacher may add to its action base (the reference joint
//! targets): opt-in levers of ours, not in the paper or the authors' code.
//!
//! * **Gravity** ([`Env::gravity_action`], `haic train --gravity-ff on`): the waist and arm
//!   targets offset by MuJoCo's bias force over kp, so the untrained teacher is PD with gravity
//!   compensation.
//! * **Pre-grasp opening** ([`Env::pregrasp_action`], `haic train --pregrasp S`): in the S
//!   seconds before a hand's labelled contact, the same force pushes it horizontally away from
//!   the object, so the hand arrives beside the box rather than on its top.
//! * **Grip** ([`Env::grip_action`], `haic train --grip-ff N`): while the clip labels a hand as
//!   in contact with an object, that arm's targets are offset so that, with the hand blocked by
//!   the object, the PD torque equals `Jᵀ·F` for a force `F` of N newtons from the hand toward
//!   the object's centre. Why: with the paper's soft PD gains a hand placed on the box by the
//!   reference presses it with the PD error only — on `default` 1–5 N per hand at the grasp,
//!   less than the 6.4 N each hand needs to hold the 1.3 kg box by friction (μ = 1) — so the
//!   box slips from the moment it is lifted unless the policy first discovers a squeeze.
//!
//! [`Feedforward`] names which terms a policy's action base carries (recorded in a checkpoint's
//! contract), and [`crate::VecEnv::add_feedforward`] adds them for every env in place.

use crate::env::Env;
use haic_core::contract::contact_mask;
use haic_core::math::{cross, dot, norm, sub, Vec3};
use haic_core::robot::{ACTION_JOINTS, NUM_ACTIONS, UPPER_BODY_FIRST_JOINT};

/// Commanded arm joints (canonical joint order) of the left and right arm: shoulder pitch, roll,
/// yaw and elbow; the wrists are not commanded.
pub const ARM_JOINTS: [[usize; 4]; 2] = [[15, 16, 17, 18], [22, 23, 24, 25]];

/// The feedforward terms of an action base (serialized in stage 2's config for its frozen
/// teacher; absent fields = off).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Feedforward {
    /// Upper-body gravity compensation ([`Env::gravity_action`]).
    pub gravity: bool,
    /// Grip force per hand in labelled contact, N ([`Env::grip_action`]); 0 = off.
    pub grip_n: f64,
    /// Pre-grasp opening window, s ([`Env::pregrasp_action`] with `grip_n` newtons over this
    /// many seconds before each hand's labelled contact); 0 = off (absent in older configs).
    #[serde(skip_serializing_if = "is_zero")]
    pub pregrasp_s: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Feedforward {
    /// No feedforward: the action base is the reference alone.
    pub const NONE: Feedforward = Feedforward {
        gravity: false,
        grip_n: 0.0,
        pregrasp_s: 0.0,
    };

    /// The pre-grasp window in clip frames (50 Hz control steps), rounded.
    pub fn pregrasp_frames(&self) -> usize {
        (self.pregrasp_s * haic_core::contract::CONTROL_HZ)
            .round()
            .max(0.0) as usize
    }

    /// Whether any term is on.
    pub fn any(&self) -> bool {
        self.gravity || self.grip_n != 0.0
    }

    /// Checks that this action base can be trained: a finite grip ≥ 0 N and pre-grasp window
    /// ≥ 0 s, gravity and grip only on residual actions (they add to the reference action), and a
    /// pre-grasp window only with a grip (it opens the hands with the grip's force). The one rule
    /// set behind `haic train --gravity-ff/--grip-ff/--pregrasp`, a training config's
    /// `gravity_ff`/`grip_ff_n`/`pregrasp_s` and `--override grip_ff=`; `names` says how the
    /// caller spells each setting, and the message is complete with it.
    ///
    /// # Errors
    /// The first rule broken, as a sentence naming the setting, its value and what is expected.
    pub fn check(&self, residual_actions: bool, names: &FeedforwardNames) -> Result<(), String> {
        let n = names;
        let grip = || format!("{}{}{}", n.grip, n.sep, off_or_value(self.grip_n));
        let pregrasp = || format!("{}{}{}", n.pregrasp, n.sep, off_or_value(self.pregrasp_s));
        if !(self.grip_n >= 0.0 && self.grip_n.is_finite()) {
            return Err(format!("{}: expected {GRIP_EXPECTED}", grip()));
        }
        if !(self.pregrasp_s >= 0.0 && self.pregrasp_s.is_finite()) {
            return Err(format!("{}: expected {PREGRASP_EXPECTED}", pregrasp()));
        }
        if self.gravity && !residual_actions {
            return Err(format!(
                "{} adds to the residual teacher's reference action: it needs {}",
                n.gravity, n.residual
            ));
        }
        if self.grip_n != 0.0 && !residual_actions {
            return Err(format!(
                "{} adds to the residual teacher's reference action: it needs {}",
                grip(),
                n.residual
            ));
        }
        if self.pregrasp_s > 0.0 && self.grip_n == 0.0 {
            return Err(format!(
                "{} opens the hands with the grip's force: it needs {} > 0",
                pregrasp(),
                n.grip
            ));
        }
        Ok(())
    }
}

/// What [`Feedforward::check`] expects of a grip force.
pub const GRIP_EXPECTED: &str = "a force in N ≥ 0 (e.g. 10) or `off`";
/// What [`Feedforward::check`] expects of a pre-grasp window.
pub const PREGRASP_EXPECTED: &str = "a window in s ≥ 0 (e.g. 0.3) or `off`";

/// How a caller of [`Feedforward::check`] spells the settings in its messages: the CLI's flags
/// ([`FeedforwardNames::CLI`]), a training config's fields ([`FeedforwardNames::CONFIG`]) or a
/// resume's override.
#[derive(Clone, Copy, Debug)]
pub struct FeedforwardNames {
    /// The gravity term switched on (`--gravity-ff on`).
    pub gravity: &'static str,
    /// The grip force's name (`--grip-ff`).
    pub grip: &'static str,
    /// The pre-grasp window's name (`--pregrasp`).
    pub pregrasp: &'static str,
    /// Between a name and its value (`" "` for a flag or an override, `" = "` for a field).
    pub sep: &'static str,
    /// What a policy with residual actions is called (`--residual on`).
    pub residual: &'static str,
}

impl FeedforwardNames {
    /// `haic train`'s flags.
    pub const CLI: FeedforwardNames = FeedforwardNames {
        gravity: "--gravity-ff on",
        grip: "--grip-ff",
        pregrasp: "--pregrasp",
        sep: " ",
        residual: "--residual on",
    };
    /// A training config's fields.
    pub const CONFIG: FeedforwardNames = FeedforwardNames {
        gravity: "gravity_ff = true",
        grip: "grip_ff_n",
        pregrasp: "pregrasp_s",
        sep: " = ",
        residual: "residual_actions",
    };
}

/// A feedforward setting as `haic train --grip-ff`/`--pregrasp` and `--override grip_ff=` spell
/// it: `off` is 0, else a finite number ≥ 0 (N or s). `None` for anything else.
pub fn off_or_non_negative(v: &str) -> Option<f64> {
    match v {
        "off" => Some(0.0),
        v => v.parse::<f64>().ok().filter(|x| *x >= 0.0 && x.is_finite()),
    }
}

fn off_or_value(x: f64) -> String {
    if x == 0.0 {
        "off".into()
    } else {
        format!("{x}")
    }
}

fn action_index(joint: usize) -> usize {
    ACTION_JOINTS
        .iter()
        .position(|&j| j == joint)
        .expect("arm joints are commanded")
}

impl Env {
    /// The joint-target offsets that hold the upper body against gravity at the current state,
    /// in action units `[23]`: for the waist and arm joints `qfrc_bias / kp / scale` (MuJoCo's
    /// bias force, gravity plus Coriolis, over this episode's PD stiffness), 0 for the legs (a
    /// floating-base bias at a leg joint is not the torque that supports the body on its feet).
    /// An opt-in addition to a residual teacher's reference action (`haic train --gravity-ff on`):
    /// with it the untrained teacher is PD with gravity compensation. Not in the paper or the
    /// authors' code.
    pub fn gravity_action(&self, out: &mut [f32]) {
        let bias = self.data.qfrc_bias();
        let r = &self.spec.scene.scene.robot;
        let scale = &self.spec.action_map.scale;
        for (a, &j) in ACTION_JOINTS.iter().enumerate() {
            out[a] = if j >= UPPER_BODY_FIRST_JOINT {
                (bias[r.joint_qvel[j]] / self.pd.kp[j] / scale[a]) as f32
            } else {
                0.0
            };
        }
    }

    /// Adds to `out` `[23]` the joint-target offsets of arm `side` (0 left, 1 right) whose PD
    /// torque, with the hand at `p` blocked, equals the Jacobian-transpose torque of force `f`
    /// (N, world) at `p`: for each commanded arm joint `τ = (axis × (p − anchor)) · f`, offset
    /// `τ / kp / scale`.
    fn add_arm_force(&self, side: usize, p: Vec3, f: Vec3, out: &mut [f32]) {
        let r = &self.spec.scene.scene.robot;
        let dof_jnt = self.data.model().dof_jntid();
        let (xaxis, xanchor) = (self.data.xaxis(), self.data.xanchor());
        let scale = &self.spec.action_map.scale;
        for &j in &ARM_JOINTS[side] {
            let jid = dof_jnt[r.joint_qvel[j]] as usize;
            let tau = dot(cross(xaxis[jid], sub(p, xanchor[jid])), f);
            let a = action_index(j);
            out[a] += (tau / self.pd.kp[j] / scale[a]) as f32;
        }
    }

    /// The joint-target offsets, in action units `[23]`, that make every hand the clip labels as
    /// in contact with an object at the frame the next step moves to (the contact mask of the
    /// contact reward, Eq. 6–8) push toward that object's centre with `force_n` newtons:
    /// for each commanded joint of that arm, `τ = (axis × (p_hand − anchor)) · F` (the
    /// Jacobian-transpose torque of a revolute joint), offset `τ / kp / scale`. `p_hand` is the
    /// hand collider's centre, `F = force_n · (c − p_hand)/‖c − p_hand‖` with `c` the object's
    /// body position (this step's snapshot). Feet (the skateboard's end effectors) get no grip. 0 everywhere else.
    /// An opt-in addition to a residual teacher's reference action (`haic train --grip-ff N`).
    pub fn grip_action(&self, force_n: f64, out: &mut [f32]) {
        out[..NUM_ACTIONS].fill(0.0);
        if force_n == 0.0 {
            return;
        }
        let spec = &self.spec;
        let r = &spec.scene.scene.robot;
        let geom_xpos = self.data.geom_xpos();
        let t = (self.frame + 1).min(spec.frames() - 1);
        for (i, ob) in spec.objects.iter().enumerate() {
            let mask = contact_mask(&spec.clip, &ob.reference(), t);
            let centre: Vec3 = self.snap.obj_pos[i];
            for (k, &g) in ob.eef_geoms.iter().enumerate() {
                let Some(side) = r.hand_geoms.iter().position(|&h| h == g) else {
                    continue;
                };
                if mask[k] < 0.5 {
                    continue;
                }
                let p: Vec3 = geom_xpos[g];
                let d = sub(centre, p);
                let n = norm(d);
                if n < 1e-6 {
                    continue;
                }
                self.add_arm_force(
                    side,
                    p,
                    [force_n * d[0] / n, force_n * d[1] / n, force_n * d[2] / n],
                    out,
                );
            }
        }
    }

    /// The joint-target offsets, in action units `[23]`, that open the arms before a grasp: every
    /// hand the clip does not label as in contact at the frame the next step moves to, but labels
    /// within the following `frames` frames, is pushed with `force_n` newtons horizontally away
    /// from that object's centre (the Jacobian-transpose rule of [`Env::grip_action`]). Why: the
    /// authors' clips squeeze a box by penetration (box_1's reference hands descend at
    /// |y| ≈ 0.15–0.19 m onto a box 0.18 m half-wide), so a tracker's hands come down onto the
    /// box's top instead of beside it; this lever makes the untrained teacher's hands arrive
    /// outside the faces, to be closed by [`Env::grip_action`]. Ours; 0 where it does not apply.
    pub fn pregrasp_action(&self, force_n: f64, frames: usize, out: &mut [f32]) {
        out[..NUM_ACTIONS].fill(0.0);
        if force_n == 0.0 || frames == 0 {
            return;
        }
        let spec = &self.spec;
        let r = &spec.scene.scene.robot;
        let geom_xpos = self.data.geom_xpos();
        let last = spec.frames() - 1;
        let t = (self.frame + 1).min(last);
        for (i, ob) in spec.objects.iter().enumerate() {
            let now = contact_mask(&spec.clip, &ob.reference(), t);
            let mut soon = [0.0f64; 2];
            for u in t + 1..=(t + frames).min(last) {
                let m = contact_mask(&spec.clip, &ob.reference(), u);
                soon[0] = soon[0].max(m[0]);
                soon[1] = soon[1].max(m[1]);
            }
            let centre: Vec3 = self.snap.obj_pos[i];
            for (k, &g) in ob.eef_geoms.iter().enumerate() {
                let Some(side) = r.hand_geoms.iter().position(|&h| h == g) else {
                    continue;
                };
                if now[k] > 0.5 || soon[k] < 0.5 {
                    continue;
                }
                let p: Vec3 = geom_xpos[g];
                let d = [p[0] - centre[0], p[1] - centre[1], 0.0];
                let n = norm(d);
                if n < 1e-6 {
                    continue;
                }
                self.add_arm_force(side, p, [force_n * d[0] / n, force_n * d[1] / n, 0.0], out);
            }
        }
    }

    /// [`Env::gravity_action`] and [`Env::grip_action`] as `ff` names them, added to `out`
    /// `[23]` in place; allocates nothing.
    pub fn add_feedforward(&self, ff: Feedforward, out: &mut [f32]) {
        let mut g = [0f32; NUM_ACTIONS];
        if ff.gravity {
            self.gravity_action(&mut g);
            for (o, x) in out.iter_mut().zip(&g) {
                *o += x;
            }
        }
        if ff.grip_n != 0.0 {
            self.grip_action(ff.grip_n, &mut g);
            for (o, x) in out.iter_mut().zip(&g) {
                *o += x;
            }
            if ff.pregrasp_s > 0.0 {
                self.pregrasp_action(ff.grip_n, ff.pregrasp_frames(), &mut g);
                for (o, x) in out.iter_mut().zip(&g) {
                    *o += x;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ff(gravity: bool, grip_n: f64, pregrasp_s: f64) -> Feedforward {
        Feedforward {
            gravity,
            grip_n,
            pregrasp_s,
        }
    }

    #[test]
    fn the_rules_and_their_messages_in_each_spelling() {
        let (cli, cfg) = (&FeedforwardNames::CLI, &FeedforwardNames::CONFIG);
        assert_eq!(ff(true, 10.0, 0.3).check(true, cli), Ok(()));
        assert_eq!(Feedforward::NONE.check(false, cli), Ok(()));
        assert_eq!(
            ff(false, -3.0, 0.0).check(true, cli),
            Err(format!("--grip-ff -3: expected {GRIP_EXPECTED}"))
        );
        assert_eq!(
            ff(false, f64::NAN, 0.0).check(true, cfg),
            Err(format!("grip_ff_n = NaN: expected {GRIP_EXPECTED}"))
        );
        assert_eq!(
            ff(false, 10.0, -0.1).check(true, cfg),
            Err(format!("pregrasp_s = -0.1: expected {PREGRASP_EXPECTED}"))
        );
        assert_eq!(
            ff(true, 0.0, 0.0).check(false, cli),
            Err("--gravity-ff on adds to the residual teacher's reference action: it needs --residual on".into())
        );
        assert_eq!(
            ff(false, 10.0, 0.0).check(false, cfg),
            Err("grip_ff_n = 10 adds to the residual teacher's reference action: it needs residual_actions".into())
        );
        assert_eq!(
            ff(false, 0.0, 0.3).check(true, cli),
            Err(
                "--pregrasp 0.3 opens the hands with the grip's force: it needs --grip-ff > 0"
                    .into()
            )
        );
        let o = FeedforwardNames {
            grip: "grip_ff",
            pregrasp: "the run's pre-grasp window",
            ..FeedforwardNames::CLI
        };
        assert_eq!(
            ff(false, 0.0, 0.3).check(true, &o),
            Err("the run's pre-grasp window 0.3 opens the hands with the grip's force: it needs grip_ff > 0".into())
        );
    }

    #[test]
    fn off_or_non_negative_reads_the_cli_spelling() {
        assert_eq!(off_or_non_negative("off"), Some(0.0));
        assert_eq!(off_or_non_negative("0"), Some(0.0));
        assert_eq!(off_or_non_negative("12.5"), Some(12.5));
        for bad in ["-1", "soon", "inf", "NaN", ""] {
            assert_eq!(off_or_non_negative(bad), None, "{bad}");
        }
    }
}
