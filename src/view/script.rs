//! `bounce view --script FILE`: timed input for unattended runs.
//!
//! One command per line, `frame N COMMAND ARGS...`; `#` starts a comment; blank lines are
//! skipped. N counts ticks of the demo's main loop from 0 — one tick per rendered frame,
//! and ticks go on (about 60 per second) while rendering is paused at 0×0, so `restore`
//! after `minimize` is reached. Commands of one tick run in file order, before that tick's
//! frame is rendered. Lines need not be sorted (they are, stably, by frame).
//!
//! | command | effect |
//! |---|---|
//! | `key NAME` | press NAME once (same handler as the keyboard; `Shift+NAME` holds Shift). Movement keys (WASDQE) move for 1/30 s |
//! | `resize W H` | ask the window system for a W×H window (a real resize) |
//! | `minimize` / `restore` | a 0×0 resize / back to the window's size, through the same handler as a real `Resized` event |
//! | `camera_move DX DY DZ` | move eye and target by a world offset |
//! | `camera_turn YAW PITCH` | turn the camera (degrees, yaw right, pitch up) |
//! | `orbit YAW PITCH` | move the eye around the target (degrees) |
//! | `drag DX DY` | a left-button mouse drag of DX, DY pixels (look / orbit) |
//! | `scroll LINES` | mouse wheel |
//! | `light_move DX DY DZ` | move the light by a world offset |
//! | `light_aim YAW PITCH` | turn the spot light's axis (degrees) |
//! | `view NAME` | show a buffer (`final`, `albedo`, `ao-raw`, … as `bounce render --view`) |
//! | `screenshot PATH` | PNG of the next presented frame |
//! | `trace PATH` | Chrome trace JSON of the last 120 frames |
//! | `ui on` / `ui off` | show / hide the overlay (the panel; as the U key) |
//! | `light K kind spot\|point\|directional` / `light K intensity X` | light K's type or intensity, as the panel's light controls set them |
//! | `scene NAME` | load a scene (`default`, scenes/NAME.toml or a file) as the panel's scene list does: its camera, lights, `[display]` and `[settings]` |
//! | `set NAME VALUE` | set a render setting as its flag would (`set rsm-samples 64`, `set ssao false`); the renderer is rebuilt as when the panel changes it |
//! | `measure [SIZE [SPP]]` | measure this view as the panel's button does (the longer side SIZE px, its truth SPP samples per pixel; without them the panel's, 128 and 256 at the start) and print its errors; the script waits until the truth is traced (the window goes on drawing) |
//! | `click LABEL` | click the panel's widget of that label: its buttons (`Measure this view`, `cancel`), section headers (`Memory`, `Frame plan`, …), on/off settings (`ssao`, `visibility`, …) and the measurement's `image` / `truth` / `error`; the script waits for the click (pressed one frame, released the next). An unknown label is an error listing those on screen |
//! | `pointer X Y` | put the pointer at window pixel (X, Y), as a mouse move would, and print the value under it (`under the cursor: VIEW at (X, Y): R G B A`, the shown buffer's linear values, as the panel's Buffers section shows it) |
//! | `quit` | close the window and exit |

use super::input::parse_key;
use crate::renderer::View;
use clap::ValueEnum;
use glam::Vec3;
use std::path::{Path, PathBuf};
use winit::keyboard::KeyCode;

