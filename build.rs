//! Build script: locate the system Ipopt and link its **shared** library.
//!
//! pedalopt talks to Ipopt through its C interface (`IpStdCInterface.h`) with its own thin FFI in
//! `src/solver/ffi.rs`. We link only `libipopt.so`, dynamically. Its dependencies (MUMPS, BLAS,
//! LAPACK, gfortran, libstdc++) are recorded in the shared library itself, so the dynamic loader
//! resolves them and we do not name them here.
//!
//! Why not `ipopt-sys`: it links everything statically. Debian also ships `libipopt.a`, but a
//! static link of Ipopt plus its Fortran/MUMPS/BLAS dependency chain fails on Debian. Linking the
//! shared library and declaring the handful of C functions ourselves avoids that.
//!
//! Lookup order:
//! 1. `pkg-config ipopt` (the `pkg-config` binary, or `$PKG_CONFIG`). We use its `libdir` variable
//!    and its `-L` paths.
//! 2. `IPOPT_LIB_DIR`, a directory that holds `libipopt.so`. This is used only when pkg-config
//!    fails. To override what pkg-config finds, point `PKG_CONFIG_PATH` at another `ipopt.pc`.
//!
//! The build script also sets `PEDALOPT_IPOPT_VERSION` (pkg-config's `--modversion`, or `unknown`)
//! for the crate at compile time.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

const INSTALL_HINT: &str = "install Ipopt with `apt-get install coinor-libipopt-dev pkg-config` \
     (or set IPOPT_LIB_DIR to the directory containing libipopt.so)";

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    for var in [
        "IPOPT_LIB_DIR",
        "PKG_CONFIG",
        "PKG_CONFIG_PATH",
        "PKG_CONFIG_LIBDIR",
        "PKG_CONFIG_SYSROOT_DIR",
    ] {
        println!("cargo::rerun-if-env-changed={var}");
    }

    let lib_dir_env = env::var_os("IPOPT_LIB_DIR").map(PathBuf::from);

    match from_pkg_config() {
        Ok(found) => {
            if let Some(dir) = &lib_dir_env {
                println!(
                    "cargo::warning=IPOPT_LIB_DIR={} is ignored because pkg-config found Ipopt {} \
                     (set PKG_CONFIG_PATH to choose another Ipopt)",
                    dir.display(),
                    found.version
                );
            }
            for dir in &found.search_dirs {
                println!("cargo::rustc-link-search=native={}", dir.display());
            }
            println!("cargo::rustc-env=PEDALOPT_IPOPT_VERSION={}", found.version);
        }
        Err(pkg_config_error) => match lib_dir_env {
            Some(dir) if has_shared_ipopt(&dir) => {
                println!("cargo::rustc-link-search=native={}", dir.display());
                // A directory that is not on the loader's default path has to be found again at
                // run time, so record it as an rpath. Otherwise tests and examples would fail
                // to start.
                if env::var("CARGO_CFG_TARGET_FAMILY").as_deref() == Ok("unix") {
                    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
                }
                println!("cargo::rustc-env=PEDALOPT_IPOPT_VERSION=unknown");
            }
            Some(dir) => fail(&format!(
                "pkg-config could not find Ipopt ({pkg_config_error}), and IPOPT_LIB_DIR={} \
                 does not contain a shared libipopt",
                dir.display()
            )),
            None => fail(&format!(
                "pkg-config could not find Ipopt ({pkg_config_error}), and IPOPT_LIB_DIR is not set"
            )),
        },
    }

    // Dynamic only: never `static=ipopt`. See the module comment.
    println!("cargo::rustc-link-lib=dylib=ipopt");
    // The collocation benchmark counts MUMPS factorisations by defining `dmumps_c` itself
    // (forwarding to MUMPS's through dlsym(RTLD_NEXT)); the symbol must be in the
    // executable's dynamic table to take precedence over the library's. Benches only.
    println!("cargo::rustc-link-arg-benches=-Wl,--export-dynamic-symbol=dmumps_c");
}

struct PkgConfigIpopt {
    version: String,
    search_dirs: Vec<PathBuf>,
}

fn from_pkg_config() -> Result<PkgConfigIpopt, String> {
    let version = pkg_config(&["--modversion", "ipopt"])?;
    let libdir = pkg_config(&["--variable=libdir", "ipopt"])?;
    let l_flags = pkg_config(&["--libs-only-L", "ipopt"])?;

    let mut candidates: Vec<PathBuf> = Vec::new();
    if !libdir.is_empty() {
        candidates.push(PathBuf::from(&libdir));
    }
    for flag in l_flags.split_whitespace() {
        if let Some(dir) = flag.strip_prefix("-L") {
            let dir = PathBuf::from(dir);
            if !candidates.contains(&dir) {
                candidates.push(dir);
            }
        }
    }
    // Debian's ipopt.pc lists the gcc and multiarch directories along with Ipopt's own. Only
    // directories that actually hold libipopt.so need to be on the link path. If none does (an
    // unusual layout), pass them all on and let the linker decide.
    let holding: Vec<PathBuf> = candidates
        .iter()
        .filter(|d| has_shared_ipopt(d))
        .cloned()
        .collect();
    let search_dirs = if holding.is_empty() {
        candidates
    } else {
        holding
    };
    Ok(PkgConfigIpopt {
        version,
        search_dirs,
    })
}

/// Runs pkg-config and returns its trimmed stdout. `PKG_CONFIG_ALLOW_SYSTEM_LIBS` keeps `-L/usr/lib`
/// in the output, which is where Debian puts libipopt.so.
fn pkg_config(args: &[&str]) -> Result<String, String> {
    let program = env::var("PKG_CONFIG").unwrap_or_else(|_| "pkg-config".to_string());
    let output = Command::new(&program)
        .args(args)
        .env("PKG_CONFIG_ALLOW_SYSTEM_LIBS", "1")
        .output()
        .map_err(|e| format!("cannot run `{program}`: {e}"))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        return Err(format!(
            "`{program} {}` failed: {}",
            args.join(" "),
            stderr.trim()
        ));
    }
    Ok(String::from_utf8_lossy(&output.stdout).trim().to_string())
}

/// Whether `dir` holds the unversioned shared library that `-lipopt` resolves to (the versioned
/// `libipopt.so.1` alone, from the runtime package without `-dev`, is not enough to link).
fn has_shared_ipopt(dir: &Path) -> bool {
    ["libipopt.so", "libipopt.dylib"]
        .iter()
        .any(|name| dir.join(name).exists())
}

fn fail(reason: &str) -> ! {
    println!("cargo::warning=pedalopt: Ipopt not found: {reason}. Please {INSTALL_HINT}.");
    panic!("pedalopt needs the Ipopt shared library: {reason}.\nPlease {INSTALL_HINT}.");
}
