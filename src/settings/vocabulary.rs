//! The settings vocabulary's words: what a setting is (`Setting`: name, kind, range,
//! unit, help text, the field it sets, the bench's axis), its values and their parsing
//! from flags, sweeps and scene files. The settings themselves are declared once each in
//! `table.rs`; from that table come the command-line flags, the scene file's
//! `[settings]` keys, the bench's sweep axes, the stats' `settings` and docs/settings.md
//! (docs/architecture.md, "Adding a setting").
//!
//! The defaults are `Settings::default()`'s; the ranges here are checked when a value is
//! parsed (flag, file), `Settings::validate` checks the combinations and the device's
//! limits.

use super::Settings;

/// A setting's value, as parsed from a flag, a file or a sweep.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Uint(u32),
    Float(f32),
    Bool(bool),
    /// An optional number left to the renderer (`auto`).
    Auto,
    /// A choice's name on the command line (`rsm-camera`).
    Choice(String),
}

/// What values a setting takes.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// A whole number in `min..=max`.
    Uint { min: u32, max: u32 },
    /// A number in `[min, max]` (`(min, max]` when `open_min`); `max` may be infinite.
    Float { min: f32, max: f32, open_min: bool },
    /// As `Float`, or `auto` (the renderer's choice).
    FloatOrAuto { min: f32, max: f32 },
    /// `1/N` for N in the list (`1` for N = 1).
    Fraction(&'static [u32]),
    /// `true` or `false` (a flag that takes a value: `--rotate false`).
    Bool,
    /// On by default; the flag `--no-NAME` turns it off (`NAME = false` in a file).
    Switch,
    /// Off by default; the flag `--NAME` turns it on (`NAME = true` in a file).
    Flag,
    /// One of the names.
    Choice(fn() -> Vec<&'static str>),
}

/// Where a setting's value lives in `Settings`.
#[derive(Clone, Copy)]
pub enum Field {
    Uint(fn(&mut Settings) -> &mut u32),
    Float(fn(&mut Settings) -> &mut f32),
    Bool(fn(&mut Settings) -> &mut bool),
    OptionalFloat(fn(&mut Settings) -> &mut Option<f32>),
    Choice {
        get: fn(&Settings) -> &'static str,
        set: fn(&mut Settings, &str),
    },
}

/// One setting.
#[derive(Clone, Copy)]
pub struct Setting {
    /// The flag (`--rsm-samples`) and, with `_` for `-`, the scene file's key.
    pub name: &'static str,
    /// Other spellings of the flag.
    pub aliases: &'static [&'static str],
    pub kind: Kind,
    /// The unit of a number (empty for none).
    pub unit: &'static str,
    pub help: &'static str,
    pub field: Field,
    /// The bench's name for the axis (`--axes`, row names `AXIS=VALUE`) when it sweeps
    /// this setting, and the values it visits, in order.
    pub axis: Option<(&'static str, &'static [&'static str])>,
    /// What a sweep changes with the value so that the row measures something
    /// (`visibility-steps` needs visibility on), applied after the value.
    pub couple: Option<fn(&mut Settings)>,
    /// Whether the setting changes the image given the others (`None`: always): the
    /// fallback acts only with interpolation. Two bench rows that differ only in
    /// settings that do not act are one measurement (`Config::same_as`).
    pub acts: Option<fn(&Settings) -> bool>,
    /// Where the shaders read the setting (`None`: on the host only, or a lane the
    /// renderer derives with the scene, such as the visibility thickness in world units).
    pub lane: Option<Lane>,
}

/// A setting's place in the per-frame uniform block: a member of `FrameUniforms`
/// (shaders/shared.h) and its components, `"counts.z"` or `"ambient.xyz"` (each gets the
/// value), and the value the setting puts there given the others (`visibility-steps`
/// puts 0 with visibility off). `renderer::uniforms` writes every lane after the lanes it
/// derives from the scene; its tests check that each names a member of the right type
/// and that no two settings share a component.
#[derive(Clone, Copy)]
pub struct Lane {
    pub at: &'static str,
    pub value: LaneValue,
}

/// What a lane holds: a `uvec4` component (counts, modes, 0/1 switches) or a `vec4` one.
#[derive(Clone, Copy)]
pub enum LaneValue {
    Uint(fn(&Settings) -> u32),
    Float(fn(&Settings) -> f32),
}

impl Lane {
    pub const fn uint(at: &'static str, value: fn(&Settings) -> u32) -> Option<Lane> {
        Some(Lane {
            at,
            value: LaneValue::Uint(value),
        })
    }

    pub const fn float(at: &'static str, value: fn(&Settings) -> f32) -> Option<Lane> {
        Some(Lane {
            at,
            value: LaneValue::Float(value),
        })
    }

    /// The member's name and the components' indices (`"counts.z"` → `("counts", [2])`);
    /// `None` for a name without a `.xyzw` swizzle.
    pub fn member_and_components(&self) -> Option<(&'static str, Vec<usize>)> {
        let (member, swizzle) = self.at.split_once('.')?;
        let components: Option<Vec<usize>> = swizzle.chars().map(|c| "xyzw".find(c)).collect();
        components.filter(|c| !c.is_empty()).map(|c| (member, c))
    }
}

impl std::fmt::Debug for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "--{}", self.name)
    }
}

