//! The skin driven as a piston (the walls still) by the BEM, on the coarse body, against the
//! compact law without and with the faces' shadows fitted to it (`modal::shadow`): dB
//! against the BEM on a half circle 1 m from the box's middle, from the skin's axis (0°)
//! to the back's (180°), at quarter-octave frequencies to 6 kHz.
//! `cargo run --release --example air_piston_shadow`

use erhu::acoustics::{Air, LinearSpace, Radiation};
use erhu::modal::air::{AirGrid, air_grid};
use erhu::modal::compact::{CompactSources, faces};
use erhu::modal::shadow::{Piston, fit, fit_frequencies, fit_points};
use erhu::model::{ErhuModel, MeshSize};
use faer::c64;
use nalgebra::Vector3;

fn main() {
    let model = ErhuModel::paper(MeshSize::Coarse);
    let grid = air_grid(&model, AirGrid::Structural).unwrap();
    let air = Air::default();
    let dims = &model.dimensions;
    let centres = CompactSources::face_centres_of([0.0; 3], dims.box_depth);
    let volume = faces(&grid, 0.0, centres, &|_| Vector3::new(0.0, 0.0, 1.0)).volume[0];
    let plain = CompactSources::new(
        vec![volume],
        vec![0.0],
        [0.0; 3],
        dims.box_depth,
        1.5 * 3f64.sqrt() * dims.hex_radius().powi(2),
        air.sound_speed,
    );
    let piston = Piston {
        volume,
        skin_centre: plain.skin_centre,
        back_centre: plain.back_centre,
        tube_length: plain.tube_length,
        tube_area: plain.tube_area,
    };
    let space = LinearSpace::new(grid);
    let middle = [0.0, 0.0, -0.5 * dims.box_depth];
    let pressures = |frequency: f64, points: &[[f64; 3]]| -> Vec<c64> {
        let bem = Radiation::new(&space, air, frequency).unwrap();
        let jump = bem
            .jump_for_normal_velocity(|_, n| c64::new(n.z, 0.0))
            .unwrap();
        points
            .iter()
            .map(|x| bem.pressure(&jump, Vector3::from(*x)).unwrap())
            .collect()
    };
    let frequencies = fit_frequencies(f64::INFINITY);
    let points = fit_points(middle);
    let field: Vec<Vec<c64>> = frequencies.iter().map(|&f| pressures(f, &points)).collect();
    let got = fit(&piston, &frequencies, &points, &field, air).unwrap();
    println!("{got:#?}");
    let c = air.sound_speed;
    for (name, s) in [("skin", got.shadows.skin), ("back", got.shadows.back)] {
        println!(
            "{name}: length {:.2} cm, corner {:.0} Hz, beta {:.2}",
            s.length * 100.0,
            1.0 / (std::f64::consts::TAU * s.tau),
            s.strength(c)
        );
    }
    let shadowed = plain
        .clone()
        .with_shadows(got.shadows, got.tube_length, air.sound_speed);
    let half: Vec<[f64; 3]> = points[..13].to_vec();
    let all: Vec<f64> = (0..24).map(|i| 160.0 * 2f64.powf(i as f64 / 4.0)).collect();
    for (name, law) in [
        ("without shadows", &plain),
        ("with the fitted shadows", &shadowed),
    ] {
        println!("{name}, dB against the BEM");
        print!("{:>6} |", "Hz");
        for i in 0..13 {
            print!(" {:5.0}", 15.0 * i as f64);
        }
        println!();
        for &f in &all {
            let bem = pressures(f, &half);
            print!("{f:6.0} |");
            for (x, b) in half.iter().zip(&bem) {
                let l = law.transfer(0, std::f64::consts::TAU * f, *x, air);
                print!(" {:+5.1}", 20.0 * (l.norm() / b.norm()).log10());
            }
            println!();
        }
    }
}
