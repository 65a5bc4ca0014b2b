//! A sweep through a real Slurm: `pedalopt sweep --slurm --submit` on the one-node Slurm of
//! `scripts/slurm-local.sh`, then the same plan on the local pool; the two result tables
//! (without the measured seconds) and every solution are identical.
//!
//! Needs a running Slurm (`sudo scripts/slurm-local.sh start`, then `export
//! SLURM_CONF=/tmp/pedalopt-slurm/slurm.conf`). Without one the test says so and passes,
//! unless `PEDALOPT_REQUIRE_SLURM=1` is set, as `.ci/run` sets it after starting Slurm: then a
//! missing Slurm fails the test.

mod support;

use std::path::Path;
use std::process::Command;
use support::cli::pedalopt_ok;
use support::scratch::Scratch;

fn slurm_up() -> Result<(), String> {
    let out = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .map_err(|e| format!("sinfo: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    if out.status.success()
        && text
            .lines()
            .any(|l| ["idle", "mixed", "allocated"].contains(&l.trim()))
    {
        Ok(())
    } else {
        Err(format!(
            "sinfo: {} {}",
            text.trim(),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

fn table_without_seconds(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let s = header.iter().position(|h| *h == "seconds").unwrap();
    text.lines()
        .map(|l| {
            let mut c: Vec<&str> = l.split(',').collect();
            c.remove(s);
            c.join(",")
        })
        .collect()
}

#[test]
fn slurm_and_local_sweeps_agree() {
    if let Err(why) = slurm_up() {
        assert!(
            std::env::var("PEDALOPT_REQUIRE_SLURM").as_deref() != Ok("1"),
            "PEDALOPT_REQUIRE_SLURM=1 but no Slurm answers: {why}"
        );
        eprintln!("no Slurm here ({why}); start one with scripts/slurm-local.sh to run this test");
        return;
    }
    let dir = Scratch::new("sweep-slurm");
    let plan = dir.join("plan.toml");
    std::fs::write(
        &plan,
        format!(
            "format_version = 1\nname = \"slurm-test\"\nmodel = \"{}\"\ncriteria = [\"ACT10\", \"ENERGY\"]\nnodes = 8\nstarts = 2\n[axes]\n\"task.cadence_rpm\" = [70, 90]\n",
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("models/standard.toml")
                .display()
        ),
    )
    .unwrap();
    let (slurm, local) = (dir.join("slurm"), dir.join("local"));
    let out = pedalopt_ok([
        "sweep",
        plan.to_str().unwrap(),
        "--out",
        slurm.to_str().unwrap(),
        "--slurm",
        "--time",
        "00:10:00",
        "--submit",
    ]);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(text.contains("submitted job array"), "{text}");
    let script = std::fs::read_to_string(slurm.join("slurm/sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-7"), "{script}");
    // Wait for the array; collect works meanwhile.
    let started = std::time::Instant::now();
    loop {
        let c = pedalopt_ok(["sweep", "collect", slurm.to_str().unwrap()]);
        let t = String::from_utf8_lossy(&c.stdout).to_string();
        if t.contains(": 8 converged") {
            break;
        }
        assert!(
            t.contains(" 0 unconverged, 0 failed") && t.contains(" 0 invalid"),
            "{t}"
        );
        assert!(
            started.elapsed().as_secs() < 600,
            "the array did not finish in 600 s: {t}"
        );
        std::thread::sleep(std::time::Duration::from_millis(500));
    }
    // Every task wrote its log and none ran twice.
    let logs = std::fs::read_dir(slurm.join("slurm/logs")).unwrap().count();
    assert_eq!(logs, 8);
    pedalopt_ok([
        "sweep",
        plan.to_str().unwrap(),
        "--out",
        local.to_str().unwrap(),
        "--jobs",
        "2",
        "--quiet",
    ]);
    assert_eq!(table_without_seconds(&slurm), table_without_seconds(&local));
    for e in std::fs::read_dir(local.join("jobs")).unwrap().flatten() {
        let name = e.file_name();
        let read = |d: &Path| -> serde_json::Value {
            serde_json::from_str(
                &std::fs::read_to_string(d.join("jobs").join(&name).join("solution.json")).unwrap(),
            )
            .unwrap()
        };
        let (a, b) = (read(&slurm), read(&local));
        assert_eq!(a["points"], b["points"], "{name:?}");
        assert_eq!(a["multipliers"], b["multipliers"], "{name:?}");
        // Byte for byte, once each directory's own path (in the recorded model path) is
        // taken out.
        let bytes = |d: &Path| {
            std::fs::read_to_string(d.join("jobs").join(&name).join("solution.json"))
                .unwrap()
                .replace(&d.display().to_string(), "DIR")
        };
        assert_eq!(bytes(&slurm), bytes(&local), "{name:?}");
    }
    // Submitting again has nothing to do.
    let out = pedalopt_ok([
        "sweep",
        plan.to_str().unwrap(),
        "--out",
        slurm.to_str().unwrap(),
        "--slurm",
        "--submit",
    ]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("nothing to submit"));
}