impl PartialEq for Setting {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

impl Setting {
    /// The scene file's key (`rsm_samples`).
    pub fn key(&self) -> String {
        self.name.replace('-', "_")
    }

    /// The command-line flag without its dashes (`no-indirect` for a switch).
    pub fn flag(&self) -> String {
        match self.kind {
            Kind::Switch => format!("no-{}", self.name),
            _ => self.name.to_string(),
        }
    }

    /// Parse a value written on the command line or in a sweep; the error says what the
    /// setting takes.
    pub fn parse(&self, text: &str) -> Result<Value, String> {
        let t = text.trim();
        let bad = || format!("--{} {text:?}: expected {}", self.name, self.accepts());
        match self.kind {
            Kind::Uint { .. } => {
                let v: u32 = t.parse().map_err(|_| bad())?;
                self.checked(Value::Uint(v)).map_err(|_| bad())
            }
            Kind::Float { .. } => {
                let v: f32 = t.parse().map_err(|_| bad())?;
                self.checked(Value::Float(v)).map_err(|_| bad())
            }
            Kind::FloatOrAuto { .. } if t == "auto" => Ok(Value::Auto),
            Kind::FloatOrAuto { .. } => {
                let v: f32 = t.parse().map_err(|_| bad())?;
                self.checked(Value::Float(v)).map_err(|_| bad())
            }
            Kind::Fraction(list) => {
                let d = match t.split_once('/') {
                    Some((n, d)) if n.trim() == "1" => d.trim(),
                    Some(_) => return Err(bad()),
                    None => t,
                };
                match d.parse::<u32>() {
                    Ok(v) if list.contains(&v) => Ok(Value::Uint(v)),
                    _ => Err(bad()),
                }
            }
            Kind::Bool | Kind::Switch | Kind::Flag => match t {
                "true" | "on" => Ok(Value::Bool(true)),
                "false" | "off" => Ok(Value::Bool(false)),
                _ => Err(bad()),
            },
            Kind::Choice(names) => match names().into_iter().find(|n| *n == t) {
                Some(n) => Ok(Value::Choice(n.to_string())),
                None => Err(bad()),
            },
        }
    }

    /// `value` if it is in range for this setting.
    pub fn checked(&self, value: Value) -> Result<Value, String> {
        let ok = match (&self.kind, &value) {
            (Kind::Uint { min, max }, Value::Uint(v)) => (min..=max).contains(&v),
            (Kind::Float { min, max, open_min }, Value::Float(v)) => {
                v.is_finite() && (v > min || (!open_min && v == min)) && v <= max
            }
            (Kind::FloatOrAuto { min, max }, Value::Float(v)) => {
                v.is_finite() && v > min && v <= max
            }
            (Kind::FloatOrAuto { .. }, Value::Auto) => true,
            (Kind::Fraction(list), Value::Uint(v)) => list.contains(v),
            (Kind::Bool | Kind::Switch | Kind::Flag, Value::Bool(_)) => true,
            (Kind::Choice(names), Value::Choice(c)) => names().contains(&c.as_str()),
            _ => false,
        };
        match ok {
            true => Ok(value),
            false => Err(format!("expected {}", self.accepts())),
        }
    }

    /// What the setting accepts, in words (`a whole number in 1..=1024`).
    pub fn accepts(&self) -> String {
        let num = |v: f32| {
            if v.is_infinite() {
                "∞".to_string()
            } else {
                format!("{v}")
            }
        };
        match self.kind {
            Kind::Uint { min, max } => format!("a whole number in {min}..={max}"),
            Kind::Float { min, max, open_min } => format!(
                "a number in {}{}, {}]",
                if open_min { "(" } else { "[" },
                num(min),
                num(max)
            ),
            Kind::FloatOrAuto { min, max } => {
                format!("auto or a number in ({}, {}]", num(min), num(max))
            }
            Kind::Fraction(list) => list
                .iter()
                .rev()
                .map(|&n| fraction(n))
                .collect::<Vec<_>>()
                .join(", ")
                .to_string(),
            Kind::Bool | Kind::Switch | Kind::Flag => "true or false".into(),
            Kind::Choice(names) => format!("one of {}", names().join(", ")),
        }
    }

    /// The setting's value in `s` where it acts (`acts`), else `None`.
    pub fn acting_value(&self, s: &Settings) -> Option<Value> {
        self.acts.is_none_or(|acts| acts(s)).then(|| self.get(s))
    }

