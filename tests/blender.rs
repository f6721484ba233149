//! The Blender add-on (blender/smoothcontact_blender/), baked headless in a real Blender:
//! `blender -b --factory-startup --python blender/tests/bake_test.py` with the add-on
//! installed the way a user installs a folder add-on (a user scripts directory whose
//! addons/ links to it) and the library Cargo just built. The script's checks (a soft cube
//! falls onto a sliding plane with friction, rests there with its size kept, scrubbing and
//! save/reload show the bake) are in the script. A machine without a working `blender` fails
//! this test (it is not skipped): `apt-get install -y blender` (.ci/run does), or set
//! $BLENDER to the executable.

use std::path::{Path, PathBuf};
use std::process::Command;

const LIBRARY: &str = "libsmoothcontact.so";

/// The cdylib of the current profile, deps/ first (see tests/c_examples.rs).
fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("path of the test executable");
    let deps = exe.parent().expect("deps directory");
    let profile = deps.parent().expect("profile directory");
    for dir in [deps, profile] {
        if dir.join(LIBRARY).is_file() {
            return dir.join(LIBRARY);
        }
    }
    panic!("no {LIBRARY} in {} or {}: is crate-type cdylib set?", deps.display(), profile.display());
}

#[test]
fn blender_bakes_a_soft_cube_onto_a_sliding_plane() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let blender = std::env::var_os("BLENDER").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("blender"));

    // A user scripts directory with the add-on linked in, as a folder install would be.
    let scripts = Path::new(env!("CARGO_TARGET_TMPDIR")).join("blender_user_scripts");
    let addons = scripts.join("addons");
    std::fs::create_dir_all(&addons).expect("create the add-ons directory");
    let link = addons.join("smoothcontact_blender");
    if link.symlink_metadata().is_ok() {
        std::fs::remove_file(&link).expect("remove the old add-on link");
    }
    std::os::unix::fs::symlink(root.join("blender").join("smoothcontact_blender"), &link)
        .expect("link the add-on into the user scripts directory");

    let output = Command::new(&blender)
        .args(["-b", "--factory-startup", "--python-exit-code", "1", "--python"])
        .arg(root.join("blender").join("tests").join("bake_test.py"))
        .env("BLENDER_USER_SCRIPTS", &scripts)
        .env("SMOOTHCONTACT_LIB", library())
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run {}: {e}. The add-on test needs Blender (3.4 or later): \
                 `apt-get install -y blender` (.ci/run does), or set BLENDER to its path.",
                blender.display()
            )
        });
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    println!("{stdout}\n{stderr}");
    assert!(output.status.success(), "blender failed ({}):\n--- stdout\n{stdout}\n--- stderr\n{stderr}", output.status);
    // Blender exits 0 when the script never ran (say, a bad path): demand the last line.
    assert!(stdout.contains("SC_BLENDER_TEST_OK"), "the bake test did not finish:\n{stdout}\n{stderr}");
    let result = stdout.lines().find(|l| l.starts_with("SC_RESULT")).expect("SC_RESULT line");
    println!("{result}");
}
