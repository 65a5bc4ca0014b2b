//! `pedalopt sweep` on this machine: `--jobs 2` and `--jobs 1` give the same table and
//! solutions; a sweep killed half-way finishes only its missing jobs when rerun; a job whose
//! files were altered is redone; collect reports pending jobs; bad plans and mismatched
//! directories are refused by name.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use support::cli::{pedalopt, pedalopt_ok, solve_standard, stderr};
use support::scratch::Scratch;

/// A small plan: 2 cadences × (ACT10, TRACKING) × `starts` on an 8-interval mesh.
fn write_plan(dir: &Path, starts: usize, cadences: &str) -> PathBuf {
    let path = dir.join("plan.toml");
    // The model by a path relative to the plan (as the shipped examples give it), so the
    // workers, which run from the sweep directory's copy of the plan, must not re-resolve it.
    let models = dir.join("models");
    std::fs::create_dir_all(&models).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("models/standard.toml"),
        models.join("standard.toml"),
    )
    .unwrap();
    std::fs::write(
        &path,
        format!(
            "format_version = 1\nname = \"test\"\nmodel = \"models/standard.toml\"\ncriteria = [\"ACT10\", \"TRACKING\"]\nnodes = 8\nstarts = {starts}\n[axes]\n\"task.cadence_rpm\" = {cadences}\n"
        ),
    )
    .unwrap();
    path
}

/// results.csv without the measured `seconds` column.
fn table_without_seconds(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let s = header
        .iter()
        .position(|h| *h == "seconds")
        .expect("seconds column");
    let mut header: Vec<String> = header.iter().map(|h| h.to_string()).collect();
    header.remove(s);
    std::iter::once(header)
        .chain(lines.map(|l| {
            let mut cells: Vec<String> = l.split(',').map(String::from).collect();
            cells.remove(s);
            cells
        }))
        .collect()
}

fn solution_points(dir: &Path, job: &str) -> (serde_json::Value, serde_json::Value) {
    let text = std::fs::read_to_string(dir.join("jobs").join(job).join("solution.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    (v["points"].clone(), v["multipliers"].clone())
}

fn job_ids(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir.join("jobs")) else {
        return Vec::new();
    };
    let mut ids: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.contains('.'))
        .collect();
    ids.sort();
    ids
}

