//! The three observation groups of one step (layout and frames in [`crate::obs`]) as functions of
//! the step's state snapshot and the task spec: `policy` (its reference terms through the
//! contract's `write_reference_frame`), `privileged` and `world_model` (and the critic-only
//! `dynamics`, [`write_dynamics`]), each term a small named
//! function below, written in the layout's order. What the terms read besides the snapshot
//! (the proprioceptive rings, the action ring, torques and applied targets, the randomized
//! dynamics parameters) comes in through [`ObsInputs`]; observation noise is drawn from the RNG
//! passed in ([`Noise`]), in the fixed order the values are written.

use crate::obs::Writer;
use crate::snapshot::Snapshot;
use crate::spec::TaskSpec;
use haic_core::contract::POINTS_PER_OBJECT;
use haic_core::contract::{write_reference_frame, ReferenceSink, HISTORY_RING};
use haic_core::math::{
    add, quat_conj, quat_mul, quat_rotate, quat_rotate_inv, quat_rotvec_between, quat_to_matrix,
    quat_yaw_only, sub, Quat, Vec3,
};
use haic_core::robot::{ACTION_JOINTS, DEFAULT_JOINT_POS, NUM_ACTIONS, NUM_JOINTS};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// What the observation terms read of one step besides the task: the env's state snapshot, the
/// clip frame, the proprioceptive rings and the step's bookkeeping.
pub(crate) struct ObsInputs<'a> {
    /// The step's state snapshot.
    pub snap: &'a Snapshot,
    /// Current clip frame.
    pub frame: usize,
    /// Measured joint positions ring `[HISTORY_RING][29]`, rad, newest at `hist_head`.
    pub hist_q: &'a [[f64; NUM_JOINTS]; HISTORY_RING],
    /// Root angular velocity (root frame) ring, rad/s, newest at `hist_head`.
    pub hist_w: &'a [Vec3; HISTORY_RING],
    /// Projected gravity (root frame) ring, newest at `hist_head`.
    pub hist_g: &'a [Vec3; HISTORY_RING],
    /// Index of the newest entry of the rings.
    pub hist_head: usize,
    /// Actions, newest first (`actions[0]` = a_t, `actions[1]` = a_{t−1}).
    pub actions: &'a [[f64; NUM_ACTIONS]; 4],
    /// Joint torques of the step's last substep, N·m `[29]`.
    pub tau: &'a [f64; NUM_JOINTS],
    /// Joint targets the PD loop applied, rad `[29]`.
    pub applied: &'a [f64; NUM_JOINTS],
    /// The episode's randomized dynamics parameters as the privileged group reads them (with
    /// `dynamics_to_actor`; else the `dynamics` group, [`write_dynamics`]).
    pub dynamics: &'a [f32],
}

impl ObsInputs<'_> {
    /// Ring index of the entry `back` steps before the newest (at most `HISTORY_RING − 1`).
    fn hist(&self, back: usize) -> usize {
        (self.hist_head + HISTORY_RING - back.min(HISTORY_RING - 1)) % HISTORY_RING
    }
}

/// Observation noise: `σ · z` with `z` one standard normal draw from the RNG, none for σ = 0.
pub(crate) struct Noise<'r, R: Rng + ?Sized> {
    rng: &'r mut R,
}

impl<'r, R: Rng + ?Sized> Noise<'r, R> {
    /// Noise drawn from `rng`.
    pub(crate) fn new(rng: &'r mut R) -> Self {
        Self { rng }
    }

    /// One draw of `sigma` (no draw when `sigma` is 0).
    fn draw(&mut self, sigma: f64) -> f64 {
        if sigma == 0.0 {
            0.0
        } else {
            let z: f64 = StandardNormal.sample(self.rng);
            sigma * z
        }
    }
}

/// The three groups' rows of one env, each exactly its layout's size.
pub(crate) struct ObsRows<'a> {
    pub policy: &'a mut [f32],
    pub privileged: &'a mut [f32],
    pub world_model: &'a mut [f32],
}

