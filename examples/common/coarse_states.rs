//! The coarse body in air with the air as states of its own, as the examples that study
//! them build it: the body's modes to twice the band's top, a 42-point sweep from the band's
//! foot to 1.15 times its top (so that the top third-octave band lies inside the operator),
//! the air's resonances on the sweep's operator, the load fitted with them.

use erhu::acoustics::Air;
use erhu::acoustics::resonance::Resonance;
use erhu::modal::air::{AirGrid, AirSweep, BodyInAir, SweepCache};
use erhu::modal::air_states::{AirStates, air_resonances, air_states, poles_of};
use erhu::modal::foster::AirPole;
use erhu::modal::preset::DampingPreset;
use erhu::model::{ErhuModel, MeshSize};

/// The band studied (Hz).
pub const BAND_HZ: [f64; 2] = [80.0, 5000.0];

pub struct CoarseStates {
    pub air: Air,
    pub body: BodyInAir,
    /// The sweep's factorisations and operator, for solves at any frequency in the band.
    pub cache: SweepCache,
    pub resonances: Vec<Resonance>,
    pub poles: Vec<AirPole>,
    pub states: AirStates,
    pub sweep: AirSweep,
}

pub fn coarse_states() -> CoarseStates {
    let [lo, hi] = BAND_HZ;
    let air = Air::default();
    let body = BodyInAir::new(
        &ErhuModel::paper(MeshSize::Coarse),
        2.0 * hi,
        DampingPreset::Default,
        air,
        AirGrid::Structural,
    )
    .expect("the body in air");
    let mut cache = SweepCache::default();
    let sweep = AirSweep::new_unless(
        &body,
        lo,
        1.15 * hi,
        42,
        &mut |_, _| {},
        &|| false,
        &mut cache,
    )
    .expect("the sweep");
    let operator = cache.band_operator().expect("the sweep's operator");
    let resonances = air_resonances(operator, air.wavenumber(lo)).expect("the resonances");
    let poles = poles_of(&resonances, air.sound_speed);
    let states = air_states(&body, &sweep, &resonances).expect("the air states");
    CoarseStates {
        air,
        body,
        cache,
        resonances,
        poles,
        states,
        sweep,
    }
}