#[test]
fn parallel_and_serial_sweeps_agree() {
    let dir = Scratch::new("sweep-parallel");
    let plan = write_plan(&dir, 2, "[70, 80]");
    let (a, b) = (dir.join("jobs2"), dir.join("jobs1"));
    let run = |jobs: &str, out: &Path| {
        pedalopt_ok([
            "sweep",
            plan.to_str().unwrap(),
            "--jobs",
            jobs,
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    run("2", &a);
    run("1", &b);
    let ids = job_ids(&a);
    assert_eq!(ids.len(), 2 * 2 * 2);
    assert_eq!(ids, job_ids(&b));
    for id in &ids {
        assert_eq!(solution_points(&a, id), solution_points(&b, id), "{id}");
        // Byte for byte, once each directory's own path (in the recorded model path) is
        // taken out.
        let bytes = |d: &Path| {
            std::fs::read_to_string(d.join("jobs").join(id).join("solution.json"))
                .unwrap()
                .replace(&d.display().to_string(), "DIR")
        };
        assert_eq!(bytes(&a), bytes(&b), "{id}");
    }
    let (ta, tb) = (table_without_seconds(&a), table_without_seconds(&b));
    assert_eq!(ta, tb);
    assert_eq!(ta.len(), 1 + 8);
    // Every row converged, with the axis value the point's model has.
    let header = &ta[0];
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for row in &ta[1..] {
        assert_eq!(row[col("status")], "converged", "{row:?}");
        let point: usize = row[col("point")].parse().unwrap();
        let cadence: f64 = row[col("task.cadence_rpm")].parse().unwrap();
        assert_eq!(cadence, [70.0, 80.0][point]);
    }
    // The point model at 80 rpm is the base model's numbers: its ACT10 default start is the
    // plain solve's optimum, point for point.
    let plain = dir.join("plain");
    solve_standard("ACT", 8, &plain);
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plain.join("solution.json")).unwrap())
            .unwrap();
    assert_eq!(p["points"], solution_points(&a, "p001-ACT10-s1").0);
    // The summary and the figure exist and name the axis.
    let md = std::fs::read_to_string(a.join("summary.md")).unwrap();
    assert!(md.contains("**8 jobs**: 8 converged."), "{md}");
    let svg = std::fs::read_to_string(a.join("figures/task_cadence_rpm.svg")).unwrap();
    assert!(
        svg.contains("cadence [rpm]") && svg.contains("task.cadence_rpm") && svg.contains("ACT10")
    );
    // A rerun solves nothing.
    let out = pedalopt_ok([
        "sweep",
        plan.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("8 already done, 0 solved now"), "{text}");
}

fn complete_jobs(dir: &Path) -> Vec<String> {
    job_ids(dir)
        .into_iter()
        .filter(|id| dir.join("jobs").join(id).join("job.json").is_file())
        .collect()
}

#[test]
fn a_killed_sweep_finishes_only_the_missing_jobs() {
    let dir = Scratch::new("sweep-killed");
    let plan = write_plan(&dir, 3, "[65, 75, 85]");
    let out = dir.join("sweep");
    let mut child = {
        use std::os::unix::process::CommandExt;
        Command::new(env!("CARGO_BIN_EXE_pedalopt"))
            .args([
                "sweep",
                plan.to_str().unwrap(),
                "--jobs",
                "1",
                "--quiet",
                "--out",
            ])
            .arg(&out)
            .process_group(0)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    // Kill the sweep and its worker once two jobs are complete.
    let started = std::time::Instant::now();
    while complete_jobs(&out.clone()).len() < 2 {
        assert!(
            started.elapsed().as_secs() < 300,
            "no two jobs finished in 300 s"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before it was killed"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // SIGKILL to the sweep's process group (the sweep and its worker), through kill(2)
    // itself: no shell or kill(1) parses the negative id.
    unsafe extern "C" {
        fn kill(pid: i32, sig: i32) -> i32;
    }
    let group = child.id() as i32;
    assert!(group > 1, "process group {group}");
    // SAFETY: sends a signal to the process group this test created (process_group(0)).
    let rc = unsafe { kill(-group, 9) };
    assert_eq!(rc, 0, "kill(-{group}, SIGKILL)");
    let _ = child.wait();
    std::thread::sleep(std::time::Duration::from_millis(200));
    let done = complete_jobs(&out);
    assert!(
        done.len() >= 2 && done.len() < 18,
        "{} jobs complete when killed",
        done.len()
    );
    // What the killed run finished, byte for byte and by modification time.
    let before: Vec<(String, Vec<u8>, std::time::SystemTime)> = done
        .iter()
        .map(|id| {
            let f = out.join("jobs").join(id).join("solution.json");
            (
                id.clone(),
                std::fs::read(&f).unwrap(),
                std::fs::metadata(&f).unwrap().modified().unwrap(),
            )
        })
        .collect();
    // collect on the interrupted sweep: the missing jobs are not done.
    let c = pedalopt_ok(["sweep", "collect", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&c.stdout);
    assert!(
        text.contains(&format!("{} converged", done.len())),
        "{text}"
    );
    let rerun = pedalopt_ok([
        "sweep",
        plan.to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&rerun.stdout);
    assert!(
        text.contains(&format!(
            "18 jobs; {} already done, {} solved now",
            done.len(),
            18 - done.len()
        )),
        "{text}"
    );
    for (id, bytes, modified) in before {
        let f = out.join("jobs").join(&id).join("solution.json");
        assert_eq!(std::fs::read(&f).unwrap(), bytes, "{id} rewritten");
        assert_eq!(
            std::fs::metadata(&f).unwrap().modified().unwrap(),
            modified,
            "{id} touched"
        );
    }
    assert_eq!(complete_jobs(&out).len(), 18);
    // Nothing half-written is left.
    let leftovers: Vec<String> = std::fs::read_dir(out.join("jobs"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn altered_jobs_are_redone_and_mismatches_refused() {
    let dir = Scratch::new("sweep-altered");
    let plan = write_plan(&dir, 1, "[80]");
    let out = dir.join("sweep");
    let o = out.to_str().unwrap();
    let p = plan.to_str().unwrap();
    // run-one before the sweep is planned: not a sweep directory.
    let r = pedalopt(["sweep", "run-one", p, "--job", "0", "--out", o]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        stderr(&r).contains("not a sweep directory"),
        "{}",
        stderr(&r)
    );
    pedalopt_ok(["sweep", p, "--quiet", "--out", o]);
    // Alter one job's solution: the check rejects it and the rerun redoes exactly that job.
    let sol = out.join("jobs/p000-ACT10-s1/solution.json");
    let good = std::fs::read(&sol).unwrap();
    let mut bad = good.clone();
    let k = bad.iter().rposition(|b| b.is_ascii_digit()).unwrap();
    bad[k] = if bad[k] == b'1' { b'2' } else { b'1' };
    std::fs::write(&sol, &bad).unwrap();
    let c = pedalopt_ok(["sweep", "collect", o]);
    assert!(String::from_utf8_lossy(&c.stdout).contains("1 invalid"));
    let rerun = pedalopt_ok(["sweep", p, "--out", o]);
    let text = String::from_utf8_lossy(&rerun.stdout);
    assert!(text.contains("1 already done, 1 solved now"), "{text}");
    assert_eq!(std::fs::read(&sol).unwrap(), good);
    // run-one of a job that is done skips it; an index beyond the plan is refused by name.
    let r = pedalopt_ok(["sweep", "run-one", p, "--job", "1", "--out", o]);
    assert!(stderr(&r).contains("skipped"), "{}", stderr(&r));
    let r = pedalopt(["sweep", "run-one", p, "--job", "2", "--out", o]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        stderr(&r).contains("--job 2: the plan has 2 jobs"),
        "{}",
        stderr(&r)
    );
    // Another plan in the same directory is refused, and so is run-one with it.
    let other = write_plan(&dir, 1, "[75]");
    let r = pedalopt(["sweep", other.to_str().unwrap(), "--out", o]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        stderr(&r).contains("holds a sweep of another plan"),
        "{}",
        stderr(&r)
    );
    let r = pedalopt([
        "sweep",
        "run-one",
        other.to_str().unwrap(),
        "--job",
        "0",
        "--out",
        o,
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        stderr(&r).contains("was planned from a plan with hash"),
        "{}",
        stderr(&r)
    );
    // A bad plan names its field, and nothing is created.
    std::fs::write(
        &other,
        std::fs::read_to_string(&other)
            .unwrap()
            .replace("[75]", "{ from = 60, to = 75, step = 10 }"),
    )
    .unwrap();
    let fresh = dir.join("fresh");
    let r = pedalopt([
        "sweep",
        other.to_str().unwrap(),
        "--out",
        fresh.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        stderr(&r).contains("axes.task.cadence_rpm") && stderr(&r).contains("whole steps"),
        "{}",
        stderr(&r)
    );
    assert!(!fresh.exists());
    // --force discards the old sweep for the new plan.
    let third = write_plan(&dir, 1, "[75]");
    pedalopt_ok([
        "sweep",
        third.to_str().unwrap(),
        "--quiet",
        "--force",
        "--out",
        o,
    ]);
    assert!(out.join("points/p000.toml").is_file());
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("| 75 | ACT10 |"), "{md}");
}
