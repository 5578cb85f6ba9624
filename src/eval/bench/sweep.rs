//! The configurations a bench run measures: a base configuration, one-axis-at-a-time
//! variations around it (never the Cartesian product), the thesis' configurations, the
//! `--quick` preset's handful and the rows of the thesis' Table 5.1.
//!
//! A row's configuration is the renderer's own `Settings` with a name: an axis is a
//! setting of the vocabulary with the values it visits (`Axis::apply`). The flat form rows
//! take in `bench.json` is the file format of `record.rs`.

use crate::passes::indirect::Weights;
use crate::passes::ssao::Blur;
use crate::renderer::{Settings, View};
use crate::settings::table;
use crate::settings::vocabulary::{Setting, Value};

pub use super::record::Config;

impl Config {
    /// The bench's base: the renderer's defaults with the given RSM size. The sweeps
    /// measure what every pass costs in a full frame, so the light is never cached (a
    /// static camera would otherwise reuse the RSM after the warm-up frame).
    pub fn base(rsm_size: u32) -> Config {
        Config {
            name: "base".into(),
            axis: "base".into(),
            thesis: false,
            settings: Settings {
                shadow_map_size: rsm_size,
                view: View::Final,
                cache_light: false,
                ..Settings::default()
            },
        }
    }

    /// The base with every technique beyond the thesis off (the renderer's defaults before
    /// they came), kept in every sweep so that the default is compared with it in the same
    /// run.
    pub fn techniques_off(rsm_size: u32) -> Config {
        Config {
            name: "techniques-off".into(),
            axis: "techniques-off".into(),
            ..Config::base(rsm_size).without_techniques()
        }
    }

    /// This configuration with the techniques beyond the thesis off.
    pub fn without_techniques(&self) -> Config {
        Config {
            settings: self.settings.clone().without_techniques(),
            ..self.clone()
        }
    }

    /// The settings that make two rows the same measurement (name and axis excluded):
    /// every setting of the table where it acts (`Setting::acts`), with what the
    /// renderer derives resolved (fallback samples 0 = the gather's count).
    fn key(&self) -> Vec<Option<Value>> {
        let mut s = self.settings.clone();
        s.indirect.fallback_samples = s.indirect.fallback_sample_count();
        table::SETTINGS.iter().map(|x| x.acting_value(&s)).collect()
    }

    /// Same measurement as `other` (ignoring names).
    pub fn same_as(&self, other: &Config) -> bool {
        self.key() == other.key()
    }

    /// Renderer settings for this configuration at `width × height`.
    pub fn settings(&self, width: u32, height: u32, ambient: f32, exposure: f32) -> Settings {
        Settings {
            width,
            height,
            ambient,
            exposure,
            ..self.settings.clone()
        }
    }

    /// This configuration with one axis set to `value` (named `axis=value`).
    pub fn with(&self, axis: Axis, value: AxisValue) -> Config {
        let mut c = self.clone();
        axis.apply(&mut c.settings, &value);
        c.axis = axis.name().into();
        c.name = format!("{}={}", axis.name(), value.label);
        c.thesis = false;
        c
    }

    /// `with` for an axis and a value by name, both known to exist (the presets').
    fn with_named(&self, axis: &str, value: &str) -> Config {
        let axis = Axis::named(axis).unwrap_or_else(|| panic!("no axis {axis}"));
        let value = axis.parse(value).unwrap_or_else(|e| panic!("{e}"));
        self.with(axis, value)
    }
}

/// A swept parameter (`--axes`): a setting of the vocabulary that names a bench axis
/// and the values it visits (`settings::vocabulary`, `Setting::axis`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis(pub &'static Setting);

/// One value of an axis, with its label in row names (`indirect-res=1/8`).
#[derive(Clone, Debug, PartialEq)]
pub struct AxisValue {
    pub label: String,
    pub value: Value,
}

impl Axis {
    /// Every axis, in the vocabulary's order.
    pub fn all() -> Vec<Axis> {
        table::SETTINGS
            .iter()
            .filter(|s| s.axis.is_some())
            .map(Axis)
            .collect()
    }

    /// The axis named `name` (case-insensitive).
    pub fn named(name: &str) -> Option<Axis> {
        table::find_axis(&name.to_ascii_lowercase()).map(Axis)
    }

