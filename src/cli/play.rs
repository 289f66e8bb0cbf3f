//! `erhu play`: Standard MIDI Files rendered headless through the plugin's own player, to
//! stereo WAV streamed to disk; several files in parallel, one per core.

use super::write_atomic;
use anyhow::{Context, bail};
use erhu::engine::mapping::{Mapping, Profile};
use erhu::engine::tuning::{A4_RANGE, Keymap, Scale, Tuning};
use erhu::modal::asset::{ModalAsset, ValidAsset};
use erhu::offline::midi;
use erhu::offline::play::{MAX_TAIL, PlaySettings, SAMPLE_RATES, play};
use erhu::plugin::presets::FactoryPreset;
use erhu::plugin::settings::Settings;
use indicatif::MultiProgress;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum OutputArg {
    /// The microphone pair around the body in air (the plugin's default).
    Mic,
    /// The skin's velocity at the receiving point, on both channels.
    Skin,
    /// The bowed string's force on the bridge, on both channels.
    Bridge,
}

#[derive(clap::Args)]
pub struct Args {
    /// Standard MIDI Files (format 0 or 1) to play.
    #[arg(required = true, value_name = "IN.mid")]
    inputs: Vec<PathBuf>,
    /// The WAV to write (for one input): stereo, 32-bit float, the plugin's output level.
    #[arg(long, conflicts_with = "out_dir", value_name = "OUT.wav")]
    out: Option<PathBuf>,
    /// A folder for one WAV per input, named after it; the inputs render in parallel, one
    /// per core.
    #[arg(long, value_name = "DIR")]
    out_dir: Option<PathBuf>,
    /// Sample rate (Hz), 22050 to 384000.
    #[arg(long, default_value = "48000", allow_hyphen_values = true)]
    sample_rate: u32,
    /// A preset file (JSON: `{"params": {"bow_pos": 0.03, "output": "mic"}}`), or a
    /// factory preset's id (`paper-run`, `sweet-far`, `bright-near`, `slow-legato`,
    /// `paper-damping`) when no such file exists; applied before any `--param`.
    #[arg(long, value_name = "FILE|ID")]
    preset: Option<PathBuf>,
    /// A plugin parameter by its id, in its own unit (`bow_force=0.8`, `level=-6` dB,
    /// `output=skin`); repeat for several. An unknown name lists them all.
    #[arg(long = "param", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    params: Vec<String>,
    /// What the WAV holds (the `output` parameter).
    #[arg(long, value_enum)]
    output: Option<OutputArg>,
    /// Play only this MIDI channel (1-16); default every channel.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=16))]
    channel: Option<u8>,
    /// After the last event the sound rings until it dies away, at most this long (s, 0-30).
    #[arg(long, default_value = "3", allow_hyphen_values = true)]
    tail: f64,
    /// A modal asset to play instead of the embedded one.
    #[arg(long, value_name = "FILE")]
    asset: Option<PathBuf>,
    /// The pitch of A4 (Hz, 415-466) for equal temperament, or for a scale without a
    /// keyboard map.
    #[arg(long, default_value = "440", allow_hyphen_values = true)]
    a4: f64,
    /// A Scala scale (`.scl`): each key plays its degrees, from middle C, with A4 at `--a4`
    /// unless a keyboard map says otherwise.
    #[arg(long, value_name = "FILE.scl")]
    scale: Option<PathBuf>,
    /// A Scala keyboard map (`.kbm`) for `--scale`: which key plays which degree, and the
    /// reference key's frequency.
    #[arg(long, value_name = "FILE.kbm", requires = "scale")]
    keymap: Option<PathBuf>,
    /// How the file's controllers drive the bow and the finger: a shipped profile
    /// (`keyboard`, the default; `breath`; `mpe`) or a mapping file (JSON, as the plugin's
    /// state keeps it: `{"bow_position": [{"source": {"cc": 21}, "curve": {"lo": 0.5,
    /// "hi": 2}}]}`).
    #[arg(long, value_name = "PROFILE|FILE", default_value = "keyboard")]
    mapping: String,
}

