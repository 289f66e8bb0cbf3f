//! `Player::hand_over`, the engine's side of re-designing while playing: a new instrument
//! takes over at once when nothing sounds, after its pre-roll and fade while a note does,
//! and every instrument it replaces waits to be collected rather than being dropped on the
//! audio thread.

use erhu::engine::instrument::Instrument;
use erhu::engine::performer::{Controls, Event, PLAYED_BODY_MAX_HZ, Player};
use erhu::modal::asset::{Medium, ModalAsset};

const FS: f64 = 48_000.0;

fn instrument() -> Box<Instrument> {
    let asset = ModalAsset::embedded();
    Box::new(Instrument::new(&asset, FS, PLAYED_BODY_MAX_HZ, Medium::Air).unwrap())
}

fn play(player: &mut Player, c: &Controls, seconds: f64) -> Vec<f32> {
    (0..(seconds * FS) as usize)
        .map(|_| player.sample(c, 1.0)[0])
        .collect()
}

#[test]
fn with_nothing_sounding_the_new_instrument_takes_over_at_once() {
    let c = Controls::default();
    let mut player = Player::new(*instrument(), FS);
    assert!(player.hand_over(instrument()).is_ok());
    assert!(player.handing_over());
    play(&mut player, &c, 1.0 / FS);
    assert!(!player.handing_over(), "a silent player still hands over");
    assert!(
        player.take_retired().is_some(),
        "the old instrument was not kept"
    );
    assert!(player.take_retired().is_none());
}

#[test]
fn while_a_note_sounds_the_hand_over_waits_for_its_pre_roll_and_fade() {
    let c = Controls::default();
    let mut player = Player::new(*instrument(), FS);
    player.event(
        Event::NoteOn {
            key: 69,
            hz: 440.0,
            velocity: 0.8,
        },
        &c,
    );
    let steady = play(&mut player, &c, 1.0);
    assert!(player.hand_over(instrument()).is_ok());
    // The pre-roll (0.25 s) and most of the fade (0.1 s): still handing over.
    let during = play(&mut player, &c, 0.34);
    assert!(player.handing_over(), "the hand-over ended before its fade");
    assert!(player.take_retired().is_none());
    let end = play(&mut player, &c, 0.02);
    assert!(
        !player.handing_over(),
        "the hand-over did not end after its fade"
    );
    assert!(player.take_retired().is_some());
    let after = play(&mut player, &c, 0.5);
    // No click: weights that sum to one never step the sum of two notes more than the
    // larger of the two steps (the weights' own change, 1/4800 a sample, moves it by
    // under 1e-4 of the notes' difference).
    let step = |x: &[f32]| {
        x.windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0f32, f32::max)
    };
    // Through the pre-roll the old note sounds alone (the new one's weight is zero): its
    // steps there are the note's own, and a stick-slip waveform's peaks wander (measured
    // 0.155 there against 0.156 in the steady second; a change of the body can put the
    // run's largest step there); the fade and its end are the mix (measured 0.146).
    let pre_roll = (0.25 * FS) as usize;
    let own = step(&steady[steady.len() / 2..])
        .max(step(&during[..pre_roll]))
        .max(step(&after));
    let worst = step(&during[pre_roll - 1..]).max(step(&end));
    assert!(
        worst <= own,
        "the hand-over steps {worst:.4}, the notes {own:.4}"
    );
}

#[test]
fn a_hand_over_with_no_place_for_what_it_retires_is_refused() {
    let c = Controls::default();
    let mut player = Player::new(*instrument(), FS);
    for _ in 0..2 {
        assert!(player.hand_over(instrument()).is_ok());
        play(&mut player, &c, 1.0 / FS);
    }
    // Two retired instruments wait uncollected: a third hand-over would need a place.
    let Err(refused) = player.hand_over(instrument()) else {
        panic!("a hand-over was taken with nowhere to retire to");
    };
    let mut collected = 0;
    while player.take_retired().is_some() {
        collected += 1;
    }
    assert_eq!(collected, 2);
    assert!(
        player.hand_over(refused).is_ok(),
        "refused again once the places are free"
    );
}
