//! `haic._native`: haic's task environments for Python (PyO3, numpy).
//!
//! One class, [`PyVecEnv`] (`haic.VecEnv` in Python), over [`haic_env::VecEnv`]: `reset()`,
//! `step(actions)` with float32 numpy arrays, the observation layout, the reward terms. The
//! Python package (`python/haic`) adds the rsl_rl and Gymnasium adapters.
//!
//! Arrays: `actions` `[num_envs, 23]` float32 (action order `haic.ACTION_JOINT_NAMES`) is read in
//! place when it is C-contiguous float32 (no copy); observations, rewards and flags come back as
//! new numpy arrays, one copy out of the env's buffers per step. rsl_rl keeps the previous step's
//! observations until it has stored the transition, so views into buffers that the next step
//! overwrites would hand it wrong data; a copy of a few hundred kB per step costs far less than
//! the physics (measured by `python -m haic.bench`).
//!
//! Errors: every `haic_env::EnvError` becomes a `ValueError` with the CLI's message; a wrong
//! shape, dtype or a non-finite action is a `ValueError` naming the argument, the expected and
//! the found value. Stepping releases the GIL.

use haic_core::robot::{ACTION_JOINTS, JOINT_NAMES, NUM_ACTIONS};
use haic_env::spec::default_data_root;
use haic_env::{TaskSpec, VecEnv};
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::Arc;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A float32 array `[n, d]` holding `data`.
fn arr2<'py>(py: Python<'py>, data: &[f32], n: usize, d: usize) -> Bound<'py, PyArray2<f32>> {
    let a = PyArray1::from_slice_bound(py, data);
    a.reshape([n, d]).expect("the buffer is n·d long")
}

/// The batch of `num_envs` environments of one task (Python: `haic.VecEnv`).
#[pyclass(name = "VecEnv", module = "haic._native")]
struct PyVecEnv {
    inner: VecEnv,
    spec: Arc<TaskSpec>,
    /// `[N, 23]` scratch for actions that are not C-contiguous float32.
    actions: Vec<f32>,
}

impl PyVecEnv {
    fn obs_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.num_envs();
        let (p, q, w) = self.inner.dims();
        let d = PyDict::new_bound(py);
        d.set_item("policy", arr2(py, &self.inner.policy, n, p))?;
        d.set_item("privileged", arr2(py, &self.inner.privileged, n, q))?;
        d.set_item("world_model", arr2(py, &self.inner.world_model, n, w))?;
        // The critic-only group of `dynamics_to_actor = false` (no terms by default: not listed).
        let k = self.spec.layout.dynamics.dim();
        if k > 0 {
            d.set_item("dynamics", arr2(py, &self.inner.dynamics, n, k))?;
        }
        Ok(d)
    }
}

#[pymethods]
impl PyVecEnv {
    /// `task`: a shipped task name (`haic task list`) or a task TOML path; `physics`:
    /// `"randomized"` (the task's training randomization, pushes and observation noise) or
    /// `"nominal"` (none of them); `threads`: stepping threads (0 = all cores); `data_root`:
    /// where the clips live (default: `../shared/data` beside the repository, as the CLI).
    #[new]
    #[pyo3(signature = (task, num_envs, seed = 0, threads = 1, physics = "randomized", data_root = None))]
    fn new(
        task: &str,
        num_envs: usize,
        seed: u64,
        threads: usize,
        physics: &str,
        data_root: Option<PathBuf>,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(value_error("num_envs: expected ≥ 1, found 0"));
        }
        let root = data_root.unwrap_or_else(default_data_root);
        let mut spec = TaskSpec::builtin(task, &root).map_err(value_error)?;
        match physics {
            "randomized" => {}
            "nominal" => spec.cfg.make_nominal(),
            other => {
                return Err(value_error(format!(
                    "physics: expected \"randomized\" or \"nominal\", found {other:?}"
                )))
            }
        }
        let spec = Arc::new(spec);
        let threads = if threads == 0 {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        } else {
            threads
        };
        // Built reset (random start frames), as `haic task check` builds it.
        let inner = VecEnv::new(spec.clone(), num_envs, seed, threads).map_err(value_error)?;
        Ok(PyVecEnv {
            inner,
            spec,
            actions: vec![0.0; num_envs * NUM_ACTIONS],
        })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    /// Actions per env (23: every joint but the wrists).
    #[getter]
    fn num_actions(&self) -> usize {
        NUM_ACTIONS
    }

    /// The task's name.
    #[getter]
    fn task(&self) -> String {
        self.spec.name.clone()
    }

