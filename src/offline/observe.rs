//! Read-only views of the coupled model for figures and analysis: a render driver that hands
//! the model itself to an observer after every sample (the probe row alone cannot show the
//! whole string), the string's deflected shape along its length from the segments' modal
//! state, and lifting the bow part-way (for measuring a free decay). Offline: allocates.

use super::render::{ProbeRow, RenderError, RenderSettings, render_with};
use crate::engine::coupled::Coupled;
use crate::engine::segment::{Axis, Segment};
use crate::engine::voice::Model;
use crate::modal::asset::ValidAsset;
use crate::model::StringId;

/// Why an observed render cannot start.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ObserveError {
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error("observed renders run the coupled model only")]
    NotCoupled,
}

/// Deflection of `string` along y_S and z_S (m) at `x` metres from the bridge, the string's
/// ends moving with the body. `x` is clamped to the sounding length.
pub fn string_deflection(model: &Coupled, string: StringId, x: f64) -> [f64; 2] {
    Axis::TRANSVERSE.map(|axis| {
        let seg = model.segment(string, axis);
        let x = x.clamp(0.0, seg.spec.length);
        Segment::dot(&seg.point_shape(x), &seg.x)
    })
}

/// Renders as [`render`](super::render::render) does for the coupled model, calling
/// `observe` with each sample's probe row and the model after that sample. From `lift_at`
/// seconds on (if given) the bow is lifted (force zero), so the string rings freely.
pub fn render_observed(
    asset: &ValidAsset,
    s: &RenderSettings,
    lift_at: Option<f64>,
    mut observe: impl FnMut(&ProbeRow, &Coupled),
) -> Result<(), ObserveError> {
    if s.model != Model::Coupled {
        return Err(ObserveError::NotCoupled);
    }
    render_with(asset, s, lift_at, |row, model| {
        if let Some(model) = model {
            observe(row, model);
        }
    })?;
    Ok(())
}