/// Writes the three observation groups of `spec` for the step `x` into `out`, drawing the
/// observation noise from `noise`.
pub(crate) fn write<R: Rng + ?Sized>(
    spec: &TaskSpec,
    x: &ObsInputs<'_>,
    noise: &mut Noise<'_, R>,
    out: ObsRows<'_>,
) {
    write_policy(spec, x, noise, out.policy);
    write_privileged(spec, x, noise, out.privileged);
    write_world_model(spec, x, out.world_model);
}

/// The `policy` group: everything here is computable on the robot (IMU, encoders, the last
/// actions and the reference clip).
fn write_policy<R: Rng + ?Sized>(
    spec: &TaskSpec,
    x: &ObsInputs<'_>,
    noise: &mut Noise<'_, R>,
    row: &mut [f32],
) {
    let mut w = Writer::new(row);
    base_ang_vel(&mut w, spec, x, noise);
    projected_gravity(&mut w, spec, x, noise);
    joint_pos_history(&mut w, spec, x, noise);
    joint_vel(&mut w, spec, x, noise);
    prev_actions(&mut w, spec, x);
    reference(&mut w, spec, x, noise);
    if spec.cfg.observation.point_cloud {
        object_point_clouds(&mut w, spec);
    }
    w.finish("policy");
}

/// The `privileged` group: what only the simulator knows.
fn write_privileged<R: Rng + ?Sized>(
    spec: &TaskSpec,
    x: &ObsInputs<'_>,
    noise: &mut Noise<'_, R>,
    row: &mut [f32],
) {
    let mut w = Writer::new(row);
    clean_ang_vel_history(&mut w, spec, x);
    clean_gravity_history(&mut w, spec, x);
    clean_joint_pos_history(&mut w, spec, x);
    clean_joint_vel(&mut w, x);
    root_lin_vel(&mut w, x);
    feet_lin_vel(&mut w, x);
    body_heights(&mut w, x);
    ref_root_future_global(&mut w, spec, x);
    ref_diff_local(&mut w, spec, x);
    object_states(&mut w, spec, x, noise);
    if spec.cfg.observation.privileged_object_points {
        object_points_posed(&mut w, spec, x);
    }
    applied_torque(&mut w, x);
    applied_action(&mut w, x);
    if spec.cfg.observation.dynamics_to_actor {
        dynamics_params(&mut w, x.dynamics);
    }
    w.finish("privileged");
}

/// The `dynamics` group (the critic's only; no terms unless `dynamics_to_actor = false`): the
/// episode's randomized dynamics parameters `dynamics` `[n_dyn]`, noise-free, the values and
/// order `dynamics_params` of `privileged` has by default. The episode's values change only at
/// a reset, so [`crate::VecEnv`] writes this row after each step and reset.
pub(crate) fn write_dynamics(spec: &TaskSpec, dynamics: &[f32], row: &mut [f32]) {
    let mut w = Writer::new(row);
    if !spec.cfg.observation.dynamics_to_actor {
        dynamics_params(&mut w, dynamics);
    }
    w.finish("dynamics");
}

/// The `world_model` group: each object's state in the robot root frame, clean.
fn write_world_model(spec: &TaskSpec, x: &ObsInputs<'_>, row: &mut [f32]) {
    let mut w = Writer::new(row);
    let mut state = [0.0; 21];
    for i in 0..spec.objects.len() {
        object_state(x.snap, i, &mut state);
        for v in state {
            w.push(v);
        }
    }
    w.finish("world_model");
}

// --- policy terms ---

/// `base_ang_vel`: root angular velocity in the root frame, noisy, rad/s `[3]`.
fn base_ang_vel<R: Rng + ?Sized>(
    w: &mut Writer<'_>,
    spec: &TaskSpec,
    x: &ObsInputs<'_>,
    noise: &mut Noise<'_, R>,
) {
    for k in 0..3 {
        let n = noise.draw(spec.cfg.observation.noise_ang_vel);
        w.push(x.snap.root_ang_local[k] + n);
    }
}

/// `projected_gravity`: gravity direction in the root frame, noisy `[3]`.
fn projected_gravity<R: Rng + ?Sized>(
    w: &mut Writer<'_>,
    spec: &TaskSpec,
    x: &ObsInputs<'_>,
    noise: &mut Noise<'_, R>,
) {
    for k in 0..3 {
        let n = noise.draw(spec.cfg.observation.noise_gravity);
        w.push(x.snap.gravity_local[k] + n);
    }
}