    /// The clip's frames: no episode is longer (control steps at 50 Hz).
    #[getter]
    fn max_episode_length(&self) -> usize {
        self.spec.frames()
    }

    /// Control period, s (50 Hz).
    #[getter]
    fn dt(&self) -> f64 {
        1.0 / haic_core::contract::CONTROL_HZ
    }

    /// Steps taken in each env's current episode, int32 `[num_envs]` (0 right after a reset).
    #[getter]
    fn episode_steps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i32>> {
        let v: Vec<i32> = self
            .inner
            .envs()
            .iter()
            .map(|e| e.episode_steps() as i32)
            .collect();
        PyArray1::from_vec_bound(py, v)
    }

    /// The observation layout: `{group: [(term, start, size), …]}` for the groups `policy`,
    /// `privileged`, `world_model`, and `dynamics` where the task's `dynamics_to_actor = false`
    /// gives the critic that group (each group's columns in this order).
    #[getter]
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new_bound(py);
        for g in self.spec.layout.groups() {
            let terms = PyList::empty_bound(py);
            let mut start = 0;
            for t in &g.terms {
                terms.append((t.name.clone(), start, t.size))?;
                start += t.size;
            }
            d.set_item(g.name, terms)?;
        }
        Ok(d)
    }

    /// Names of the reward terms, in the order of `info["reward_terms"]`'s columns.
    #[getter]
    fn reward_terms(&self) -> Vec<&'static str> {
        haic_env::reward::TERMS.to_vec()
    }

    /// Resets every env (random start frames as in training; `start` = one frame for all) and
    /// returns the observation groups `{policy, privileged, world_model}` (and `dynamics`, see
    /// `layout`), float32 `[N, dim]`.
    #[pyo3(signature = (start = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        start: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if let Some(f) = start {
            if f >= self.spec.frames() {
                return Err(value_error(format!(
                    "start: expected a clip frame in [0, {}), found {f}",
                    self.spec.frames()
                )));
            }
        }
        py.allow_threads(|| self.inner.reset_all(start));
        self.inner.drain_episodes();
        self.obs_dict(py)
    }

    /// The current observation groups (as `reset` returns them), without stepping.
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.obs_dict(py)
    }

    /// Steps every env with `actions` (float32 `[num_envs, 23]`, finite). Returns
    /// `(obs, rewards, terminated, time_outs, info)`: `obs` as from `reset` (after the automatic
    /// reset of finished envs), rewards float32 `[N]`, `terminated` / `time_outs` bool `[N]`,
    /// `info` with `reward_terms` float32 `[N, terms]` (weighted, dt-scaled), `episode_steps`
    /// int32 `[N]` (before the resets of this step: the length of a finished episode) and
    /// `episodes` (a list of dicts, one per episode that ended: length, return, termination,
    /// reached_end, start_frame).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let n = self.inner.num_envs();
        let Ok(arr) = actions.downcast::<PyArrayDyn<f32>>() else {
            let dtype = actions
                .getattr("dtype")
                .map(|d| d.to_string())
                .unwrap_or_else(|_| actions.get_type().to_string());
            return Err(value_error(format!("actions: expected a float32 numpy array of shape [{n}, {NUM_ACTIONS}], found {dtype}")));
        };
        if arr.shape() != [n, NUM_ACTIONS] {
            return Err(value_error(format!(
                "actions: expected shape [{n}, {NUM_ACTIONS}], found {:?}",
                arr.shape()
            )));
        }
        let ro = arr.readonly();
        // `as_slice` also accepts Fortran-contiguous memory, whose order is not the rows'.
        let in_place = if arr.is_c_contiguous() {
            ro.as_slice().ok()
        } else {
            None
        };
        let acts: &[f32] = match in_place {
            Some(s) => s,
            None => {
                for (o, v) in self.actions.iter_mut().zip(ro.as_array().iter()) {
                    *o = *v;
                }
                &self.actions
            }
        };
        if let Some(k) = acts.iter().position(|v| !v.is_finite()) {
            return Err(value_error(format!(
                "actions: expected finite values, found {} at [{}, {}]",
                acts[k],
                k / NUM_ACTIONS,
                k % NUM_ACTIONS
            )));
        }
        let before: Vec<u32> = self
            .inner
            .envs()
            .iter()
            .map(|e| e.episode_steps() as u32 + 1)
            .collect();
        let inner = &mut self.inner;
        py.allow_threads(|| inner.step(acts))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        drop(ro);
        let obs = self.obs_dict(py)?;
        let rewards = PyArray1::from_slice_bound(py, &self.inner.rewards);
        let term = PyArray1::from_vec_bound(
            py,
            self.inner
                .terminated
                .iter()
                .map(|&t| t != 0)
                .collect::<Vec<bool>>(),
        );
        let tout = PyArray1::from_vec_bound(
            py,
            self.inner
                .time_outs
                .iter()
                .map(|&t| t != 0)
                .collect::<Vec<bool>>(),
        );
        let k = haic_env::reward::TERMS.len();
        let mut terms = Vec::with_capacity(n * k);
        for i in 0..n {
            terms.extend(self.inner.last_terms(i).iter().map(|&v| v as f32));
        }
        let info = PyDict::new_bound(py);
        info.set_item("reward_terms", arr2(py, &terms, n, k))?;
        info.set_item(
            "episode_steps",
            PyArray1::from_vec_bound(py, before.iter().map(|&s| s as i32).collect::<Vec<i32>>()),
        )?;
        let eps = PyList::empty_bound(py);
        for e in self.inner.drain_episodes() {
            let d = PyDict::new_bound(py);
            d.set_item("length", e.length)?;
            d.set_item("return", e.ret)?;
            d.set_item("termination", e.termination.map(|t| t.as_str()))?;
            d.set_item("reached_end", e.reached_end)?;
            d.set_item("start_frame", e.start_frame)?;
            eps.append(d)?;
        }
        info.set_item("episodes", eps)?;
        Ok(pyo3::types::PyTuple::new_bound(
            py,
            [
                obs.into_any(),
                rewards.into_any(),
                term.into_any(),
                tout.into_any(),
                info.into_any(),
            ],
        ))
    }

    /// Steps the envs `steps` times with zero actions from Rust alone (no Python per step) and
    /// returns the wall seconds: the binding's overhead is `step`'s time over this one
    /// (`python -m haic.bench`).
    fn _rust_only_seconds(&mut self, py: Python<'_>, steps: usize) -> PyResult<f64> {
        let acts = vec![0f32; self.inner.num_envs() * NUM_ACTIONS];
        let inner = &mut self.inner;
        let t = py.allow_threads(|| {
            let t0 = std::time::Instant::now();
            for _ in 0..steps {
                inner.step(&acts)?;
                inner.drain_episodes();
            }
            Ok::<f64, haic_env::EnvError>(t0.elapsed().as_secs_f64())
        });
        t.map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        let (p, q, w) = self.inner.dims();
        format!(
            "haic.VecEnv(task={:?}, num_envs={}, policy={p}, privileged={q}, world_model={w})",
            self.spec.name,
            self.inner.num_envs()
        )
    }
}