/// The controller mapping `--mapping` names: a shipped profile, or a file.
fn mapping(a: &Args) -> anyhow::Result<Mapping> {
    if let Some(profile) = Profile::find(&a.mapping) {
        return Ok(profile.mapping());
    }
    let path = Path::new(&a.mapping);
    if !path.exists() {
        bail!(
            "--mapping {}: no such file, and not a profile (keyboard, breath, mpe)",
            a.mapping
        );
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("the mapping {}", path.display()))
}

/// The tuning the flags ask for.
fn tuning(a: &Args) -> anyhow::Result<Tuning> {
    if !(a.a4.is_finite() && A4_RANGE.contains(&a.a4)) {
        bail!(
            "--a4 {} is outside {} to {} Hz",
            a.a4,
            A4_RANGE.start(),
            A4_RANGE.end()
        );
    }
    let Some(scl) = &a.scale else {
        return Ok(Tuning::equal(a.a4));
    };
    let read = |path: &Path| {
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
    };
    let scale =
        Scale::parse(&read(scl)?).with_context(|| format!("the scale {}", scl.display()))?;
    let keymap = match &a.keymap {
        Some(kbm) => Some(
            Keymap::parse(&read(kbm)?)
                .with_context(|| format!("the keyboard map {}", kbm.display()))?,
        ),
        None => None,
    };
    Ok(Tuning::scala(&scale, keymap.as_ref(), a.a4)?)
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let fs = f64::from(a.sample_rate);
    if !(SAMPLE_RATES.0..=SAMPLE_RATES.1).contains(&fs) {
        bail!(
            "--sample-rate {} is outside {} to {} Hz",
            a.sample_rate,
            SAMPLE_RATES.0,
            SAMPLE_RATES.1
        );
    }
    if !(a.tail.is_finite() && (0.0..=MAX_TAIL).contains(&a.tail)) {
        bail!("--tail {} is outside 0 to {MAX_TAIL} s", a.tail);
    }
    let mut settings = Settings::new();
    if let Some(preset) = &a.preset {
        let factory = preset.to_str().and_then(FactoryPreset::find);
        match factory {
            Some(f) if !preset.exists() => settings.apply_preset(f.id, f.text)?,
            _ => settings.load_preset(preset)?,
        }
    }
    for p in &a.params {
        settings.set_assignment(p).context("--param")?;
    }
    if let Some(output) = a.output {
        let id = match output {
            OutputArg::Mic => "mic",
            OutputArg::Skin => "skin",
            OutputArg::Bridge => "bridge",
        };
        settings.set("output", id)?;
    }
    let tuning = tuning(&a)?;
    let mapping = mapping(&a)?;
    let jobs = outputs(&a)?;
    let asset = instrument(&a, &settings)?;
    let play_settings = PlaySettings {
        sample_rate: fs,
        controls: settings.controls(),
        level: settings.level(),
        tail: a.tail,
        tuning,
        mapping,
    };

    let bars = MultiProgress::new();
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(jobs.len());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((input, out)) = jobs.get(i) else {
                        break;
                    };
                    match render_one(&asset, input, out, a.channel, &play_settings, &bars) {
                        Ok(report) => bars.suspend(|| println!("{report}")),
                        Err(e) => failures
                            .lock()
                            .expect("no worker panics holding it")
                            .push(format!("{}: {e:#}", input.display())),
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().expect("no worker panicked");
    if failures.is_empty() {
        Ok(())
    } else {
        bail!("{}", failures.join("\n"))
    }
}

/// Each input with the WAV it writes.
fn outputs(a: &Args) -> anyhow::Result<Vec<(PathBuf, PathBuf)>> {
    match (&a.out, &a.out_dir) {
        (Some(out), None) => {
            if a.inputs.len() != 1 {
                bail!(
                    "--out names one WAV but {} inputs were given; use --out-dir",
                    a.inputs.len()
                );
            }
            Ok(vec![(a.inputs[0].clone(), out.clone())])
        }
        (None, Some(dir)) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let mut jobs: Vec<(PathBuf, PathBuf)> = Vec::new();
            for input in &a.inputs {
                let stem = input
                    .file_stem()
                    .with_context(|| format!("{} names no file", input.display()))?;
                let out = dir.join(stem).with_extension("wav");
                if let Some((other, _)) = jobs.iter().find(|(_, o)| *o == out) {
                    bail!(
                        "{} and {} would both write {}",
                        other.display(),
                        input.display(),
                        out.display()
                    );
                }
                jobs.push((input.clone(), out));
            }
            Ok(jobs)
        }
        _ => bail!("give --out OUT.wav (one input) or --out-dir DIR"),
    }
}

