//! `docs/VALIDATION.md`'s predictive section of the standard model is what `pedalopt validate
//! --predictions` writes today: it re-solves ACT10 and STRESS10 at N = 50 (about 10 s) and
//! compares the section line by line. (The park2022 section is written by the same code; its
//! ACT10 has local optima that round-off can choose between, docs/MODEL.md, so it is not
//! re-solved here.) The rest of the document is checked without solves in
//! `commands::validate`'s unit test.

mod support;

use support::cli::pedalopt_ok;

fn section<'a>(text: &'a str, model: &str) -> Vec<&'a str> {
    let start = format!("<!-- predictions: {model} -->");
    let end = format!("<!-- end predictions: {model} -->");
    let lines: Vec<&str> = text.lines().collect();
    let a = lines
        .iter()
        .position(|l| *l == start)
        .unwrap_or_else(|| panic!("no `{start}`"));
    let b = lines
        .iter()
        .position(|l| *l == end)
        .unwrap_or_else(|| panic!("no `{end}`"));
    lines[a..=b].to_vec()
}

#[test]
fn the_standard_models_predictive_section_is_the_commands_output() {
    let out = pedalopt_ok(["validate", "models/standard.toml", "--predictions"]);
    let fresh = String::from_utf8(out.stdout).unwrap();
    let shipped = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/VALIDATION.md"),
    )
    .unwrap();
    let (now, doc) = (
        section(&fresh, "models/standard.toml"),
        section(&shipped, "models/standard.toml"),
    );
    assert!(now.len() > 20, "{now:?}");
    for (k, (a, b)) in now.iter().zip(&doc).enumerate() {
        assert_eq!(
            a, b,
            "docs/VALIDATION.md line {k} of the standard model's predictive section is stale: \
             regenerate it with `pedalopt validate models/standard.toml models/park2022.toml \
             --predictions > docs/VALIDATION.md`"
        );
    }
    assert_eq!(now.len(), doc.len());
}