/// `joint_pos_history`: measured joint positions minus the default pose at the configured steps
/// back, noisy, rad `[29 · H]`.
fn joint_pos_history<R: Rng + ?Sized>(
    w: &mut Writer<'_>,
    spec: &TaskSpec,
    x: &ObsInputs<'_>,
    noise: &mut Noise<'_, R>,
) {
    let o = &spec.cfg.observation;
    for &h in &o.joint_pos_history {
        let idx = x.hist(h);
        for j in 0..NUM_JOINTS {
            let n = noise.draw(o.noise_joint_pos);
            w.push(x.hist_q[idx][j] - DEFAULT_JOINT_POS[j] + n);
        }
    }
}

/// `joint_vel`: measured joint velocities, noisy, rad/s `[29]`.
fn joint_vel<R: Rng + ?Sized>(
    w: &mut Writer<'_>,
    spec: &TaskSpec,
    x: &ObsInputs<'_>,
    noise: &mut Noise<'_, R>,
) {
    for j in 0..NUM_JOINTS {
        let n = noise.draw(spec.cfg.observation.noise_joint_vel);
        w.push(x.snap.qd[j] + n);
    }
}

/// `prev_actions`: the last actions, newest first `[23 · prev_actions]`.
fn prev_actions(w: &mut Writer<'_>, spec: &TaskSpec, x: &ObsInputs<'_>) {
    for p in 1..=spec.cfg.observation.prev_actions {
        for a in 0..NUM_ACTIONS {
            w.push(x.actions[p - 1][a]);
        }
    }
}

/// The reference terms: the contract's writer (the artifact's reference table is built by the
/// same function), observation noise on the contact positions.
fn reference<R: Rng + ?Sized>(
    w: &mut Writer<'_>,
    spec: &TaskSpec,
    x: &ObsInputs<'_>,
    noise: &mut Noise<'_, R>,
) {
    let o = &spec.cfg.observation;
    write_reference_frame(
        &spec.clip,
        &o.future_steps,
        &spec.keypoints,
        spec.objects.iter().map(|ob| ob.reference()),
        &DEFAULT_JOINT_POS,
        x.frame,
        &mut NoisyReference {
            w,
            noise,
            sigma: o.noise_contact_pos,
        },
    );
}

/// `object_points_<i>` of `policy`: each object's canonical point cloud (zeros when the clip has
/// none), m `[3 · POINTS_PER_OBJECT]` per object.
fn object_point_clouds(w: &mut Writer<'_>, spec: &TaskSpec) {
    let clip = &spec.clip;
    for ob in &spec.objects {
        match clip.object_points() {
            Some(pts) => {
                for p in pts.object(ob.index) {
                    w.push3(*p);
                }
            }
            None => {
                for _ in 0..POINTS_PER_OBJECT {
                    w.push3([0.0; 3]);
                }
            }
        }
    }
}

// --- privileged terms ---

/// `clean_ang_vel_history`: root angular velocity, root frame, the last
/// `privileged_history` steps, rad/s `[3 · h]`.
fn clean_ang_vel_history(w: &mut Writer<'_>, spec: &TaskSpec, x: &ObsInputs<'_>) {
    for h in 0..spec.cfg.observation.privileged_history {
        w.push3(x.hist_w[x.hist(h)]);
    }
}

/// `clean_gravity_history`: projected gravity, the last `privileged_history` steps `[3 · h]`.
fn clean_gravity_history(w: &mut Writer<'_>, spec: &TaskSpec, x: &ObsInputs<'_>) {
    for h in 0..spec.cfg.observation.privileged_history {
        w.push3(x.hist_g[x.hist(h)]);
    }
}

/// `clean_joint_pos_history`: joint positions minus the default pose, the last
/// `privileged_history` steps, rad `[29 · h]`.
fn clean_joint_pos_history(w: &mut Writer<'_>, spec: &TaskSpec, x: &ObsInputs<'_>) {
    for h in 0..spec.cfg.observation.privileged_history {
        let idx = x.hist(h);
        for j in 0..NUM_JOINTS {
            w.push(x.hist_q[idx][j] - DEFAULT_JOINT_POS[j]);
        }
    }
}

