//! Runs the Python binding's unit tests (python/tests/, plain unittest) with the system
//! `python3` against the library Cargo just built: `cargo test --release` covers the ctypes
//! layer too. A machine without python3 fails this test (it is not skipped).

use std::path::Path;
use std::process::Command;

mod common;

#[test]
fn python_binding_unit_tests_pass() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let output = Command::new("python3")
        .args(["-m", "unittest", "discover", "-v", "-s"])
        .arg(root.join("python").join("tests"))
        .arg("-t")
        .arg(root.join("python").join("tests"))
        .env("SMOOTHCONTACT_LIB", common::cdylib())
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 (install it: apt-get install -y python3): {e}"));
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    println!("{stdout}{stderr}");
    assert!(output.status.success(), "python unittest failed ({}):\n{stdout}\n{stderr}", output.status);
    // unittest exits 0 with "Ran 0 tests" on Python < 3.12: demand that tests ran.
    assert!(stderr.contains("Ran ") && !stderr.contains("Ran 0 tests"), "no Python test ran:\n{stderr}");
}
