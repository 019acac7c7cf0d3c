//! The batched rollout, from the simulator's side: genomes cut into batches for the
//! `kernels` crate's SIMD rollouts, and what no kernel batches scored one by one.
//!
//! The kernels give per genome the same bits as [`Simulator::score`]; see the `kernels`
//! crate for the kernel matrix. Rowat-Selverston CPGs run on the kernel asked for; Hopf CPGs
//! on one kernel per machine whatever the kernel asked for ([`Kernel::for_other_kinds`]:
//! each kind's rollout is compiled once per lane type, so one bounds the code and its build
//! time), with the same bits. Matsuoka CPGs are scored one genome at a time: batched, a step
//! in which any lane crosses the rectifier's kink is split for every lane, and a batch
//! measured slower than the scalar rollout (11.3 against 4.7 ms per 10 s rollout in one
//! binary, `docs/feedback.md`). A two-leg robot's Rowat-Selverston genomes run on the
//! narrow kernel of the instruction set asked for (`kernels::score_two_legs`), other kinds genome by
//! genome.

use cpg::CpgKind;
use kernels::{Descriptors, Kernel, LegPair, MAX_LANES, Outcome, Spec};

use crate::costs::Costs;
use crate::error::GaitError;
use crate::genome::Genome;
use crate::rollout::Simulator;
use crate::walker::RobotCpgs;

impl Simulator {
    /// The costs of each genome (`out[i]` for `genomes[i]`), stepping [`Kernel::lanes`]
    /// genomes together. Lane for lane the same bits as [`Simulator::score`], errors
    /// included; a short last batch runs on the narrowest kernel that holds it
    /// ([`Kernel::for_batch`]), padded with copies of a valid genome.
    ///
    /// Allocates nothing. `out[i]` is written for `i < min(genomes.len(), out.len())`; extra
    /// genomes or slots are left alone.
    pub fn score_batch(
        &self,
        kernel: Kernel,
        genomes: &[Genome],
        out: &mut [Result<Costs, GaitError>],
    ) {
        self.score_batch_into(kernel, genomes, out, None);
    }

    /// [`Simulator::score_batch`] that also tallies each genome's gait descriptors in the
    /// same pass, `descriptors[i]` beside `out[i]` (meaningful where `out[i]` is `Ok`): lane
    /// for lane the same bits as [`Simulator::score_described`], and the costs the same
    /// bits as [`Simulator::score_batch`]'s. Allocates nothing; writes
    /// `min(genomes.len(), out.len(), descriptors.len())` results.
    pub fn score_batch_described(
        &self,
        kernel: Kernel,
        genomes: &[Genome],
        out: &mut [Result<Costs, GaitError>],
        descriptors: &mut [Descriptors],
    ) {
        let n = genomes.len().min(out.len()).min(descriptors.len());
        self.score_batch_into(
            kernel,
            &genomes[..n],
            &mut out[..n],
            Some(&mut descriptors[..n]),
        );
    }

