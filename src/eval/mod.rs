//! Measuring the renderer: image comparison (`compare`), the references it is measured
//! against (`reference`: ray-traced AO, the exact RSM model, the path-traced ground
//! truth; `mitsuba`: the scene exported for Mitsuba 3), and `bounce bench`'s sweeps,
//! reports and plots (`bench`); error in motion: flicker, lag and the truth's noise
//! removed (`motion`).

pub mod bench;
pub mod compare;
pub mod mitsuba;
pub mod motion;
pub mod reference;
