//! What the audio thread shows the editor, published without locks or allocation: the
//! bowed string's state as plain atomics, refreshed every control tick, and a ring of its
//! latest bow-point samples. The editor reads them at its own rate; a read may see fields
//! from two successive ticks, never a torn value.

use super::friction::SchellengLimits;
use super::regime::Regime;
use crate::model::StringId;
use atomic_float::AtomicF32;
use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering::Relaxed};

/// Bow-point samples the scope keeps: 43 ms at 48 kHz, five periods of D4.
pub const SCOPE_LEN: usize = 2048;

/// One state of the bowed string, as the editor draws it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BowView {
    pub string: Option<StringId>,
    /// The note wanted (Hz) and the pitch heard from the slips (Hz; zero unless Helmholtz).
    pub wanted_hz: f64,
    pub heard_hz: f64,
    /// The sounding length (m; the loop at the bridge on a harmonic) and the open length.
    pub length: f64,
    pub open_length: f64,
    /// The bow as played: its distance from the bridge (m), force (N) and speed (m/s).
    pub bow_position: f64,
    pub bow_force: f64,
    pub bow_speed: f64,
    /// The string's wave impedance (kg/s), the friction's μ_s - μ_d and the termination
    /// resistance of Schelleng's minimum (kg/s).
    pub impedance: f64,
    pub dmu: f64,
    pub resistance: f64,
    pub regime: Regime,
    /// Peak output over the last tick, and the share of real time the last block took.
    pub level: f64,
    pub cpu: f64,
    /// The open strings' notes (Hz, at A4 = 440 Hz whatever the reference), inner and
    /// outer: the instrument's compass, as its keys name it.
    pub open_hz: [f64; 2],
}

impl BowView {
    /// The bow's relative position β on the sounding length.
    pub fn beta(&self) -> f64 {
        self.bow_position / self.length.max(1e-9)
    }

    /// Schelleng's limits for the string and bow speed shown, if a bow is on a string (a
    /// positive speed, impedance, friction difference and resistance).
    pub fn limits(&self) -> Option<SchellengLimits> {
        let limits = SchellengLimits {
            impedance: self.impedance,
            bow_speed: self.bow_speed.abs(),
            dmu: self.dmu,
            resistance: self.resistance,
        };
        let ok = |x: f64| x.is_finite() && x > 0.0;
        let bowing = self.string.is_some() && self.bow_force > 0.0;
        (bowing
            && ok(limits.impedance)
            && ok(limits.bow_speed)
            && ok(limits.dmu)
            && ok(limits.resistance))
        .then_some(limits)
    }
}

/// The published state: written by the audio thread, read by the editor.
pub struct Monitor {
    string: AtomicU32,
    fields: [AtomicF32; 14],
    regime: AtomicU32,
    scope: [[AtomicF32; SCOPE_LEN]; 3],
    head: AtomicUsize,
    /// The last MIDI controller heard, for the editor's learning: its number in the low
    /// byte, above it a count of controller events (so the same controller moved again is
    /// news).
    controller: AtomicU32,
}

impl Default for Monitor {
    fn default() -> Self {
        Self::new()
    }
}

impl Monitor {
    pub fn new() -> Self {
        Self {
            string: AtomicU32::new(u32::MAX),
            fields: std::array::from_fn(|_| AtomicF32::new(0.0)),
            regime: AtomicU32::new(Regime::Silent.code()),
            scope: std::array::from_fn(|_| std::array::from_fn(|_| AtomicF32::new(0.0))),
            head: AtomicUsize::new(0),
            controller: AtomicU32::new(0),
        }
    }

    /// Publishes `v` (audio thread: stores only).
    pub fn publish(&self, v: &BowView) {
        self.string
            .store(v.string.map_or(u32::MAX, |s| s.index() as u32), Relaxed);
        let values = [
            v.wanted_hz,
            v.heard_hz,
            v.length,
            v.open_length,
            v.bow_position,
            v.bow_force,
            v.bow_speed,
            v.impedance,
            v.dmu,
            v.resistance,
            v.level,
            v.cpu,
            v.open_hz[0],
            v.open_hz[1],
        ];
        for (f, x) in self.fields.iter().zip(values) {
            f.store(x as f32, Relaxed);
        }
        self.regime.store(v.regime.code(), Relaxed);
    }

    /// Adds one bow-point sample to the scope: the velocity along the bow (m/s) and the
    /// displacement in the two transverse planes (m).
    pub fn push_scope(&self, velocity: f64, y: f64, z: f64) {
        let at = self.head.load(Relaxed);
        for (ring, x) in self.scope.iter().zip([velocity, y, z]) {
            ring[at].store(x as f32, Relaxed);
        }
        self.head.store((at + 1) % SCOPE_LEN, Relaxed);
    }

    /// Notes a MIDI controller `number` moved (audio thread: one load and one store).
    pub fn heard_controller(&self, number: u8) {
        let count = (self.controller.load(Relaxed) >> 8).wrapping_add(1);
        self.controller
            .store((count << 8) | u32::from(number), Relaxed);
    }

    /// The last controller heard, as (count of controller events, number); (0, _) before
    /// any.
    pub fn last_controller(&self) -> (u32, u8) {
        let v = self.controller.load(Relaxed);
        (v >> 8, (v & 0xff) as u8)
    }

    /// The state last published.
    pub fn view(&self) -> BowView {
        let f = |i: usize| f64::from(self.fields[i].load(Relaxed));
        let string = match self.string.load(Relaxed) {
            0 => Some(StringId::Inner),
            1 => Some(StringId::Outer),
            _ => None,
        };
        BowView {
            string,
            wanted_hz: f(0),
            heard_hz: f(1),
            length: f(2),
            open_length: f(3),
            bow_position: f(4),
            bow_force: f(5),
            bow_speed: f(6),
            impedance: f(7),
            dmu: f(8),
            resistance: f(9),
            regime: Regime::from_code(self.regime.load(Relaxed)),
            level: f(10),
            cpu: f(11),
            open_hz: [f(12), f(13)],
        }
    }

    /// The scope's samples, oldest first, into `out` (editor side): (velocity, y, z).
    pub fn scope_into(&self, out: &mut Vec<[f32; 3]>) {
        out.clear();
        let head = self.head.load(Relaxed);
        for k in 0..SCOPE_LEN {
            let i = (head + k) % SCOPE_LEN;
            out.push([0, 1, 2].map(|r| self.scope[r][i].load(Relaxed)));
        }
    }
}
