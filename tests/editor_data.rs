//! What the editor draws, tested without a window: Schelleng's limits against their closed
//! forms, the live regime against the offline classification of the same bowed renders, the
//! monitor's round trip, and the player's view of a bowed note.

use erhu::engine::friction::{
    FrictionLaw, SchellengLimits, schelleng_max_force, schelleng_min_force, termination_resistance,
};
use erhu::engine::instrument::Instrument;
use erhu::engine::monitor::{BowView, Monitor, SCOPE_LEN};
use erhu::engine::performer::{Controls, Event, PLAYED_BODY_MAX_HZ, Player, equal_tempered_hz};
use erhu::engine::regime::{Regime, RegimeMeter};
use erhu::engine::voice::Model;
use erhu::figures::measure::{self, classify};
use erhu::modal::asset::{Medium, ModalAsset};
use erhu::model::StringId;
use erhu::offline::render::{ProbeRow, RenderSettings, render};

const FS: f64 = 48_000.0;

/// The limits are the closed forms, and `R` inverts a decay: `F_max = 2 Z v_B/(Δμ β)`,
/// `F_min = Z² v_B/(2 R Δμ β²)`; they meet where `β = Z/(4 R)`.
#[test]
fn schelleng_limits_are_the_closed_forms() {
    let (z, v, dmu, r) = (0.1512, 0.4, 0.5, 159.0);
    let limits = SchellengLimits {
        impedance: z,
        bow_speed: v,
        dmu,
        resistance: r,
    };
    for beta in [0.01, 0.05, 0.146, 0.3] {
        let max = 2.0 * z * v / (dmu * beta);
        let min = z * z * v / (2.0 * r * dmu * beta * beta);
        assert!((limits.max_force(beta) / max - 1.0).abs() < 1e-12);
        assert!((limits.min_force(beta) / min - 1.0).abs() < 1e-12);
        assert_eq!(limits.max_force(beta), schelleng_max_force(z, v, dmu, beta));
        assert_eq!(
            limits.min_force(beta),
            schelleng_min_force(z, v, dmu, beta, r)
        );
    }
    let meet = z / (4.0 * r);
    assert!((limits.max_force(meet) / limits.min_force(meet) - 1.0).abs() < 1e-12);
    // R = 2 Z f0/σ, the figure's own measurement: σ = 0.829/s at 435.81 Hz is 159.0 kg/s.
    assert!((termination_resistance(z, 435.81, 0.829) - 159.0).abs() < 0.1);
}

/// The regime the live meter hears from the contact's slips is the offline classification's
/// (autocorrelation, slip episodes and slip share over the probe) on the same renders:
/// points of the figure's grid on the coupled outer string, one steady window of each (the
/// render's last 0.2 s), covering all three bowed regimes.
#[test]
fn the_live_regime_is_the_offline_classification() {
    let asset = ModalAsset::embedded();
    let length = asset.strings[StringId::Outer.index()].length;
    let law = FrictionLaw::default();
    let mut seen = Vec::new();
    for (beta, force) in [
        (0.146, 1.46),
        (0.146, 12.0),
        (0.03, 0.05),
        (0.08, 0.3),
        (0.2, 6.0),
    ] {
        let s = RenderSettings {
            bow_position: Some(beta * length),
            bow_force: force,
            duration: 0.6,
            ..RenderSettings::paper(Model::Coupled)
        };
        let mut rows: Vec<ProbeRow> = Vec::new();
        render(&asset, &s, |r| rows.push(*r)).unwrap();
        let tail = &rows[rows.len() - (0.2 * FS) as usize..];
        let f0 = 435.81;
        let offline = classify(tail, s.bow_speed, law.v0, f0, FS).regime;
        let slipping = measure::slipping(tail, s.bow_speed, law.v0);
        let mut meter = RegimeMeter::new(FS);
        for &slip in &slipping {
            meter.listen(true, slip, f0);
        }
        let live = meter.regime();
        let expected = match offline {
            measure::Regime::Helmholtz => Regime::Helmholtz,
            measure::Regime::MultipleSlip => Regime::MultipleSlip,
            measure::Regime::Raucous => Regime::Raucous,
        };
        eprintln!("β {beta}, {force} N: offline {offline:?}, live {live:?}");
        assert_eq!(live, expected, "β {beta}, {force} N");
        seen.push(live);
    }
    for r in [Regime::Helmholtz, Regime::MultipleSlip, Regime::Raucous] {
        assert!(seen.contains(&r), "no point in {r:?}: {seen:?}");
    }
}

