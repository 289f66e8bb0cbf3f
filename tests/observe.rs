//! `offline::observe`: the observed render is the coupled render sample for sample, the
//! string's shape passes through the bow point's probe displacement, and lifting the bow
//! lets the string ring down.

use erhu::engine::voice::Model;
use erhu::modal::asset::ModalAsset;
use erhu::model::StringId;
use erhu::offline::observe::{ObserveError, render_observed, string_deflection};
use erhu::offline::render::{ProbeRow, RenderSettings, render};

fn settings(string: StringId) -> RenderSettings {
    RenderSettings {
        string,
        duration: 0.05,
        ..RenderSettings::paper(Model::Coupled)
    }
}

#[test]
fn observed_render_matches_render_and_the_shape_meets_the_bow_point() {
    let asset = ModalAsset::embedded();
    for string in StringId::BOTH {
        let s = settings(string);
        let mut plain: Vec<ProbeRow> = Vec::new();
        render(&asset, &s, |r| plain.push(*r)).unwrap();
        let bow_x = asset.strings[string.index()].paper_bow_distance;
        let mut observed: Vec<ProbeRow> = Vec::new();
        let mut worst: f64 = 0.0;
        render_observed(&asset, &s, None, |r, model| {
            observed.push(*r);
            let d = string_deflection(model, string, bow_x);
            worst = worst
                .max((d[0] - r.disp[0]).abs())
                .max((d[1] - r.disp[1]).abs());
            assert!((model.length(string) - asset.strings[string.index()].length).abs() < 1e-12);
        })
        .unwrap();
        assert_eq!(plain, observed, "{string:?}");
        // The same modal sum, evaluated the same way: equal to rounding.
        let peak = plain
            .iter()
            .map(|r| r.disp[0].abs().max(r.disp[1].abs()))
            .fold(0.0, f64::max);
        assert!(
            worst <= 1e-9 * peak,
            "{string:?}: shape off the probe by {worst} (peak {peak})"
        );
    }
}

#[test]
fn a_lifted_bow_lets_the_string_ring_down() {
    let asset = ModalAsset::embedded();
    let s = RenderSettings {
        duration: 0.4,
        ..settings(StringId::Outer)
    };
    let mut rows: Vec<ProbeRow> = Vec::new();
    render_observed(&asset, &s, Some(0.1), |r, _| rows.push(*r)).unwrap();
    let lift = (0.1 * s.sample_rate) as usize;
    assert!(rows[lift + 10..].iter().all(|r| r.friction == 0.0));
    let energy = |a: usize, b: usize| {
        rows[a..b]
            .iter()
            .map(|r| r.vel[0].powi(2) + r.vel[1].powi(2))
            .sum::<f64>()
    };
    let w = (0.05 * s.sample_rate) as usize;
    let (early, late) = (
        energy(lift + 100, lift + 100 + w),
        energy(rows.len() - w, rows.len()),
    );
    assert!(late < early && late > 0.0, "ring-down {early} -> {late}");
}

#[test]
fn observed_renders_refuse_other_models_and_moving_fingers() {
    let asset = ModalAsset::embedded();
    let kishi = RenderSettings {
        model: Model::Kishi,
        ..settings(StringId::Outer)
    };
    assert_eq!(
        render_observed(&asset, &kishi, None, |_, _| {}),
        Err(ObserveError::NotCoupled)
    );
    let long = RenderSettings {
        duration: 601.0,
        ..settings(StringId::Outer)
    };
    assert!(matches!(
        render_observed(&asset, &long, None, |_, _| {}),
        Err(ObserveError::Render(_))
    ));
    let low = RenderSettings {
        freq_hz: Some(400.0),
        ..settings(StringId::Outer)
    };
    assert!(matches!(
        render_observed(&asset, &low, None, |_, _| {}),
        Err(ObserveError::Render(_))
    ));
}