#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    Key {
        key: KeyCode,
        shift: bool,
    },
    Resize(u32, u32),
    Minimize,
    Restore,
    CameraMove(Vec3),
    CameraTurn(f32, f32),
    Orbit(f32, f32),
    Drag(f32, f32),
    Scroll(f32),
    LightMove(Vec3),
    LightAim(f32, f32),
    View(View),
    Screenshot(PathBuf),
    Trace(PathBuf),
    Ui(bool),
    Scene(String),
    /// Light K's type (a `overlay::LIGHT_KINDS` name).
    LightKind(usize, &'static str),
    /// Light K's intensity (W/sr, or W/m² for a sun).
    LightIntensity(usize, f32),
    /// A setting of the vocabulary (its name) and its value, checked when parsed.
    Set(&'static str, crate::settings::vocabulary::Value),
    /// Measure this view (its size and samples, or the panel's); the script waits for it.
    Measure {
        side: Option<u32>,
        spp: Option<u32>,
    },
    /// Click the panel's widget of this label.
    Click(String),
    /// Put the pointer at window pixel (x, y) and print the value under it.
    Pointer(u32, u32),
    Quit,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Timed {
    pub frame: u64,
    pub command: Command,
    /// 1-based line in the file (for messages).
    pub line: usize,
}

#[derive(Clone, Debug, Default)]
pub struct Script {
    commands: Vec<Timed>,
    next: usize,
}

impl Script {
    pub fn load(path: &Path) -> anyhow::Result<Script> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("cannot read script {}: {e}", path.display()))?;
        Script::parse(&text).map_err(|e| anyhow::anyhow!("script {}:{e}", path.display()))
    }

    /// Parse script text; errors read `LINE: message`.
    pub fn parse(text: &str) -> Result<Script, String> {
        let mut commands = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let t = parse_line(line).map_err(|e| format!("{}: {e} (in {line:?})", i + 1))?;
            commands.push(Timed {
                frame: t.0,
                command: t.1,
                line: i + 1,
            });
        }
        commands.sort_by_key(|t| t.frame);
        Ok(Script { commands, next: 0 })
    }

    pub fn commands(&self) -> &[Timed] {
        &self.commands
    }

    /// Commands due at or before `frame` that have not run yet, in order.
    pub fn take_due(&mut self, frame: u64) -> Vec<Timed> {
        let start = self.next;
        while self.next < self.commands.len() && self.commands[self.next].frame <= frame {
            self.next += 1;
        }
        self.commands[start..self.next].to_vec()
    }

    pub fn finished(&self) -> bool {
        self.next >= self.commands.len()
    }
}