/// A running FNV-1a over float32 arrays (C order): `haic task check --json` prints the same
/// fingerprint of every step's observations as `obs_fnv1a`, so a test compares Python and Rust
/// bit for bit.
#[pyclass(name = "Fnv1a", module = "haic._native")]
struct PyFnv1a(haic_core::fnv::Fnv1a);

#[pymethods]
impl PyFnv1a {
    #[new]
    fn new() -> Self {
        PyFnv1a(haic_core::fnv::Fnv1a::new())
    }

    /// Adds every value of a float32 array, in C order.
    fn update(&mut self, data: numpy::PyReadonlyArrayDyn<'_, f32>) {
        for v in data.as_array().iter() {
            self.0.f32(*v);
        }
    }

    /// The hash as 16 hex digits (as `haic task check` prints it).
    fn hexdigest(&self) -> String {
        format!("{:016x}", self.0.finish())
    }
}

/// The actions `haic task check --actions random` sends at step `step`: float32
/// `[num_envs, 23]` in [−1, 1), a seeded hash of (seed, step, index).
#[pyfunction]
fn check_actions<'py>(
    py: Python<'py>,
    num_envs: usize,
    step: u64,
    seed: u64,
) -> Bound<'py, PyArray2<f32>> {
    let mut out = vec![0f32; num_envs * NUM_ACTIONS];
    haic_env::fingerprint::check_actions(&mut out, step, seed);
    arr2(py, &out, num_envs, NUM_ACTIONS)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyVecEnv>()?;
    m.add_class::<PyFnv1a>()?;
    m.add_function(wrap_pyfunction!(check_actions, m)?)?;
    m.add(
        "ACTION_JOINT_NAMES",
        ACTION_JOINTS
            .iter()
            .map(|&j| JOINT_NAMES[j])
            .collect::<Vec<&str>>(),
    )?;
    m.add("JOINT_NAMES", JOINT_NAMES.to_vec())?;
    m.add("NUM_ACTIONS", NUM_ACTIONS)?;
    Ok(())
}
