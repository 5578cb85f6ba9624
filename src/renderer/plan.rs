//! The frame plan's policy: which passes these settings run, skip or prune, and what the
//! composite's view reads.

use super::*;

/// The resources the composite shows for the view (what the frame plan keeps alive).
pub fn view_reads(s: &Settings) -> Vec<Res> {
    match s.view {
        View::Final => {
            let mut v = vec![Res::Direct, Res::Albedo];
            if s.ao_used() {
                v.push(Res::Ao);
            }
            if s.indirect.enabled {
                v.push(Res::Indirect);
            }
            v
        }
        View::Direct => vec![Res::Direct],
        View::Ao => vec![Res::Ao],
        View::AoRaw => vec![Res::AoRaw],
        View::Normal => vec![Res::Normal],
        View::Depth | View::Position => vec![Res::Position],
        View::Albedo => vec![Res::Albedo],
        View::RsmFlux => vec![Res::RsmFlux],
        View::RsmNormal => vec![Res::RsmNormal],
        View::RsmPosition => vec![Res::RsmPosition],
        View::IndirectLowres => vec![Res::IndirectLowres],
        View::Indirect | View::FallbackMask => vec![Res::Indirect],
    }
}

/// Every pass a frame can have, in recording order, with what these settings make of it:
/// run, or skipped with the reason (AO off, indirect off, shadows and indirect off, a view
/// that does not show the pass's outputs). Skipped passes are never recorded; those
/// skipped by the settings are not allocated either. The renderer adds, per frame, the
/// light's cache and empty-frustum decisions (`Renderer::last_plan`).
pub fn frame_plan(s: &Settings) -> Vec<PlannedPass> {
    planned(s, true)
}

/// The passes these settings run whatever the view shows (the frame plan without the
/// view's pruning): what the renderer allocates (`Targets`), since the view may change
/// between frames.
pub fn allocation_plan(s: &Settings) -> Vec<PlannedPass> {
    planned(s, false)
}

fn planned(s: &Settings, prune_view: bool) -> Vec<PlannedPass> {
    let pass = |decl, off: Option<&'static str>| PlannedPass {
        decl,
        status: match off.filter(|_| s.prune) {
            Some(why) => PassStatus::Skipped(why),
            None => PassStatus::Run,
        },
    };
    let ind = s.indirect.enabled || !s.prune;
    let mut v = vec![pass(
        if ind {
            passes::rsm::DECL
        } else {
            passes::rsm::SHADOW_ONLY_DECL
        },
        (!s.shadows && !ind).then_some("shadows and indirect light are off"),
    )];
    v.push(pass(passes::gbuffer::DECL, None));
    v.push(pass(passes::direct_light::DECL, None));
    let ao_off = if !s.ssao.enabled {
        Some("SSAO is off")
    } else if s.ao_unused() {
        Some("AO darkens only the ambient term (--ao-on ambient), which is 0")
    } else {
        None
    };
    let ind_off = (!s.indirect.enabled).then_some("indirect light is off");
    v.push(pass(passes::ssao::DECL, ao_off));
    v.push(pass(passes::ssao::BLUR_DECL, ao_off));
    if s.flux_pyramid_runs() {
        v.push(pass(passes::flux_sampling::DECL, ind_off));
    }
    let i = &s.indirect;
    if i.interpolation {
        v.push(pass(passes::indirect::lowres_gather_decl(i), ind_off));
        // The temporal gradient gathers last frame's samples again as soon as this
        // frame's are gathered: the history fill reads it.
        if i.gradient_runs() {
            let decl = if i.denoise {
                passes::gradient::RAW_DECL
            } else {
                passes::gradient::DECL
            };
            v.push(pass(decl, ind_off));
        }
        if i.denoise {
            v.push(pass(passes::indirect::DENOISE_DECL, ind_off));
        }
        let interpolate = match (i.history_fill_runs(), i.gradient_runs()) {
            (false, _) => passes::indirect::INTERPOLATE_DECL,
            (true, false) => passes::indirect::INTERPOLATE_HISTORY_DECL,
            (true, true) => passes::indirect::INTERPOLATE_HISTORY_GRADIENT_DECL,
        };
        v.push(pass(interpolate, ind_off));
        v.push(pass(passes::indirect::FALLBACK_DECL, ind_off));
    } else {
        v.push(pass(passes::indirect::FULL_GATHER_DECL, ind_off));
    }
    if i.accumulate > 0 {
        let decl = if i.gradient_runs() {
            passes::temporal::GRADIENT_DECL
        } else {
            passes::temporal::DECL
        };
        v.push(pass(decl, ind_off));
    }
    if s.prune && prune_view {
        prune(&mut v, &view_reads(s), "the view does not show its outputs");
    }
    v.push(pass(passes::composite::DECL, None));
    v
}
