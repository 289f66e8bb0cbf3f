//! The energy the engine's microphones hear against what each mode loses to the air: the
//! compact sources' radiated power per unit modal velocity beside the radiation damping's
//! `ω ζ_rad` (the BEM's load), for every mode of the body in air that radiates:
//! `cargo run --release --example air_energy`. A struck body's acoustic energy flux
//! balances its loss of mechanical energy mode by mode only where the two agree.

use erhu::acoustics::air::Air;
use erhu::modal::asset::ModalAsset;

fn main() {
    let asset = ModalAsset::embedded();
    let air = asset.air().expect("the embedded asset has the air");
    let medium = Air {
        density: air.density,
        sound_speed: air.sound_speed,
    };
    let [lo, hi] = air.band_hz;
    let mut within = 0;
    let mut total = 0;
    println!("mode  Hz       part         lost (W)    compact (W)  compact/lost");
    for k in 0..air.body.omega.len() {
        let w = air.body.omega[k];
        let f = w / std::f64::consts::TAU;
        let lost = w * air.radiation_damping[k];
        if !(lo..=hi).contains(&f) || lost < 1e-3 * w * 1e-3 {
            continue;
        }
        let compact = air.sources.power(k, w, medium);
        let ratio = compact / lost;
        total += 1;
        if (ratio - 1.0).abs() < 0.05 {
            within += 1;
        }
        println!(
            "{k:4}  {f:7.1}  {:<11}  {lost:.3e}   {compact:.3e}    {ratio:.3}",
            air.body.dominant[k]
        );
    }
    println!("{within} of {total} radiating modes within 5%");
}
