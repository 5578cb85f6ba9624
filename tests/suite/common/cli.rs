//! The real `bounce` binary in a child process, and the assertions the CLI tests make on
//! its result: a clean failure names the problem, never panics and reports no validation
//! message.

use std::ffi::OsStr;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Run `bounce ARGS` in `cwd` (with `env` added) with stdout and stderr pipes whose
/// reading ends are closed before the child writes, as `bounce … 2>&1 | head -1` leaves
/// them once `head` is done: the exit status (101 for a panic, -1 for a signal).
pub fn run_with_closed_pipes(cwd: &Path, args: &[&str], env: &[(&str, &str)]) -> i32 {
    let mut child = Command::new(env!("CARGO_BIN_EXE_bounce"))
        .args(args)
        .current_dir(cwd)
        .env_remove("RUST_LOG")
        .env("BOUNCE_VALIDATION", "1")
        .envs(env.iter().copied())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn bounce");
    drop(child.stdout.take());
    drop(child.stderr.take());
    child.wait().expect("wait").code().unwrap_or(-1)
}

/// What one run of the binary produced.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
    pub elapsed: Duration,
    /// The command line, for failure messages.
    pub what: String,
}

/// Run `bounce ARGS` in `cwd` with `BOUNCE_VALIDATION=1`, no `RUST_LOG`, and `env` added.
pub fn run<S: AsRef<OsStr>>(cwd: &Path, args: &[S], env: &[(&str, &str)]) -> Run {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bounce"));
    c.args(args)
        .current_dir(cwd)
        .env("BOUNCE_VALIDATION", "1")
        .env_remove("RUST_LOG")
        .envs(env.iter().copied());
    let t0 = Instant::now();
    let out = c.output().expect("run bounce");
    let what = format!(
        "bounce {}",
        args.iter()
            .map(|a| a.as_ref().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join(" ")
    );
    Run {
        code: out
            .status
            .code()
            .unwrap_or_else(|| panic!("{what}: killed by a signal ({:?})", out.status)),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        elapsed: t0.elapsed(),
        what,
    }
}

impl Run {
    /// Exit 0, no panic, no validation message.
    pub fn ok(&self) -> &Self {
        self.no_panic();
        self.no_validation_messages();
        assert_eq!(self.code, 0, "{}\nstderr:\n{}", self.what, self.stderr);
        self
    }

    /// Exit 0 with a clean validation count, and stderr has every part.
    pub fn succeeds_with(&self, parts: &[&str]) -> &Self {
        self.ok();
        self.stderr_has("validation: 0 message(s)", "validation did not run clean");
        self.mentions(parts)
    }

    /// A clean failure (exit 1 or 2, no panic, no validation message) whose stderr has an
    /// `error: ` line and every part. A failure after the Vulkan context was created still
    /// reports `validation: 0 message(s)` (the count is printed when the context drops).
    pub fn fails_with(&self, parts: &[&str]) -> &Self {
        self.no_panic();
        self.no_validation_messages();
        assert!(
            self.code == 1 || self.code == 2,
            "{}: expected exit 1 or 2, got {}\nstderr:\n{}",
            self.what,
            self.code,
            self.stderr
        );
        self.stderr_has("error: ", "no 'error: ' line");
        self.mentions(parts)
    }

    pub fn mentions(&self, parts: &[&str]) -> &Self {
        for p in parts {
            self.stderr_has(p, &format!("stderr lacks {p:?}"));
        }
        self
    }

    /// stderr has `part` exactly `times` times.
    pub fn mentions_times(&self, part: &str, times: usize) -> &Self {
        let n = self.stderr.matches(part).count();
        assert_eq!(
            n, times,
            "{}: stderr has {part:?} {n} times, not {times}\nstderr:\n{}",
            self.what, self.stderr
        );
        self
    }

    /// Fails with `why` (after the command line, before stderr) unless stderr has `part`.
    fn stderr_has(&self, part: &str, why: &str) {
        assert!(
            self.stderr.contains(part),
            "{}: {why}\nstderr:\n{}",
            self.what,
            self.stderr
        );
    }

    /// No `[vulkan ...]` message was logged and any `validation: N message(s)` line says 0.
    pub fn no_validation_messages(&self) {
        assert!(
            !self.stderr.contains("[vulkan"),
            "{}: validation messages\nstderr:\n{}",
            self.what,
            self.stderr
        );
        for line in self.stderr.lines() {
            if let Some(rest) = line.trim().strip_prefix("validation: ") {
                assert!(
                    rest.starts_with("0 "),
                    "{}: {line}\nstderr:\n{}",
                    self.what,
                    self.stderr
                );
            }
        }
    }

    /// A failure after the Vulkan device was created: it reports a clean validation count.
    pub fn validated(&self) -> &Self {
        self.stderr_has(
            "validation: 0 message(s)",
            "no validation count on the failure path",
        );
        self
    }

    pub fn no_panic(&self) {
        assert!(
            !self.stderr.contains("panicked") && self.code != 101,
            "{}: panicked (exit {})\nstderr:\n{}",
            self.what,
            self.code,
            self.stderr
        );
    }

    pub fn exit_code(&self, code: i32) -> &Self {
        assert_eq!(self.code, code, "{}\nstderr:\n{}", self.what, self.stderr);
        self
    }

    /// The check happened before any Vulkan or rendering work (within a second).
    pub fn before_rendering(&self) -> &Self {
        assert!(!self.stderr.contains("rendering "), "{}", self.stderr);
        assert!(
            self.elapsed < Duration::from_secs(1),
            "{}: took {:?}",
            self.what,
            self.elapsed
        );
        self
    }
}
