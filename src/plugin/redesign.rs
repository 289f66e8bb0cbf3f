//! Re-designing while playing. A background thread watches the "Instrument" parameters;
//! when they settle on a new design it reduces it (the coarse mesh, the air included, up to
//! the played 10 kHz), builds the instrument for the host's rate and sends it to the audio
//! thread, which fades it in at a control tick ([`Player::hand_over`]) and sends the old one
//! back to be dropped here. The audio thread only ever tries a bounded channel: it never
//! waits, allocates or locks. A change while a reduction runs cancels it and starts the
//! next; a design refused (a value out of its physical range) is logged and the instrument
//! playing keeps playing.
//!
//! [`Player::hand_over`]: crate::engine::performer::Player::hand_over

use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use atomic_float::{AtomicF32, AtomicF64};
use crossbeam::channel::{Receiver, Sender, TrySendError, bounded};
use nice_plug::prelude::*;

use super::params::{ErhuParams, FamilyChoice, InstrumentParams};
use crate::engine::instrument::Instrument;
use crate::engine::performer::PLAYED_BODY_MAX_HZ;
use crate::modal::air::SweepCache;
use crate::modal::air_body::AirOptions;
use crate::modal::asset::{ModalAsset, ValidAsset};
use crate::modal::reduce::{ReduceError, ReduceOptions, Stage, reduce_unless};
use crate::model::MeshSize;
use crate::model::design::Design;
use crate::model::family::{Adjustments, Family};

/// How long the controls must rest before their design is reduced: a knob being turned
/// sends a value every few milliseconds, and only where it stops is worth reducing.
const SETTLE: Duration = Duration::from_millis(250);
/// How often the thread looks at the controls and collects retired instruments.
const POLL: Duration = Duration::from_millis(20);
/// Reduced designs kept, so that going back to one (comparing two) is immediate.
const CACHED: usize = 4;
/// Instruments in flight each way: one is all the audio thread ever takes at a time.
const CHANNEL: usize = 4;

/// Hand-overs to a re-designed instrument begun, by every instance in the process: what a
/// test host, which sees no more of the plugin than its sound, can wait on.
pub static HANDOVERS: AtomicU64 = AtomicU64::new(0);

/// What the redesign is doing, for the editor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Status {
    /// The instrument playing is the one the controls ask for.
    Playing = 0,
    /// The controls are moving: waiting for them to rest.
    Settling = 1,
    /// Reducing the new design.
    Reducing = 2,
    /// The controls ask for a design out of range; the last good instrument plays.
    Refused = 3,
}

impl Status {
    fn from_u8(v: u8) -> Self {
        match v {
            1 => Status::Settling,
            2 => Status::Reducing,
            3 => Status::Refused,
            _ => Status::Playing,
        }
    }
}

/// The redesign's state as other threads read it.
pub struct Progress {
    status: AtomicU8,
    /// Share of the reduction done, 0 to 1.
    done: AtomicF32,
    /// The last message (the design played or why one was refused), for the editor.
    message: Mutex<String>,
}

impl Default for Progress {
    fn default() -> Self {
        Self {
            status: AtomicU8::new(Status::Playing as u8),
            done: AtomicF32::new(1.0),
            message: Mutex::new(String::new()),
        }
    }
}

impl Progress {
    pub fn status(&self) -> Status {
        Status::from_u8(self.status.load(Ordering::Relaxed))
    }

    pub fn done(&self) -> f32 {
        self.done.load(Ordering::Relaxed)
    }

    /// Not for the audio thread: a lock.
    pub fn message(&self) -> String {
        super::tuning::lock(&self.message).clone()
    }

    fn set(&self, status: Status, message: Option<String>) {
        self.status.store(status as u8, Ordering::Relaxed);
        if let Some(m) = message {
            *super::tuning::lock(&self.message) = m;
        }
    }
}

/// The design the controls ask for.
pub fn adjustments_of(p: &InstrumentParams) -> Adjustments {
    let ratio = |f: &FloatParam| f64::from(f.value()) / 100.0;
    Adjustments {
        family: match p.family.value() {
            FamilyChoice::Erhu => Family::Erhu,
            FamilyChoice::Zhonghu => Family::Zhonghu,
            FamilyChoice::Gaohu => Family::Gaohu,
        },
        skin_tension: ratio(&p.skin_tension),
        skin_thickness: ratio(&p.skin_thickness),
        string_tension: ratio(&p.string_tension),
        box_depth: ratio(&p.box_depth),
        qianjin: ratio(&p.qianjin),
        suppressor: p.suppressor.value(),
        suppressor_pressure: ratio(&p.suppressor_pressure),
    }
}

