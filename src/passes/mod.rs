//! The techniques, one file per pass (and one shader per stage, named the same):
//!
//! | pass           | reads                          | writes                               |
//! |----------------|--------------------------------|--------------------------------------|
//! | `rsm`          | scene geometry, textures       | shadow depth, RSM position/normal/flux (`shadow_map`: depth only); 1 layer for a spot, 6 cube faces for a point light |
//! | `gbuffer`      | scene geometry, textures       | normal, albedo, position, light-pos, depth |
//! | `direct_light` | G-buffer (input attachments), shadow depth | direct radiance          |
//! | `ssao`         | depth, normal                  | raw AO                               |
//! | `ssao_blur`    | raw AO, depth, normal          | AO                                   |
//! | `flux_sampling` | RSM flux                      | flux pyramid, drawn texels (`--flux-samples`) |
//! | `indirect_gather` | position, normal, RSM, drawn texels | low-res indirect irradiance    |
//! | `indirect_interpolate` | low-res indirect, position, normal | indirect, fallback list     |
//! | `indirect_fallback` | fallback list, position, normal, RSM | indirect                  |
//! | `indirect_temporal` | indirect, position, normal, history | indirect, history (`--accumulate`) |
//! | `composite`    | direct, albedo, AO, indirect   | final HDR, final sRGB                |

pub mod check_finite;
pub mod composite;
pub mod direct_light;
pub mod flux_sampling;
pub mod gbuffer;
pub mod indirect;
pub mod rsm;
pub mod ssao;
pub mod temporal;

pub use crate::frame_plan::Stage;

/// A pass as the frame sees it: a name, the kind of work it records (which decides the
/// pipeline stages of its accesses) and the named resources it reads and writes. The
/// frame plan (`frame_plan`) prunes passes and places barriers from these declarations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PassDecl {
    pub name: &'static str,
    pub stage: Stage,
    pub reads: &'static [&'static str],
    pub writes: &'static [&'static str],
}
