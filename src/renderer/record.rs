//! Recording a frame: the plan of this frame (which passes run, are skipped or cached,
//! from the settings, the view and what the light pass left), then each pass between its
//! timestamps with the barriers the plan derives (the dispatch on `PassId`).

use super::*;

impl Renderer {
    /// Everything the shadow map and RSM depend on besides the (fixed) settings and
    /// materials: the light's uniforms and the geometry version.
    pub(super) fn light_key(&self) -> Vec<u8> {
        let u = &self.uniforms;
        let mut k = Vec::with_capacity(640);
        k.extend_from_slice(bytemuck::bytes_of(&u.light_view_proj));
        for v in [&u.light_pos, &u.light_dir, &u.light_radiance, &u.spot_cos] {
            k.extend_from_slice(bytemuck::cast_slice(v));
        }
        // The lights' kinds, layers and faces, and the map's size.
        k.extend_from_slice(bytemuck::cast_slice(&u.light_info));
        for v in [u.light_layers.x, u.light_layers.y, u.counts.x] {
            k.extend_from_slice(&v.to_le_bytes());
        }
        k.extend_from_slice(bytemuck::cast_slice(&u.face_view_proj));
        k.extend_from_slice(&self.geometry_version.to_le_bytes());
        k
    }

    /// This frame's plan (settings plus the light's cache and empty-frustum decisions)
    /// and the per-view draw lists (camera; each light layer).
    pub(super) fn plan_frame(
        &mut self,
        key: &[u8],
    ) -> (Vec<PlannedPass>, Vec<bool>, Vec<Vec<bool>>) {
        let mut plan = frame_plan(&self.settings);
        let draws = &self.scene.draws;
        let cull_on = self.settings.cull;
        let (camera, cam_stats) = cull(draws, &self.uniforms.view_proj, cull_on, "camera");
        let mut culling = vec![cam_stats];
        let mut light = Vec::new();
        if plan[0].status == PassStatus::Run {
            if self.settings.cache_light && self.light_content.as_deref() == Some(key) {
                plan[0].status = PassStatus::Cached("light, geometry and RSM settings unchanged");
            } else {
                let layers = self.shadow.layers() as usize;
                let rendered = self.uniforms.layers_rendered();
                let lights = self.uniforms.light_layers.y as usize;
                let mut drawn = 0;
                for face in 0..layers {
                    let on = rendered & (1 << face) != 0;
                    // One light: "light", "light face F"; several: "light K", "light K
                    // face F". A layer not rendered: a wide spot's face outside the cone,
                    // or a light without flux.
                    let (k, f) = self.uniforms.layer_light_face(face);
                    let label = if lights > 1 {
                        format!("light {k}")
                    } else {
                        "light".to_string()
                    };
                    let of_light = self.uniforms.light_info[k].z;
                    let dark = self.uniforms.light_info[k].w == 0 && lights > 1;
                    let mut name = if of_light == 1 {
                        label
                    } else {
                        format!("{label} face {f}")
                    };
                    if dark {
                        name += " (no flux: skipped)";
                    } else if !on {
                        name += " (outside the cone)";
                    }
                    let vp = &self.uniforms.face_view_proj[face];
                    let (mut vis, mut st) = cull(draws, vp, cull_on, &name);
                    if !on {
                        // A wide spot's face outside the cone: nothing drawn (Rsm::record
                        // does not render it).
                        vis.iter_mut().for_each(|v| *v = false);
                        st.culled_triangles += st.drawn_triangles;
                        st.drawn_triangles = 0;
                    }
                    drawn += st.drawn_triangles;
                    culling.push(st);
                    light.push(vis);
                }
                if !self.has_light {
                    plan[0].status = PassStatus::Skipped(NO_LIGHT);
                } else if drawn == 0 {
                    plan[0].status = PassStatus::Skipped(EMPTY_LIGHT);
                }
            }
        }
        // --flux-samples: the drawn texels depend only on the RSM (and, with --accumulate, on
        // the frame index): a cached RSM keeps the last draw.
        let rsm_cached = matches!(plan[0].status, PassStatus::Cached(_));
        if rsm_cached && self.flux_drawn && self.settings.indirect.accumulate == 0 {
            for p in plan.iter_mut() {
                if p.decl.id == PassId::FluxSampling && p.status == PassStatus::Run {
                    p.status = PassStatus::Cached("the RSM is cached, so its flux draw is too");
                }
            }
        }
        self.last_culling = culling;
        (plan, camera, light)
    }