    pub fn name(self) -> &'static str {
        self.0.axis.map_or(self.0.name, |(a, _)| a)
    }

    /// The values the sweep visits, in order.
    pub fn values(self) -> Vec<AxisValue> {
        let texts = self.0.axis.map_or(&[][..], |(_, v)| v);
        texts
            .iter()
            .map(|t| self.parse(t).unwrap_or_else(|e| panic!("{e}")))
            .collect()
    }

    /// A value written as on the command line (or `on`/`off` for a switch).
    pub fn parse(self, text: &str) -> Result<AxisValue, String> {
        let value = self.0.parse(text).map_err(|e| {
            let values = self.0.axis.map_or(&[][..], |(_, v)| v).join(", ");
            format!("{e} (the sweep visits {values})")
        })?;
        Ok(AxisValue {
            label: text.trim().to_string(),
            value,
        })
    }

    /// Set this axis of `s` to `value`, and what the row needs with it (`Setting::couple`).
    pub fn apply(self, s: &mut Settings, value: &AxisValue) {
        self.0.set(s, &value.value);
        if let Some(couple) = self.0.couple {
            couple(s);
        }
    }
}

/// The thesis' configurations (Table 5.1 and Fig. 5.1-5.4): 200 and 400 RSM samples at
/// 1/8 resolution with interpolation and the full-gather fallback, the thesis' ξ1²
/// weights, SSAO 16 at full resolution with the thesis' 2D box blur, one shadow map / RSM
/// for every spot.
pub fn thesis_configs(rsm_size: u32) -> Vec<Config> {
    [200, 400]
        .into_iter()
        .map(|n| {
            let mut s = Config::base(rsm_size).settings.without_techniques();
            s.indirect.samples = n;
            s.indirect.scale = 8;
            s.indirect.interpolation = true;
            s.indirect.weights = Weights::Thesis;
            s.ssao.samples = 16;
            s.ssao.blur = Blur::Box;
            Config {
                name: format!("thesis-{n}"),
                axis: "thesis".into(),
                thesis: true,
                settings: s,
            }
        })
        .collect()
}

/// The renderer with the techniques beyond the thesis off and its RSM-sample variations:
/// the front the default must lie below (named `techniques-off`, `techniques-off
/// rsm-samples=N`).
pub fn techniques_off_configs(rsm_size: u32) -> Vec<Config> {
    let b = Config::techniques_off(rsm_size);
    let mut v = vec![b.clone()];
    let samples = Axis::named("rsm-samples").expect("the rsm-samples axis");
    for value in samples.values() {
        let mut c = b.with(samples, value);
        c.name = format!("techniques-off {}", c.name);
        c.axis = "techniques-off".into();
        push_unique(&mut v, c);
    }
    v
}

/// The thesis' "DL + SSAO" column: direct light with SSAO 16 (box blur), no indirect.
pub fn dl_ssao_config(rsm_size: u32) -> Config {
    let mut c = thesis_configs(rsm_size).remove(0);
    c.settings.indirect.enabled = false;
    Config {
        name: "dl+ssao".into(),
        axis: "table".into(),
        ..c
    }
}

/// Push `c` unless an identical measurement is already listed.
fn push_unique(v: &mut Vec<Config>, c: Config) {
    if !v.iter().any(|o| o.same_as(&c)) {
        v.push(c);
    }
}

/// The base, then each axis in `axes` varied on its own around the base (the base itself
/// is measured once), then (with `compare`) the thesis' configurations and the renderer
/// with the techniques beyond the thesis off, with its RSM-sample variations
/// (`techniques_off_configs`).
pub fn sweep(base: &Config, axes: &[Axis], compare: bool) -> Vec<Config> {
    let mut v = vec![base.clone()];
    for &axis in axes {
        for value in axis.values() {
            push_unique(&mut v, base.with(axis, value));
        }
    }
    if compare {
        for c in thesis_configs(base.settings.shadow_map_size)
            .into_iter()
            .chain(techniques_off_configs(base.settings.shadow_map_size))
        {
            push_unique(&mut v, c);
        }
    }
    v
}

