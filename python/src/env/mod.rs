//! The vector environment: N vehicles, each its own FMU instances, stepped in parallel on
//! a pool of threads (rayon). Every thread builds and keeps its own share of the
//! vehicles (in a thread-local) and is the only one that ever calls their FMUs: an FMU
//! instance stays on the thread that made it, which every FMU tolerates (some, such as
//! pythonfmu's, care), and nothing of an FMU crosses threads. Each step is one
//! `broadcast` on the pool: thread k steps share k.

mod chain;
mod config;
mod vehicle;

use std::cell::RefCell;
use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Result, anyhow};
use pyo3::buffer::PyBuffer;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::to_py;
use chain::Fmus;
use config::Config;
use vehicle::{ACT, OBS, Shared, Vehicle};

/// Length of [`Vehicle::state`]'s row.
const STATE: usize = 14;

/// One thread's vehicles: `range` of the vector.
struct Share {
    _fmus: Fmus,
    vehicles: Vec<Vehicle>,
    range: Range<usize>,
    obs: Vec<f32>,
    outcomes: Vec<vehicle::Outcome>,
}

thread_local! {
    /// The shares this thread holds, by vector id.
    static SHARES: RefCell<HashMap<u64, Share>> = RefCell::new(HashMap::new());
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// A share's results, handed back from its thread.
struct Stepped {
    range: Range<usize>,
    obs: Vec<f32>,
    outcomes: Vec<vehicle::Outcome>,
    /// Environments whose FMUs failed this step, and why.
    errors: Vec<(usize, String)>,
}

#[pyclass(module = "quadfmu._native")]
pub struct VecEnv {
    id: u64,
    pool: rayon::ThreadPool,
    shared: Arc<Shared>,
    #[pyo3(get)]
    num_envs: usize,
    /// The nominal vehicle: m, Jx, Jy, Jz, kb, kd, l, g, omega_max.
    #[pyo3(get)]
    nominal: Vec<f64>,
    #[pyo3(get)]
    hover_action: Vec<f64>,
}

fn split(n: usize, parts: usize) -> Vec<Range<usize>> {
    (0..parts)
        .map(|k| (n * k / parts)..(n * (k + 1) / parts))
        .collect()
}

impl VecEnv {
    /// `f(share)` on every thread's share; their results, in thread order.
    fn on_shares<R: Send>(&self, f: impl Fn(&mut Share) -> Result<R> + Sync) -> Result<Vec<R>> {
        let id = self.id;
        self.pool
            .broadcast(|_| {
                SHARES.with(|s| {
                    let mut shares = s.borrow_mut();
                    let share = shares
                        .get_mut(&id)
                        .ok_or_else(|| anyhow!("this thread holds no environments"))?;
                    f(share)
                })
            })
            .into_iter()
            .collect()
    }

    fn collect(&self, stepped: Vec<Stepped>, obs: &mut [f32], outcomes: &mut [vehicle::Outcome]) {
        for s in stepped {
            obs[s.range.start * OBS..s.range.end * OBS].copy_from_slice(&s.obs);
            outcomes[s.range.clone()].copy_from_slice(&s.outcomes);
        }
    }
}

/// A writable C-contiguous buffer of `n` elements.
fn output<T: pyo3::buffer::Element>(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    n: usize,
    what: &str,
) -> PyResult<PyBuffer<T>> {
    let b = PyBuffer::<T>::get(obj)?;
    if b.readonly() || !b.is_c_contiguous() || b.item_count() != n {
        return Err(PyValueError::new_err(format!(
            "{what}: a writable C-contiguous array of {n} elements is needed"
        )));
    }
    let _ = py;
    Ok(b)
}

#[pymethods]
impl VecEnv {
    /// The environments `config` (JSON, from quadfmu.gym) describes.
    #[new]
    fn new(py: Python<'_>, config: &str) -> PyResult<VecEnv> {
        cosim::fmu_log::install(true);
        let config = Config::parse(config).map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
        let n = config.num_envs;
        let threads = config.threads.clamp(1, n);
        let shared =
            Arc::new(Shared::new(config).map_err(|e| PyValueError::new_err(format!("{e:#}")))?);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|k| format!("quadfmu-env-{k}"))
            .build()
            .map_err(|e| PyValueError::new_err(format!("cannot start {threads} threads: {e}")))?;
        let id = NEXT_ID.fetch_add(1, Ordering::Relaxed);
        let ranges = split(n, threads);
        let built: Vec<Result<(vehicle::Nominal, [f64; ACT])>> = py.detach(|| {
            pool.broadcast(|ctx| {
                let range = ranges[ctx.index()].clone();
                let components = shared.layout.components(&shared.config);
                let fmus = Fmus::unpack(&components)?;
                let vehicles = range
                    .clone()
                    .map(|i| Vehicle::new(&shared, &fmus, i))
                    .collect::<Result<Vec<_>>>()?;
                let first = vehicles
                    .first()
                    .map(|v| (v.nominal(), v.hover_action(shared.config.action)));
                let len = range.len();
                SHARES.with(|s| {
                    s.borrow_mut().insert(
                        id,
                        Share {
                            _fmus: fmus,
                            vehicles,
                            range,
                            obs: vec![0.0; len * OBS],
                            outcomes: vec![Default::default(); len],
                        },
                    )
                });
                first.ok_or_else(|| anyhow!("no environments on this thread"))
            })
        });
        let first = built.into_iter().collect::<Result<Vec<_>>>();
        let (nominal, hover) = match first {
            Ok(all) => all[0],
            Err(e) => {
                // Each thread frees the instances it made before the error.
                pool.broadcast(|_| {
                    SHARES.with(|s| s.borrow_mut().remove(&id));
                });
                return Err(to_py(e));
            }
        };
        let f = nominal.airframe;
        Ok(VecEnv {
            id,
            pool,
            shared,
            num_envs: n,
            nominal: vec![
                f.m,
                f.jx,
                f.jy,
                f.jz,
                f.kb,
                f.kd,
                f.l,
                f.g,
                nominal.omega_max,
            ],
            hover_action: hover.to_vec(),
        })
    }

    #[classattr]
    fn obs_dim() -> usize {
        OBS
    }

    #[classattr]
    fn action_dim() -> usize {
        ACT
    }

    /// Resets every environment (environment i seeded `seeds[i]` where given, else it
    /// goes on with its own numbers); the observations into `obs` (float32, N × 18).
    #[pyo3(signature = (obs, seeds=None))]
    fn reset(
        &self,
        py: Python<'_>,
        obs: &Bound<'_, PyAny>,
        seeds: Option<Vec<u64>>,
    ) -> PyResult<()> {
        let out = output::<f32>(py, obs, self.num_envs * OBS, "obs")?;
        if let Some(s) = &seeds
            && s.len() != self.num_envs
        {
            return Err(PyValueError::new_err(format!(
                "seeds: {} given for {} environments",
                s.len(),
                self.num_envs
            )));
        }
        let shared = &self.shared;
        let stepped = py
            .detach(|| {
                self.on_shares(|share| {
                    for (k, v) in share.vehicles.iter_mut().enumerate() {
                        let i = share.range.start + k;
                        let seed = seeds.as_ref().map(|s| s[i]);
                        v.reset(shared, seed, &mut share.obs[k * OBS..(k + 1) * OBS])?;
                    }
                    Ok(Stepped {
                        range: share.range.clone(),
                        obs: share.obs.clone(),
                        outcomes: Vec::new(),
                        errors: Vec::new(),
                    })
                })
            })
            .map_err(to_py)?;
        let mut all = vec![0.0f32; self.num_envs * OBS];
        for s in stepped {
            all[s.range.start * OBS..s.range.end * OBS].copy_from_slice(&s.obs);
        }
        out.copy_from_slice(py, &all)
    }

    /// One step of every environment with `actions` (float64, N × 4, in [-1, 1]): the
    /// observations, rewards, terminated and truncated flags (uint8) into the arrays
    /// given. An environment that ended at the previous step is reset instead (its
    /// action ignored, reward 0: Gymnasium's next-step autoreset). An environment whose
    /// FMUs fail ends there (terminated, the crash penalty) and is reset next; the
    /// failures are returned, (environment, message), the others step on.
    fn step(
        &self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        obs: &Bound<'_, PyAny>,
        rewards: &Bound<'_, PyAny>,
        terminated: &Bound<'_, PyAny>,
        truncated: &Bound<'_, PyAny>,
    ) -> PyResult<Vec<(usize, String)>> {
        let n = self.num_envs;
        let a = PyBuffer::<f64>::get(actions)?;
        if a.item_count() != n * ACT {
            return Err(PyValueError::new_err(format!(
                "actions: {} numbers for {n} environments of {ACT}",
                a.item_count()
            )));
        }
        let actions: Vec<f64> = a.to_vec(py)?;
        if let Some(bad) = actions.iter().position(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "actions: environment {} has a non-finite action",
                bad / ACT
            )));
        }
        let obs_out = output::<f32>(py, obs, n * OBS, "obs")?;
        let rew_out = output::<f64>(py, rewards, n, "rewards")?;
        let term_out = output::<u8>(py, terminated, n, "terminated")?;
        let trunc_out = output::<u8>(py, truncated, n, "truncated")?;
        let shared = &self.shared;
        let stepped = py
            .detach(|| {
                self.on_shares(|share| {
                    let mut errors = Vec::new();
                    for (k, v) in share.vehicles.iter_mut().enumerate() {
                        let i = share.range.start + k;
                        let o = &mut share.obs[k * OBS..(k + 1) * OBS];
                        let done = if v.needs_reset {
                            v.reset(shared, None, o)
                                .map(|()| vehicle::Outcome::default())
                        } else {
                            let a: [f64; ACT] = actions[i * ACT..(i + 1) * ACT]
                                .try_into()
                                .expect("ACT numbers");
                            v.step(shared, &a, o)
                        };
                        share.outcomes[k] = done.unwrap_or_else(|e| {
                            errors.push((i, format!("{e:#}")));
                            v.needs_reset = true;
                            vehicle::Outcome {
                                reward: -shared.config.reward.crash,
                                terminated: true,
                                truncated: false,
                            }
                        });
                    }
                    Ok(Stepped {
                        range: share.range.clone(),
                        obs: share.obs.clone(),
                        outcomes: share.outcomes.clone(),
                        errors,
                    })
                })
            })
            .map_err(to_py)?;
        let mut all_obs = vec![0.0f32; n * OBS];
        let mut outcomes = vec![vehicle::Outcome::default(); n];
        let errors: Vec<(usize, String)> = stepped.iter().flat_map(|s| s.errors.clone()).collect();
        self.collect(stepped, &mut all_obs, &mut outcomes);
        obs_out.copy_from_slice(py, &all_obs)?;
        rew_out.copy_from_slice(py, &outcomes.iter().map(|o| o.reward).collect::<Vec<_>>())?;
        term_out.copy_from_slice(
            py,
            &outcomes
                .iter()
                .map(|o| u8::from(o.terminated))
                .collect::<Vec<_>>(),
        )?;
        trunc_out.copy_from_slice(
            py,
            &outcomes
                .iter()
                .map(|o| u8::from(o.truncated))
                .collect::<Vec<_>>(),
        )?;
        Ok(errors)
    }

    /// The true state of every environment (float64, N × 14): x, y, z, vx, vy, vz, q_w,
    /// q_x, q_y, q_z, p, q, r, t.
    fn states(&self, py: Python<'_>, out: &Bound<'_, PyAny>) -> PyResult<()> {
        let buf = output::<f64>(py, out, self.num_envs * STATE, "out")?;
        let rows = py
            .detach(|| {
                self.on_shares(|share| {
                    let mut rows = vec![0.0; share.vehicles.len() * STATE];
                    for (k, v) in share.vehicles.iter().enumerate() {
                        v.state(&mut rows[k * STATE..(k + 1) * STATE]);
                    }
                    Ok((share.range.clone(), rows))
                })
            })
            .map_err(to_py)?;
        let mut all = vec![0.0; self.num_envs * STATE];
        for (range, r) in rows {
            all[range.start * STATE..range.end * STATE].copy_from_slice(&r);
        }
        buf.copy_from_slice(py, &all)
    }

    #[classattr]
    fn state_dim() -> usize {
        STATE
    }
}

impl Drop for VecEnv {
    fn drop(&mut self) {
        // Each thread frees its own instances, without the GIL (a pythonfmu FMU takes it
        // to free itself; other Python threads go on meanwhile).
        let (id, pool) = (self.id, &self.pool);
        Python::attach(|py| {
            py.detach(|| {
                pool.broadcast(|_| {
                    SHARES.with(|s| s.borrow_mut().remove(&id));
                })
            })
        });
    }
}
