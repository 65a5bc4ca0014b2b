//! A test's scratch directory under the system temporary directory, removed when the test
//! passes and kept (its path printed) when it fails.
//!
//! Shared by the integration tests (`support::scratch`) and by the library's unit tests
//! (`crate::test_scratch`, the same file through `#[path]`).

use std::ops::Deref;
use std::path::{Path, PathBuf};

/// `<temp dir>/pedalopt-<name>-<process id>`: unique to the test process and the name (the
/// tests of one binary run in parallel threads of one process, so each test needs its own
/// name). Dropping it removes the path recursively, unless the thread is panicking (a failed
/// assertion): then it stays for inspection and `kept scratch directory <path>` goes to
/// standard error.
#[derive(Debug)]
pub struct Scratch {
    path: PathBuf,
}

impl Scratch {
    /// A fresh, empty directory (what a previous run of the same process id left under the
    /// name is removed first).
    pub fn new(name: &str) -> Scratch {
        let scratch = Scratch::absent(name);
        std::fs::create_dir_all(&scratch.path).unwrap_or_else(|e| {
            panic!(
                "cannot create scratch directory {}: {e}",
                scratch.path.display()
            )
        });
        scratch
    }

    /// The same path, not created: for a test that checks that something else creates it
    /// (a directory or a file), or that nothing does. Whatever is there when the guard is
    /// dropped is removed.
    pub fn absent(name: &str) -> Scratch {
        let path = std::env::temp_dir().join(format!("pedalopt-{name}-{}", std::process::id()));
        remove(&path);
        Scratch { path }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Removes a directory tree or a file; nothing there is not an error.
fn remove(path: &Path) {
    let removed = match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => std::fs::remove_dir_all(path),
        Ok(_) => std::fs::remove_file(path),
        Err(_) => return,
    };
    if let Err(e) = removed {
        eprintln!("cannot remove scratch path {}: {e}", path.display());
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept scratch directory {}", self.path.display());
        } else {
            remove(&self.path);
        }
    }
}

impl Deref for Scratch {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.path.as_os_str()
    }
}