fn parse_line(line: &str) -> Result<(u64, Command), String> {
    let words: Vec<&str> = line.split_whitespace().collect();
    if words.len() < 3 || words[0] != "frame" {
        return Err("expected `frame N COMMAND ARGS...`".into());
    }
    let frame: u64 = words[1]
        .parse()
        .map_err(|_| format!("frame number {:?} is not a non-negative integer", words[1]))?;
    let (cmd, args) = (words[2], &words[3..]);
    let want = |n: usize| -> Result<(), String> {
        if args.len() == n {
            Ok(())
        } else {
            Err(format!("`{cmd}` takes {n} argument(s), got {}", args.len()))
        }
    };
    let num = |s: &str| -> Result<f32, String> {
        s.parse::<f32>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{s:?} is not a number"))
    };
    let vec3 = || -> Result<Vec3, String> {
        want(3)?;
        Ok(Vec3::new(num(args[0])?, num(args[1])?, num(args[2])?))
    };
    let pair = || -> Result<(f32, f32), String> {
        want(2)?;
        Ok((num(args[0])?, num(args[1])?))
    };
    let command = match cmd {
        "key" => {
            want(1)?;
            let (key, shift) =
                parse_key(args[0]).ok_or_else(|| format!("unknown key {:?}", args[0]))?;
            Command::Key { key, shift }
        }
        "resize" => {
            want(2)?;
            let dim = |s: &str| -> Result<u32, String> {
                s.parse::<u32>()
                    .ok()
                    .filter(|v| (1..=16384).contains(v))
                    .ok_or_else(|| format!("size {s:?} is not in 1..=16384"))
            };
            Command::Resize(dim(args[0])?, dim(args[1])?)
        }
        "minimize" => {
            want(0)?;
            Command::Minimize
        }
        "restore" => {
            want(0)?;
            Command::Restore
        }
        "camera_move" => Command::CameraMove(vec3()?),
        "camera_turn" => {
            let (a, b) = pair()?;
            Command::CameraTurn(a, b)
        }
        "orbit" => {
            let (a, b) = pair()?;
            Command::Orbit(a, b)
        }
        "drag" => {
            let (a, b) = pair()?;
            Command::Drag(a, b)
        }
        "scroll" => {
            want(1)?;
            Command::Scroll(num(args[0])?)
        }
        "light_move" => Command::LightMove(vec3()?),
        "light_aim" => {
            let (a, b) = pair()?;
            Command::LightAim(a, b)
        }
        "ui" => {
            want(1)?;
            match args[0] {
                "on" => Command::Ui(true),
                "off" => Command::Ui(false),
                other => return Err(format!("`ui` takes on or off, got {other:?}")),
            }
        }
        "light" => {
            want(3)?;
            let k: usize = args[0]
                .parse()
                .map_err(|_| format!("light index {:?} is not a non-negative integer", args[0]))?;
            match args[1] {
                "kind" => {
                    let kind = super::overlay::LIGHT_KINDS
                        .into_iter()
                        .find(|n| *n == args[2])
                        .ok_or_else(|| {
                            format!(
                                "light kind {:?}: expected spot, point or directional",
                                args[2]
                            )
                        })?;
                    Command::LightKind(k, kind)
                }
                "intensity" => {
                    let x = num(args[2])?;
                    if x < 0.0 {
                        return Err(format!("light intensity {x} is negative"));
                    }
                    Command::LightIntensity(k, x)
                }
                other => return Err(format!("`light K` takes kind or intensity, got {other:?}")),
            }
        }
        "scene" => {
            want(1)?;
            Command::Scene(args[0].to_string())
        }
        "set" => {
            want(2)?;
            let name = args[0].trim_start_matches("--");
            let setting = crate::settings::table::find(name).ok_or_else(|| {
                format!("unknown setting {name:?} (bounce view --help lists them)")
            })?;
            Command::Set(setting.name, setting.parse(args[1])?)
        }
        "view" => {
            want(1)?;
            Command::View(
                View::from_str(args[0], true).map_err(|_| format!("unknown view {:?}", args[0]))?,
            )
        }
        "screenshot" | "trace" => {
            if args.is_empty() {
                return Err(format!("`{cmd}` takes a path"));
            }
            // Paths may contain spaces: the rest of the line.
            let path = PathBuf::from(args.join(" "));
            if cmd == "trace" {
                Command::Trace(path)
            } else {
                Command::Screenshot(path)
            }
        }
        "measure" => {
            if args.len() > 2 {
                return Err(format!(
                    "`measure` takes at most 2 arguments, got {}",
                    args.len()
                ));
            }
            let int = |s: &str, what: &str, lo: u32, hi: u32| -> Result<u32, String> {
                s.parse::<u32>()
                    .ok()
                    .filter(|v| (lo..=hi).contains(v))
                    .ok_or_else(|| format!("{what} {s:?} is not in {lo}..={hi}"))
            };
            let side = args
                .first()
                .map(|a| int(a, "measure size", 8, crate::eval::measure_view::MAX_SIDE))
                .transpose()?;
            let spp = args
                .get(1)
                .map(|a| int(a, "samples per pixel", 2, 4096))
                .transpose()?;
            Command::Measure { side, spp }
        }
        "pointer" => {
            want(2)?;
            let px = |s: &str| -> Result<u32, String> {
                s.parse::<u32>()
                    .map_err(|_| format!("pixel {s:?} is not a non-negative integer"))
            };
            Command::Pointer(px(args[0])?, px(args[1])?)
        }
        "click" => {
            if args.is_empty() {
                return Err("`click` takes a widget's label".into());
            }
            // Labels may contain spaces: the rest of the line.
            Command::Click(args.join(" "))
        }
        "quit" => {
            want(0)?;
            Command::Quit
        }
        other => return Err(format!("unknown command {other:?}")),
    };
    Ok((frame, command))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_command() {
        let s = Script::parse(
            "# demo\n\
             frame 10 key I\n\
             frame 20 resize 320 200   # midway\n\
             frame 30 light_move 0.1 0 0\n\
             frame 40 minimize\n\
             frame 45 restore\n\
             frame 50 screenshot out dir/shot.png\n\
             frame 51 view ao-raw\n\
             frame 52 key Shift+Left\n\
             frame 53 camera_move 0 0 -0.5\n\
             frame 54 drag 10 -5\n\
             frame 55 scroll 2\n\
             frame 56 light_aim 5 -5\n\
             frame 57 trace t.json\n\
             frame 58 camera_turn 1 2\n\
             frame 59 orbit 3 4\n\
             frame 60 quit\n",
        )
        .unwrap();
        let c: Vec<&Command> = s.commands().iter().map(|t| &t.command).collect();
        assert_eq!(c.len(), 16);
        assert_eq!(
            c[0],
            &Command::Key {
                key: KeyCode::KeyI,
                shift: false
            }
        );
        assert_eq!(c[1], &Command::Resize(320, 200));
        assert_eq!(c[2], &Command::LightMove(Vec3::new(0.1, 0.0, 0.0)));
        assert_eq!(c[3], &Command::Minimize);
        assert_eq!(c[5], &Command::Screenshot("out dir/shot.png".into()));
        assert_eq!(c[6], &Command::View(View::AoRaw));
        assert_eq!(
            c[7],
            &Command::Key {
                key: KeyCode::ArrowLeft,
                shift: true
            }
        );
        assert_eq!(c[15], &Command::Quit);
        assert_eq!(s.commands()[1].line, 3);
    }

    /// `ui on|off` and `set NAME VALUE` (a setting's name, with or without its dashes,
    /// and its value parsed as the flag's).
    #[test]
    fn parses_the_panel_commands() {
        let s = Script::parse(
            "frame 1 ui off\nframe 2 ui on\nframe 3 set rsm-samples 64\n\
             frame 4 set --ssao false\nframe 5 set indirect-scale 1/4\nframe 6 scene bunny\n\
             frame 7 light 0 kind point\nframe 8 light 1 intensity 2.5\nframe 9 measure\n\
             frame 10 measure 64 16\nframe 11 click Measure this view\nframe 12 pointer 3 4\n",
        )
        .unwrap();
        let c: Vec<&Command> = s.commands().iter().map(|t| &t.command).collect();
        use crate::settings::vocabulary::Value;
        assert_eq!(c[0], &Command::Ui(false));
        assert_eq!(c[1], &Command::Ui(true));
        assert_eq!(c[2], &Command::Set("rsm-samples", Value::Uint(64)));
        assert_eq!(c[3], &Command::Set("ssao", Value::Bool(false)));
        assert_eq!(c[4], &Command::Set("indirect-scale", Value::Uint(4)));
        assert_eq!(c[5], &Command::Scene("bunny".into()));
        assert_eq!(c[6], &Command::LightKind(0, "point"));
        assert_eq!(c[7], &Command::LightIntensity(1, 2.5));
        assert_eq!(
            c[8],
            &Command::Measure {
                side: None,
                spp: None
            }
        );
        assert_eq!(
            c[9],
            &Command::Measure {
                side: Some(64),
                spp: Some(16)
            }
        );
        assert_eq!(c[10], &Command::Click("Measure this view".into()));
        assert_eq!(c[11], &Command::Pointer(3, 4));
    }

    #[test]
    fn runs_due_commands_in_order() {
        let mut s = Script::parse("frame 5 quit\nframe 2 minimize\nframe 2 restore\n").unwrap();
        assert!(s.take_due(1).is_empty());
        let due: Vec<Command> = s.take_due(3).into_iter().map(|t| t.command).collect();
        assert_eq!(due, vec![Command::Minimize, Command::Restore]);
        assert!(!s.finished());
        assert_eq!(s.take_due(100).len(), 1);
        assert!(s.finished());
        assert!(s.take_due(200).is_empty());
    }

    #[test]
    fn errors_name_the_line() {
        for (text, part) in [
            ("frame x quit", "1: frame number"),
            ("\nframe 1 jump", "2: unknown command \"jump\""),
            ("frame 1 key Ctrl+Q", "unknown key"),
            ("frame 1 resize 0 10", "not in 1..=16384"),
            ("frame 1 light_move 1 2", "takes 3 argument(s), got 2"),
            ("frame 1 view nope", "unknown view"),
            ("frame 1 screenshot", "takes a path"),
            ("key I", "expected `frame N"),
            ("frame 1 light_move 1 nan 0", "not a number"),
            ("frame 1 ui maybe", "`ui` takes on or off, got \"maybe\""),
            (
                "frame 1 light 0 kind area",
                "light kind \"area\": expected spot",
            ),
            (
                "frame 1 light 0 intensity -1",
                "light intensity -1 is negative",
            ),
            ("frame 1 light x kind spot", "light index \"x\""),
            ("frame 1 set nope 3", "unknown setting \"nope\""),
            ("frame 1 measure 4", "measure size \"4\" is not in 8..=512"),
            (
                "frame 1 measure 64 1",
                "samples per pixel \"1\" is not in 2..=4096",
            ),
            ("frame 1 measure 64 8 2", "at most 2 arguments"),
            ("frame 1 click", "takes a widget's label"),
            (
                "frame 1 pointer -1 2",
                "pixel \"-1\" is not a non-negative integer",
            ),
            ("frame 1 set rsm-samples", "takes 2 argument(s), got 1"),
            (
                "frame 1 set rsm-samples lots",
                "--rsm-samples \"lots\": expected",
            ),
            (
                "frame 1 set indirect-scale 1/3",
                "--indirect-scale \"1/3\": expected",
            ),
        ] {
            let e = Script::parse(text).unwrap_err();
            assert!(e.contains(part), "{text:?}: {e}");
        }
    }
}
