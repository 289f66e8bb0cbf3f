//! A minimal CLAP host on `clap-sys`: loads a `.clap`, plays the phrase of a JSON file
//! (`tests/hosts/phrase.json`) in fixed-size blocks, and writes the first output channel
//! as a 32-bit float WAV. The host tests compare it with the VST3 render of real hosts.
//!
//! `cargo run --example clap_host -- PLUGIN.clap PHRASE.json OUT.wav [BLOCK]`
//!
//! With `redesign` in place of the phrase it plays a held A4 at about real time, chooses
//! the gaohu after three seconds, and plays on until the re-designed instrument is heard (its
//! timbre far from the erhu's, in tune) or a time limit passes: a bundle built with
//! `assert_process_allocs` aborts if the hand-over allocates on the audio thread.

// The example uses only part of the shared host.
#[allow(dead_code)]
mod host;

use std::ffi::CString;

use anyhow::{Context, Result, bail};
use clap_sys::entry::clap_plugin_entry;
use host::{Instance, Phrase};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        bail!("usage: clap_host PLUGIN.clap PHRASE.json OUT.wav [BLOCK]");
    }
    let block: usize = match args.get(3) {
        Some(b) => b.parse().context("block size")?,
        None => 512,
    };
    if args[1] == "redesign" {
        return redesign(&args[0], &args[2]);
    }
    let phrase: Phrase = serde_json::from_str(
        &std::fs::read_to_string(&args[1]).with_context(|| format!("reading {}", args[1]))?,
    )
    .context("phrase JSON")?;
    let fs = f64::from(phrase.sample_rate);

    let library = unsafe { libloading::Library::new(&args[0]) }
        .with_context(|| format!("loading {}", args[0]))?;
    let out = {
        let entry: libloading::Symbol<*const clap_plugin_entry> =
            unsafe { library.get(b"clap_entry\0") }.context("no clap_entry")?;
        let path = CString::new(args[0].as_str())?;
        // SAFETY: the entry is the library's, and the library outlives the instance.
        let mut plugin = unsafe { Instance::new(*entry, &path, fs, block)? };
        plugin.render(&phrase.timeline(fs), phrase.samples(fs), block)
    };
    write_wav(&args[2], phrase.sample_rate, &out)
}

fn write_wav(path: &str, sample_rate: u32, out: &[f32]) -> Result<()> {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let mut w = hound::WavWriter::create(path, spec)?;
    for s in out {
        w.write_sample(*s)?;
    }
    w.finalize()?;
    eprintln!("rendered {} samples to {path}", out.len());
    Ok(())
}

/// The held A4 re-designed mid-note (see the module's doc). The plugin's log, which
/// `NICE_LOG` sends to a file, says when the new instrument is delivered.
fn redesign(plugin: &str, out_path: &str) -> Result<()> {
    use host::Note;
    const FS: f64 = 48_000.0;
    const BLOCK: usize = 256;
    // Sound played (each block followed by a sleep of its own length) before giving up: a
    // reduction takes some 15-30 s here, and the limit leaves room for a busy machine.
    const LIMIT_SECONDS: f64 = 300.0;
    const CHANGE_SECONDS: f64 = 1.0;
    // After the delivery: the next control tick, the pre-roll and the fade, and a steady
    // half second of the new instrument.
    const AFTER_SECONDS: f64 = 1.0;
    let log = std::env::temp_dir().join(format!("erhu-redesign-{}.log", std::process::id()));
    // SAFETY: no other thread runs yet; the plugin's logger reads this when it loads.
    unsafe { std::env::set_var("NICE_LOG", &log) };
    let library =
        unsafe { libloading::Library::new(plugin) }.with_context(|| format!("loading {plugin}"))?;
    let entry: libloading::Symbol<*const clap_plugin_entry> =
        unsafe { library.get(b"clap_entry\0") }.context("no clap_entry")?;
    let path = CString::new(plugin)?;
    // SAFETY: the entry is the library's, and the library outlives the instance.
    let mut inst = unsafe { Instance::new(*entry, &path, FS, BLOCK)? };
    let delivered =
        || std::fs::read_to_string(&log).is_ok_and(|text| text.contains("erhu: playing design"));
    let mut out = Vec::new();
    let mut block = vec![0.0f32; BLOCK];
    let at = |t: f64| (t * FS) as usize;
    let mut until = None;
    let mut change;
    while until.is_none_or(|end| out.len() < end) {
        if until.is_none() && out.len() > at(LIMIT_SECONDS) {
            bail!("no re-designed instrument was delivered within {LIMIT_SECONDS} s of sound");
        }
        let n = out.len();
        let events: &[(u32, Note)] = if n == 0 {
            &[(
                0,
                Note::On {
                    key: 69,
                    velocity: 0.8,
                },
            )]
        } else if (n..n + BLOCK).contains(&at(CHANGE_SECONDS)) {
            change = [(
                (at(CHANGE_SECONDS) - n) as u32,
                Note::Param {
                    id: "family",
                    value: 2.0,
                },
            )];
            &change
        } else {
            &[]
        };
        inst.process(events, &mut block);
        out.extend_from_slice(&block);
        // At most real time, so the plugin's thread reduces while the host plays.
        std::thread::sleep(std::time::Duration::from_secs_f64(BLOCK as f64 / FS));
        if until.is_none() && n > at(CHANGE_SECONDS) && n % at(0.1) < BLOCK && delivered() {
            until = Some(out.len() + at(AFTER_SECONDS));
            eprintln!(
                "the gaohu was delivered {:.1} s after it was chosen",
                out.len() as f64 / FS - CHANGE_SECONDS
            );
        }
    }
    drop(inst);
    let _ = std::fs::remove_file(&log);
    write_wav(out_path, FS as u32, &out)?;
    let tail: Vec<f64> = out[out.len() - at(0.5)..]
        .iter()
        .map(|&v| f64::from(v))
        .collect();
    let (hz, _) = erhu::figures::measure::pitch(&tail, FS, 440.0);
    let cents = 1200.0 * (hz / 440.0).log2();
    if cents.is_nan() || cents.abs() >= 10.0 {
        bail!("A4 on the re-designed instrument sounds {cents:.1} cents off");
    }
    eprintln!("A4 on the gaohu: {cents:+.1} cents");
    Ok(())
}
