//! The kinetic model (`crates/dynamics`) for Python: the mass matrix, the bias forces, a
//! scalar rollout and the MJCF export, which the MuJoCo agreement tests use.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::invalid;

/// A bench file's text (TOML), or the nominal bench.
pub fn bench(toml: Option<&str>) -> PyResult<::dynamics::Bench> {
    match toml {
        None => Ok(::dynamics::Bench::NOMINAL),
        Some(text) => ::dynamics::Bench::from_toml(text).map_err(|e| {
            let field = match &e {
                ::dynamics::BenchFileError::Invalid(b) => Some(b.field),
                ::dynamics::BenchFileError::Parse(_) => None,
            };
            invalid(e.to_string(), field)
        }),
    }
}

/// The configuration: `(x_b, θ2, θ3)`, or with the one-sided rail `(x_b, θ2, θ3, y_b)`.
fn configuration(b: &::dynamics::Bench, q: &[f64], name: &str) -> PyResult<()> {
    let n = if b.carriage.one_sided { 4 } else { 3 };
    if q.len() == n {
        Ok(())
    } else {
        Err(invalid(
            format!(
                "{name} has {} values; this bench has {n} coordinates",
                q.len()
            ),
            Some(name),
        ))
    }
}

/// The mass matrix `M(q)` (armature included) of the bench at `q = (x_b, θ2, θ3)` (3×3),
/// or with the one-sided rail at `(x_b, θ2, θ3, y_b)` (4×4).
#[pyfunction]
#[pyo3(signature = (q, bench_toml=None))]
pub fn dynamics_mass_matrix<'py>(
    py: Python<'py>,
    q: Vec<f64>,
    bench_toml: Option<&str>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let b = bench(bench_toml)?;
    configuration(&b, &q, "q")?;
    let inertia = ::dynamics::Inertia::of(&b);
    let t = ::dynamics::Trig::new(q[1], q[2]);
    let m = inertia.mass_matrix(&t);
    let mut rows = vec![
        vec![m[0], m[1], m[2]],
        vec![m[1], m[3], m[4]],
        vec![m[2], m[4], m[5]],
    ];
    if b.carriage.one_sided {
        let col = inertia.lift_column(&t);
        for (row, c) in rows.iter_mut().zip(col) {
            row.push(c);
        }
        rows.push(vec![col[0], col[1], col[2], inertia.mass]);
    }
    PyArray2::from_vec2(py, &rows).map_err(|e| invalid(e.to_string(), None))
}

/// The bias forces `c(q, q̇) + g(q)` (MuJoCo's `qfrc_bias`) of the bench, in the
/// coordinates of [`dynamics_mass_matrix`].
#[pyfunction]
#[pyo3(signature = (q, qdot, bench_toml=None))]
pub fn dynamics_bias<'py>(
    py: Python<'py>,
    q: Vec<f64>,
    qdot: Vec<f64>,
    bench_toml: Option<&str>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let b = bench(bench_toml)?;
    configuration(&b, &q, "q")?;
    configuration(&b, &qdot, "qdot")?;
    let inertia = ::dynamics::Inertia::of(&b);
    let t = ::dynamics::Trig::new(q[1], q[2]);
    let v = [qdot[0], qdot[1], qdot[2]];
    let mut out = inertia.bias(&t, &v).to_vec();
    if b.carriage.one_sided {
        out.push(inertia.lift_bias(&t, &v));
    }
    Ok(PyArray1::from_vec(py, out))
}