/// `clean_joint_vel`: joint velocities, rad/s `[29]`.
fn clean_joint_vel(w: &mut Writer<'_>, x: &ObsInputs<'_>) {
    for j in 0..NUM_JOINTS {
        w.push(x.snap.qd[j]);
    }
}

/// `root_lin_vel`: root linear velocity in the root frame, m/s `[3]`.
fn root_lin_vel(w: &mut Writer<'_>, x: &ObsInputs<'_>) {
    let s = x.snap;
    w.push3(quat_rotate_inv(s.body_quat[0], s.body_lin[0]));
}

/// `feet_lin_vel`: the two feet's linear velocities (tracked bodies 6 and 12) in the yaw frame,
/// m/s `[6]`.
fn feet_lin_vel(w: &mut Writer<'_>, x: &ObsInputs<'_>) {
    let s = x.snap;
    w.push3(quat_rotate_inv(s.yaw, s.body_lin[6]));
    w.push3(quat_rotate_inv(s.yaw, s.body_lin[12]));
}

/// `body_heights`: pelvis, torso and the two feet above the ground under each, m `[4]`.
fn body_heights(w: &mut Writer<'_>, x: &ObsInputs<'_>) {
    let s = x.snap;
    w.push(s.body_pos[0][2] - s.ground[0]);
    w.push(s.body_pos[13][2] - s.ground[1]);
    w.push(s.body_pos[6][2] - s.ground[2]);
    w.push(s.body_pos[12][2] - s.ground[3]);
}

/// `ref_root_future_global`: the reference root at each future step, position relative to the
/// robot root (world axes, m) and orientation as 6 numbers `[9 · F]`.
fn ref_root_future_global(w: &mut Writer<'_>, spec: &TaskSpec, x: &ObsInputs<'_>) {
    let clip = &spec.clip;
    let t_n = spec.frames();
    let root_p = x.snap.body_pos[0];
    for &f in &spec.cfg.observation.future_steps {
        let tf = (x.frame + f).min(t_n - 1);
        w.push3(sub(clip.body_pos_w(tf)[0], root_p));
        for v in rot6(clip.body_quat_w(tf)[0]) {
            w.push(v);
        }
    }
}

/// `ref_diff_local`: per keypoint, reference minus robot in the yaw frame: root-relative
/// position (each in its own heading frame, m), orientation (rotation vector, rad), linear and
/// angular velocity (m/s, rad/s) `[12 · K]` (four blocks of `3 · K`).
fn ref_diff_local(w: &mut Writer<'_>, spec: &TaskSpec, x: &ObsInputs<'_>) {
    let clip = &spec.clip;
    let (s, t) = (x.snap, x.frame);
    let root_p = s.body_pos[0];
    let yaw = s.yaw;
    let (rp, rq) = (clip.body_pos_w(t), clip.body_quat_w(t));
    let (rl, ra) = (clip.body_lin_vel_w(t), clip.body_ang_vel_w(t));
    let yaw_ref = quat_yaw_only(rq[0]);
    for &k in &spec.keypoints {
        let a = quat_rotate_inv(yaw, sub(s.body_pos[k], root_p));
        let b = quat_rotate_inv(yaw_ref, sub(rp[k], rp[0]));
        w.push3(sub(b, a));
    }
    for &k in &spec.keypoints {
        w.push3(quat_rotate_inv(
            yaw,
            quat_rotvec_world(s.body_quat[k], rq[k]),
        ));
    }
    for &k in &spec.keypoints {
        w.push3(quat_rotate_inv(yaw, sub(rl[k], s.body_lin[k])));
    }
    for &k in &spec.keypoints {
        w.push3(quat_rotate_inv(yaw, sub(ra[k], s.body_ang[k])));
    }
}

/// `object_state_<i>`: each object's [`object_state`], noisy `[21]` per object.
fn object_states<R: Rng + ?Sized>(
    w: &mut Writer<'_>,
    spec: &TaskSpec,
    x: &ObsInputs<'_>,
    noise: &mut Noise<'_, R>,
) {
    let mut state = [0.0; 21];
    for i in 0..spec.objects.len() {
        object_state(x.snap, i, &mut state);
        for v in state {
            let n = noise.draw(spec.cfg.observation.noise_object_state);
            w.push(v + n);
        }
    }
}

