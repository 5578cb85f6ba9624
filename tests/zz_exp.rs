mod common;
use bounce::app::render;
use bounce::passes::ssao::{AoResolution, Blur, BlurKernel, SsaoSettings};
use bounce::renderer::{Settings, View};
use common::*;

#[test]
fn exp() {
    let ctx = gpu();
    for name in ["default", "bunny", "buddha", "car", "cornell-box"] {
        let scene = bounce::scene::load(name, &assets_dir()).unwrap().scene;
        for size in [128u32, 256] {
            let with = |resolution, kernel| Settings {
                width: size,
                height: size,
                view: View::Ao,
                ssao: SsaoSettings {
                    resolution,
                    blur: Blur::Bilateral,
                    blur_kernel: kernel,
                    ..SsaoSettings::default()
                },
                ..Settings::default()
            };
            let radius =
                bounce::renderer::ssao_radius(&scene, &with(AoResolution::Full, BlurKernel::TwoD));
            let params = bounce::eval::reference::ao::AoParams {
                radius,
                rays_per_pixel: 256,
                seed: 1,
            };
            let reference =
                bounce::eval::reference::ao::reference_ao(&scene, size, size, &params, false);
            let mut base = None;
            let mut line = format!("{name:12} {size}:");
            for (res, k) in [
                (AoResolution::Full, BlurKernel::TwoD),
                (AoResolution::Half, BlurKernel::Tiled),
            ] {
                let img = render(&ctx, &scene, &with(res, k), 1).unwrap().images;
                let ao: Vec<f32> = img.hdr.chunks_exact(4).map(|p| p[0]).collect();
                let e = bounce::eval::compare::compare(&ao, &reference, 1, None).unwrap();
                if k == BlurKernel::TwoD {
                    base = Some(ao.clone());
                }
                let d = base
                    .as_ref()
                    .map(|b: &Vec<f32>| {
                        b.iter()
                            .zip(&ao)
                            .map(|(x, y)| (x - y).abs())
                            .fold(0.0f32, f32::max)
                    })
                    .unwrap();
                line += &format!(" {res:?}/{k:?} {:.5} (d {d:.1e})", e.mae);
            }
            eprintln!("{line}");
        }
    }
}
