//! The techniques, one file per pass (and one shader per stage, named the same):
//!
//! | pass           | reads                          | writes                               |
//! |----------------|--------------------------------|--------------------------------------|
//! | `shadow_map`   | scene geometry                 | shadow depth (spot light)            |
//! | `gbuffer`      | scene geometry, textures       | normal, albedo, position, light-pos, depth |
//! | `direct_light` | G-buffer (input attachments), shadow depth | direct radiance          |
//! | `ssao`         | depth, normal                  | raw AO                               |
//! | `ssao_blur`    | raw AO, depth, normal          | AO                                   |
//! | `composite`    | direct radiance, albedo, AO    | final HDR, final sRGB                |

pub mod composite;
pub mod direct_light;
pub mod gbuffer;
pub mod shadow_map;
pub mod ssao;

/// A pass as the frame sees it: a name and the named resources it reads and writes.
#[derive(Clone, Copy, Debug)]
pub struct PassDecl {
    pub name: &'static str,
    pub reads: &'static [&'static str],
    pub writes: &'static [&'static str],
}
