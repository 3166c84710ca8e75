//! `flexwing._native`: the Python package's bridge to the Rust library.
//!
//! Every function takes the deck as its source (text, file name, `--set` overrides), runs one
//! analysis of [`flexwing::jobs`] with the GIL released, and returns the report as JSON text
//! (the CLI's `--json` schema, decoded by the Python side) and the arrays as numpy arrays. The
//! Python classes (`python/flexwing/`) wrap these; nothing is computed here that the CLI does
//! not compute the same way.

use flexwing::deck::{self, Deck, DeckError};
use flexwing::jobs::{self, JobError};
use flexwing::param_study;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A deck as Python holds it: its text, the name its errors carry, and the overrides.
type Source = (String, String, Vec<String>);

/// The Python exception of a library error: `flexwing.DeckError(file, field, message)`,
/// `flexwing.AnalysisRefused(message)` or `flexwing.SolveError(message)`, classes defined in
/// `flexwing/errors.py`.
fn to_py_err(py: Python<'_>, e: JobError) -> PyErr {
    let raise = |class: &str, args| python_error(py, class, args);
    match e {
        JobError::Deck(DeckError {
            file,
            field,
            message,
        }) => raise("DeckError", (file, field, message)),
        JobError::Refused(m) => raise("AnalysisRefused", (m, String::new(), String::new())),
        e @ JobError::Invalid { .. } => raise(
            "AnalysisRefused",
            (e.to_string(), String::new(), String::new()),
        ),
        e @ JobError::Solve { .. } => {
            raise("SolveError", (e.to_string(), String::new(), String::new()))
        }
    }
}

/// An instance of the class `class` of `flexwing/errors.py` made with `args`, as a `PyErr`
/// (or the error of making it).
fn python_error(py: Python<'_>, class: &str, args: (String, String, String)) -> PyErr {
    let made = py
        .import("flexwing.errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call1(args));
    match made {
        Ok(value) => PyErr::from_value(value),
        Err(e) => e,
    }
}

/// Read the deck of a source (syntax, types, overrides; not yet its consistency).
fn read(source: &Source) -> Result<Deck, JobError> {
    let (text, name, overrides) = source;
    Ok(deck::read_str(text, name, overrides)?)
}

/// Run `job` with the GIL released and turn its error into the Python exception.
fn detached<T: Send>(
    py: Python<'_>,
    job: impl FnOnce() -> Result<T, JobError> + Send,
) -> PyResult<T> {
    py.detach(job).map_err(|e| to_py_err(py, e))
}

/// An n x 3 array of vectors.
fn vectors<'py>(py: Python<'py>, rows: &[[f64; 3]]) -> Bound<'py, PyAny> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    Array2::from_shape_vec((rows.len(), 3), flat)
        .expect("n x 3 entries")
        .into_pyarray(py)
        .into_any()
}

/// Check a deck completely (its mesh too); raises `DeckError`.
#[pyfunction]
fn check_deck(py: Python<'_>, text: String, name: String, overrides: Vec<String>) -> PyResult<()> {
    let source = (text, name, overrides);
    detached(py, move || {
        read(&source)?.to_model()?;
        Ok(())
    })
}

/// A deck written as TOML text from its JSON form (what `Deck.from_dict` was given).
#[pyfunction]
fn toml_from_json(py: Python<'_>, json: String, name: String) -> PyResult<String> {
    let refuse = |message: String| {
        to_py_err(
            py,
            JobError::Deck(DeckError {
                file: name.clone(),
                field: String::new(),
                message,
            }),
        )
    };
    let value: serde_json::Value =
        serde_json::from_str(&json).map_err(|e| refuse(format!("not a deck: {e}")))?;
    if !value.is_object() {
        return Err(refuse("a deck is a table (a dict of its fields)".into()));
    }
    let table = toml::Value::try_from(value)
        .map_err(|e| refuse(format!("not representable in TOML: {e}")))?;
    toml::to_string(&table).map_err(|e| refuse(format!("not representable in TOML: {e}")))
}

/// The number at an override path of a deck (after its overrides).
#[pyfunction]
fn number_at(
    py: Python<'_>,
    text: String,
    name: String,
    overrides: Vec<String>,
    path: String,
) -> PyResult<f64> {
    detached(py, move || {
        Ok(deck::number_at(&text, &name, &overrides, &path)?)
    })
}

