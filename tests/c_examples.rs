//! Builds the C examples (examples_c/) with CMake against the library Cargo just built, and
//! runs them with ctest: `cargo test --release` runs the C side too. A machine without cmake
//! fails this test (it is not skipped): install it with `apt-get install cmake` or
//! `pip install cmake` (.ci/run does).

use std::path::{Path, PathBuf};
use std::process::Command;

const LIBRARY: &str = "libsmoothcontact.so";

/// The directory of the cdylib of the current profile. The test executable lives in
/// `<target>/<profile>/deps/`. `cargo test` builds the library there and does not refresh the
/// copy in `<target>/<profile>/` (only `cargo build` does), so deps/ comes first.
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("path of the test executable");
    let deps = exe.parent().expect("deps directory");
    let profile = deps.parent().expect("profile directory");
    for dir in [deps, profile] {
        if dir.join(LIBRARY).is_file() {
            return dir.to_path_buf();
        }
    }
    panic!("no {LIBRARY} in {} or {}: is crate-type cdylib set?", profile.display(), deps.display());
}

fn run(what: &str, command: &mut Command) -> String {
    // Cargo puts <target>/<profile> on LD_LIBRARY_PATH, which beats the examples' RUNPATH and
    // would load the (possibly stale) copy there instead of the library just built.
    let output = command
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot run {:?}: {e}", command.get_program()));
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        panic!("{what} failed ({}):\n--- stdout\n{stdout}\n--- stderr\n{stderr}", output.status);
    }
    format!("{stdout}{stderr}")
}

fn require_tool(tool: &str) {
    if Command::new(tool).arg("--version").output().is_err() {
        panic!(
            "`{tool}` was not found on PATH. The C examples need CMake (>= 3.16) and a C compiler: \
             install them with `apt-get install -y cmake gcc g++` or `pip install cmake` \
             (.ci/run does this on a fresh machine)."
        );
    }
}

#[test]
fn c_examples_build_and_pass_under_ctest() {
    require_tool("cmake");
    require_tool("ctest");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let lib_dir = library_dir();
    let build = Path::new(env!("CARGO_TARGET_TMPDIR")).join("examples_c");
    // A fresh build tree each time: no stale cache from another compiler or library path.
    if build.exists() {
        std::fs::remove_dir_all(&build).expect("remove the old build directory");
    }

    let configure = run(
        "cmake configure",
        Command::new("cmake")
            .arg("-S")
            .arg(root.join("examples_c"))
            .arg("-B")
            .arg(&build)
            .arg(format!("-DSMOOTHCONTACT_LIB_DIR={}", lib_dir.display()))
            .arg(format!("-DSMOOTHCONTACT_INCLUDE_DIR={}", root.join("include").display()))
            .arg("-DCMAKE_BUILD_TYPE=Release"),
    );
    println!("{configure}");
    let compile = run("cmake --build", Command::new("cmake").arg("--build").arg(&build).arg("-j2"));
    println!("{compile}");
    let tests =
        run("ctest", Command::new("ctest").current_dir(&build).args(["--output-on-failure", "--no-tests=error"]));
    println!("{tests}");
}
