//! `cpgwalk.bench`: the test bench from Python, through the same runtime and trial session
//! as `cpgwalk run` and `cpgwalk evolve --device` (`bench_host`): [`run`], one gait on the
//! mock or a serial device, and [`PyBenchTrials`], the ask/tell trial session an optimiser
//! (pycma, pyribs, a Bayesian optimiser) drives.
//!
//! Ctrl-C: a trial runs on a thread of its own while the calling thread waits, checking
//! Python's signals every 20 ms; a `KeyboardInterrupt` tells the controller to make the leg
//! safe, waits for it, and is raised once the leg is at rest and the log closed.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bench_host::trials::{
    BenchTrials, Note, Purpose, ResetMode, Rig, TrialError, TrialRecord, TrialsFile, TrialsSetup,
};
use bench_host::{Device, SetupClock, open_device};
use bench_io::Protocol;
use bench_io::controller::CycleRecord;
use gait::Objective;
use gait::file::GaitFile;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{Kind, invalid, raise};
use crate::file::PyGait;
use crate::model::PyCosts;

/// A trial session's error as the exception a Python user expects: `KeyboardInterrupt` for
/// Ctrl-C, `InvalidParameterError` for bad input, `GaitIOError` for a file, else
/// `CpgwalkError` (a bench that failed its health check, a reset that could not finish).
fn trial_error(e: TrialError) -> PyErr {
    match &e {
        TrialError::Interrupted(_) => pyo3::exceptions::PyKeyboardInterrupt::new_err(e.to_string()),
        TrialError::File { path, source } => {
            crate::errors::io_error(source, &path.display().to_string())
        }
        e if e.is_bad_input() => invalid(e.to_string(), None),
        e => raise(Kind::Base, e.to_string(), &[]),
    }
}

fn protocol_of(name: &str) -> PyResult<Protocol> {
    Protocol::from_name(name).ok_or_else(|| {
        invalid(
            format!("protocol {name:?}: use \"firmata\" or \"dynamixel\""),
            Some("protocol"),
        )
    })
}

/// The calibration: a file's path, TOML text, or `None` for the stock bench's.
fn calibration_of(
    calibration: Option<&str>,
    protocol: Protocol,
) -> PyResult<bench_io::Calibration> {
    let path = calibration.map(Path::new).filter(|p| p.is_file());
    match (calibration, path) {
        (None, _) | (Some(_), Some(_)) => bench_host::device::read_calibration(path, protocol, 1)
            .map_err(|e| invalid(e.to_string(), Some("calibration"))),
        (Some(text), None) => bench_io::Calibration::from_toml_str_for(text, protocol)
            .map_err(|e| invalid(format!("calibration: {e}"), Some("calibration"))),
    }
}

/// Opens `device` (`"mock"` or a serial port) for one leg; Ctrl-C gives up the bring-up.
#[allow(clippy::too_many_arguments)]
fn open(
    py: Python<'_>,
    device: &str,
    protocol: Protocol,
    cal: &bench_io::Calibration,
    rate_hz: f64,
    seed: u64,
    mock_bench: Option<&str>,
    interrupts: &Arc<AtomicU32>,
) -> PyResult<(Device, Option<bench_io::mock::MockConfig>)> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(invalid(
            format!("rate {rate_hz} must be a positive number of Hz"),
            Some("rate"),
        ));
    }
    let mock = if device == "mock" {
        let mut config = bench_io::mock::MockConfig::for_protocol(protocol, seed);
        if let Some(b) = mock_bench {
            let bench = match Path::new(b).is_file() {
                true => std::fs::read_to_string(b).map_err(|e| crate::errors::io_error(&e, b))?,
                false => b.to_string(),
            };
            let bench = dynamics::Bench::from_toml(&bench)
                .map_err(|e| invalid(format!("mock_bench: {e}"), Some("mock_bench")))?;
            config = config.with_dynamics(bench);
        }
        Some(config)
    } else {
        None
    };
    let armed = Arc::new(AtomicBool::new(true));
    let clock = SetupClock::new(Arc::clone(interrupts), Arc::clone(&armed));
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let robot = gait::Robot::ONE_LEG;
    let opened = interruptible(py, interrupts, || {
        open_device(device, protocol, cal, &robot, mock, period, clock)
    })?;
    armed.store(false, Ordering::Relaxed);
    opened
        .map(|(d, _found)| (d, mock))
        .map_err(|e| raise(Kind::Base, e.to_string(), &[]))
}