/// `static`: (report JSON, arrays).
#[pyfunction]
fn run_static(
    py: Python<'_>,
    source: Source,
    plain_element: bool,
) -> PyResult<(String, Bound<'_, PyDict>)> {
    let (json, x, nodes, deformed, disp, rot, forces, moments) = detached(py, move || {
        let l = jobs::load(read(&source)?, true, plain_element)?;
        let run = jobs::static_analysis(&l)?;
        let x = run.solution.x.clone();
        let s = &l.system;
        let nodes: Vec<[f64; 3]> = s.node_positions().iter().map(|p| (*p).into()).collect();
        let deformed: Vec<[f64; 3]> = s.deformed_nodes(&x).iter().map(|p| (*p).into()).collect();
        let node_states: Vec<_> = (0..s.n_nodes()).map(|j| s.node_state(&x, j)).collect();
        let disp: Vec<[f64; 3]> = node_states.iter().map(|n| n.u.into()).collect();
        let rot: Vec<[f64; 3]> = node_states
            .iter()
            .map(|n| flexwing::rotation::rotation_vector(&n.theta).into())
            .collect();
        let elements: Vec<_> = (0..s.n_elements())
            .map(|e| s.element_state(&x, e))
            .collect();
        let forces: Vec<[f64; 3]> = elements.iter().map(|e| e.force.into()).collect();
        let moments: Vec<[f64; 3]> = elements.iter().map(|e| e.moment.into()).collect();
        let json = serde_json::to_string(&run.output).expect("a report serialises");
        Ok((json, x, nodes, deformed, disp, rot, forces, moments))
    })?;
    let arrays = PyDict::new(py);
    arrays.set_item("state", PyArray1::from_vec(py, x))?;
    arrays.set_item("node_positions", vectors(py, &nodes))?;
    arrays.set_item("deformed_nodes", vectors(py, &deformed))?;
    arrays.set_item("displacements", vectors(py, &disp))?;
    arrays.set_item("rotation_vectors", vectors(py, &rot))?;
    arrays.set_item("element_forces", vectors(py, &forces))?;
    arrays.set_item("element_moments", vectors(py, &moments))?;
    Ok((json, arrays))
}

/// `modes`: (report JSON, arrays).
#[pyfunction]
fn run_modes(
    py: Python<'_>,
    source: Source,
    count: usize,
    aero: bool,
    deformed: bool,
    plain_element: bool,
) -> PyResult<(String, Bound<'_, PyDict>)> {
    let (json, nodes, run) = detached(py, move || {
        let l = jobs::load(read(&source)?, aero, plain_element)?;
        let run = jobs::modes_analysis(&l, jobs::ModesRequest { count, deformed })?;
        let nodes: Vec<[f64; 3]> = l
            .system
            .node_positions()
            .iter()
            .map(|p| (*p).into())
            .collect();
        let json = serde_json::to_string(&run.output).expect("a report serialises");
        Ok((json, nodes, run))
    })?;
    let n_nodes = nodes.len();
    let eigenvalues: Vec<numpy::Complex64> = run.modes.iter().map(|m| m.eigenvalue).collect();
    let shapes: Vec<f64> = run
        .modes
        .iter()
        .flat_map(|m| m.node_shapes.iter().flatten().copied())
        .collect();
    let shapes = numpy::ndarray::Array3::from_shape_vec((run.modes.len(), n_nodes, 6), shapes)
        .expect("modes x nodes x 6 entries");
    let arrays = PyDict::new(py);
    arrays.set_item("eigenvalues", PyArray1::from_vec(py, eigenvalues))?;
    arrays.set_item("shapes", shapes.into_pyarray(py))?;
    arrays.set_item("node_positions", vectors(py, &nodes))?;
    arrays.set_item("state", PyArray1::from_vec(py, run.x))?;
    Ok((json, arrays))
}