/// Rolls the scalar dynamic leg out over `commands` (one `(θ2_cmd, θ3_cmd)` pair per step of
/// `dt`), from the start pose or from `q0`, `v0`. Returns a dict of arrays, one row per step
/// (the state after it): `q` and `v` (n×3), `lift` (n×2: the carriage's height above its
/// rails and its rate, zero with the two-sided rail), `normal`, `tangential` (n), `torque`
/// and `reference` (n×2), `stance` (n, 0/1), `foot` (n×2).
#[pyfunction]
#[pyo3(signature = (commands, dt=1e-3, substeps=1, bench_toml=None, q0=None, v0=None))]
pub fn dynamics_rollout<'py>(
    py: Python<'py>,
    commands: Vec<[f64; 2]>,
    dt: f64,
    substeps: u32,
    bench_toml: Option<&str>,
    q0: Option<[f64; 3]>,
    v0: Option<[f64; 3]>,
) -> PyResult<Bound<'py, PyDict>> {
    let b = bench(bench_toml)?;
    let mut leg = ::dynamics::DynamicLeg::new((), &b, dt, substeps)
        .map_err(|e| invalid(e.to_string(), None))?;
    leg.set_state(q0.unwrap_or(leg.q()), v0.unwrap_or(leg.v()));
    let n = commands.len();
    let mut lift = Vec::with_capacity(n);
    let (mut q, mut v, mut torque, mut reference, mut foot) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    let (mut normal, mut tangential, mut stance) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    py.detach(|| {
        for [hip, knee] in &commands {
            let s = leg.step(*hip, *knee);
            q.push(s.q.to_vec());
            v.push(s.v.to_vec());
            lift.push(s.lift.to_vec());
            torque.push(s.torque.to_vec());
            reference.push(s.reference.to_vec());
            let (x, y) = leg.foot();
            foot.push(vec![x, y]);
            normal.push(s.normal);
            tangential.push(s.tangential);
            stance.push(f64::from(u8::from(s.stance)));
        }
    });
    let d = PyDict::new(py);
    d.set_item("q", table(py, &q, 3)?)?;
    d.set_item("v", table(py, &v, 3)?)?;
    d.set_item("lift", table(py, &lift, 2)?)?;
    d.set_item("torque", table(py, &torque, 2)?)?;
    d.set_item("reference", table(py, &reference, 2)?)?;
    d.set_item("foot", table(py, &foot, 2)?)?;
    d.set_item("normal", PyArray1::from_vec(py, normal))?;
    d.set_item("tangential", PyArray1::from_vec(py, tangential))?;
    d.set_item("stance", PyArray1::from_vec(py, stance))?;
    Ok(d)
}

/// The bench (nominal, or parsed from `bench_toml`) as a MuJoCo MJCF model.
#[pyfunction]
#[pyo3(signature = (bench_toml=None))]
pub fn dynamics_export_mjcf(bench_toml: Option<&str>) -> PyResult<String> {
    Ok(::dynamics::mjcf(&bench(bench_toml)?))
}

/// The nominal bench description as TOML (every field).
#[pyfunction]
pub fn dynamics_nominal_bench() -> String {
    ::dynamics::Bench::NOMINAL.to_toml()
}

/// The two-leg model of the bench (`dynamics::DynamicTwoLegs`) with the hips at `hip_x`.
fn two_legs(
    b: &::dynamics::Bench,
    hip_x: (f64, f64),
    dt: f64,
    substeps: u32,
) -> PyResult<::dynamics::DynamicTwoLegs> {
    ::dynamics::DynamicTwoLegs::new((), b, [hip_x.0, hip_x.1], dt, substeps).map_err(|e| {
        let field = match e {
            ::dynamics::DynamicsError::OneSidedTwoLegs => Some("carriage.one_sided"),
            ::dynamics::DynamicsError::HipX { .. } => Some("hip_x"),
            _ => None,
        };
        invalid(e.to_string(), field)
    })
}

/// Five values `(x_b, θ2a, θ3a, θ2b, θ3b)`.
fn five(x: &[f64], name: &str) -> PyResult<[f64; 5]> {
    <[f64; 5]>::try_from(x).map_err(|_| {
        invalid(
            format!("{name} has {} values; two legs have 5 coordinates", x.len()),
            Some(name),
        )
    })
}

/// The two-leg model's mass matrix (5×5, armature included) at `q = (x_b, θ2a, θ3a, θ2b,
/// θ3b)`, the legs of the bench on one carriage.
#[pyfunction]
#[pyo3(signature = (q, bench_toml=None))]
pub fn dynamics_two_leg_mass_matrix<'py>(
    py: Python<'py>,
    q: Vec<f64>,
    bench_toml: Option<&str>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let mut legs = two_legs(&bench(bench_toml)?, (0.0, 0.0), 1e-3, 1)?;
    legs.set_state(five(&q, "q")?, [0.0; 5]);
    let rows: Vec<Vec<f64>> = legs
        .mass_matrix()
        .dense()
        .iter()
        .map(|r| r.to_vec())
        .collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| invalid(e.to_string(), None))
}

/// The two-leg model's bias forces (MuJoCo's `qfrc_bias`) at `q`, `qdot`.
#[pyfunction]
#[pyo3(signature = (q, qdot, bench_toml=None))]
pub fn dynamics_two_leg_bias<'py>(
    py: Python<'py>,
    q: Vec<f64>,
    qdot: Vec<f64>,
    bench_toml: Option<&str>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let mut legs = two_legs(&bench(bench_toml)?, (0.0, 0.0), 1e-3, 1)?;
    legs.set_state(five(&q, "q")?, five(&qdot, "qdot")?);
    Ok(PyArray1::from_vec(py, legs.bias().to_vec()))
}