/// The `--quick` preset's rows: the base, the sample-count extremes, one other
/// resolution, interpolation off, the cheapest SSAO, the box blur and the thesis' two.
pub fn quick_configs(base: &Config) -> Vec<Config> {
    let mut v = vec![base.clone()];
    for (axis, value) in [
        ("rsm-samples", "25"),
        ("rsm-samples", "800"),
        ("indirect-res", "1/2"),
        ("interpolation", "off"),
        ("ssao-samples", "4"),
        ("blur", "box"),
    ] {
        push_unique(&mut v, base.with_named(axis, value));
    }
    for c in thesis_configs(base.settings.shadow_map_size) {
        push_unique(&mut v, c);
    }
    push_unique(
        &mut v,
        Config::techniques_off(base.settings.shadow_map_size),
    );
    v
}

/// `bench --path`'s rows without `--axes`: the base (today's default), the base with
/// `--accumulate 16` (history across frames, dropped where the light changed by the
/// temporal gradient, serving the fallback's pixels), the same without the gradient and
/// the history fill (the accumulation before them) and, with `thesis`, the thesis'
/// configurations.
pub fn motion_configs(base: &Config, thesis: bool) -> Vec<Config> {
    let accumulate = base.with_named("accumulate", "16");
    let mut plain = accumulate
        .with_named("gradient-strata", "0")
        .with_named("fallback-history", "0");
    plain.name = "accumulate=16+gradient-strata=0+fallback-history=0".into();
    let mut v = vec![base.clone(), accumulate];
    push_unique(&mut v, plain);
    if thesis {
        for c in thesis_configs(base.settings.shadow_map_size) {
            push_unique(&mut v, c);
        }
    }
    v
}

