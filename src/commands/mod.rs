//! The `pedalopt` subcommands as library functions (the binary only parses arguments).
//! Each returns `Ok(exit_code)` for completed runs (0 = success, 1 = the run finished but did
//! not meet its goal, e.g. an unconverged solve or a failed check) and `Err` for bad input.

pub mod anneal;
pub mod check_derivatives;
pub mod check_model;
pub mod compare;
pub mod fit_paths;
pub mod plot;
pub mod reference;
pub mod sensitivity;
pub mod simulate;
pub mod solve;
pub mod split_model;
pub mod study;
pub mod sweep;
pub mod torque_angle;
pub mod validate;
pub mod validate_predictions;
pub mod verify;

pub use crate::io::result_dir::tool_version;

use crate::model::Model;
use crate::system::System;
use std::path::Path;

/// Load and validate a model file into a [`System`].
pub fn load_system(path: &Path) -> Result<System, String> {
    Model::load(path)
        .map(System::new)
        .map_err(|e| e.to_string())
}

/// Create an output directory.
pub fn create_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create output directory {}: {e}", dir.display()))
}