/// Whether `asset` was reduced from the instrument `design` describes.
pub fn is_of(asset: &ModalAsset, design: &Design) -> bool {
    asset.dimensions == design.dimensions
        && asset.materials == design.materials
        && asset.open_notes == design.open_notes
}

/// What the plugin's re-reduction keeps: the body up to the played band, the air over its
/// default band, no validation modes (nothing plays them).
pub fn options() -> ReduceOptions {
    ReduceOptions {
        max_freq_hz: PLAYED_BODY_MAX_HZ,
        validation_freq_hz: 1.0,
        air: Some(AirOptions::default()),
    }
}

/// The instrument for `asset` at `sample_rate`, in air where the asset has it.
pub fn instrument_of(asset: &ValidAsset, sample_rate: f64) -> Result<Instrument, String> {
    Instrument::new(asset, sample_rate, PLAYED_BODY_MAX_HZ, asset.medium())
        .map_err(|e| e.to_string())
}

/// State both sides hold.
struct Shared {
    stop: AtomicBool,
    sample_rate: AtomicF64,
    /// The asset of the instrument last delivered (or the base one): what a re-activation
    /// builds on.
    current: Mutex<Arc<ValidAsset>>,
    progress: Arc<Progress>,
}

/// The plugin's side of the redesign: the channels and the thread.
pub struct Redesigner {
    shared: Arc<Shared>,
    deliveries: Receiver<(Box<Instrument>, f64)>,
    retired: Sender<Box<Instrument>>,
    /// Retired instruments the channel had no room for, kept until it has (never dropped
    /// here: this is the audio thread's side).
    parked: [Option<Box<Instrument>>; CHANNEL],
    worker: Option<JoinHandle<()>>,
}

impl Redesigner {
    /// Starts the thread; `base` plays while the controls ask for its own design, and
    /// `progress` tells the editor what the thread does.
    pub fn spawn(
        params: Arc<ErhuParams>,
        base: Arc<ValidAsset>,
        sample_rate: f64,
        progress: Arc<Progress>,
    ) -> Self {
        let shared = Arc::new(Shared {
            stop: AtomicBool::new(false),
            sample_rate: AtomicF64::new(sample_rate),
            current: Mutex::new(base.clone()),
            progress,
        });
        let (deliver, deliveries) = bounded(CHANNEL);
        let (retired, collect) = bounded(CHANNEL);
        let worker = {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("erhu redesign".into())
                .spawn(move || work(&shared, &params, base, &deliver, &collect))
                .map_err(|e| nice_error!("erhu: cannot start the redesign thread: {e}"))
                .ok()
        };
        Self {
            shared,
            deliveries,
            retired,
            parked: Default::default(),
            worker,
        }
    }

    /// The rate instruments are to be built for (not the audio thread: it is set where the
    /// plugin activates).
    pub fn set_sample_rate(&self, sample_rate: f64) {
        self.shared
            .sample_rate
            .store(sample_rate, Ordering::Relaxed);
    }

    /// The asset to build a new player on (not the audio thread: a lock).
    pub fn current(&self) -> Arc<ValidAsset> {
        super::tuning::lock(&self.shared.current).clone()
    }

    /// The newest instrument built for `sample_rate`, if one has arrived (audio thread:
    /// lock-free tries). Older ones (several arrive while a host leaves the plugin
    /// unprocessed) and any built for another rate are sent back.
    pub fn delivery(&mut self, sample_rate: f64) -> Option<Box<Instrument>> {
        let mut newest = None;
        while let Ok((instrument, rate)) = self.deliveries.try_recv() {
            if rate != sample_rate {
                self.retire(instrument);
            } else if let Some(older) = newest.replace(instrument) {
                self.retire(older);
            }
        }
        newest
    }