    /// [`Simulator::score_batch`], with the descriptors where `descriptors` is given (as long
    /// as `genomes`).
    fn score_batch_into(
        &self,
        kernel: Kernel,
        genomes: &[Genome],
        out: &mut [Result<Costs, GaitError>],
        mut descriptors: Option<&mut [Descriptors]>,
    ) {
        let n = genomes.len().min(out.len());
        let all = |kind: CpgKind| genomes[..n].iter().all(|g| g.cpg == kind);
        let two_legs = !self.settings().robot.is_one_leg();
        if two_legs && all(CpgKind::RowatSelverston) {
            // Two legs: batches of the narrow kernel only (`kernels::score_two_legs`).
            let kernel = kernel.narrow();
            let lanes = kernel.lanes();
            for (i, (genomes, out)) in genomes[..n]
                .chunks(lanes)
                .zip(out[..n].chunks_mut(lanes))
                .enumerate()
            {
                let d = descriptors
                    .as_deref_mut()
                    .map(|d| &mut d[i * lanes..][..genomes.len()]);
                self.score_two_leg_batch(kernel, genomes, out, d);
            }
            return;
        }
        let batched = if two_legs {
            // Two legs of another kind: one genome at a time.
            None
        } else if all(CpgKind::RowatSelverston) {
            Some(kernel)
        } else if all(CpgKind::Hopf) {
            Kernel::for_other_kinds()
        } else {
            None
        };
        // Matsuoka, mixed kinds, two legs, or no kernel for Hopf: one genome at a time.
        let Some(kernel) = batched else {
            for (i, (slot, g)) in out.iter_mut().zip(&genomes[..n]).enumerate() {
                *slot = match descriptors.as_deref_mut() {
                    None => self.score(g),
                    Some(d) => self.score_described(g).map(|(costs, gait)| {
                        d[i] = gait;
                        costs
                    }),
                };
            }
            return;
        };
        let mut start = 0;
        while start < n {
            let batch = kernel.for_batch(n - start);
            let end = (start + batch.lanes()).min(n);
            let d = descriptors.as_deref_mut().map(|d| &mut d[start..end]);
            self.score_one_batch(batch, &genomes[start..end], &mut out[start..end], d);
            start = end;
        }
    }

    /// Scores at most `kernel.lanes()` genomes as one batch.
    fn score_one_batch(
        &self,
        kernel: Kernel,
        batch: &[Genome],
        results: &mut [Result<Costs, GaitError>],
        descriptors: Option<&mut [Descriptors]>,
    ) {
        let mut cpgs = [None; MAX_LANES];
        for ((genome, result), cpg) in batch.iter().zip(results.iter_mut()).zip(&mut cpgs) {
            match self.cpg(genome) {
                Ok(c) => *cpg = Some(c),
                Err(e) => *result = Err(e),
            }
        }
        // Lanes without a valid genome repeat a valid one; their results are dropped.
        let Some(fill) = cpgs.iter().flatten().next().copied() else {
            return;
        };
        let lanes = cpgs.map(|c| c.unwrap_or(fill));
        let lanes = &lanes[..kernel.lanes().min(batch.len()).max(1)];
        let mut costs: [Outcome; MAX_LANES] = [Ok(Costs::default()); MAX_LANES];
        let mut gaits = [Descriptors::default(); MAX_LANES];
        let spec = self.spec();
        let done = if descriptors.is_some() {
            kernels::score_described(kernel, &spec, lanes, &mut costs, &mut gaits)
        } else {
            kernels::score(kernel, &spec, lanes, &mut costs)
        };
        if !done {
            // Not batchable on this kernel (cannot happen for the kinds sent here): one by one.
            for (i, (result, cpg)) in results.iter_mut().zip(&cpgs).enumerate() {
                if let Some(c) = cpg {
                    let one = RobotCpgs::one(*c);
                    *result = if descriptors.is_some() {
                        self.score_cpg_described(one).map(|(costs, g)| {
                            gaits[i] = g;
                            costs
                        })
                    } else {
                        self.score_cpg(one)
                    };
                }
            }
        }
        if let Some(d) = descriptors {
            for (slot, g) in d.iter_mut().zip(gaits) {
                *slot = g;
            }
        }
        if !done {
            return;
        }
        for ((result, cpg), cost) in results.iter_mut().zip(&cpgs).zip(costs) {
            if cpg.is_some() {
                *result = cost.map_err(|d| GaitError::Diverged { step: d.step });
            }
        }
    }