/// Table 5.1's rows for one resolution: DL + SSAO, then 200 and 400 RSM samples.
pub fn table_configs(rsm_size: u32) -> Vec<Config> {
    let mut v = vec![dl_ssao_config(rsm_size)];
    for mut c in thesis_configs(rsm_size) {
        c.axis = "table".into();
        v.push(c);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::passes::indirect::Fallback;
    use crate::passes::ssao::{AoResolution, BlurKernel};
    use crate::renderer::WideSpot;

    #[test]
    fn sweep_varies_one_axis_at_a_time_and_measures_the_base_once() {
        let base = Config::base(256);
        let v = sweep(&base, &Axis::all(), true);
        // 78 values on 24 axes (7 + 5 + 4 + 3 + 2 + 2 + 2 + 2 + 3 + 4 + 5 + 4 + 2 + 2 + 2 +
        // 3 + 2 + 2 + 6 + 3 + 3 + 3 + 3 + 4), each axis contains the base once → minus 24,
        // plus the base, plus 2 thesis configurations, plus techniques-off and its 6 other
        // RSM sample counts; reservoir-history's 3 other values do not act at the base (it
        // does not accumulate), so they are the base again.
        assert_eq!(v.len(), 78 - 24 + 1 + 2 + 7 - 3, "{:#?}", v);
        assert_eq!(v.iter().filter(|c| c.same_as(&base)).count(), 1);
        for (i, a) in v.iter().enumerate() {
            for b in &v[i + 1..] {
                assert!(!a.same_as(b), "{} and {} are the same", a.name, b.name);
            }
        }
        let names: Vec<&str> = v.iter().map(|c| c.name.as_str()).collect();
        for n in [
            "base",
            "rsm-samples=25",
            "indirect-res=1/16",
            "indirect-res=1",
        ] {
            assert!(names.contains(&n), "{names:?}");
        }
        assert!(names.contains(&"interpolation=off") && names.contains(&"thesis-400"));
        assert!(names.contains(&"wide-spot=single"), "{names:?}");
        let single = v.iter().find(|c| c.name == "wide-spot=single").unwrap();
        assert_eq!(single.settings(8, 8, 0.0, 1.0).wide_spot, WideSpot::Single);
        assert_eq!(base.settings(8, 8, 0.0, 1.0).wide_spot, WideSpot::Cube);
        assert!(thesis_configs(256)
            .iter()
            .all(|c| c.settings.wide_spot == WideSpot::Single));
        for n in [
            "fallback=gather",
            "fallback-samples=50",
            "blur-kernel=2d",
            "ssao-res=full",
        ] {
            assert!(names.contains(&n), "{names:?}");
        }
        let g = v.iter().find(|c| c.name == "fallback=gather").unwrap();
        let s = g.settings(64, 64, 0.0, 1.0);
        assert_eq!(s.indirect.fallback, Fallback::Gather);
        let f = v.iter().find(|c| c.name == "fallback-samples=50").unwrap();
        let s = f.settings(64, 64, 0.0, 1.0).indirect;
        assert_eq!((s.samples, s.fallback_sample_count()), (200, 50));
        let t = v.iter().find(|c| c.name == "thesis-200").unwrap();
        let s = t.settings(64, 64, 0.0, 1.0);
        assert_eq!(
            (s.indirect.fallback, s.ssao.blur_kernel, s.ssao.resolution),
            (Fallback::Gather, BlurKernel::TwoD, AoResolution::Full),
            "the thesis preset keeps the thesis' passes"
        );
        let only = sweep(&base, &[Axis::named("rsm-samples").unwrap()], false);
        assert_eq!(only.len(), 7);
        assert!(only
            .iter()
            .all(|c| c.settings.ssao.blur == base.settings.ssao.blur
                && c.settings.shadow_map_size == 256));
    }

    #[test]
    fn settings_follow_the_config() {
        let c = Config::base(128).with_named("indirect-res", "1/2");
        let s = c.settings(96, 64, 0.1, 1.5);
        assert_eq!((s.width, s.height, s.shadow_map_size), (96, 64, 128));
        assert_eq!(s.indirect.scale, 2);
        assert_eq!((s.ambient, s.exposure), (0.1, 1.5));
        // The accumulate axis: N frames averaged, the rotation on (it must turn per frame).
        let a = Config::base(128)
            .with_named("rotate", "off")
            .with_named("accumulate", "16");
        assert_eq!(a.name, "accumulate=16");
        let s = a.settings(32, 32, 0.0, 1.0);
        assert_eq!((s.indirect.accumulate, s.indirect.rotate), (16, true));
        assert!(!a.same_as(&Config::base(128).with_named("accumulate", "4")));
        assert_eq!(
            Config::base(128)
                .settings(8, 8, 0.0, 1.0)
                .indirect
                .accumulate,
            0
        );
        // The flux-samples axis: the total per receiver stays the base's.
        let f = Config::base(128).with_named("flux-samples", "32");
        assert_eq!(f.name, "flux-samples=32");
        let s = f.settings(32, 32, 0.0, 1.0);
        assert_eq!((s.indirect.samples, s.indirect.flux_samples), (168, 32));
        assert_eq!(s.indirect.weights, Weights::Unbiased);
        assert!(s.indirect.validate().is_ok());
        assert!(!f.same_as(&Config::base(128)));
        let t = table_configs(256);
        assert_eq!(t.len(), 3);
        let samples = |c: &Config| c.settings.indirect.samples;
        assert!(!t[0].settings.indirect.enabled && samples(&t[1]) == 200 && samples(&t[2]) == 400);
        assert!(t
            .iter()
            .all(|c| c.settings.ssao.blur == Blur::Box && c.settings.ssao.samples == 16));
    }

    #[test]
    fn settings_that_do_not_act_leave_the_row_the_same() {
        let base = Config::base(128);
        let mut off = base.clone();
        off.settings.indirect.interpolation = false;
        // Without interpolation the fallback, its samples and the scale do not act.
        let mut other = off.clone();
        other.settings.indirect.fallback = match base.settings.indirect.fallback {
            Fallback::Gather => Fallback::Hierarchical,
            _ => Fallback::Gather,
        };
        other.settings.indirect.fallback_samples = 77;
        other.settings.indirect.scale = 4;
        assert!(other.same_as(&off));
        // With it they do, and so does every setting of the table, e.g. the RSM radius.
        other.settings.indirect.interpolation = true;
        assert!(!other.same_as(&base));
        let mut radius = base.clone();
        radius.settings.indirect.radius *= 2.0;
        assert!(!radius.same_as(&base));
        // Fallback samples 0 is the gather's own count: the same row as that count.
        let mut explicit = base.clone();
        explicit.settings.indirect.fallback_samples =
            base.settings.indirect.fallback_sample_count();
        assert!(explicit.same_as(&base));
    }
}
