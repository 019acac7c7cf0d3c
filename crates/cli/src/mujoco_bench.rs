//! `cpgwalk emulate --mujoco`: the bench the model did not write (`docs/mujoco-bench.md`),
//! served by the Python module `cpgwalk.mujoco_bench` (MuJoCo behind a StandardFirmata board
//! or a Dynamixel bus on a pty), started here with this process's stdin, stdout and stderr,
//! so its contract is `emulate`'s: the device path on the first stdout line, `silent S` on
//! stdin, exit 2 for bad input.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result};

use crate::args::EmulateArgs;
use crate::failure::bad_input;

/// Runs the MuJoCo bench until it exits; its exit code is this process's.
///
/// # Errors
/// Flags the MuJoCo bench does not take, or no Python to run it.
pub fn serve(args: &EmulateArgs) -> Result<()> {
    if args.plant.plant.is_some() || args.robot.is_some() || !args.fault.is_empty() {
        return Err(bad_input(
            "--mujoco serves one leg on MuJoCo's plant: drop --plant, --robot and --fault \
             (its faults are `silent S` on stdin)",
        ));
    }
    if args.vary_every.is_some() {
        return Err(bad_input(
            "--vary-every draws the kinetic model's benches; the MuJoCo bench takes its \
             parameters from --bench or --mjcf",
        ));
    }
    let python = args
        .python
        .clone()
        .unwrap_or_else(|| PathBuf::from("python3"));
    let mut cmd = Command::new(&python);
    // From a checkout: the module's source folder alone (it imports only its own files and
    // MuJoCo, not the compiled extension); else the installed package's.
    match source_module() {
        Some(dir) => {
            let path = std::env::var_os("PYTHONPATH").unwrap_or_default();
            let mut paths = vec![dir];
            paths.extend(std::env::split_paths(&path));
            cmd.env("PYTHONPATH", std::env::join_paths(paths)?);
            cmd.args(["-m", "mujoco_bench"]);
        }
        None => {
            cmd.args(["-m", "cpgwalk.mujoco_bench"]);
        }
    }
    cmd.args(["--protocol", args.protocol.name()]);
    cmd.args(["--seed", &args.seed.to_string()]);
    let files = [
        ("--mjcf", args.mjcf.as_deref()),
        ("--bench", args.plant.bench.as_deref()),
        ("--effects", args.effects.as_deref()),
        ("--calibration", args.calibration.as_deref()),
    ];
    for (flag, path) in files {
        if let Some(p) = path {
            cmd.arg(flag).arg(p);
        }
    }
    if let Some(d) = args.duration {
        cmd.args(["--duration", &d.to_string()]);
    }
    // `--mjcf export` (the default) runs this binary's `export mjcf`.
    if let Ok(exe) = std::env::current_exe() {
        cmd.env("CPGWALK_CLI", exe);
    }
    let status = cmd.status().with_context(|| {
        format!(
            "could not start {} for the MuJoCo bench; install Python 3 with `pip install \
             mujoco`, or give --python",
            python.display()
        )
    })?;
    match status.code() {
        Some(0) => Ok(()),
        Some(code) => std::process::exit(code),
        None => Err(anyhow::anyhow!("the MuJoCo bench was killed by a signal")),
    }
}

/// The checkout's `python/cpgwalk` folder (holding `mujoco_bench/`), found from the
/// binary's place in `target/PROFILE/` or the working directory, if there is one.
fn source_module() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let cwd = std::env::current_dir().ok()?;
    exe.ancestors()
        .chain(cwd.ancestors())
        .map(|dir| dir.join("python/cpgwalk"))
        .find(|dir| is_module_folder(dir))
}

fn is_module_folder(dir: &Path) -> bool {
    dir.join("mujoco_bench/__main__.py").is_file()
}
