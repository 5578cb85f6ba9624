//! Measuring the renderer: image comparison (`compare`), the references it is measured
//! against (`reference`: ray-traced AO, the exact RSM model, the path-traced ground
//! truth; `mitsuba`: the scene exported for Mitsuba 3), and `bounce bench`'s sweeps,
//! reports and plots (`bench`); error in motion: flicker, lag and the truth's noise
//! removed (`motion`); one view's errors against its own truth, for the window's
//! "measure this view" (`measure_view`).

pub mod bench;
pub mod compare;
pub mod measure_view;
pub mod mitsuba;
pub mod motion;
pub mod reference;