    /// Record one whole frame into `cmd` (for callers that submit themselves, such as the
    /// window, which adds a blit of `display_image()` to the swapchain). After the frame,
    /// `display_image()` is in TRANSFER_SRC_OPTIMAL layout; read the timings with
    /// `timings()` once the submission completed.
    ///
    /// `slot` (mod `FRAMES_IN_FLIGHT`) picks the uniform buffer and timestamp queries:
    /// the frame last recorded into that slot must have completed (the window passes its
    /// swapchain frame's slot, whose fence the acquire waited on); the other slot's frame
    /// may still run.
    pub fn record(&mut self, cmd: &Cmd, readback: bool, slot: usize) {
        self.record_with(cmd, readback, slot, None)
    }

    /// `record`, with the window's overlay drawn over the display image after the
    /// composite (the `ui` pass, timed like the others).
    pub fn record_with(
        &mut self,
        cmd: &Cmd,
        readback: bool,
        slot: usize,
        overlay: Option<&mut dyn Overlay>,
    ) {
        self.slot = slot % FRAMES_IN_FLIGHT;
        let key = self.light_key();
        let (plan, camera, light) = self.plan_frame(&key);
        let runs = |id: PassId| {
            plan.iter()
                .any(|p| p.decl.id == id && p.status == PassStatus::Run)
        };
        // --accumulate: this frame's index (the pattern's rotation) and the camera the
        // history was seen from; the first frame has no history.
        let temporal_runs = self.screen.temporal.is_some() && runs(PassId::IndirectTemporal);
        if temporal_runs {
            let u = &mut self.uniforms;
            let prev = self.prev_camera.unwrap_or(PrevCamera::of(u));
            u.prev_view_proj = prev.view_proj;
            u.prev_inv_view_proj = prev.inv_view_proj;
            u.prev_camera_pos = prev.pos;
            u.temporal.x = self.temporal_frame as u32;
            u.temporal.z = self.prev_camera.is_some() as u32;
            // The gradient re-gathers only when the light differs from last frame's.
            u.history.y = (self.prev_light_key.as_deref() != Some(&key[..])) as u32;
        }
        self.prev_light_key = Some(key.clone());
        let slot = &mut self.slots[self.slot];
        if let Err(e) = slot.ubo.write(0, bytemuck::bytes_of(&self.uniforms)) {
            self.serialize_error.get_or_insert(e);
        }
        let temporal_frame = self.temporal_frame;
        let direct_runs = runs(PassId::DirectLight);
        let Renderer {
            scene,
            slots,
            slot,
            shadow,
            screen,
            check,
            sync,
            light_content,
            targets_written,
            uniforms,
            serialize_error,
            settings,
            flux_drawn,
            ..
        } = self;
        let FrameSlot {
            set: frame_set,
            timer,
            ..
        } = &mut slots[*slot];
        let frame_set = *frame_set;
        // --serialize-passes: submit and wait after each timed pass (outside render passes).
        let serialize = settings.serialize_passes;
        let split = |timer: &mut GpuTimer, err: &mut Option<crate::gpu::VkError>| {
            if !serialize || err.is_some() {
                return;
            }
            match cmd.serialize_point() {
                Ok(Some(ms)) => timer.end_segment(ms),
                Ok(None) => {}
                Err(e) => *err = Some(e),
            }
        };
        // The barrier a pass (or a render pass's subpasses) needs, from the declarations.
        let barrier = |decls: &[&PassDecl], sync: &mut SyncState| {
            if let Some(b) = sync.before_all(decls) {
                b.record(cmd);
            }
        };
        timer.reset(cmd);
        for p in &plan {
            let decl = &p.decl;
            let name = decl.name;
            let run = p.status == PassStatus::Run;
            match decl.id {
                PassId::Light => {
                    if run {
                        barrier(&[decl], sync);
                        timer.begin(cmd, name);
                        let faces = uniforms.layers_rendered();
                        shadow.record(cmd, scene, frame_set, &light, faces);
                        timer.end(cmd);
                        split(timer, serialize_error);
                        *light_content = Some(key.clone());
                    } else if let PassStatus::Skipped(why) = p.status {
                        // Not recorded, but its targets are sampled: they must hold "no
                        // occluder, no flux" (an empty light) or at least be defined.
                        let empty_light = why == NO_LIGHT || why == EMPTY_LIGHT;
                        let clear = if empty_light {
                            light_content.as_deref() != Some(&[])
                        } else {
                            light_content.is_none()
                        };
                        if clear {
                            barrier(&[decl], sync);
                            let none =
                                vec![vec![false; scene.draws.len()]; shadow.layers() as usize];
                            shadow.record(cmd, scene, frame_set, &none, u64::MAX);
                            *light_content = Some(Vec::new());
                        }
                    }
                }
                PassId::Gbuffer => {
                    // Subpass 0 of the deferred render pass; direct_light is subpass 1.
                    if !run && *targets_written {
                        continue;
                    }
                    let mut decls = vec![decl];
                    if direct_runs {
                        decls.push(&passes::direct_light::DECL);
                    }
                    barrier(&decls, sync);
                    if run {
                        timer.begin(cmd, name);
                    }
                    screen.deferred.begin(cmd);
                    if run {
                        screen.gbuffer.record(cmd, scene, frame_set, &camera);
                        timer.end(cmd);
                    }
                    cmd.next_subpass();
                    if direct_runs {
                        timer.begin(cmd, passes::direct_light::DECL.name);
                        screen.direct.record(cmd, frame_set);
                    }
                    cmd.end_render_pass();
                    if direct_runs {
                        timer.end(cmd);
                    }
                    split(timer, serialize_error);
                    *targets_written = true;
                }
                PassId::Composite => {
                    barrier(&[decl], sync);
                    timer.begin(cmd, name);
                    screen.composite.record(cmd, frame_set);
                    timer.end(cmd);
                    split(timer, serialize_error);
                }
                _ if !run => {}
                PassId::DirectLight => {} // recorded with the G-buffer
                PassId::Ssao | PassId::SsaoBlur => {
                    let Some(ssao) = screen.ssao.as_ref() else {
                        continue;
                    };
                    barrier(&[decl], sync);
                    timer.begin(cmd, name);
                    if decl.id == PassId::Ssao {
                        ssao.record(cmd, frame_set);
                    } else {
                        ssao.record_blur(cmd, frame_set);
                    }
                    timer.end(cmd);
                    split(timer, serialize_error);
                }
                PassId::Ui | PassId::CheckFinite | PassId::Readback => {} // after the loop
                PassId::IndirectExact => {} // never in a frame (exact_indirect)
                id @ (PassId::IndirectGather
                | PassId::IndirectDenoise
                | PassId::IndirectInterpolate
                | PassId::IndirectFallback
                | PassId::IndirectGradient
                | PassId::IndirectTemporal
                | PassId::FluxSampling) => {
                    let Some(ind) = screen.indirect.as_ref() else {
                        continue;
                    };
                    barrier(&[decl], sync);
                    timer.begin(cmd, name);
                    match id {
                        PassId::IndirectGather if !ind.interpolates() => {
                            ind.record_full_gather(cmd, frame_set)
                        }
                        PassId::IndirectGather => ind.record_gather(cmd, frame_set),
                        PassId::IndirectDenoise => ind.record_denoise(cmd, frame_set),
                        PassId::IndirectInterpolate => {
                            let fill = screen.temporal.as_ref();
                            let fill = fill.and_then(|t| t.fill_binding(temporal_frame));
                            ind.record_interpolate(cmd, frame_set, fill)
                        }
                        PassId::IndirectFallback => ind.record_fallback(cmd, frame_set),
                        PassId::IndirectGradient => {
                            if let Some(g) = screen.gradient.as_ref() {
                                g.record(cmd, frame_set);
                            }
                        }
                        PassId::IndirectTemporal => {
                            if let Some(t) = screen.temporal.as_ref() {
                                t.record(cmd, frame_set, temporal_frame);
                            }
                        }
                        PassId::FluxSampling => {
                            if let Some(f) = screen.flux.as_ref() {
                                f.record(cmd, frame_set);
                                *flux_drawn = true;
                            }
                        }
                        _ => {} // the other passes have their arms above
                    }
                    timer.end(cmd);
                    split(timer, serialize_error);
                }
            }
        }
        if let (Some(o), Some(ldr)) = (overlay, screen.targets.image(Res::FinalLdr)) {
            barrier(&[&passes::UI_DECL], sync);
            timer.begin(cmd, passes::UI_DECL.name);
            if let Err(e) = o.record(cmd, ldr) {
                serialize_error.get_or_insert(e);
            }
            timer.end(cmd);
            split(timer, serialize_error);
        }
        if let Some(check) = check.as_ref() {
            barrier(&[&passes::check_finite::DECL], sync);
            check.record(cmd);
        }
        if readback {
            barrier(&[&READBACK_DECL], sync);
            // Allocated whenever the renderer exists (the composite writes the images;
            // the readbacks are always in the buffer table).
            if let (Ok((hdr, ldr)), Some(h), Some(l)) = (
                screen.readbacks(),
                screen.targets.image(Res::FinalHdr),
                screen.targets.image(Res::FinalLdr),
            ) {
                let mut chain = Chain::new(cmd);
                chain.touch(&[(hdr, Access::TransferWrite), (ldr, Access::TransferWrite)]);
                cmd.copy_image_to_buffer(h, hdr);
                cmd.copy_image_to_buffer(l, ldr);
                chain.touch(&[(hdr, Access::HostRead), (ldr, Access::HostRead)]);
            }
        }
        self.last_plan = plan;
        if temporal_runs {
            self.prev_camera = Some(PrevCamera::of(&self.uniforms));
            self.temporal_frame += 1;
        }
    }
}
