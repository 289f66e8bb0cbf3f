//! Random automation never makes the engine's output non-finite or unbounded.
//!
//! The bound: the friction force is at most μ_s f_B ≤ 10 · 5 N here, and a string driven by
//! 50 N moves at most a few tens of m/s at its bow point; 100 m/s flags a blow-up, not
//! physics.

use erhu::engine::bow::BowInput;
use erhu::engine::coupled::{Coupled, CoupledSettings};
use erhu::engine::friction::FrictionLaw;
use erhu::engine::kishi::{IdealString, IdealStringSpec};
use erhu::modal::asset::ModalAsset;
use erhu::modal::report::DampingPreset;
use erhu::model::StringId;
use proptest::prelude::*;
use std::sync::OnceLock;

fn asset() -> &'static ModalAsset {
    static A: OnceLock<ModalAsset> = OnceLock::new();
    A.get_or_init(ModalAsset::embedded)
}

fn automation() -> impl Strategy<Value = Vec<(f64, f64, f64)>> {
    prop::collection::vec((-2.0f64..2.0, 0.0f64..5.0, -3.2f64..3.2), 1..12)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn coupled_model_stays_finite_and_bounded(
        moves in automation(),
        mu_s in 0.1f64..10.0,
        mu_d_frac in 0.0f64..0.99,
        v0 in 1e-5f64..1.0,
        stop in 0.3f64..1.0,
        paper in any::<bool>(),
        inner in any::<bool>(),
    ) {
        let a = asset();
        let bowed = if inner { StringId::Inner } else { StringId::Outer };
        let mut lengths = [a.strings[0].length, a.strings[1].length];
        lengths[bowed.index()] *= stop;
        let settings = CoupledSettings {
            bowed,
            bow_position: 0.03,
            lengths,
            damping: if paper { DampingPreset::Paper } else { DampingPreset::Default },
            sample_rate: 44_100.0,
        };
        let law = FrictionLaw { mu_s, mu_d: mu_s * mu_d_frac, v0 };
        let mut m = Coupled::new(a, &settings, law);
        for (speed, force, angle) in moves {
            for _ in 0..400 {
                let o = m.step(BowInput { speed, force, angle });
                for x in o.velocity.iter().chain(&o.bridge_force).chain(&[o.receiver_velocity, o.friction]) {
                    prop_assert!(x.is_finite());
                }
                prop_assert!(o.velocity.iter().all(|v| v.abs() < 100.0), "{o:?}");
            }
        }
    }

    #[test]
    fn ideal_string_stays_finite_and_bounded(moves in automation(), beta in 0.01f64..0.99) {
        let spec = IdealStringSpec { length: 0.387, tension: 51.5, linear_density: 4.44e-4, bow_position: beta * 0.387 };
        let mut s = IdealString::new(spec, 96_000.0, |_| 2e-4, FrictionLaw::default());
        for (speed, force, angle) in moves {
            for _ in 0..800 {
                let o = s.step(BowInput { speed, force, angle });
                prop_assert!(o.velocity.iter().all(|v| v.is_finite() && v.abs() < 100.0));
            }
        }
    }
}
