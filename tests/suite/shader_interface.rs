//! The shaders are the one source of their interfaces (`gpu::shader`): set layouts come
//! from the reflected SPIR-V, and descriptor writes and pipeline layouts that disagree
//! with the shaders are refused at construction, with a message naming the binding.
//! A pass's set is also checked against its declaration (`passes::PassSet`): a frame
//! resource bound but not declared would get no barrier. These run the checks through a
//! real device (the registry of live set layouts), under validation.

use crate::common::*;
use ash::vk;
use bounce::gpu::{Bind, DescriptorBinding};
use bounce::{shaders, shared};

#[test]
fn descriptor_writes_and_pipeline_layouts_are_checked_against_the_shaders() {
    let ctx = gpu();
    let blur = [&shaders::SSAO_BLUR_COMP, &shaders::SSAO_UPSAMPLE_COMP];
    // Owned by the bag, destroyed when it is dropped (and the context collects).
    let mut o = ctx.objects();
    let layout = o.keep(ctx.create_set_layout_for(&blur, 1).unwrap());
    let frame = o.keep(
        ctx.create_set_layout(&[DescriptorBinding {
            binding: shared::BINDING_FRAME_UBO,
            ty: vk::DescriptorType::UNIFORM_BUFFER,
            stages: vk::ShaderStageFlags::COMPUTE,
        }])
        .unwrap(),
    );
    let pool = o.keep(ctx.create_descriptor_pool(1).unwrap());
    let set = ctx.allocate_set(pool, layout).unwrap();
    let img = ctx
        .create_image(&bounce::gpu::ImageDesc {
            name: "test ao",
            width: 4,
            height: 4,
            format: vk::Format::R32_SFLOAT,
            usage: vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED,
        })
        .unwrap();
    let sampler = o.keep(ctx.create_sampler(false, false, false).unwrap());
    // The blur's inputs without its output (nor the upsample's noise and kernel):
    // refused, the first missing binding named, nothing written.
    let partial = [
        (shared::BINDING_BLUR_IN, Bind::SampledGeneral(&img, sampler)),
        (shared::BINDING_BLUR_DEPTH, Bind::Sampled(&img, sampler)),
        (shared::BINDING_BLUR_NORMAL, Bind::Sampled(&img, sampler)),
    ];
    let e = ctx
        .write_set("ssao_blur", layout, set, &partial)
        .unwrap_err();
    let want = format!(
        "shader interface mismatch: ssao_blur: binding {} (STORAGE_IMAGE) is not written",
        shared::BINDING_BLUR_OUT
    );
    assert_eq!(e.to_string(), want);
    // The output as a sampled image: the wrong kind.
    let mut wrong = partial.to_vec();
    wrong.push((shared::BINDING_BLUR_OUT, Bind::Sampled(&img, sampler)));
    let e = ctx.write_set("ssao_blur", layout, set, &wrong).unwrap_err();
    assert!(e
        .to_string()
        .contains("is STORAGE_IMAGE but is written as COMBINED_IMAGE_SAMPLER"));
    // Pipeline layouts: the blur's set layout serves the blur, not SSAO (whose set 1 has
    // the kernel's uniform buffer) nor a push-constant range shorter than its block.
    let e = ctx
        .create_pipeline_layout(&[&shaders::SSAO_COMP], &[frame, layout], 20)
        .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("shader interface mismatch: ssao.comp: set 1 binding"),
        "{e}"
    );
    let e = ctx
        .create_pipeline_layout(&blur, &[frame, layout], 8)
        .unwrap_err();
    assert!(e
        .to_string()
        .contains("ssao_blur.comp: its push-constant block is 40 bytes"));
    // Sets the declarations refuse, each with its reason named: a frame resource bound but
    // not declared by the pass (it would get no barrier), declared as another kind of
    // access (its barriers would be for other stages), or written through a read-only
    // binding.
    use bounce::passes::{direct_light, ssao, PassSet, Res};
    let refused = |w: PassSet, want: &str| {
        let e = w.commit(&ctx, layout, set).unwrap_err().to_string();
        assert!(e.contains(want), "{e}\nwanted: {want}");
    };
    let (blur_decl, direct_decl) = ([&ssao::BLUR_DECL], [&direct_light::DECL]);
    let blur_in = Bind::SampledGeneral(&img, sampler);
    refused(
        PassSet::new(&blur_decl).read(shared::BINDING_BLUR_IN, Res::Albedo, blur_in),
        &format!(
            "shader interface mismatch: ssao_blur: binding {} reads `albedo`, which its \
             declaration does not read (it would get no barrier)",
            shared::BINDING_BLUR_IN
        ),
    );
    let out = Bind::Storage(&img);
    refused(
        PassSet::new(&blur_decl).write(shared::BINDING_BLUR_OUT, Res::AoRaw, out),
        "writes `ao_raw`, which its declaration does not write",
    );
    let input = Bind::Input(&img);
    refused(
        PassSet::new(&blur_decl).read(shared::BINDING_BLUR_DEPTH, Res::Depth, input),
        "reads `depth` through a INPUT_ATTACHMENT binding, but its declaration uses it as \
         [ComputeRead]",
    );
    let sampled = Bind::Sampled(&img, sampler);
    refused(
        PassSet::new(&direct_decl).read(shared::BINDING_IN_NORMAL, Res::Normal, sampled),
        "but its declaration uses it as [InputAttachment]",
    );
    refused(
        PassSet::new(&blur_decl).write(shared::BINDING_BLUR_OUT, Res::Ao, sampled),
        "writes `ao` through a read-only COMBINED_IMAGE_SAMPLER",
    );
    // And the right ones work.
    let kernel = ctx
        .create_buffer_with_data(
            "test kernel",
            &[0u8; 16 * shared::MAX_SSAO_SAMPLES as usize],
            vk::BufferUsageFlags::UNIFORM_BUFFER,
        )
        .unwrap();
    let mut full = partial.to_vec();
    full.push((shared::BINDING_BLUR_OUT, Bind::Storage(&img)));
    full.push((shared::BINDING_BLUR_NOISE, Bind::Sampled(&img, sampler)));
    full.push((shared::BINDING_BLUR_KERNEL, Bind::Uniform(&kernel)));
    ctx.write_set("ssao_blur", layout, set, &full).unwrap();
    PassSet::new(&[&ssao::BLUR_DECL])
        .read(
            shared::BINDING_BLUR_IN,
            Res::AoRaw,
            Bind::SampledGeneral(&img, sampler),
        )
        .read(
            shared::BINDING_BLUR_DEPTH,
            Res::Depth,
            Bind::Sampled(&img, sampler),
        )
        .read(
            shared::BINDING_BLUR_NORMAL,
            Res::Normal,
            Bind::Sampled(&img, sampler),
        )
        .write(shared::BINDING_BLUR_OUT, Res::Ao, Bind::Storage(&img))
        .private(shared::BINDING_BLUR_NOISE, Bind::Sampled(&img, sampler))
        .private(shared::BINDING_BLUR_KERNEL, Bind::Uniform(&kernel))
        .commit(&ctx, layout, set)
        .unwrap();
    let pl = ctx.create_pipeline_layout(&blur, &[frame, layout], 40);
    drop(pl.unwrap());
    drop((o, img, kernel));
}