/// `flutter`: (report JSON, arrays); with `direct` (or sensitivities) the crossings are also
/// solved directly, as `flutter --direct --sensitivities`, under the report's `direct`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (source, speeds, modes, linear, root_aoa_deg, plain_element, direct=false, sensitivities=Vec::new()))]
fn run_flutter(
    py: Python<'_>,
    source: Source,
    speeds: Vec<f64>,
    modes: usize,
    linear: bool,
    root_aoa_deg: Option<f64>,
    plain_element: bool,
    direct: bool,
    sensitivities: Vec<String>,
) -> PyResult<(String, Bound<'_, PyDict>)> {
    let request = jobs::FlutterRequest {
        speeds,
        modes,
        linear,
        root_aoa_deg,
        plain_element,
    };
    let (run, direct) = detached(py, move || {
        let run = jobs::flutter_analysis(read(&source)?, &request, &mut |_, _| {})?;
        let direct = if direct || !sensitivities.is_empty() {
            let (text, name, overrides) = source;
            let deck = jobs::DeckSource {
                text,
                name,
                overrides,
            };
            let points = jobs::direct_points(&run, &request, &deck, &sensitivities)?;
            Some(jobs::direct_reports(&run.result, &points))
        } else {
            None
        };
        Ok((run, direct))
    })?;
    let mut report = serde_json::to_value(&run.output).expect("a report serialises");
    if let Some(d) = direct {
        report["direct"] = serde_json::to_value(d).expect("a report serialises");
    }
    let json = report.to_string();
    let points = &run.result.points;
    let tracked = points.first().map_or(0, |p| p.eigenvalues.len());
    let roots: Vec<numpy::Complex64> = points
        .iter()
        .flat_map(|p| p.eigenvalues.iter().copied())
        .collect();
    let roots = Array2::from_shape_vec((points.len(), tracked), roots)
        .map_err(|e| PyRuntimeError::new_err(format!("ragged root table: {e}")))?;
    let arrays = PyDict::new(py);
    let speeds: Vec<f64> = points.iter().map(|p| p.speed).collect();
    arrays.set_item("speeds", PyArray1::from_vec(py, speeds))?;
    arrays.set_item("eigenvalues", roots.into_pyarray(py))?;
    let tip: Vec<[f64; 3]> = points.iter().map(|p| p.max_element_displacement).collect();
    arrays.set_item("tip_displacements", vectors(py, &tip))?;
    Ok((json, arrays))
}

/// `trim`: (report JSON, arrays).
#[pyfunction]
fn run_trim(
    py: Python<'_>,
    source: Source,
    speeds: Option<Vec<f64>>,
    plain_element: bool,
) -> PyResult<(String, Bound<'_, PyDict>)> {
    let run = detached(py, move || {
        let a = jobs::load_aircraft(read(&source)?, plain_element)?;
        Ok(jobs::trim_analysis(&a, speeds.as_deref()))
    })?;
    let json = serde_json::to_string(&run.output).expect("a report serialises");
    let points = &run.sweep.points;
    let column = |f: &dyn Fn(&flexwing::flight::TrimPoint) -> f64| -> Vec<f64> {
        points.iter().map(f).collect()
    };
    let arrays = PyDict::new(py);
    arrays.set_item("speeds", PyArray1::from_vec(py, column(&|p| p.speed_m_s)))?;
    arrays.set_item(
        "root_aoa_deg",
        PyArray1::from_vec(py, column(&|p| p.root_aoa_deg)),
    )?;
    arrays.set_item(
        "elevator_deg",
        PyArray1::from_vec(py, column(&|p| p.elevator_deg.unwrap_or(f64::NAN))),
    )?;
    arrays.set_item(
        "thrust_n",
        PyArray1::from_vec(py, column(&|p| p.thrust_n.unwrap_or(f64::NAN))),
    )?;
    let tip: Vec<[f64; 3]> = points
        .iter()
        .map(|p| p.tip_displacement.unwrap_or([f64::NAN; 3]))
        .collect();
    arrays.set_item("tip_displacements", vectors(py, &tip))?;
    Ok((json, arrays))
}

/// `flight-modes`: (report JSON, arrays).
#[pyfunction]
fn run_flight_modes(
    py: Python<'_>,
    source: Source,
    speeds: Option<Vec<f64>>,
    count: usize,
    single: bool,
    plain_element: bool,
) -> PyResult<(String, Bound<'_, PyDict>)> {
    let (run, names) = detached(py, move || {
        let a = jobs::load_aircraft(read(&source)?, plain_element)?;
        let dynamics = &a.flight.dynamics;
        let names: Vec<String> = (0..dynamics.len())
            .map(|i| dynamics.unknown_name(i))
            .collect();
        let run = jobs::flight_modes_analysis(&a, speeds.as_deref(), count, single);
        Ok((run, names))
    })?;
    let json = serde_json::to_string(&run.output).expect("a report serialises");
    let arrays = PyDict::new(py);
    let mut vectors = Vec::new();
    for (_, ms) in &run.points {
        let flat: Vec<numpy::Complex64> =
            ms.iter().flat_map(|m| m.vector.iter().copied()).collect();
        let table = Array2::from_shape_vec((ms.len(), names.len()), flat)
            .map_err(|e| PyRuntimeError::new_err(format!("ragged eigenvectors: {e}")))?;
        vectors.push(table.into_pyarray(py));
    }
    arrays.set_item("vectors", vectors)?;
    arrays.set_item("unknown_names", names)?;
    let speeds: Vec<f64> = run.points.iter().map(|(p, _)| p.speed_m_s).collect();
    arrays.set_item("speeds", PyArray1::from_vec(py, speeds))?;
    let roots: Vec<Bound<'_, PyArray1<numpy::Complex64>>> = run
        .points
        .iter()
        .map(|(_, ms)| PyArray1::from_vec(py, ms.iter().map(|m| m.eigenvalue).collect()))
        .collect();
    arrays.set_item("eigenvalues", roots)?;
    Ok((json, arrays))
}

