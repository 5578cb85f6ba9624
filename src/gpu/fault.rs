//! Fault injection for what a healthy device never does (`BOUNCE_FAULT`): a device lost at
//! a chosen queue submission, fence wait, acquire or present, a swapchain that never hands
//! out an image, and storms of out-of-date / suboptimal swapchain results. The faults
//! that a count of creations can provoke are the context's own switches
//! (`BOUNCE_FAIL_ALLOC_AFTER`, `BOUNCE_FAIL_OBJECT_AFTER`).
//!
//! `BOUNCE_FAULT` is a comma-separated list of `EFFECT@CALL:WHEN`:
//!
//! | effect | calls | what the call reports |
//! |---|---|---|
//! | `device-lost` | `submit`, `wait`, `acquire`, `present` | `VK_ERROR_DEVICE_LOST`; the device stays lost, so every later submit, wait, acquire and present fails at once |
//! | `no-image` | `acquire` | nothing until the wait timeout (`BOUNCE_FENCE_TIMEOUT_S`), then `VK_TIMEOUT` |
//! | `out-of-date` | `acquire`, `present` | `VK_ERROR_OUT_OF_DATE_KHR` |
//! | `suboptimal` | `acquire`, `present` | `VK_SUBOPTIMAL_KHR` |
//!
//! `WHEN` is `N` (the N-th such call, from 1) or `%N` (every N-th); `no-image` alone means
//! `no-image@acquire:%1`. The injected call itself runs for real first wherever it has an
//! effect the GPU relies on (a submission's fence is signalled, a presented image is
//! released), so a run that fails on an injected fault tears down like any other.

use super::Locked;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// The Vulkan calls a fault can be attached to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    Submit,
    Wait,
    Acquire,
    Present,
}

impl Call {
    const ALL: [Call; 4] = [Call::Submit, Call::Wait, Call::Acquire, Call::Present];

    fn name(self) -> &'static str {
        match self {
            Call::Submit => "submit",
            Call::Wait => "wait",
            Call::Acquire => "acquire",
            Call::Present => "present",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// What an injected call reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Effect {
    DeviceLost,
    NoImage,
    OutOfDate,
    Suboptimal,
}

impl Effect {
    const ALL: [Effect; 4] = [
        Effect::DeviceLost,
        Effect::NoImage,
        Effect::OutOfDate,
        Effect::Suboptimal,
    ];

    fn name(self) -> &'static str {
        match self {
            Effect::DeviceLost => "device-lost",
            Effect::NoImage => "no-image",
            Effect::OutOfDate => "out-of-date",
            Effect::Suboptimal => "suboptimal",
        }
    }