/// `object_points_<i>` of `privileged`: the clip's object points posed by the true object pose,
/// root frame: R·P + p with the pose [`object_state`] gives (clean: privileged), what the
/// authors' encoder_priv reads; zeros when the clip has none, m `[3 · POINTS_PER_OBJECT]` per
/// object.
fn object_points_posed(w: &mut Writer<'_>, spec: &TaskSpec, x: &ObsInputs<'_>) {
    let s = x.snap;
    let clip = &spec.clip;
    let (rp, rq) = (s.body_pos[0], s.body_quat[0]);
    for (i, ob) in spec.objects.iter().enumerate() {
        let p = quat_rotate_inv(rq, sub(s.obj_pos[i], rp));
        let rel = quat_mul(quat_conj(rq), s.obj_quat[i]);
        match clip.object_points() {
            Some(pts) => {
                for q in pts.object(ob.index) {
                    w.push3(add(quat_rotate(rel, *q), p));
                }
            }
            None => {
                for _ in 0..POINTS_PER_OBJECT {
                    w.push3([0.0; 3]);
                }
            }
        }
    }
}

/// `applied_torque`: joint torques over each motor's effort limit `[29]`.
fn applied_torque(w: &mut Writer<'_>, x: &ObsInputs<'_>) {
    let effort = haic_core::robot::JOINT_MOTORS;
    for j in 0..NUM_JOINTS {
        w.push(x.tau[j] / effort[j].effort_limit_nm());
    }
}

/// `applied_action`: the applied targets of the commanded joints minus the default pose, rad
/// `[23]`.
fn applied_action(w: &mut Writer<'_>, x: &ObsInputs<'_>) {
    for &j in &ACTION_JOINTS {
        w.push(x.applied[j] - DEFAULT_JOINT_POS[j]);
    }
}

/// `dynamics_params`: the episode's randomized dynamics parameters `[n_dyn]`.
fn dynamics_params(w: &mut Writer<'_>, dynamics: &[f32]) {
    for &v in dynamics {
        w.push(v as f64);
    }
}

// --- shared ---

/// Object `i` in the robot root frame: pos 3, rot 6, lin vel 3, ang vel 3, lin acc 3, ang acc 3.
pub(crate) fn object_state(s: &Snapshot, i: usize, out: &mut [f64; 21]) {
    {
        let (rp, rq) = (s.body_pos[0], s.body_quat[0]);
        let p = quat_rotate_inv(rq, sub(s.obj_pos[i], rp));
        let rel = quat_mul(quat_conj(rq), s.obj_quat[i]);
        let r6 = rot6(rel);
        let parts = [
            quat_rotate_inv(rq, s.obj_lin[i]),
            quat_rotate_inv(rq, s.obj_ang[i]),
            quat_rotate_inv(rq, s.obj_lin_acc[i]),
            quat_rotate_inv(rq, s.obj_ang_acc[i]),
        ];
        out[..3].copy_from_slice(&p);
        out[3..9].copy_from_slice(&r6);
        for (k, v) in parts.iter().enumerate() {
            out[9 + 3 * k..12 + 3 * k].copy_from_slice(v);
        }
    }
}

/// The first two columns of `q`'s rotation matrix.
fn rot6(q: Quat) -> [f64; 6] {
    let m = quat_to_matrix(q);
    [m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1]]
}

/// The `policy` row's writer as [`write_reference_frame`]'s sink: each value as written, a
/// contact-position coordinate plus one noise draw of `sigma`.
struct NoisyReference<'a, 'w, 'r, R: Rng + ?Sized> {
    w: &'a mut Writer<'w>,
    noise: &'a mut Noise<'r, R>,
    sigma: f64,
}

impl<R: Rng + ?Sized> ReferenceSink for NoisyReference<'_, '_, '_, R> {
    fn push(&mut self, x: f64) {
        self.w.push(x);
    }
    fn push_contact_pos(&mut self, x: f64) {
        let n = self.noise.draw(self.sigma);
        self.w.push(x + n);
    }
}

/// Rotation vector (world axes) from orientation `a` to orientation `b`.
fn quat_rotvec_world(a: Quat, b: Quat) -> Vec3 {
    quat_rotate(a, quat_rotvec_between(a, b))
}