#[test]
fn compute_pipelines_are_compiled_once_per_shader_and_layout() {
    // The second renderer on a context (a resize in the window, the next row of a bench
    // sweep) takes every compute pipeline from the memo; settings that add a pass add
    // only that pass's pipelines. The images are unchanged (tests/golden.rs).
    use bounce::renderer::{Renderer, Settings};
    use bounce::scene::Scene;
    let ctx = gpu();
    let scene = Scene::default_scene();
    let s = Settings {
        width: 32,
        height: 32,
        shadow_map_size: 64,
        ..Settings::default()
    };
    let first = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    let n = ctx.memoized_pipelines();
    assert!(n >= 8, "{n} compute pipelines memoized");
    let made = ctx.small_objects_made();
    let second = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    assert_eq!(
        ctx.memoized_pipelines(),
        n,
        "the second renderer compiled again"
    );
    let per_renderer = ctx.small_objects_made() - made;
    drop((first, second));
    let mut flux = s.clone();
    flux.indirect.flux_samples = 16;
    let third = Renderer::new(&ctx, &scene, flux).unwrap();
    assert_eq!(
        ctx.memoized_pipelines(),
        n + 2,
        "flux sampling adds its pyramid and draw pipelines only"
    );
    drop(third);
    assert!(per_renderer > 0);
}