/// The turbulence of `simulate(turbulence=(sigma, length, seed, spectrum))`.
fn turbulence_of(
    spec: Option<(f64, f64, u64, String)>,
) -> Result<Option<flexwing::turbulence::Turbulence>, JobError> {
    let Some((sigma, length, seed, spectrum)) = spec else {
        return Ok(None);
    };
    let invalid = |message: String| JobError::Invalid {
        field: "turbulence",
        message,
    };
    let spectrum = match spectrum.as_str() {
        "dryden" => flexwing::turbulence::Spectrum::Dryden,
        "von-karman" | "von_karman" => flexwing::turbulence::Spectrum::VonKarman,
        other => {
            return Err(invalid(format!(
                "the spectrum is `dryden` or `von-karman`, not `{other}`"
            )))
        }
    };
    flexwing::turbulence::Turbulence::new(spectrum, sigma, length, seed)
        .map(Some)
        .map_err(|e| invalid(e.to_string()))
}

/// `simulate`: (report JSON, arrays, the failure message if a step failed). The arrays hold
/// every state's history row, the watched elements, the deformed nodes every `frames` steps,
/// and the end state (JSON, for `restart`).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (source, alpha, speed, dt, steps, time, tol, mode, flight_mode, amplitude, scheme, gust, turbulence, stall, watch, restart, frames, plain_element))]
fn run_simulate(
    py: Python<'_>,
    source: Source,
    alpha: Option<f64>,
    speed: Option<f64>,
    dt: f64,
    steps: usize,
    time: Option<f64>,
    tol: Option<f64>,
    mode: usize,
    flight_mode: Option<String>,
    amplitude: f64,
    scheme: String,
    gust: Option<(f64, f64, f64)>,
    turbulence: Option<(f64, f64, u64, String)>,
    stall: bool,
    watch: Vec<usize>,
    restart: Option<String>,
    frames: Option<usize>,
    plain_element: bool,
) -> PyResult<(String, Bound<'_, PyDict>, Option<String>)> {
    struct Marched {
        json: String,
        failure: Option<String>,
        history: Vec<[f64; 10]>,
        watched: Vec<f64>,
        n_watched: usize,
        frames: Vec<f64>,
        frame_times: Vec<f64>,
        n_nodes: usize,
        end_state: String,
        steady: Vec<f64>,
    }
    let m = detached(py, move || {
        if frames == Some(0) {
            return Err(JobError::Invalid {
                field: "frames",
                message: "the frame interval must be at least 1 step".into(),
            });
        }
        let restart = restart
            .map(|text| {
                serde_json::from_str(&text).map_err(|e| JobError::Invalid {
                    field: "restart",
                    message: format!("not a march state (a result's end_state): {e}"),
                })
            })
            .transpose()?;
        let gust = gust.map(|(w0, h, t0)| flexwing::gust::Gust::vertical(w0, h, t0));
        let request = jobs::SimulateRequest {
            alpha,
            speed,
            dt,
            steps,
            time,
            tol,
            mode,
            flight_mode,
            amplitude,
            scheme: jobs::parse_scheme(&scheme)?,
            gust,
            turbulence: turbulence_of(turbulence)?,
            stall,
            watch,
            restart,
            plain_element,
        };
        let sim = jobs::prepare_simulation(read(&source)?, &request)?;
        let n_nodes = sim.system.n_nodes();
        let (mut history, mut watched) = (Vec::new(), Vec::new());
        let (mut shapes, mut frame_times) = (Vec::new(), Vec::new());
        let mut step = 0_usize;
        let mut state = sim.start.clone();
        let run = sim.run(&mut state, &mut |system, t, x, row| {
            history.push(row.values);
            watched.extend(row.watched.iter().flatten());
            if frames.is_some_and(|k| step.is_multiple_of(k)) {
                shapes.extend(
                    system
                        .deformed_nodes(x)
                        .iter()
                        .flat_map(|p| [p[0], p[1], p[2]]),
                );
                frame_times.push(t);
            }
            step += 1;
        })?;
        Ok(Marched {
            json: serde_json::to_string(&run.output).expect("a report serialises"),
            failure: run.failure_message(),
            history,
            watched,
            n_watched: request.watch.len(),
            frames: shapes,
            frame_times,
            n_nodes,
            end_state: serde_json::to_string(&state).expect("a march state serialises"),
            steady: sim.steady,
        })
    })?;
    let n = m.history.len();
    let history = Array2::from_shape_vec((n, 10), m.history.into_iter().flatten().collect())
        .expect("states x 10 entries");
    let watched = numpy::ndarray::Array3::from_shape_vec((n, m.n_watched, 5), m.watched)
        .expect("states x watched x 5 entries");
    let n_frames = m.frame_times.len();
    let frames = numpy::ndarray::Array3::from_shape_vec((n_frames, m.n_nodes, 3), m.frames)
        .expect("frames x nodes x 3 entries");
    let arrays = PyDict::new(py);
    arrays.set_item("history", history.into_pyarray(py))?;
    arrays.set_item("history_columns", jobs::HISTORY_COLUMNS.to_vec())?;
    arrays.set_item("watched", watched.into_pyarray(py))?;
    arrays.set_item("watched_columns", jobs::WATCHED_COLUMNS.to_vec())?;
    arrays.set_item("frames", frames.into_pyarray(py))?;
    arrays.set_item("frame_times", PyArray1::from_vec(py, m.frame_times))?;
    arrays.set_item("steady_state", PyArray1::from_vec(py, m.steady))?;
    arrays.set_item("end_state", m.end_state)?;
    Ok((m.json, arrays, m.failure))
}

