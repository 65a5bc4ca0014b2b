//! Running the `pedalopt` binary from an integration test.

use std::ffi::OsStr;
use std::process::{Command, Output};

/// Runs the `pedalopt` binary built for this test with `args`, from the crate root (so the
/// shipped `models/` and `examples/` paths resolve), and returns its output.
pub fn pedalopt<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    Command::new(env!("CARGO_BIN_EXE_pedalopt"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("run pedalopt")
}

/// [`pedalopt`], failing the test with the arguments and the standard error unless the run
/// succeeded.
pub fn pedalopt_ok<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    let args: Vec<std::ffi::OsString> = args.into_iter().map(|a| a.as_ref().to_owned()).collect();
    let out = pedalopt(&args);
    assert!(
        out.status.success(),
        "pedalopt {:?} failed: {}",
        args,
        stderr(&out)
    );
    out
}

/// A run's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// `pedalopt solve models/standard.toml --criterion <criterion> --nodes <nodes> --quiet --out
/// <out>` (the shipped standard model), failing the test unless it succeeded.
pub fn solve_standard(criterion: &str, nodes: usize, out: &std::path::Path) -> Output {
    pedalopt_ok([
        "solve",
        "models/standard.toml",
        "--criterion",
        criterion,
        "--nodes",
        &nodes.to_string(),
        "--quiet",
        "--out",
        out.to_str().expect("a UTF-8 path"),
    ])
}