/// The two-leg model's foot centres `[(x_f, y_f), (x_f, y_f)]` at `q` with the hips at
/// `hip_x` (m).
#[pyfunction]
#[pyo3(signature = (q, hip_x, bench_toml=None))]
pub fn dynamics_two_leg_feet<'py>(
    py: Python<'py>,
    q: Vec<f64>,
    hip_x: (f64, f64),
    bench_toml: Option<&str>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let mut legs = two_legs(&bench(bench_toml)?, hip_x, 1e-3, 1)?;
    legs.set_state(five(&q, "q")?, [0.0; 5]);
    let rows: Vec<Vec<f64>> = legs.feet().iter().map(|&(x, y)| vec![x, y]).collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| invalid(e.to_string(), None))
}

/// Rolls the scalar two-leg model out over `commands` (one row `(θ2a, θ3a, θ2b, θ3b)`
/// commanded per step of `dt`), the hips at `hip_x`, from the start pose or from `q0`, `v0`.
/// Returns a dict of arrays, one row per step (the state after it): `q` and `v` (n×5),
/// `normal`, `tangential`, `stance` (n×2, per leg), `torque` and `reference` (n×4), `feet`
/// (n×4: `x_f, y_f` of each leg).
#[pyfunction]
#[pyo3(signature = (commands, hip_x, dt=1e-3, substeps=1, bench_toml=None, q0=None, v0=None))]
#[allow(clippy::too_many_arguments)]
pub fn dynamics_two_leg_rollout<'py>(
    py: Python<'py>,
    commands: Vec<[f64; 4]>,
    hip_x: (f64, f64),
    dt: f64,
    substeps: u32,
    bench_toml: Option<&str>,
    q0: Option<[f64; 5]>,
    v0: Option<[f64; 5]>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut legs = two_legs(&bench(bench_toml)?, hip_x, dt, substeps)?;
    legs.set_state(q0.unwrap_or(legs.q()), v0.unwrap_or(legs.v()));
    let n = commands.len();
    let rows = || Vec::<Vec<f64>>::with_capacity(n);
    let (mut q, mut v, mut normal, mut tangential, mut stance) =
        (rows(), rows(), rows(), rows(), rows());
    let (mut torque, mut reference, mut feet) = (rows(), rows(), rows());
    py.detach(|| {
        for c in &commands {
            let [a, b] = legs.step([(c[0], c[1]), (c[2], c[3])]);
            q.push(legs.q().to_vec());
            v.push(legs.v().to_vec());
            normal.push(vec![a.normal, b.normal]);
            tangential.push(vec![a.tangential, b.tangential]);
            stance.push(vec![
                f64::from(u8::from(a.stance)),
                f64::from(u8::from(b.stance)),
            ]);
            torque.push([a.torque, b.torque].concat());
            reference.push([a.reference, b.reference].concat());
            let [(xa, ya), (xb, yb)] = legs.feet();
            feet.push(vec![xa, ya, xb, yb]);
        }
    });
    let d = PyDict::new(py);
    d.set_item("q", table(py, &q, 5)?)?;
    d.set_item("v", table(py, &v, 5)?)?;
    d.set_item("normal", table(py, &normal, 2)?)?;
    d.set_item("tangential", table(py, &tangential, 2)?)?;
    d.set_item("stance", table(py, &stance, 2)?)?;
    d.set_item("torque", table(py, &torque, 4)?)?;
    d.set_item("reference", table(py, &reference, 4)?)?;
    d.set_item("feet", table(py, &feet, 4)?)?;
    Ok(d)
}

/// A rollout's rows as an `(n, width)` array (`(0, width)` for no rows).
fn table<'py>(
    py: Python<'py>,
    rows: &[Vec<f64>],
    width: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if rows.is_empty() {
        Ok(PyArray2::zeros(py, [0, width], false))
    } else {
        PyArray2::from_vec2(py, rows).map_err(|e| invalid(e.to_string(), None))
    }
}

/// Two legs of the bench on one carriage, the hips at `hip_x`, as a MuJoCo MJCF model.
#[pyfunction]
#[pyo3(signature = (hip_x, bench_toml=None))]
pub fn dynamics_export_mjcf_two_legs(
    hip_x: (f64, f64),
    bench_toml: Option<&str>,
) -> PyResult<String> {
    ::dynamics::mjcf_two_legs(&bench(bench_toml)?, [hip_x.0, hip_x.1]).map_err(|e| {
        let field = match e {
            ::dynamics::DynamicsError::OneSidedTwoLegs => Some("carriage.one_sided"),
            ::dynamics::DynamicsError::HipX { .. } => Some("hip_x"),
            _ => None,
        };
        invalid(e.to_string(), field)
    })
}

/// Adds this module's functions to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dynamics_mass_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_bias, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_rollout, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_export_mjcf, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_nominal_bench, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_two_leg_mass_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_two_leg_bias, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_two_leg_feet, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_two_leg_rollout, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_export_mjcf_two_legs, m)?)?;
    Ok(())
}