/// A checked parameter study (`flexwing study`): its points, and one point's analysis as the
/// command line runs it. Built from the study text and its deck's text (`flexwing.Study`
/// holds those, so that it pickles, and rebuilds this where it is unpickled).
#[pyclass(module = "flexwing._native", frozen)]
struct NativeStudy {
    study: param_study::Study,
}

/// The Python exception of a study error: `flexwing.StudyError(file, field, message)`.
fn study_err(py: Python<'_>, e: param_study::StudyError) -> PyErr {
    python_error(py, "StudyError", (e.file, e.field, e.message))
}

/// A study row as a dict: index, params, status, outputs (None where there is none), message.
fn row_dict<'py>(py: Python<'py>, row: param_study::StudyRow) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", row.index)?;
    d.set_item("params", row.params)?;
    d.set_item("status", row.status.as_str())?;
    d.set_item("outputs", row.outputs)?;
    d.set_item("message", row.message)?;
    Ok(d)
}

#[pymethods]
impl NativeStudy {
    /// Check a study (its text and name) against its deck (text and name; None for the built-in
    /// deck), before any point runs.
    #[new]
    #[pyo3(signature = (text, name, deck=None))]
    fn new(
        py: Python<'_>,
        text: String,
        name: String,
        deck: Option<(String, String)>,
    ) -> PyResult<Self> {
        let study = py
            .detach(move || {
                let spec = param_study::StudySpec::from_toml(&text, &name)?;
                param_study::Study::new(spec, deck.as_ref().map(|(t, n)| (t.as_str(), n.as_str())))
            })
            .map_err(|e| study_err(py, e))?;
        Ok(Self { study })
    }

    /// The deck file the study names, relative to the study file (None: the built-in deck).
    #[staticmethod]
    fn deck_path(py: Python<'_>, text: &str, name: &str) -> PyResult<Option<String>> {
        param_study::StudySpec::from_toml(text, name)
            .map(|s| s.deck)
            .map_err(|e| study_err(py, e))
    }

    fn __len__(&self) -> usize {
        self.study.len()
    }

    /// The varied deck paths.
    fn paths(&self) -> Vec<String> {
        self.study.paths().to_vec()
    }

    /// The points: one list of values (per path) each.
    fn points(&self) -> Vec<Vec<f64>> {
        self.study.points().to_vec()
    }

