//! `cpgwalk identify`: system identification of the kinetic model's bench parameters
//! (`dynamics::Bench`) from the bench's own logs (`cpgwalk run --log`, `crates/bench-host/src/schema.rs`). The
//! work is `crates/identify`'s (the replay on the mock, the cost, the staged CMA-ES, the
//! report); this is its glue: the flags, the files and the terminal. The result is `--out`
//! (the `--start` bench, or the logs' protocol's mock plant, with the fitted values
//! substituted) and its report, printed and written as JSON beside it (`BENCH.toml` →
//! `BENCH.report.json`). `docs/identify.md` has the rest.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Result;
use identify::{
    DEFAULT_EVALUATIONS, DEFAULT_SEED, Fitting, IdentifyError, Logs, MAX_LOGS, Progress,
};

use crate::args::IdentifyArgs;
use crate::failure::bad_input;

/// An identification's error as the CLI reports it: bad input (exit 2) but for the
/// optimiser's own failure, with `flag` in front where a flag was wrong.
fn failed(flag: &str, e: IdentifyError) -> anyhow::Error {
    if e.is_bad_input() {
        bad_input(format!("{flag}{e}"))
    } else {
        anyhow::Error::new(e)
    }
}

/// `BENCH.toml` → `BENCH.report.json`.
fn report_path(out: &Path) -> PathBuf {
    out.with_extension("report.json")
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// The progress on stderr (nothing with `--quiet`).
struct Terminal {
    quiet: bool,
    /// The line printed with the start bench's cost.
    heading: String,
}

impl Progress for Terminal {
    fn start(&mut self, cost: f64) {
        if !self.quiet {
            eprintln!("{}; start cost {cost:.5}", self.heading);
        }
    }

    fn stage(&mut self, text: &str) {
        if !self.quiet {
            eprintln!("  {text}");
        }
    }

    fn generation(&mut self, generation: u64, evaluations: u64, best_cost: f64) {
        if !self.quiet && generation % 20 == 19 {
            eprintln!("  {evaluations} evaluations, best cost {best_cost:.5}");
        }
    }
}

/// `cpgwalk identify`.
pub fn run(args: IdentifyArgs) -> Result<()> {
    let params =
        identify::parse_params(args.params.as_deref()).map_err(|e| failed("--params: ", e))?;
    let threads = crate::evaluate::threads_flag(args.threads)?;
    let evaluations = identify::check_evaluations(args.evaluations.unwrap_or(DEFAULT_EVALUATIONS))
        .map_err(|e| failed("--evaluations ", e))?;
    let seed = args.seed.unwrap_or(DEFAULT_SEED);
    if args.log.is_empty() {
        return Err(bad_input("give at least one --log FILE to fit"));
    }
    let count = args.log.len() + args.holdout.len();
    if count > MAX_LOGS {
        return Err(failed("", IdentifyError::TooManyLogs(count)));
    }
    let report_file = report_path(&args.out);
    for input in args
        .log
        .iter()
        .chain(&args.holdout)
        .chain(args.start.as_ref())
    {
        if same_file(input, &args.out) || same_file(input, &report_file) {
            return Err(bad_input(format!(
                "--out {} would overwrite the input {}",
                args.out.display(),
                input.display()
            )));
        }
    }

    let logs = Logs::read(&args.log, &args.holdout).map_err(|e| failed("", e))?;
    let (start, ranges) = match &args.start {
        Some(path) => crate::model::load_bench_with_ranges(path)?,
        None => (logs.default_start(), None),
    };
    let fitting = Fitting {
        params,
        start,
        ranges,
        start_name: args.start.as_ref().map(|p| p.display().to_string()),
        evaluations,
        seed,
        threads,
    };
    let n = fitting.params.len();
    let mut terminal = Terminal {
        quiet: args.quiet,
        heading: format!(
            "identify: {n} parameter{} from {} log{} ({} cycles), {evaluations} evaluations on \
             {threads} thread{}, seed {seed}",
            plural(n),
            logs.fitted.len(),
            plural(logs.fitted.len()),
            logs.fitted.iter().map(identify::Log::cycles).sum::<usize>(),
            plural(threads),
        ),
    };
    let mut identified =
        identify::identify(&logs, &fitting, &mut terminal).map_err(|e| failed("", e))?;
    identified.report.bench = Some(args.out.display().to_string());

    let text = identified.bench_file(&logs, &fitting)?;
    crate::output::write_bytes_atomic(&args.out, text.as_bytes())?;
    crate::output::write_atomic(&report_file, |w| {
        serde_json::to_writer_pretty(&mut *w, &identified.report)?;
        w.write_all(b"\n")?;
        Ok(())
    })?;

    let mut out = std::io::stdout().lock();
    write!(out, "{}", identified.report)?;
    writeln!(
        out,
        "wrote {} and {}",
        args.out.display(),
        report_file.display()
    )?;
    Ok(())
}