    /// Sends `old` to be dropped off the audio thread (a lock-free try; if the channel is
    /// full it waits in a fixed place for the next call).
    pub fn retire(&mut self, old: Box<Instrument>) {
        for slot in &mut self.parked {
            if let Some(waiting) = slot.take()
                && let Err(TrySendError::Full(back) | TrySendError::Disconnected(back)) =
                    self.retired.try_send(waiting)
            {
                *slot = Some(back);
            }
        }
        if let Err(TrySendError::Full(back) | TrySendError::Disconnected(back)) =
            self.retired.try_send(old)
        {
            match self.parked.iter_mut().find(|s| s.is_none()) {
                Some(free) => *free = Some(back),
                // Every place full: the thread is gone. Leaking beats freeing here.
                None => std::mem::forget(back),
            }
        }
    }
}

impl Drop for Redesigner {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

/// The thread: watch, settle, reduce (or take the base or a cached asset), build, deliver.
fn work(
    shared: &Shared,
    params: &ErhuParams,
    base: Arc<ValidAsset>,
    deliver: &Sender<(Box<Instrument>, f64)>,
    collect: &Receiver<Box<Instrument>>,
) {
    let progress = &shared.progress;
    let wanted = || adjustments_of(&params.instrument);
    // The base (the built-in asset, or the one `ERHU_ASSET` names) is what the controls'
    // defaults play.
    let defaults = adjustments_of(&InstrumentParams::default());
    let mut served = defaults;
    let mut cache: Vec<(Adjustments, Arc<ValidAsset>)> = Vec::new();
    // The BEM's matrices of the last box reduced: a design of the same box needs none.
    let mut bem = SweepCache::default();
    let mut moved: Option<(Adjustments, Instant)> = None;
    while !shared.stop.load(Ordering::Relaxed) {
        // Dropping here is what the channel is for.
        while collect.try_recv().is_ok() {}
        std::thread::sleep(POLL);
        let now = wanted();
        if now == served {
            moved = None;
            continue;
        }
        match moved {
            Some((last, since)) if last == now => {
                if since.elapsed() < SETTLE {
                    continue;
                }
            }
            _ => {
                moved = Some((now, Instant::now()));
                progress.set(Status::Settling, None);
                continue;
            }
        }
        moved = None;
        let design = match now.design() {
            Ok(d) => d,
            Err(e) => {
                let why = format!(
                    "the instrument's controls ask for a design out of range: {e}; the last instrument plays on"
                );
                nice_warn!("erhu: {why}");
                progress.set(Status::Refused, Some(why));
                served = now;
                continue;
            }
        };
        let asset = if now == defaults || is_of(&base, &design) {
            base.clone()
        } else if let Some((_, a)) = cache.iter().find(|(adj, _)| *adj == now) {
            a.clone()
        } else {
            match reduce_design(shared, &design, &now, &wanted, &mut bem) {
                Ok(a) => {
                    let a = Arc::new(a);
                    if cache.len() == CACHED {
                        cache.remove(0);
                    }
                    cache.push((now, a.clone()));
                    a
                }
                // A newer change: the loop takes it up.
                Err(ReduceError::Cancelled) => continue,
                Err(e) => {
                    let why = format!(
                        "cannot reduce {}: {e}; the last instrument plays on",
                        design.name
                    );
                    nice_error!("erhu: {why}");
                    progress.set(Status::Refused, Some(why));
                    served = now;
                    continue;
                }
            }
        };
        served = now;
        if Arc::ptr_eq(&asset, &super::tuning::lock(&shared.current)) {
            // Already playing (the base, at the start): nothing to hand over.
            progress.set(Status::Playing, None);
            continue;
        }
        *super::tuning::lock(&shared.current) = asset.clone();
        // The rate read after the asset is published: a re-activation in between builds on
        // this asset itself, and an instrument for its old rate is refused by the audio
        // thread.
        let sample_rate = shared.sample_rate.load(Ordering::Relaxed);
        match instrument_of(&asset, sample_rate) {
            Ok(instrument) => {
                // Never blocking: a host that stops calling the plugin must not leave this
                // thread waiting when the plugin is dropped.
                let mut parcel = (Box::new(instrument), sample_rate);
                loop {
                    match deliver.try_send(parcel) {
                        Ok(()) => break,
                        Err(TrySendError::Full(back)) => {
                            if shared.stop.load(Ordering::Relaxed) {
                                return;
                            }
                            parcel = back;
                            while collect.try_recv().is_ok() {}
                            std::thread::sleep(POLL);
                        }
                        Err(TrySendError::Disconnected(_)) => return,
                    }
                }
                let line = format!("playing {}", design.summary());
                nice_log!("erhu: {line}");
                progress.set(Status::Playing, Some(line));
            }
            Err(e) => {
                let why = format!("cannot build {}: {e}", design.name);
                nice_error!("erhu: {why}");
                progress.set(Status::Refused, Some(why));
            }
        }
    }
}

/// Reduces `design`, reporting progress, until the controls ask for something else than
/// `asked` or the plugin stops.
fn reduce_design(
    shared: &Shared,
    design: &Design,
    asked: &Adjustments,
    wanted: &dyn Fn() -> Adjustments,
    bem: &mut SweepCache,
) -> Result<ValidAsset, ReduceError> {
    let progress = &shared.progress;
    let started = Instant::now();
    nice_log!("erhu: reducing {}", design.summary());
    progress.set(Status::Reducing, Some(format!("reducing {}", design.name)));
    progress.done.store(0.0, Ordering::Relaxed);
    let model = design
        .model(MeshSize::Coarse)
        .map_err(|e| ReduceError::Options(e.to_string()))?;
    // Each stage's share of the time on the coarse mesh (the air's operator is assembled
    // beside the body's modes, and reported only if it has to be assembled again after).
    let span = |stage: Stage| match stage {
        Stage::BodyModes => (0.0, 0.35),
        Stage::AirOperator => (0.35, 0.45),
        Stage::AirSweep => (0.45, 0.8),
        Stage::AirFields => (0.8, 0.99),
        Stage::FullModes => (0.99, 1.0),
    };
    let mut last_stage = None;
    let asset = reduce_unless(
        &model,
        &options(),
        &mut |stage, done, total| {
            let (lo, hi) = span(stage);
            let share = total.map_or(0.0, |t| done as f32 / t.max(1) as f32);
            progress
                .done
                .store(lo + (hi - lo) * share, Ordering::Relaxed);
            if last_stage != Some(stage) {
                nice_log!("erhu: reduction: {stage:?}");
                last_stage = Some(stage);
            }
        },
        &|| shared.stop.load(Ordering::Relaxed) || wanted() != *asked,
        bem,
    )?;
    progress.done.store(1.0, Ordering::Relaxed);
    nice_log!(
        "erhu: reduced {} in {:.1} s",
        design.name,
        started.elapsed().as_secs_f64()
    );
    Ok(asset)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every setting the controls can reach is a design that builds: the sliders' ranges
    /// keep each value inside its physical range for every member of the family, so the
    /// plugin never refuses what a host can automate. Checked at every corner of the box
    /// the six ratios span (each value is monotonic in its ratio, and each check is a
    /// bound on one value, so the corners are the extremes).
    #[test]
    fn every_corner_of_the_controls_is_a_buildable_design() {
        let p = InstrumentParams::default();
        let ends = |f: &FloatParam| {
            let (lo, hi) = (f.preview_plain(0.0), f.preview_plain(1.0));
            [f64::from(lo) / 100.0, f64::from(hi) / 100.0]
        };
        let ranges = [
            ends(&p.skin_tension),
            ends(&p.skin_thickness),
            ends(&p.string_tension),
            ends(&p.box_depth),
            ends(&p.qianjin),
            ends(&p.suppressor_pressure),
        ];
        for family in Family::ALL {
            for corner in 0..1u32 << ranges.len() {
                let r = |i: usize| ranges[i][((corner >> i) & 1) as usize];
                let adj = Adjustments {
                    family,
                    skin_tension: r(0),
                    skin_thickness: r(1),
                    string_tension: r(2),
                    box_depth: r(3),
                    qianjin: r(4),
                    suppressor: true,
                    suppressor_pressure: r(5),
                };
                let design = adj
                    .design()
                    .unwrap_or_else(|e| panic!("{adj:?} is refused: {e}"));
                design
                    .model(MeshSize::Coarse)
                    .unwrap_or_else(|e| panic!("{adj:?} does not build: {e}"));
            }
        }
    }

    #[test]
    fn the_default_controls_describe_the_embedded_asset() {
        let design = adjustments_of(&InstrumentParams::default())
            .design()
            .unwrap();
        assert!(is_of(&ModalAsset::embedded(), &design));
    }
}
