//! Which modes of the body in air the air's resistance couples: from the asset's fields, the
//! radiation resistance between modes k and l, `D_kl = Re ∫A_k A_l* dΩ / ρc` (the far fields
//! per unit modal velocity, each at its own frequency; `D_kk = 2 ζ_rad ω_k`), the pairs
//! whose cross term, weighted by how far their responses overlap in frequency
//! (`2√(σ_k σ_l)/|σ_k + σ_l − jΔω|`, σ = ζω), is at least `τ √(D_kk D_ll)`, and the clusters
//! they join (connected components): what an engine that coupled the modes' damping would
//! have to solve together. At low `ka` every mode radiates as a monopole and `D` is nearly
//! of rank one: the weight is what leaves only the pairs close in frequency.
//! `cargo run --release --example cross_damping_pairs` (the embedded asset).

use erhu::modal::asset::ModalAsset;
use erhu::modal::multipole::{Scratch, sphere_points};
use faer::c64;
use std::f64::consts::TAU;

fn main() {
    let asset = ModalAsset::embedded();
    let air = asset.air().expect("the embedded asset has the air");
    let body = &air.body;
    let [lo, hi] = air.band_hz;
    let directions = sphere_points(700, 1.0);
    let weight = 4.0 * std::f64::consts::PI / directions.len() as f64;
    let rho_c = air.density * air.sound_speed;
    let mut scratch = Scratch::default();
    let modes: Vec<usize> = (0..body.omega.len())
        .filter(|&k| {
            let f = body.omega[k] / TAU;
            (lo..=hi).contains(&f) && air.fields[k].degree > 0
        })
        .collect();
    let far: Vec<Vec<c64>> = modes
        .iter()
        .map(|&k| {
            directions
                .iter()
                .map(|&u| air.fields[k].far_field(air.radius, u, &mut scratch))
                .collect()
        })
        .collect();
    let n = modes.len();
    let d = |i: usize, j: usize| -> c64 {
        far[i]
            .iter()
            .zip(&far[j])
            .map(|(x, y)| x * y.conj())
            .sum::<c64>()
            * weight
            / rho_c
    };
    let diag: Vec<f64> = (0..n).map(|i| d(i, i).re).collect();
    let mut worst_diag: f64 = 0.0;
    for (i, &k) in modes.iter().enumerate() {
        let loss = 2.0 * air.radiation_damping[k] * body.omega[k];
        if loss > 1e-9 * diag.iter().cloned().fold(0.0, f64::max) {
            worst_diag = worst_diag.max((diag[i] / loss - 1.0).abs());
        }
    }
    println!(
        "{n} radiating modes in the band; the fields' D_kk against 2 ζ_rad ω: worst {worst_diag:.3}"
    );
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let v = d(i, j);
            let scale = (diag[i] * diag[j]).sqrt();
            // What the cross term does to a struck body's energy, against the two diagonals':
            // its response overlaps theirs over `|σ_k + σ_l − jΔω|`, theirs over 2σ each.
            let (a, b) = (modes[i], modes[j]);
            let (sa, sb) = (
                body.damping_default[a] * body.omega[a],
                body.damping_default[b] * body.omega[b],
            );
            let overlap =
                2.0 * (sa * sb).sqrt() / c64::new(sa + sb, body.omega[a] - body.omega[b]).norm();
            if scale > 0.0 {
                pairs.push((v.re / scale * overlap, v.im / scale * overlap, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
    for tau in [0.3, 0.1, 0.03] {
        let kept: Vec<_> = pairs.iter().filter(|p| p.0.abs() >= tau).collect();
        // Connected components by union-find.
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        for &&(_, _, i, j) in &kept {
            let (a, b) = (root(&mut parent, i), root(&mut parent, j));
            parent[a] = b;
        }
        let mut sizes = std::collections::BTreeMap::new();
        for i in 0..n {
            let r = root(&mut parent, i);
            *sizes.entry(r).or_insert(0usize) += 1;
        }
        let mut clusters: Vec<usize> = sizes.values().cloned().filter(|&s| s > 1).collect();
        clusters.sort_unstable_by(|a, b| b.cmp(a));
        let in_clusters: usize = clusters.iter().sum();
        let dense: usize = clusters.iter().map(|s| s * s).sum();
        println!(
            "τ {tau}: {} pairs, {in_clusters} modes in {} clusters of sizes {clusters:?} ({dense} entries dense)",
            kept.len(),
            clusters.len()
        );
    }
    println!("the strongest pairs (Re and Im over √(D_kk D_ll), weighted):");
    for &(re, im, i, j) in pairs.iter().take(12) {
        let (a, b) = (modes[i], modes[j]);
        println!(
            "  {:.0} Hz ({}) / {:.0} Hz ({}): {re:+.3} {im:+.3}j",
            body.omega[a] / TAU,
            body.dominant[a],
            body.omega[b] / TAU,
            body.dominant[b]
        );
    }
}