    /// The setting's value in `s`.
    pub fn get(&self, s: &Settings) -> Value {
        let mut c = s.clone();
        match self.field {
            Field::Uint(f) => Value::Uint(*f(&mut c)),
            Field::Float(f) => Value::Float(*f(&mut c)),
            Field::Bool(f) => Value::Bool(*f(&mut c)),
            Field::OptionalFloat(f) => f(&mut c).map_or(Value::Auto, Value::Float),
            Field::Choice { get, .. } => Value::Choice(get(s).to_string()),
        }
    }

    /// Set the setting in `s` (a value of the wrong kind is a bug: `parse` and `checked`
    /// make the values).
    pub fn set(&self, s: &mut Settings, v: &Value) {
        match (self.field, v) {
            (Field::Uint(f), Value::Uint(x)) => *f(s) = *x,
            (Field::Float(f), Value::Float(x)) => *f(s) = *x,
            (Field::Bool(f), Value::Bool(x)) => *f(s) = *x,
            (Field::OptionalFloat(f), Value::Float(x)) => *f(s) = Some(*x),
            (Field::OptionalFloat(f), Value::Auto) => *f(s) = None,
            (Field::Choice { set, .. }, Value::Choice(c)) => set(s, c),
            _ => panic!("--{}: {v:?} is not a value of this setting", self.name),
        }
    }

    /// The value as the command line writes it (`1/8`, `true`, `rsm-camera`).
    pub fn show(&self, v: &Value) -> String {
        match (self.kind, v) {
            (Kind::Fraction(_), Value::Uint(n)) => fraction(*n),
            (_, Value::Uint(n)) => n.to_string(),
            (_, Value::Float(x)) => format!("{x}"),
            (_, Value::Bool(b)) => b.to_string(),
            (_, Value::Auto) => "auto".into(),
            (_, Value::Choice(c)) => c.clone(),
        }
    }

    /// The default, as the command line writes it.
    pub fn default_text(&self) -> String {
        self.show(&self.get(&Settings::default()))
    }
}

fn fraction(n: u32) -> String {
    match n {
        1 => "1".into(),
        n => format!("1/{n}"),
    }
}

/// The command-line names of a choice's values.
pub(crate) fn names<T: clap::ValueEnum>() -> Vec<&'static str> {
    T::value_variants()
        .iter()
        .filter_map(|v| v.to_possible_value())
        .map(|p| leak_name(p.get_name()))
        .collect()
}

/// A value's command-line name.
pub(crate) fn name_of<T: clap::ValueEnum>(v: T) -> &'static str {
    v.to_possible_value()
        .map(|p| leak_name(p.get_name()))
        .unwrap_or("")
}

/// The value named `n` (parsed before, so it exists).
pub(crate) fn parse_choice<T: clap::ValueEnum>(n: &str) -> T {
    T::from_str(n, false).unwrap_or_else(|e| panic!("{n:?} is not a value: {e}"))
}

/// clap hands out value names as `&str` borrowed from a temporary; the names are a fixed
/// set, interned once each.
fn leak_name(n: &str) -> &'static str {
    static NAMES: std::sync::Mutex<Vec<&'static str>> = std::sync::Mutex::new(Vec::new());
    let mut v = NAMES.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(s) = v.iter().find(|s| **s == n) {
        return s;
    }
    let s: &'static str = Box::leak(n.to_string().into_boxed_str());
    v.push(s);
    s
}

/// A value of a scene file's `[settings]` table: TOML integers, floats, booleans and
/// strings, checked against the setting.
pub fn from_toml(setting: &Setting, v: &toml::Value) -> Result<Value, String> {
    let value = match (setting.kind, v) {
        (Kind::Uint { .. }, toml::Value::Integer(n)) => {
            Value::Uint(u32::try_from(*n).map_err(|_| format!("expected {}", setting.accepts()))?)
        }
        (Kind::Fraction(_), toml::Value::String(t)) => return setting.parse(t),
        (Kind::Fraction(_), toml::Value::Integer(n)) => return setting.parse(&n.to_string()),
        (Kind::Float { .. } | Kind::FloatOrAuto { .. }, toml::Value::Float(x)) => {
            Value::Float(*x as f32)
        }
        (Kind::Float { .. } | Kind::FloatOrAuto { .. }, toml::Value::Integer(n)) => {
            Value::Float(*n as f32)
        }
        (Kind::FloatOrAuto { .. }, toml::Value::String(t)) if t == "auto" => Value::Auto,
        (Kind::Bool | Kind::Switch | Kind::Flag, toml::Value::Boolean(b)) => Value::Bool(*b),
        (Kind::Choice(_), toml::Value::String(t)) => return setting.parse(t),
        _ => return Err(format!("expected {}", setting.accepts())),
    };
    setting.checked(value)
}