/// Plays `input` into `out`, through a partial file renamed only when the whole is written.
fn render_one(
    asset: &ValidAsset,
    input: &Path,
    out: &Path,
    channel: Option<u8>,
    settings: &PlaySettings,
    bars: &MultiProgress,
) -> anyhow::Result<String> {
    let bytes = std::fs::read(input).context("reading it")?;
    let timeline = midi::read(&bytes, settings.sample_rate, channel)?;
    let spec = hound::WavSpec {
        channels: 2,
        sample_rate: settings.sample_rate as u32,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let played = write_atomic(out, |partial| {
        let mut wav = hound::WavWriter::create(partial, spec)
            .with_context(|| format!("creating {}", partial.display()))?;
        let bar = bars.add(super::progress_bar(1, "samples"));
        bar.set_message(
            input
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        );
        let played = play(
            asset,
            &timeline,
            settings,
            |y| {
                for v in y {
                    wav.write_sample(v).map_err(std::io::Error::other)?;
                }
                Ok(())
            },
            |done, most| {
                bar.set_length(most);
                bar.set_position(done);
            },
        )?;
        bar.finish_and_clear();
        wav.finalize()
            .with_context(|| format!("writing {}", partial.display()))?;
        Ok(played)
    })
    .with_context(|| format!("writing {}", out.display()))?;
    let seconds = played.samples as f64 / settings.sample_rate;
    let peak_db = 20.0 * f64::from(played.peak).max(1e-12).log10();
    let mut report = format!(
        "{}: {} notes, {seconds:.1} s, peak {peak_db:.1} dBFS -> {}",
        input.display(),
        timeline.notes,
        out.display()
    );
    if timeline.notes == 0 {
        report.push_str(" (the file plays no notes: silence)");
    }
    if played.in_vacuo {
        report.push_str(" (the asset has no air: the microphones hear the skin's velocity)");
    }
    Ok(report)
}

/// The instrument played: the `--asset`, or the one the "Instrument" parameters describe,
/// reduced as the plugin reduces it (the embedded asset when they are at their defaults).
fn instrument(a: &Args, settings: &Settings) -> anyhow::Result<ValidAsset> {
    use erhu::plugin::redesign::{is_of, options};
    let asked = settings.adjustments();
    let defaults = Settings::new().adjustments();
    if let Some(path) = &a.asset {
        if asked != defaults {
            bail!(
                "the instrument's parameters (family, skin_tension, skin_thickness, \
                 string_tension, box_depth, qianjin, suppressor, suppressor_pressure) re-design \
                 the instrument, and cannot change the --asset's; give one or the other"
            );
        }
        return ModalAsset::load(path)
            .with_context(|| format!("reading the asset {}", path.display()));
    }
    let design = asked.design().context("the instrument's parameters")?;
    let embedded = ModalAsset::embedded();
    if is_of(&embedded, &design) {
        return Ok(embedded);
    }
    eprintln!("reducing {}", design.summary());
    let model = design.model(erhu::model::MeshSize::Coarse)?;
    super::reduce_with_progress(&model, &options())
}