/// Runs `work` on a thread of its own while this thread checks Python's signals; a
/// `KeyboardInterrupt` counts in `interrupts` (the controller makes the leg safe) and is
/// raised once `work` has returned.
fn interruptible<T: Send>(
    py: Python<'_>,
    interrupts: &AtomicU32,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|s| {
        let handle = s.spawn(work);
        let mut signal: Option<PyErr> = None;
        while !handle.is_finished() {
            py.detach(|| std::thread::sleep(Duration::from_millis(20)));
            if signal.is_none()
                && let Err(e) = py.check_signals()
            {
                interrupts.fetch_add(1, Ordering::Relaxed);
                signal = Some(e);
            }
        }
        let out = handle
            .join()
            .map_err(|_| raise(Kind::Base, "the bench thread panicked", &[]))?;
        match signal {
            Some(e) => Err(e),
            None => Ok(out),
        }
    })
}

/// A trial record as a dict: `index`, `purpose`, `generation`, `genes` (list), `costs`
/// (`Costs` or `None` for a failed trial), `cost` (the session's objective, `None` if
/// failed), `distance` (m), `sim_distance` (the model's, m), `x_start`, `x_end` (m, IR),
/// `edge_stop_s`, `fault`, `wall_s`, `log` (path).
fn record_dict<'py>(
    py: Python<'py>,
    r: &TrialRecord,
    objective: Objective,
    dir: &Path,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", r.index)?;
    d.set_item("purpose", r.purpose.name())?;
    d.set_item("generation", r.generation)?;
    d.set_item("genes", r.genes.clone())?;
    d.set_item("costs", r.costs.map(PyCosts::from))?;
    d.set_item("cost", r.cost(objective))?;
    d.set_item("feasible", r.costs.is_some_and(|c| c.feasible()))?;
    d.set_item("distance", r.costs.map(|c| c.distance))?;
    d.set_item("sim_distance", r.sim_distance_m)?;
    d.set_item("x_start", r.x_start_m)?;
    d.set_item("x_end", r.x_end_m)?;
    d.set_item("edge_stop_s", r.edge_stop_s)?;
    d.set_item("fault", r.fault.clone())?;
    d.set_item("wall_s", r.wall_s)?;
    d.set_item("log", dir.join(r.log_name()))?;
    Ok(d)
}

/// The walk's cycles as numpy columns: `t` (s), `cpg_hip`, `cpg_knee`, `cmd_hip`, `cmd_knee`,
/// `measured_hip`, `measured_knee` (rad; NaN where the servos report none), `ir_m`,
/// `x_body_raw`, `x_body` (m), `foot_force` (N, the FSRs' sum), `stance` (bool).
fn trace_dict<'py>(py: Python<'py>, records: &[CycleRecord]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let col = |f: fn(&CycleRecord) -> f64| records.iter().map(f).collect::<Vec<f64>>();
    d.set_item("t", col(|r| r.t_ns as f64 * 1e-9).into_pyarray(py))?;
    d.set_item("cpg_hip", col(|r| r.cpg_rad.hip).into_pyarray(py))?;
    d.set_item("cpg_knee", col(|r| r.cpg_rad.knee).into_pyarray(py))?;
    d.set_item("cmd_hip", col(|r| r.cmd_rad.hip).into_pyarray(py))?;
    d.set_item("cmd_knee", col(|r| r.cmd_rad.knee).into_pyarray(py))?;
    d.set_item("measured_hip", col(|r| r.measured_rad.hip).into_pyarray(py))?;
    d.set_item(
        "measured_knee",
        col(|r| r.measured_rad.knee).into_pyarray(py),
    )?;
    d.set_item("ir_m", col(|r| r.ir_m).into_pyarray(py))?;
    d.set_item("x_body_raw", col(|r| r.x_body_raw_m).into_pyarray(py))?;
    d.set_item("x_body", col(|r| r.x_body_m).into_pyarray(py))?;
    d.set_item(
        "foot_force",
        col(|r| r.fsr_n.iter().filter(|f| f.is_finite()).sum()).into_pyarray(py),
    )?;
    let stance: Vec<bool> = records.iter().map(|r| r.stance).collect();
    d.set_item("stance", stance.into_pyarray(py))?;
    Ok(d)
}