    /// Scores at most `kernel.lanes()` genomes of a two-leg robot as one batch.
    fn score_two_leg_batch(
        &self,
        kernel: Kernel,
        batch: &[Genome],
        results: &mut [Result<Costs, GaitError>],
        descriptors: Option<&mut [Descriptors]>,
    ) {
        let mut gaits = [Descriptors::default(); MAX_LANES];
        let mut pairs = [None; MAX_LANES];
        for (i, ((genome, result), pair)) in batch
            .iter()
            .zip(results.iter_mut())
            .zip(&mut pairs)
            .enumerate()
        {
            match self.robot_cpgs(genome) {
                Ok(RobotCpgs {
                    first,
                    second: Some((second, coupling)),
                }) => {
                    *pair = Some(LegPair {
                        first,
                        second,
                        coupling,
                    })
                }
                Ok(one) => {
                    *result = self.score_cpg_described(one).map(|(costs, g)| {
                        gaits[i] = g;
                        costs
                    })
                }
                Err(e) => *result = Err(e),
            }
        }
        let Some(fill) = pairs.iter().flatten().next().copied() else {
            if let Some(d) = descriptors {
                d.copy_from_slice(&gaits[..d.len()]);
            }
            return;
        };
        let lanes = pairs.map(|p| p.unwrap_or(fill));
        let lanes = &lanes[..batch.len().min(kernel.lanes())];
        let mut costs: [Outcome; MAX_LANES] = [Ok(Costs::default()); MAX_LANES];
        let mut batched = [Descriptors::default(); MAX_LANES];
        let spec = self.spec();
        let done = if descriptors.is_some() {
            kernels::score_two_legs_described(kernel, &spec, lanes, &mut costs, &mut batched)
        } else {
            kernels::score_two_legs(kernel, &spec, lanes, &mut costs)
        };
        for (i, pair) in pairs.iter().enumerate().take(batch.len()) {
            if let Some(p) = pair {
                if done {
                    gaits[i] = batched[i];
                } else {
                    results[i] = self
                        .score_cpg_described(RobotCpgs {
                            first: p.first,
                            second: Some((p.second, p.coupling)),
                        })
                        .map(|(costs, g)| {
                            gaits[i] = g;
                            costs
                        });
                }
            }
        }
        if let Some(d) = descriptors {
            d.copy_from_slice(&gaits[..d.len()]);
        }
        if !done {
            return;
        }
        for ((result, pair), cost) in results.iter_mut().zip(&pairs).zip(costs) {
            if pair.is_some() {
                *result = cost.map_err(|d| GaitError::Diverged { step: d.step });
            }
        }
    }

    /// What the kernels need of the settings.
    fn spec(&self) -> Spec {
        let settings = self.settings();
        Spec {
            leg: settings.leg,
            plant: *self.plant(),
            dt: settings.dt,
            steps: self.steps(),
            energy_weight: settings.energy_weight,
            joint_max: settings.robot.joint_max(),
            hip_x: crate::rollout::hip_x(settings),
        }
    }
}

/// The scalar rollout ([`Simulator::rollout`]'s loop) compiled with FMA, so that `f64`'s
/// fused multiply-adds are `vfmadd` instructions instead of calls to the C library's `fma`
/// (the same, correctly rounded bits).
#[cfg(all(target_arch = "x86_64", feature = "std"))]
#[allow(unsafe_code)]
#[inline]
pub(crate) fn rollout_fma<S: crate::rollout::Samples>(
    token: lanes::FmaToken,
    sim: &Simulator,
    cpg: crate::walker::RobotCpgs,
    sink: S,
) -> Result<Costs, GaitError> {
    // SAFETY: the token proves this machine has FMA, what the function is compiled for.
    unsafe { scalar_fma(token, sim, cpg, sink) }
}

/// [`Simulator::rollout_loop`] with FMA enabled (`f64::mul_add` becomes `vfmadd…sd`).
#[cfg(all(target_arch = "x86_64", feature = "std"))]
#[target_feature(enable = "fma")]
fn scalar_fma<S: crate::rollout::Samples>(
    _: lanes::FmaToken,
    sim: &Simulator,
    cpg: crate::walker::RobotCpgs,
    sink: S,
) -> Result<Costs, GaitError> {
    sim.rollout_loop(cpg, sink)
}
