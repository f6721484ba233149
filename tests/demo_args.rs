//! The demo's command line: `--help` and `--out DIR`; anything else is refused with a
//! message and exit code 2, and writes nothing (it used to write 124 files into a folder
//! named after the unknown argument).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn demo(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_demo")).args(args).current_dir(cwd).output().expect("run the demo")
}

/// An empty scratch folder to run the demo in.
fn empty_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("demo_args").join(name);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

#[test]
fn help_prints_the_usage_and_writes_nothing() {
    for flag in ["--help", "-h"] {
        let dir = empty_dir(&format!("help{flag}"));
        let out = demo(&dir, &[flag]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{flag}: {:?}", out.status);
        assert!(stdout.starts_with("usage: demo [--out DIR] [--help]") && stdout.contains("--out DIR"), "{stdout}");
        assert!(entries(&dir).is_empty(), "{flag} wrote {:?}", entries(&dir));
    }
}

#[test]
fn bad_arguments_exit_with_2_name_the_argument_and_write_nothing() {
    let cases: [(&[&str], &str); 6] = [
        (&["--bogus"], "unknown option '--bogus'"),
        (&["out_here"], "unexpected argument 'out_here'"),
        (&["--out"], "--out needs a folder"),
        (&["--out="], "--out needs a folder, got an empty one"),
        (&["--out", "a", "--out", "b"], "--out is given twice (again as 'b')"),
        (&["--out", "a", "--verbose"], "unknown option '--verbose'"),
    ];
    for (i, (args, message)) in cases.iter().enumerate() {
        let dir = empty_dir(&format!("bad{i}"));
        let out = demo(&dir, args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message) && stderr.contains("--help"), "{args:?}: {stderr}");
        assert!(entries(&dir).is_empty(), "{args:?} wrote {:?}", entries(&dir));
    }
}

#[test]
fn out_dir_receives_every_frame_and_the_stats() {
    let dir = empty_dir("run");
    let out = demo(&dir, &["--out=frames/here"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Only the asked-for folder is made.
    assert_eq!(entries(&dir), vec!["frames".to_string()]);
    let files = entries(&dir.join("frames/here"));
    // 60 frames at 30 frames/s plus the initial one, each as OBJ and VTK; the ground; stats.
    let frames = 61;
    assert_eq!(files.len(), 2 * frames + 2, "{files:?}");
    for f in 0..frames {
        for ext in ["obj", "vtk"] {
            assert!(files.contains(&format!("cube_{f:04}.{ext}")), "cube_{f:04}.{ext} is missing");
        }
    }
    assert!(files.contains(&"ground.obj".to_string()));
    // One line per step (60 frames x 2 substeps) after the header.
    let stats = std::fs::read_to_string(dir.join("frames/here/stats.csv")).unwrap();
    assert_eq!(stats.lines().count(), 1 + 60 * 2);
}