/// What the audio thread publishes is what the editor reads (to f32), and the scope gives
/// its samples oldest first.
#[test]
fn the_monitor_round_trips() {
    let monitor = Monitor::new();
    let v = BowView {
        string: Some(StringId::Inner),
        wanted_hz: 293.66,
        heard_hz: 293.5,
        length: 0.2,
        open_length: 0.33,
        bow_position: 0.03,
        bow_force: 0.4,
        bow_speed: -0.3,
        impedance: 0.15,
        dmu: 0.5,
        resistance: 150.0,
        regime: Regime::Raucous,
        level: 0.25,
        cpu: 0.05,
        open_hz: [196.0, 293.66],
    };
    monitor.publish(&v);
    let back = monitor.view();
    assert_eq!(back.string, v.string);
    assert_eq!(back.regime, v.regime);
    for (a, b) in [
        (back.wanted_hz, v.wanted_hz),
        (back.bow_speed, v.bow_speed),
        (back.resistance, v.resistance),
        (back.cpu, v.cpu),
        (back.open_hz[0], v.open_hz[0]),
        (back.open_hz[1], v.open_hz[1]),
    ] {
        assert!((a - b).abs() <= 1e-6 * b.abs(), "{a} vs {b}");
    }
    for i in 0..SCOPE_LEN + 10 {
        monitor.push_scope(i as f64, 0.0, 0.0);
    }
    let mut scope = Vec::new();
    monitor.scope_into(&mut scope);
    assert_eq!(scope.len(), SCOPE_LEN);
    assert_eq!(scope[0][0], 10.0);
    assert_eq!(scope[SCOPE_LEN - 1][0], (SCOPE_LEN + 9) as f32);
}

/// The player's view of its default patch bowing A4: the outer string open, the bow where
/// the plugin places it, Helmholtz motion heard at the note within 5 cents (the ear tunes the
/// peg within its first second), the operating point between the string's own limits.
#[test]
fn the_player_shows_the_bowed_note() {
    let asset = ModalAsset::embedded();
    let inst = Instrument::new(&asset, FS, PLAYED_BODY_MAX_HZ, Medium::Air).unwrap();
    let mut player = Player::new(inst, FS);
    let c = Controls::default();
    assert_eq!(player.view().string, None, "nothing bows at rest");
    player.event(
        Event::NoteOn {
            key: 69,
            hz: equal_tempered_hz(69),
            velocity: 0.7,
        },
        &c,
    );
    for _ in 0..(1.5 * FS) as usize {
        player.sample(&c, 1.0);
    }
    let v = player.view();
    assert_eq!(v.string, Some(StringId::Outer));
    assert_eq!(v.regime, Regime::Helmholtz);
    let cents = 1200.0 * (v.heard_hz / 440.0).log2();
    assert!(cents.abs() < 5.0, "heard {:.2} Hz", v.heard_hz);
    assert!((v.length - asset.strings[1].length).abs() < 1e-9);
    let limits = v.limits().expect("bowing");
    let beta = v.beta();
    assert!(
        limits.min_force(beta) < v.bow_force && v.bow_force < limits.max_force(beta),
        "{:.3} N at β {beta:.3}: limits {:.3}-{:.3} N",
        v.bow_force,
        limits.min_force(beta),
        limits.max_force(beta)
    );
}

/// "Hold a note" offers each open string and its octave of the instrument playing: the
/// erhu's D4, A4, D5 and A5, the gaohu's G4, D5, G5 and D6; the erhu's until the audio
/// thread has published anything.
#[test]
fn the_held_notes_follow_the_open_strings() {
    use erhu::plugin::editor::audition_keys;
    let hz = |key: f64| 440.0 * ((key - 69.0) / 12.0).exp2();
    assert_eq!(audition_keys([hz(62.0), hz(69.0)]), [62, 69, 74, 81]);
    assert_eq!(audition_keys([hz(67.0), hz(74.0)]), [67, 74, 79, 86]);
    assert_eq!(audition_keys([hz(55.0), hz(62.0)]), [55, 62, 67, 74]);
    assert_eq!(audition_keys([0.0, 0.0]), [62, 69, 74, 81]);
    assert_eq!(audition_keys([f64::NAN, f64::INFINITY]), [62, 69, 74, 81]);
}
