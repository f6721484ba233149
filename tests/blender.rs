//! The Blender add-on (blender/smoothcontact_blender/), baked headless in a real Blender:
//! `blender -b --factory-startup --python blender/tests/bake_test.py` with the add-on
//! installed the way a user installs a folder add-on (a user scripts directory whose
//! addons/ links to it) and the library Cargo just built. The script's checks (a soft cube
//! falls onto a sliding plane with friction, rests there with its size kept, scrubbing and
//! save/reload show the bake) are in the script. A machine without a working `blender` fails
//! this test (it is not skipped): `apt-get install -y blender` (.ci/run does), or set
//! $BLENDER to the executable.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

fn blender() -> PathBuf {
    std::env::var_os("BLENDER").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("blender"))
}

/// Runs `blender -b --factory-startup --python script` with `envs` set (None: removed);
/// returns stdout after checking the exit status and that the script printed `marker`.
fn run_blender(script: &Path, envs: &[(&str, Option<&OsStr>)], marker: &str) -> String {
    let program = blender();
    let mut command = Command::new(&program);
    command.args(["-b", "--factory-startup", "--python-exit-code", "1", "--python"]).arg(script);
    command.env("PYTHONDONTWRITEBYTECODE", "1");
    for (key, value) in envs {
        match value {
            Some(v) => command.env(key, v),
            None => command.env_remove(key),
        };
    }
    let output = command.output().unwrap_or_else(|e| {
        panic!(
            "cannot run {}: {e}. The add-on test needs Blender (3.4 or later): \
             `apt-get install -y blender` (.ci/run does), or set BLENDER to its path.",
            program.display()
        )
    });
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&output.stderr);
    println!("{stdout}\n{stderr}");
    assert!(output.status.success(), "blender failed ({}):\n--- stdout\n{stdout}\n--- stderr\n{stderr}", output.status);
    // Blender exits 0 when the script never ran (say, a bad path): demand the marker.
    assert!(stdout.contains(marker), "the script did not finish ({marker} missing):\n{stdout}\n{stderr}");
    stdout
}

/// A fresh directory under the test's temporary directory.
fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).expect("remove the old directory");
    }
    std::fs::create_dir_all(&dir).expect("create the directory");
    dir
}

#[test]
fn blender_bakes_a_soft_cube_onto_a_sliding_plane() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));

    // A user scripts directory with the add-on linked in, as a folder install would be.
    let scripts = fresh_dir("blender_user_scripts");
    let addons = scripts.join("addons");
    std::fs::create_dir_all(&addons).expect("create the add-ons directory");
    let link = addons.join("smoothcontact_blender");
    std::os::unix::fs::symlink(root.join("blender").join("smoothcontact_blender"), &link)
        .expect("link the add-on into the user scripts directory");

    let lib = common::cdylib();
    let stdout = run_blender(
        &root.join("blender").join("tests").join("bake_test.py"),
        &[("BLENDER_USER_SCRIPTS", Some(scripts.as_os_str())), ("SMOOTHCONTACT_LIB", Some(lib.as_os_str()))],
        "SC_BLENDER_TEST_OK",
    );
    let result = stdout.lines().find(|l| l.starts_with("SC_RESULT")).expect("SC_RESULT line");
    println!("{result}");
}

/// The zip a user installs: built by blender/package_addon.py with the library bundled,
/// installed through Preferences > Install into an empty user scripts directory, no
/// SMOOTHCONTACT_LIB: the binding and the library must come from inside the add-on.
#[test]
fn the_addon_zip_installs_and_bakes_with_its_bundled_library() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = fresh_dir("blender_zip");
    let zip = dir.join("smoothcontact_blender.zip");
    let scripts = dir.join("user_scripts");
    std::fs::create_dir_all(&scripts).expect("create the user scripts directory");
    let packed = Command::new("python3")
        .arg(root.join("blender").join("package_addon.py"))
        .arg("-o")
        .arg(&zip)
        .arg("--lib")
        .arg(common::cdylib())
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .expect("run python3 blender/package_addon.py");
    assert!(packed.status.success(), "package_addon.py failed: {}", String::from_utf8_lossy(&packed.stderr));
    run_blender(
        &root.join("blender").join("tests").join("zip_install_test.py"),
        &[
            ("BLENDER_USER_SCRIPTS", Some(scripts.as_os_str())),
            ("SMOOTHCONTACT_ZIP", Some(zip.as_os_str())),
            ("SMOOTHCONTACT_LIB", None),
            ("SMOOTHCONTACT_PREFIX", None),
        ],
        "SC_ZIP_TEST_OK",
    );
}

/// Pinning: a soft cube hangs from a vertex group while its object slides; the pinned
/// corners follow the transform exactly and the stored frames account for the moving
/// object (blender/tests/pin_test.py).
#[test]
fn pinned_vertices_follow_the_animated_object() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scripts = fresh_dir("blender_pin_scripts");
    let addons = scripts.join("addons");
    std::fs::create_dir_all(&addons).expect("create the add-ons directory");
    std::os::unix::fs::symlink(
        root.join("blender").join("smoothcontact_blender"),
        addons.join("smoothcontact_blender"),
    )
    .expect("link the add-on into the user scripts directory");
    let lib = common::cdylib();
    run_blender(
        &root.join("blender").join("tests").join("pin_test.py"),
        &[("BLENDER_USER_SCRIPTS", Some(scripts.as_os_str())), ("SMOOTHCONTACT_LIB", Some(lib.as_os_str()))],
        "SC_PIN_TEST_OK",
    );
}
