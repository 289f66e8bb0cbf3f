//! A minimal CLAP host on `clap-sys`: loads a `.clap`, plays the phrase of a JSON file
//! (`tests/hosts/phrase.json`) in fixed-size blocks, and writes the first output channel
//! as a 32-bit float WAV. The host tests compare it with the VST3 render of real hosts.
//!
//! `cargo run --example clap_host -- PLUGIN.clap PHRASE.json OUT.wav [BLOCK]`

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
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: phrase.sample_rate,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let mut w = hound::WavWriter::create(&args[2], spec)?;
    for s in &out {
        w.write_sample(*s)?;
    }
    w.finalize()?;
    eprintln!("rendered {} samples to {}", out.len(), args[2]);
    Ok(())
}
