//! Integration tests of the gait simulator (one test binary; see each module).

/// `archive.csv`: a quality-diversity run's archive written and read back to the bits, and
/// what the reader refuses.
mod archive_file;
/// Batched rollouts give the scalar rollout's bits, at every lane count, and the gait
/// problem's (J1, energy) evaluations too.
mod batch;
/// Costs against the trace, determinism and a pinned reference rollout.
mod costs;
/// The kinds of CPG: their gene names in files and search boxes, the simulator driving each
/// with its pulse train, feedback on each, and an evolution over a kind.
mod cpg_kinds;
/// The CSV trace: header, row count, floats that parse back to the same bits.
mod csv;
/// Gait descriptors: the metrics' definitions, batched as scalar, as the problem's measures.
mod descriptors;
/// The dynamic model through the simulator: scalar and batched bits, its trace columns,
/// the bench in the settings.
mod dynamic;
/// Sensory feedback through the simulator: zero gains give the pinned open-loop bits, the
/// batched closed loop the scalar one's, and each law acts as it says.
mod feedback;
/// The gait file: round trips and errors that name the field.
mod file;
/// Spec invariants as property tests over random genomes of the default search box.
mod invariants;
/// The limits on sizes and values: what passes validation stays within them, and
/// what would diverge is refused naming the field.
mod limits;
/// The history file's rows and the robust costs' aggregates.
mod pieces;
/// A run's segments, best gait and files; an evaluation on randomised benches.
mod run;
/// Robots as data: the one-leg robot file gives the paper's bits, two legs on one carriage
/// through the simulator (costs, trace, metrics, files), and the genes between the legs.
mod two_legs;
