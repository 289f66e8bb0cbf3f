//! The numbers of figs. 13 and 17-19 from the paper-default renders (1 s), without writing
//! any figure: `cargo run --release --example figure_numbers`.
use erhu::figures::FigureOptions;
use erhu::figures::bowed::{Runs, bow_point_figure, receiver_figure, snapshots_figure};
use erhu::modal::asset::ModalAsset;
use erhu::model::StringId;

fn main() {
    let asset = ModalAsset::embedded();
    let o = FigureOptions::default();
    let a4 = Runs::render(&asset, StringId::Outer, &o).expect("A4 renders");
    let d4 = Runs::render(&asset, StringId::Inner, &o).expect("D4 renders");
    let figs = [
        snapshots_figure(&a4),
        bow_point_figure(&d4),
        receiver_figure(&d4, true, false),
        receiver_figure(&d4, false, true),
    ];
    for f in figs {
        let (_, fig) = f.expect("figure");
        println!("## {}\n{}", fig.file, fig.caption);
        for n in &fig.numbers {
            println!("  {} = {}", n.key, n.value);
        }
    }
}
