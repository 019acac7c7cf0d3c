//! The independent reference of the oscillator tests: an adaptive Dormand–Prince 5(4)
//! integrator, over any fixed-size state, in plain `std`
//! arithmetic; `tests/accuracy.rs` checks the Rowat-Selverston neuron against it too.

/// Dormand–Prince 5(4) for the autonomous `dx/dt = f(x)` from `x` over `[0, span]`, with
/// adaptive steps to an error per step of `atol + rtol |x|` (component by component).
///
/// The tests call it once per RK4 sample interval with the input held, the way the RK4 step
/// holds it. Where the right-hand side has a kink (Matsuoka's `max(0, u)`), a step across it
/// has a local error of order `h^2` instead of `h^5`; the error estimate sees that too and
/// the controller shrinks the step around the kink until the tolerance holds, so the kink is
/// resolved (`tests/matsuoka.rs` checks this on a closed form).
pub fn dopri<const N: usize>(
    f: impl Fn(&[f64; N]) -> [f64; N],
    mut x: [f64; N],
    span: f64,
    rtol: f64,
    atol: f64,
) -> [f64; N] {
    // The input is held and the system is autonomous, so the nodes c_i are not needed.
    const A: [[f64; 6]; 7] = [
        [0.0; 6],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
        ],
        [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
        ],
    ];
    const B5: [f64; 7] = [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
        0.0,
    ];
    const B4: [f64; 7] = [
        5179.0 / 57600.0,
        0.0,
        7571.0 / 16695.0,
        393.0 / 640.0,
        -92097.0 / 339200.0,
        187.0 / 2100.0,
        1.0 / 40.0,
    ];
    let mut t = 0.0;
    let mut h = span / 4.0;
    while t < span {
        h = h.min(span - t);
        let mut k = [[0.0; N]; 7];
        for s in 0..7 {
            let mut xs = x;
            for (j, kj) in k.iter().enumerate().take(s) {
                for d in 0..N {
                    xs[d] += h * A[s][j] * kj[d];
                }
            }
            k[s] = f(&xs);
        }
        let mut x5 = x;
        let mut err = 0.0f64;
        for d in 0..N {
            let (mut s5, mut s4) = (0.0, 0.0);
            for s in 0..7 {
                s5 += B5[s] * k[s][d];
                s4 += B4[s] * k[s][d];
            }
            x5[d] += h * s5;
            let scale = atol + rtol * x[d].abs().max(x5[d].abs());
            err = err.max((h * (s5 - s4)).abs() / scale);
        }
        if err <= 1.0 {
            t += h;
            x = x5;
        }
        h *= (0.9 * err.max(1e-10).powf(-0.2)).clamp(0.2, 5.0);
    }
    x
}

/// The least-squares slope of `ln e` against `ln dt`: the observed order of convergence.
#[allow(dead_code)] // not every test binary fits orders
pub fn observed_order(dts: &[f64], errors: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = dts
        .iter()
        .zip(errors)
        .map(|(d, e)| (d.ln(), e.ln()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

/// `xs` as `[1.234e-5, …]`, for the measured errors the tests print.
#[allow(dead_code)] // not every test binary prints lists
pub fn sci(xs: &[f64]) -> String {
    let items: Vec<String> = xs.iter().map(|x| format!("{x:.3e}")).collect();
    format!("[{}]", items.join(", "))
}
