//! The SSAO pass's settings (thesis §3.1; passes/ssao.rs).

/// Which blur removes the 4×4 noise pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
pub enum Blur {
    /// The thesis' plain 4×4 average.
    Box,
    /// 4×4 average over pixels of the same surface only (no halos).
    Bilateral,
}

/// How the blur's 4×4 footprint is evaluated at full resolution (at `--ssao-res half` the
/// blur is a 3×3 tent over blocks in one pass, whatever the kernel).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
pub enum BlurKernel {
    /// A row of four, then a column of four (8 taps; exact for the box blur, the usual
    /// separable approximation of the bilateral one).
    Separable,
    /// All 16 taps in one pass (the thesis').
    #[value(name = "2d")]
    TwoD,
    /// The 2D kernel's 16 taps (the same result), read from workgroup shared memory that
    /// each 16×16 group fills once with its footprint's AO, positions and normals
    /// (`ssao_blur_tiled.comp`): about 1.4 loads per pixel and input instead of 16. On
    /// lavapipe no faster than `2d`: a shader with a barrier runs its invocations as
    /// coroutines there (measured: a store-only pass 3.3 ms without, 80 ms with, 1024×768).
    Tiled,
}

/// Where the SSAO estimate is computed.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
pub enum AoResolution {
    /// Every pixel (the thesis).
    Full,
    /// One pixel per 2×2 block (the 2×2 period of the rotation noise), blurred at that
    /// resolution by a 3×3 tent and brought to full resolution depth-aware
    /// (`ssao_upsample.comp`); pixels at creases and silhouettes, where fewer than three
    /// of their four blocks lie on their surface, estimate their AO themselves.
    Half,
    /// `half` without the edge refinement: every pixel interpolates its blocks.
    HalfUnrefined,
}

impl AoResolution {
    pub fn scale(self) -> u32 {
        match self {
            AoResolution::Full => 1,
            AoResolution::Half | AoResolution::HalfUnrefined => 2,
        }
    }

    /// The upsample re-estimates a pixel with fewer than this many of its four blocks on
    /// its surface (0: never).
    pub fn refine_below(self) -> u32 {
        match self {
            AoResolution::Half => HALF_REFINE_BELOW,
            AoResolution::Full | AoResolution::HalfUnrefined => 0,
        }
    }
}

/// `--ssao-res half`: pixels with fewer than 3 of their 4 blocks on their surface are
/// re-estimated (6 % of the default view at 256²; with `< 2`, 0.3 %, the error is that of
/// `half-unrefined`).
const HALF_REFINE_BELOW: u32 = 3;

#[derive(Clone, Debug, serde::Serialize)]
pub struct SsaoSettings {
    pub enabled: bool,
    /// Samples per pixel, 4..=64.
    pub samples: u32,
    /// World-space radius; `None` = 10 % of the scene's bounding-box diagonal.
    pub radius: Option<f32>,
    pub blur: Blur,
    /// Self-occlusion bias as a fraction of the radius.
    pub bias: f32,
    /// The blur in one 2D pass or two separable ones (`--ssao-blur-kernel`).
    pub blur_kernel: BlurKernel,
    /// Full or half resolution (`--ssao-res`).
    pub resolution: AoResolution,
}

impl Default for SsaoSettings {
    fn default() -> Self {
        SsaoSettings {
            enabled: true,
            samples: 16,
            radius: None,
            blur: Blur::Bilateral,
            bias: 0.02,
            blur_kernel: BlurKernel::Separable,
            resolution: AoResolution::Half,
        }
    }
}