    /// The calls that can report this effect.
    fn calls(self) -> &'static [Call] {
        match self {
            Effect::DeviceLost => &Call::ALL,
            Effect::NoImage => &[Call::Acquire],
            Effect::OutOfDate | Effect::Suboptimal => &[Call::Acquire, Call::Present],
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum When {
    /// The N-th call (1-based).
    Nth(u64),
    /// Every N-th call.
    Every(u64),
}

#[derive(Clone, Debug, PartialEq, Eq)]
struct Rule {
    effect: Effect,
    call: Call,
    when: When,
    /// The rule as written, for messages.
    text: String,
}

/// The parsed `BOUNCE_FAULT` rules and the calls counted so far.
#[derive(Debug, Default)]
pub struct Faults {
    rules: Vec<Rule>,
    calls: [AtomicU64; 4],
    /// When the first fault was injected (tests bound the time from there to the exit).
    first_fired: Mutex<Option<Instant>>,
}

impl Faults {
    /// Parse `BOUNCE_FAULT`'s value; the error names the rule and what is wrong with it.
    pub fn parse(spec: &str) -> Result<Faults, String> {
        let mut rules = Vec::new();
        for text in spec.split(',').map(str::trim).filter(|t| !t.is_empty()) {
            rules.push(parse_rule(text)?);
        }
        if rules.is_empty() {
            return Err(format!("BOUNCE_FAULT = {spec:?} names no fault"));
        }
        Ok(Faults {
            rules,
            ..Default::default()
        })
    }

    /// No rule: nothing is ever injected.
    pub fn is_empty(&self) -> bool {
        self.rules.is_empty()
    }

    /// Count one `call` and return the fault to inject into it, with its rule's text.
    pub(super) fn fire(&self, call: Call) -> Option<(Effect, &str)> {
        if self.rules.is_empty() {
            return None;
        }
        let n = self.calls[call.index()].fetch_add(1, Ordering::SeqCst) + 1;
        let rule = self.rules.iter().find(|r| {
            r.call == call
                && match r.when {
                    When::Nth(k) => n == k,
                    When::Every(k) => n.is_multiple_of(k),
                }
        })?;
        let mut first = self.first_fired.locked();
        first.get_or_insert_with(Instant::now);
        Some((rule.effect, &rule.text))
    }

    /// When the first fault was injected, if one was.
    pub fn first_fired(&self) -> Option<Instant> {
        *self.first_fired.locked()
    }

    /// Calls of each kind counted so far: (submit, wait, acquire, present).
    pub fn calls_seen(&self) -> [u64; 4] {
        Call::ALL.map(|c| self.calls[c.index()].load(Ordering::SeqCst))
    }
}

fn parse_rule(text: &str) -> Result<Rule, String> {
    let bad = |why: String| {
        Err(format!(
            "BOUNCE_FAULT: {text:?} {why} (write EFFECT@CALL:N or EFFECT@CALL:%N; effects: \
             {}; calls: submit, wait, acquire, present)",
            Effect::ALL.map(Effect::name).join(", ")
        ))
    };
    let (effect_name, target) = match text.split_once('@') {
        Some((e, t)) => (e, Some(t)),
        None => (text, None),
    };
    let Some(effect) = Effect::ALL.into_iter().find(|e| e.name() == effect_name) else {
        return bad(format!("has no known effect {effect_name:?}"));
    };
    let (call, when) = match target {
        None if effect == Effect::NoImage => (Call::Acquire, When::Every(1)),
        None => return bad("names no call".into()),
        Some(t) => {
            let Some((call_name, when)) = t.split_once(':') else {
                return bad("says at which call (:N or :%N)".into());
            };
            let Some(call) = Call::ALL.into_iter().find(|c| c.name() == call_name) else {
                return bad(format!("has no known call {call_name:?}"));
            };
            let (every, count) = match when.strip_prefix('%') {
                Some(n) => (true, n),
                None => (false, when),
            };
            let n: u64 = match count.parse() {
                Ok(n) if n >= 1 => n,
                _ => return bad(format!("has {when:?}, not a count from 1")),
            };
            (call, if every { When::Every(n) } else { When::Nth(n) })
        }
    };
    if !effect.calls().contains(&call) {
        return bad(format!(
            "attaches {} to {}, which cannot report it",
            effect.name(),
            call.name()
        ));
    }
    Ok(Rule {
        effect,
        call,
        when,
        text: text.to_string(),
    })
}

/// A fault-injection threshold: of the creations counted from `from` on, the first `n`
/// succeed and every later one fails.
#[derive(Clone, Copy, Debug)]
pub(super) struct FailAfter {
    pub(super) from: u64,
    pub(super) n: u64,
}

impl FailAfter {
    /// Whether creation number `made` (counted from the context's start) fails.
    pub(super) fn fails(slot: &Mutex<Option<FailAfter>>, made: u64) -> Option<u64> {
        let f = (*slot.locked())?;
        (made >= f.from.saturating_add(f.n)).then_some(f.n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_fire_at_their_calls() {
        let f = Faults::parse("device-lost@submit:3, out-of-date@acquire:%2").unwrap();
        let submits: Vec<bool> = (0..5).map(|_| f.fire(Call::Submit).is_some()).collect();
        assert_eq!(submits, [false, false, true, false, false]);
        let acquires: Vec<bool> = (0..5).map(|_| f.fire(Call::Acquire).is_some()).collect();
        assert_eq!(acquires, [false, true, false, true, false]);
        assert!(f.fire(Call::Present).is_none());
        assert_eq!(f.calls_seen(), [5, 0, 5, 1]);
        assert!(f.first_fired().is_some());
        let f = Faults::parse("no-image").unwrap();
        assert_eq!(f.fire(Call::Acquire).map(|(e, _)| e), Some(Effect::NoImage));
        assert!(Faults::default().fire(Call::Submit).is_none());
    }

    #[test]
    fn malformed_rules_are_refused_naming_them() {
        for (spec, why) in [
            ("", "names no fault"),
            ("lost@submit:1", "no known effect \"lost\""),
            ("device-lost", "names no call"),
            ("device-lost@submit", "says at which call"),
            ("device-lost@draw:1", "no known call \"draw\""),
            ("device-lost@submit:0", "not a count from 1"),
            ("device-lost@submit:%x", "not a count from 1"),
            ("no-image@present:1", "cannot report it"),
            ("out-of-date@wait:1", "cannot report it"),
        ] {
            let e = Faults::parse(spec).unwrap_err();
            assert!(e.contains("BOUNCE_FAULT") && e.contains(why), "{spec}: {e}");
        }
    }
}