fn gait_or_default(gait: Option<&Bound<'_, PyAny>>) -> PyResult<GaitFile> {
    match gait {
        None => Ok(GaitFile::new(
            gait::Genome::EXAMPLE,
            gait::Settings::default(),
        )),
        Some(g) => {
            if let Ok(g) = g.cast::<PyGait>() {
                return Ok(g.get().inner.clone());
            }
            let path: PathBuf = g
                .extract()
                .map_err(|_| invalid("gait: a Gait or a gait file's path", Some("gait")))?;
            Ok(PyGait::load(&path)?.inner)
        }
    }
}

/// Runs a gait on the bench: ``device`` ``"mock"`` (in simulated time: no waiting, the same
/// numbers every run) or a serial port (``"/dev/ttyUSB0"``, a pty of ``cpgwalk emulate``) on
/// ``protocol`` ``"firmata"`` or ``"dynamixel"``, with ``calibration`` (a file's path or its
/// TOML text; ``None``: the stock bench's). From the safe pose the controller ramps in,
/// walks ``duration`` s, stops at the IR window's edge if the body gets there, and ramps
/// back; the log (MCAP, ``cpgwalk inspect`` reads it) goes to ``log``.
///
/// Returns a dict: ``costs`` (``Costs`` from the bench's sensors, on the model's scale;
/// ``None`` after a fault), ``distance`` (m, IR), ``fault``, ``x_start``, ``x_end``,
/// ``edge_stop_s``, ``log``, and ``trace``: the walk's cycles as numpy arrays.
#[pyfunction(name = "bench_run")]
#[pyo3(signature = (gait=None, *, device="mock", protocol="firmata", calibration=None, duration=3.0, rate=100.0, log=None, seed=1, mock_bench=None))]
#[allow(clippy::too_many_arguments)]
pub fn run<'py>(
    py: Python<'py>,
    gait: Option<&Bound<'py, PyAny>>,
    device: &str,
    protocol: &str,
    calibration: Option<&str>,
    duration: f64,
    rate: f64,
    log: Option<PathBuf>,
    seed: u64,
    mock_bench: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let gait = gait_or_default(gait)?;
    let protocol = protocol_of(protocol)?;
    let cal = calibration_of(calibration, protocol)?;
    let interrupts = Arc::new(AtomicU32::new(0));
    let (mut dev, mock) = open(
        py,
        device,
        protocol,
        &cal,
        rate,
        seed,
        mock_bench,
        &interrupts,
    )?;
    let log = match log {
        Some(p) => p,
        None => std::env::temp_dir().join(format!("cpgwalk-bench-{}.mcap", std::process::id())),
    };
    let meta = bench_host::schema::run_metadata(&bench_host::schema::RunInfo {
        device,
        protocol,
        rate_hz: rate,
        duration_s: duration,
        seed,
        gait: &gait,
        calibration: &cal,
        robot: &gait.settings.robot,
        mock: mock.as_ref(),
    });
    let rig = Rig {
        device_name: device.into(),
        calibration: cal,
        protocol,
        rate_hz: rate,
        interrupts: Arc::clone(&interrupts),
        simulated: dev.is_simulated(),
    };
    let result = interruptible(py, &interrupts, || {
        bench_host::trials::run_gait(&mut dev, &rig, &gait, duration, &log, meta)
    })?
    .map_err(trial_error)?;
    let d = PyDict::new(py);
    let o = &result;
    d.set_item("costs", o.costs.map(PyCosts::from))?;
    d.set_item("distance", o.costs.map(|c| c.distance))?;
    d.set_item("fault", o.fault.clone())?;
    d.set_item("x_start", o.x_start)?;
    d.set_item("x_end", o.x_end)?;
    d.set_item("edge_stop_s", o.edge.map(|e| e.walk_s))?;
    d.set_item("edge_stop_x", o.edge.map(|e| e.x_m))?;
    d.set_item("edge_stop_speed", o.edge.map(|e| e.speed_mps))?;
    d.set_item("log", log)?;
    d.set_item("trace", trace_dict(py, &o.records)?)?;
    Ok(d)
}

