//! The [`Observer`] that [`run`](crate::run) reports every generation to
//! (progress bars, history files, Ctrl-C handling).

use core::ops::ControlFlow;

use crate::{GenerationStats, Individual, RunReport};

/// Receives each generation's statistics from [`run`](crate::run).
pub trait Observer {
    /// Called after every `tell` with that generation's statistics and the
    /// best individual so far. Return `ControlFlow::Break(())` to stop the run
    /// (it then returns [`StopReason::Observer`](crate::StopReason::Observer)).
    fn on_generation(
        &mut self,
        stats: &GenerationStats,
        best: Option<&Individual>,
    ) -> ControlFlow<()>;

    /// Called once when the run ends. Does nothing by default.
    fn on_finish(&mut self, report: &RunReport) {
        let _ = report;
    }
}

/// The observer that ignores everything.
impl Observer for () {
    fn on_generation(&mut self, _: &GenerationStats, _: Option<&Individual>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// Any `FnMut(&GenerationStats, Option<&Individual>) -> ControlFlow<()>` is an
/// observer.
impl<F> Observer for F
where
    F: FnMut(&GenerationStats, Option<&Individual>) -> ControlFlow<()>,
{
    fn on_generation(
        &mut self,
        stats: &GenerationStats,
        best: Option<&Individual>,
    ) -> ControlFlow<()> {
        self(stats, best)
    }
}
