//! The shipped criterion files (`examples/criteria/`): the `preset_*.toml` files equal the
//! presets term for term; together the files use every built-in term kind; each one solves
//! on a small mesh.

mod support;

use pedalopt::criteria::CriterionConfig;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use support::cli::pedalopt;
use support::scratch::Scratch;

fn files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/criteria");
    let mut f: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    f.sort();
    f
}

#[test]
fn preset_files_equal_the_presets() {
    for (file, name, exponent) in [
        ("preset_tracking.toml", "TRACKING", None),
        ("preset_stress10.toml", "STRESS", Some(10.0)),
        ("preset_act10.toml", "ACT", Some(10.0)),
        ("preset_energy.toml", "ENERGY", None),
        ("preset_smooth_energy.toml", "SMOOTH-ENERGY", None),
        ("preset_fdot.toml", "FDOT", None),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/criteria")
            .join(file);
        let from_file = CriterionConfig::load(&path).unwrap();
        let preset = CriterionConfig::preset(name, exponent).unwrap();
        assert_eq!(from_file, preset, "{file}");
    }
}

#[test]
fn every_term_kind_has_an_example_and_each_solves() {
    let files = files();
    let kinds: BTreeSet<String> = files
        .iter()
        .flat_map(|f| CriterionConfig::load(f).unwrap().terms)
        .map(|t| t.kind)
        .collect();
    let built_in: BTreeSet<String> = pedalopt::criteria::builtin::BUILT_IN
        .iter()
        .map(|t| t.name.to_string())
        .collect();
    assert_eq!(kinds, built_in);
    // One `term_*.toml` per kind.
    for k in &built_in {
        let f = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/criteria")
            .join(format!("term_{k}.toml"));
        assert!(f.is_file(), "{}", f.display());
    }
    let out = Scratch::absent("criteria");
    for f in files.iter().filter(|f| {
        f.file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with("term_"))
    }) {
        let dir = out.join(f.file_stem().unwrap());
        let _ = std::fs::remove_dir_all(&dir);
        let r = pedalopt([
            "solve",
            "models/standard.toml",
            "--criterion",
            f.to_str().unwrap(),
            "--nodes",
            "8",
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(
            r.status.success(),
            "{}: {}",
            f.display(),
            String::from_utf8_lossy(&r.stderr)
        );
    }
}
