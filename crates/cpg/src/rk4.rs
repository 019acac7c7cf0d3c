//! The classic fourth-order Runge-Kutta step, generic over the state size.

/// One classic RK4 step of `dt` from `(t, x)` for `dx/dt = f(t, x)`.
///
/// The state is a fixed-size array so the step never allocates; `N` is 2 for a
/// Rowat-Selverston neuron and can be larger for a dynamic leg model. The arithmetic order is
/// fixed (`x + dt/6 * (k1 + 2 k2 + 2 k3 + k4)`, component by component) so results are
/// reproducible bit for bit.
///
/// ```
/// // dx/dt = -x from x = 1: one step of 0.1 against exp(-0.1).
/// let [x] = cpg::rk4_step(|_, x: &[f64; 1]| [-x[0]], 0.0, &[1.0], 0.1);
/// assert!((x - (-0.1f64).exp()).abs() < 1e-7);
/// ```
#[inline]
pub fn rk4_step<const N: usize, F>(mut f: F, t: f64, x: &[f64; N], dt: f64) -> [f64; N]
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let half = 0.5 * dt;
    let k1 = f(t, x);
    let x2 = core::array::from_fn(|i| x[i] + half * k1[i]);
    let k2 = f(t + half, &x2);
    let x3 = core::array::from_fn(|i| x[i] + half * k2[i]);
    let k3 = f(t + half, &x3);
    let x4 = core::array::from_fn(|i| x[i] + dt * k3[i]);
    let k4 = f(t + dt, &x4);
    let sixth = dt / 6.0;
    core::array::from_fn(|i| x[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

#[cfg(test)]
mod tests {
    use super::rk4_step;

    #[test]
    fn integrates_a_time_only_cubic_exactly() {
        // dx/dt = 3 t^2 has x(t) = t^3; for f(t) alone RK4 is Simpson's rule, exact for cubics.
        let mut x = [0.0];
        let dt = 0.25;
        for k in 0..4 {
            x = rk4_step(|t, _| [3.0 * t * t], k as f64 * dt, &x, dt);
        }
        assert!((x[0] - 1.0).abs() < 1e-15, "{}", x[0]);
    }

    #[test]
    fn harmonic_oscillator_keeps_energy_to_fifth_order() {
        let mut x = [1.0, 0.0];
        let dt = 1e-3;
        for k in 0..6283 {
            x = rk4_step(|_, s| [s[1], -s[0]], k as f64 * dt, &x, dt);
        }
        let energy = x[0] * x[0] + x[1] * x[1];
        assert!((energy - 1.0).abs() < 1e-12, "{energy}");
    }
}
