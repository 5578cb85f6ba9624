//! The `BOUNCE_*` environment switches, parsed as booleans in one place: `1`, `true`,
//! `yes`, `on` turn a switch on; `0`, `false`, `no`, `off` and the empty string turn it
//! off (case-insensitive). Anything else is an error at start-up (`check`) and, where a
//! library reads a switch directly, a warning and "off". `bounce --help` lists them.

/// Every switch: name and what it does.
pub const SWITCHES: &[(&str, &str)] = &[
    (
        "BOUNCE_VALIDATION",
        "VK_LAYER_KHRONOS_validation with synchronization validation; prints the message count at exit and fails the run when it is not zero",
    ),
    (
        "BOUNCE_FREEZE_HISTORY",
        "tests only: temporal accumulation (--accumulate) ignores every new frame where it has history, so a moving light is never followed (the positive control of bench --path's lag)",
    ),
    (
        "BOUNCE_POISON_INDIRECT",
        "tests only: temporal accumulation (--accumulate) sees NaN irradiance at every fourth pixel of every fourth row in its frames 0 and 2 and 1e6 (beyond fp16) at the pixels (2, 2) off them in frame 1, and its temporal gradient (--gradient-strata) keeps a NaN sample in every other stratum in frames 0 and 2 and gathers NaN in the other strata in frames 1 and 3 (the positive controls of the guards that keep NaN/Inf out of the history and the gradient)",
    ),
    (
        "BOUNCE_CHECK_FINITE",
        "after every frame, count NaN/Inf texels in every intermediate buffer and fail the frame naming them",
    ),
];

/// The `BOUNCE_*` variables that carry a value rather than a boolean: name and meaning.
/// They are parsed (and a bad value refused) where they are read,
/// `ContextOptions::from_env_checked`.
pub const VALUES: &[(&str, &str)] = &[
    (
        "BOUNCE_FENCE_TIMEOUT_S",
        "seconds a GPU submission or a swapchain acquire may take before the run fails as hung (default 60)",
    ),
    (
        "BOUNCE_FAIL_ALLOC_AFTER",
        "fault injection: every image/buffer allocation after the first N fails as out of memory",
    ),
    (
        "BOUNCE_FAIL_OBJECT_AFTER",
        "fault injection: every small object (pipeline, shader module, layout, render pass, framebuffer, image view, sampler, descriptor pool/set, semaphore, fence, command buffer, query pool) after the first N fails",
    ),
    (
        "BOUNCE_FAULT",
        "fault injection, comma-separated EFFECT@CALL:N (the N-th call) or EFFECT@CALL:%N (every N-th): device-lost@submit|wait|acquire|present, out-of-date@acquire|present, suboptimal@acquire|present, no-image (no acquire ever returns an image)",
    ),
    (
        "BOUNCE_LEAK_BYTES_PER_FRAME",
        "positive control of render --check-leaks: the render loop leaks this many bytes of host memory per frame",
    ),
    (
        "BOUNCE_REQUIRE_ASSETS",
        "tests only: a missing ../shared/assets or X server fails a test instead of skipping it",
    ),
];

/// `Some(true/false)` for the accepted spellings, `None` for anything else.
pub fn parse_bool(value: &str) -> Option<bool> {
    match value.trim().to_ascii_lowercase().as_str() {
        "1" | "true" | "yes" | "on" => Some(true),
        "0" | "false" | "no" | "off" | "" => Some(false),
        _ => None,
    }
}

/// The switch `name`'s value; unset is off. An unparsable value warns and counts as off
/// (the CLI rejects it before this is reached, see `check`).
pub fn flag(name: &str) -> bool {
    match std::env::var(name) {
        Err(_) => false,
        Ok(v) => parse_bool(&v).unwrap_or_else(|| {
            log::warn!("{name}={v:?} is not a boolean (1/true/yes/on or 0/false/no/off); treating it as off");
            false
        }),
    }
}

/// Every set switch must parse; also warns about `BOUNCE_*` variables that are not
/// switches (a typo would otherwise be silently ignored).
pub fn check() -> Result<(), String> {
    for (name, value) in std::env::vars_os() {
        let Some(name) = name.to_str() else { continue };
        if !name.starts_with("BOUNCE_") {
            continue;
        }
        if VALUES.iter().any(|(n, _)| *n == name) {
            continue;
        }
        if !SWITCHES.iter().any(|(n, _)| *n == name) {
            log::warn!(
                "{name} is not a bounce switch (known: {}); ignored",
                SWITCHES
                    .iter()
                    .chain(VALUES)
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            continue;
        }
        let v = value.to_string_lossy();
        if parse_bool(&v).is_none() {
            return Err(format!(
                "{name}={v:?} is not a boolean: use 1, true, yes, on or 0, false, no, off"
            ));
        }
    }
    Ok(())
}

/// The text `bounce --help` ends with.
pub fn help() -> String {
    let mut s = String::from("Environment (booleans: 1/true/yes/on, 0/false/no/off):\n");
    for (name, what) in SWITCHES.iter().chain(VALUES) {
        s += &format!("  {name:<24} {what}\n");
    }
    s += "  RUST_LOG                 log level: warn (default), info (device, scene, pass plan, timings), debug (allocations, per-frame detail)\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `BOUNCE_*` variable the code reads is known here, so none draws the
    /// "not a bounce switch" warning (the test-only one included).
    #[test]
    fn every_variable_read_is_known() {
        let known: Vec<&str> = SWITCHES.iter().chain(VALUES).map(|(n, _)| *n).collect();
        for name in [
            "BOUNCE_VALIDATION",
            "BOUNCE_CHECK_FINITE",
            "BOUNCE_FENCE_TIMEOUT_S",
            "BOUNCE_FAIL_ALLOC_AFTER",
            "BOUNCE_FAIL_OBJECT_AFTER",
            "BOUNCE_FAULT",
            "BOUNCE_LEAK_BYTES_PER_FRAME",
            "BOUNCE_REQUIRE_ASSETS",
            "BOUNCE_POISON_INDIRECT",
        ] {
            assert!(known.contains(&name), "{name}");
            assert!(help().contains(name), "{name} missing from --help");
        }
    }

    #[test]
    fn booleans() {
        for on in ["1", "true", "TRUE", "yes", "On", " on "] {
            assert_eq!(parse_bool(on), Some(true), "{on}");
        }
        for off in ["0", "false", "No", "off", ""] {
            assert_eq!(parse_bool(off), Some(false), "{off}");
        }
        for bad in ["2", "enable", "tru", "-1"] {
            assert_eq!(parse_bool(bad), None, "{bad}");
        }
    }
}