    /// The names of the outputs of each point.
    fn output_columns(&self) -> Vec<String> {
        self.study.output_columns().to_vec()
    }

    /// The study's fingerprint (as the CLI's study.json records it).
    fn fingerprint(&self) -> String {
        self.study.fingerprint()
    }

    /// The indices of shard `index` of `count` (1-based, as `--shard I/N`).
    fn shard_points(&self, py: Python<'_>, index: usize, count: usize) -> PyResult<Vec<usize>> {
        let shard = param_study::Shard::parse(&format!("{index}/{count}"))
            .map_err(|e| to_py_err(py, JobError::Refused(format!("shard: {e}"))))?;
        Ok(self.study.shard_points(shard))
    }

    /// Compute point `i`, with the GIL released: a failure is a row with status "failed".
    fn run_point<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        if i >= self.study.len() {
            return Err(to_py_err(
                py,
                JobError::Refused(format!(
                    "point {i}: the study has {} points",
                    self.study.len()
                )),
            ));
        }
        let row = py.detach(|| self.study.run_point(i));
        row_dict(py, row)
    }

    /// Compute the points `indices` on `threads` worker threads (0: one per core), with the
    /// GIL released; rows in the order of `indices`.
    #[pyo3(signature = (indices, threads=0))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        indices: Vec<usize>,
        threads: usize,
    ) -> PyResult<Vec<Bound<'py, PyDict>>> {
        if let Some(&bad) = indices.iter().find(|&&i| i >= self.study.len()) {
            return Err(to_py_err(
                py,
                JobError::Refused(format!(
                    "point {bad}: the study has {} points",
                    self.study.len()
                )),
            ));
        }
        let rows = py.detach(|| {
            let done = std::sync::Mutex::new(Vec::with_capacity(indices.len()));
            let _ = self.study.run(&indices, threads, |row| {
                done.lock().unwrap_or_else(|e| e.into_inner()).push(row);
                Ok::<(), ()>(())
            });
            let mut rows = done.into_inner().unwrap_or_else(|e| e.into_inner());
            let order: std::collections::HashMap<usize, usize> =
                indices.iter().enumerate().map(|(k, &i)| (i, k)).collect();
            rows.sort_by_key(|r| order[&r.index]);
            rows
        });
        rows.into_iter().map(|r| row_dict(py, r)).collect()
    }
}

/// The speeds FROM, FROM + STEP, ... up to TO, as the command line's `--speeds FROM:TO:STEP`.
#[pyfunction]
fn speed_grid(py: Python<'_>, from: f64, to: f64, step: f64) -> PyResult<Vec<f64>> {
    jobs::speed_grid(from, to, step).map_err(|e| to_py_err(py, e))
}

/// The built-in decks: (text, file name) of the Patil wing and the Patil aircraft.
#[pyfunction]
fn builtin_decks() -> Vec<(&'static str, &'static str, &'static str)> {
    vec![
        ("patil_wing", deck::PATIL_WING, deck::PATIL_WING_NAME),
        (
            "patil_aircraft",
            deck::PATIL_AIRCRAFT,
            deck::PATIL_AIRCRAFT_NAME,
        ),
        ("pazy_wing", deck::PAZY_WING, deck::PAZY_WING_NAME),
        (
            "pazy_wing_noskin",
            deck::PAZY_WING_NOSKIN,
            deck::PAZY_WING_NOSKIN_NAME,
        ),
    ]
}

/// The library's version.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Dense eigen work inside the Krylov-Schur search runs on this thread (as the CLI does):
    // faer's rayon workers spun in sched_yield for 12 % of a simulation's CPU (issue 11).
    faer::set_global_parallelism(faer::Par::Seq);
    m.add_function(wrap_pyfunction!(check_deck, m)?)?;
    m.add_function(wrap_pyfunction!(toml_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(number_at, m)?)?;
    m.add_function(wrap_pyfunction!(run_static, m)?)?;
    m.add_function(wrap_pyfunction!(run_modes, m)?)?;
    m.add_function(wrap_pyfunction!(run_flutter, m)?)?;
    m.add_class::<NativeStudy>()?;
    m.add_function(wrap_pyfunction!(run_trim, m)?)?;
    m.add_function(wrap_pyfunction!(run_flight_modes, m)?)?;
    m.add_function(wrap_pyfunction!(run_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(speed_grid, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_decks, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
