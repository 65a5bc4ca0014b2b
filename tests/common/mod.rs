//! Helpers shared by the integration tests.

use pedalopt::model::Model;
use pedalopt::system::System;

/// The shipped standard model.
pub fn standard_system() -> System {
    System::new(
        Model::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/standard.toml"
        )))
        .unwrap(),
    )
}

/// The scratch-directory guard of `support` (one file for both).
#[allow(dead_code)]
#[path = "../support/scratch.rs"]
pub mod scratch;