/// A trial session on the bench, for any optimiser: ``run(genes)`` runs one trial of the
/// base gait's 12 CPG genes (the carriage reset after the last trial, a health check, the
/// walk, its score) and books it in ``out`` (``trials.csv``, ``trials/NNNN.mcap``,
/// ``gaits.csv``, ``best.json`` and the checkpoint), as ``cpgwalk evolve --device`` does.
///
/// ``BenchTrials(out, resume=True, ...)`` reopens a session: it replays its recorded trials
/// to an optimiser that asks for the same gaits in the same order (the same seed), then goes
/// on, so no trial runs twice. Ctrl-C during a trial makes the leg safe and raises
/// ``KeyboardInterrupt``; that trial does not count.
#[pyclass(name = "BenchTrials", module = "cpgwalk._cpgwalk")]
pub struct PyBenchTrials {
    inner: Mutex<BenchTrials>,
    notes: Arc<Mutex<Vec<String>>>,
}

impl PyBenchTrials {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, BenchTrials>> {
        self.inner
            .lock()
            .map_err(|_| raise(Kind::State, "the session failed in an earlier call", &[]))
    }
}

#[pymethods]
impl PyBenchTrials {
    /// A new session in ``out`` (or, with ``resume``, the one there). ``base`` is the gait
    /// whose settings, kind of CPG and feedback every trialled gait shares (a ``Gait`` or a
    /// gait file's path; ``None``: the example gait).
    #[new]
    #[pyo3(signature = (out, *, device="mock", protocol="firmata", calibration=None, base=None, trial_duration=3.0, rate=100.0, cost="j1", reset="auto", reset_tolerance=0.05, seed=1, mock_bench=None, resume=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        out: PathBuf,
        device: &str,
        protocol: &str,
        calibration: Option<&str>,
        base: Option<&Bound<'_, PyAny>>,
        trial_duration: f64,
        rate: f64,
        cost: &str,
        reset: &str,
        reset_tolerance: f64,
        seed: u64,
        mock_bench: Option<&str>,
        resume: bool,
    ) -> PyResult<Self> {
        let file = if resume {
            TrialsFile::read(&out).map_err(trial_error)?
        } else {
            if out.join(bench_host::trials::CHECKPOINT_FILE).exists() {
                return Err(invalid(
                    format!(
                        "{} holds a trial session already: reopen it with resume=True, or \
                         choose another folder",
                        out.display()
                    ),
                    Some("out"),
                ));
            }
            let protocol = protocol_of(protocol)?;
            let setup = TrialsSetup {
                base: gait_or_default(base)?,
                calibration: calibration_of(calibration, protocol)?,
                protocol,
                objective: Objective::from_name(cost).ok_or_else(|| {
                    invalid(format!("cost {cost:?}: use \"j1\" or \"j2\""), Some("cost"))
                })?,
                rate_hz: rate,
                trial_duration_s: trial_duration,
                reset: match reset {
                    "auto" => ResetMode::Auto,
                    other => {
                        return Err(invalid(
                            format!(
                                "reset {other:?}: from Python the reset is \"auto\" (the \
                                 operator's reset is the CLI's, at its terminal)"
                            ),
                            Some("reset"),
                        ));
                    }
                },
                reset_tolerance_m: reset_tolerance,
                seed,
                command: vec!["python".into(), "cpgwalk.bench.BenchTrials".into()],
                strategy: None,
            };
            setup.controller_config().map_err(trial_error)?;
            std::fs::create_dir_all(&out)
                .map_err(|e| crate::errors::io_error(&e, &out.display().to_string()))?;
            TrialsFile::new(&setup).map_err(trial_error)?
        };
        let setup = file.setup().map_err(trial_error)?;
        let interrupts = Arc::new(AtomicU32::new(0));
        let (dev, _) = open(
            py,
            device,
            setup.protocol,
            &setup.calibration,
            setup.rate_hz,
            setup.seed,
            mock_bench,
            &interrupts,
        )?;
        let mut trials =
            BenchTrials::open(&out, file, dev, device, interrupts).map_err(trial_error)?;
        if resume {
            trials = trials.replaying();
        }
        let notes = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&notes);
        trials.on_note(move |n: Note| {
            if let Ok(mut v) = sink.lock() {
                v.push(n.to_string());
            }
        });
        Ok(Self {
            inner: Mutex::new(trials),
            notes,
        })
    }

    /// Runs (or, replaying a resumed session, hands back) a trial of ``genes``: returns its
    /// record (a dict: ``index``, ``purpose``, ``costs``, ``cost``, ``feasible``,
    /// ``distance``, ``sim_distance``, ``fault``, ``log``, …). A failed trial is a record with
    /// ``costs`` ``None``, not an exception.
    #[pyo3(signature = (genes, purpose="candidate", generation=0))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        genes: Vec<f64>,
        purpose: &str,
        generation: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let purpose = Purpose::from_name(purpose).ok_or_else(|| {
            invalid(
                format!("purpose {purpose:?}: use \"init\", \"candidate\" or \"reevaluation\""),
                Some("purpose"),
            )
        })?;
        let mut trials = self.lock()?;
        let interrupts = Arc::clone(trials.interrupts());
        let objective = trials.setup().objective;
        let dir = trials.dir().to_path_buf();
        let session: &mut BenchTrials = &mut trials;
        let record = interruptible(py, &interrupts, || {
            session.run(&genes, purpose, generation).cloned()
        });
        // Ctrl-C is counted for one trial only: the next call starts afresh.
        interrupts.store(0, Ordering::Relaxed);
        record_dict(py, &record?.map_err(trial_error)?, objective, &dir)
    }

    /// The cost a minimiser is told for ``genes``' trial: the session's cost (J1 or J2) of a
    /// feasible trial; ``1e6`` plus the violation for an infeasible one, ``1e9`` for a failed
    /// one (worse than any walk, as the CLI's GA is told).
    #[pyo3(signature = (genes, purpose="candidate", generation=0))]
    fn evaluate(
        &self,
        py: Python<'_>,
        genes: Vec<f64>,
        purpose: &str,
        generation: u64,
    ) -> PyResult<f64> {
        let r = self.run(py, genes, purpose, generation)?;
        let costs: Option<PyRef<'_, PyCosts>> = r.get_item("costs")?.and_then(|c| c.extract().ok());
        let cost: Option<f64> = r.get_item("cost")?.and_then(|c| c.extract().ok());
        Ok(match (costs, cost) {
            (Some(c), Some(cost)) if c.violation <= 0.0 => cost,
            (Some(c), _) => 1e6 + c.violation,
            _ => 1e9,
        })
    }

    /// Every trial so far (the records ``run`` returns).
    #[getter]
    fn trials<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let t = self.lock()?;
        let objective = t.setup().objective;
        t.trials()
            .iter()
            .map(|r| record_dict(py, r, objective, t.dir()))
            .collect()
    }

    /// The search box of the 12 CPG genes, ``[(low, high), …]`` (the CLI's).
    #[getter]
    fn bounds(&self) -> PyResult<Vec<(f64, f64)>> {
        let t = self.lock()?;
        let search = gait::SearchBox::for_cpg(t.setup().base.genome.cpg);
        Ok(gait::GaitProblem::bounds_of(&search)
            .into_iter()
            .take(12)
            .map(|b| (b.min, b.max))
            .collect())
    }

    /// The base gait's genes (a start for an optimiser).
    #[getter]
    fn base_genes(&self) -> PyResult<Vec<f64>> {
        Ok(self.lock()?.setup().base.genome.to_array().to_vec())
    }

    /// The model's distance of ``genes`` over a trial's duration (m).
    fn predicted_distance(&self, genes: Vec<f64>) -> PyResult<Option<f64>> {
        Ok(self.lock()?.predicted_distance(&genes))
    }

    /// The incumbent (the lowest mean cost over its trials) as a ``Gait`` with its mean bench
    /// costs (``best.json``); ``None`` before any trial was scored.
    fn best(&self) -> PyResult<Option<PyGait>> {
        Ok(self.lock()?.best().map(|inner| PyGait { inner }))
    }

    /// What the session said so far (health-check retries, reset moves, notes), and clears it.
    fn notes(&self) -> Vec<String> {
        self.notes
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }

    /// The session's folder.
    #[getter]
    fn out(&self) -> PyResult<PathBuf> {
        Ok(self.lock()?.dir().to_path_buf())
    }
}
