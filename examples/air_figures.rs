//! Draws the body-in-air figures (directivity, radiation efficiency) from an asset, without
//! the renders of `erhu figures`. `cargo run --release --example air_figures -- ASSET OUT_DIR`

use erhu::figures::air::{directivity_figure, efficiency_figure};
use erhu::modal::asset::ModalAsset;

fn main() {
    let mut args = std::env::args().skip(1);
    let asset =
        ModalAsset::load(std::path::Path::new(&args.next().expect("asset path"))).expect("asset");
    let out = std::path::PathBuf::from(args.next().expect("output directory"));
    std::fs::create_dir_all(&out).expect("output directory");
    let air = asset.air().expect("an asset with the air");
    for (bytes, fig) in [
        directivity_figure(air).unwrap(),
        efficiency_figure(air).unwrap(),
    ] {
        std::fs::write(out.join(&fig.file), bytes).expect("write");
        println!("{}: {}", fig.file, fig.caption);
        for n in &fig.numbers {
            println!("  {} = {:.4} {} ({})", n.key, n.value, n.unit, n.meaning);
        }
    }
}
