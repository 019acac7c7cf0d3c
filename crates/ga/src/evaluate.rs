//! Parallel evaluation of a batch on a rayon pool of a fixed number of
//! threads, one contiguous chunk per task, each result written to its own
//! slot (so results never depend on the thread count).

use rayon::prelude::*;

use crate::{Evaluation, GaError, Problem};

/// Evaluates batches with [`Problem::evaluate_batch`] on a dedicated rayon
/// pool of exactly the requested number of threads.
///
/// With one thread the batch is evaluated on the calling thread, with no pool.
#[derive(Debug)]
pub struct ParallelEvaluator {
    pool: Option<rayon::ThreadPool>,
    threads: usize,
    chunk_size: Option<usize>,
}

impl ParallelEvaluator {
    /// An evaluator with `threads` worker threads.
    ///
    /// # Errors
    /// [`GaError::ZeroThreads`] for `threads == 0`, [`GaError::TooManyThreads`] above
    /// [`MAX_THREADS`](crate::MAX_THREADS), [`GaError::ThreadPool`] if
    /// rayon cannot start the threads.
    pub fn new(threads: usize) -> Result<Self, GaError> {
        if threads == 0 {
            return Err(GaError::ZeroThreads);
        }
        if threads > crate::MAX_THREADS {
            return Err(GaError::TooManyThreads {
                threads,
                max: crate::MAX_THREADS,
            });
        }
        let pool = if threads == 1 {
            None
        } else {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .thread_name(|i| format!("cpgwalk-ga-eval-{i}"))
                .build()
                .map_err(|e| GaError::ThreadPool {
                    threads,
                    message: e.to_string(),
                })?;
            Some(pool)
        };
        Ok(Self {
            pool,
            threads,
            chunk_size: None,
        })
    }

    /// Sets the number of genomes per task; by default a batch is cut into
    /// `threads` chunks of nearly equal size (`ceil(len / threads)`).
    ///
    /// # Errors
    /// [`GaError::ZeroChunkSize`] for `chunk_size == 0`.
    pub fn with_chunk_size(mut self, chunk_size: usize) -> Result<Self, GaError> {
        if chunk_size == 0 {
            return Err(GaError::ZeroChunkSize);
        }
        self.chunk_size = Some(chunk_size);
        Ok(self)
    }

    /// The number of worker threads.
    #[must_use]
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Evaluates `genomes` into `out` (`out[i]` for `genomes[i]`).
    ///
    /// # Errors
    /// [`GaError::WrongEvaluationCount`] if the lengths differ.
    pub fn evaluate<P: Problem + Sync + ?Sized>(
        &self,
        problem: &P,
        genomes: &[Vec<f64>],
        out: &mut [Evaluation],
    ) -> Result<(), GaError> {
        if genomes.len() != out.len() {
            return Err(GaError::WrongEvaluationCount {
                expected: genomes.len(),
                got: out.len(),
            });
        }
        self.evaluate_same_len(problem, genomes, out);
        Ok(())
    }

    /// [`evaluate`](Self::evaluate) for `out.len() == genomes.len()`.
    pub(crate) fn evaluate_same_len<P: Problem + Sync + ?Sized>(
        &self,
        problem: &P,
        genomes: &[Vec<f64>],
        out: &mut [Evaluation],
    ) {
        if genomes.is_empty() {
            return;
        }
        match &self.pool {
            None => problem.evaluate_batch(genomes, out),
            Some(pool) => {
                let chunk = self
                    .chunk_size
                    .unwrap_or_else(|| genomes.len().div_ceil(self.threads));
                pool.install(|| {
                    genomes
                        .par_chunks(chunk)
                        .zip(out.par_chunks_mut(chunk))
                        .for_each(|(g, o)| problem.evaluate_batch(g, o));
                });
            }
        }
    }
}
