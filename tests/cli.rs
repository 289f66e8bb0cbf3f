//! The `erhu` command line: outputs in the documented shapes, clear errors for bad input,
//! and no half-written files.

use std::process::Command;

fn erhu(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_erhu"))
        .args(args)
        .output()
        .expect("run erhu")
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn modes_json_has_the_documented_keys() {
    let o = erhu(&["modes", "--mesh", "coarse", "--max-freq", "600", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert!(rows.len() >= 10);
    let parts = [
        "inner_string",
        "outer_string",
        "nut",
        "neck",
        "pegs",
        "skin",
        "soundbox",
        "bridge",
        "suppressor",
    ];
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r["index"].as_u64().unwrap() as usize, i);
        assert!(r["freq_hz"].as_f64().unwrap() > 0.0);
        assert!(r["damping_ratio"].as_f64().unwrap() > 0.0);
        assert!(parts.contains(&r["dominant"].as_str().unwrap()));
        let f = r["fractions"].as_object().unwrap();
        assert_eq!(f.len(), parts.len());
        let sum: f64 = f.values().map(|v| v.as_f64().unwrap()).sum();
        assert!((sum - 1.0).abs() < 1e-9);
    }
    let freqs: Vec<f64> = rows
        .iter()
        .map(|r| r["freq_hz"].as_f64().unwrap())
        .collect();
    assert!(freqs.windows(2).all(|w| w[0] <= w[1]) && *freqs.last().unwrap() <= 600.0);
}

#[test]
fn bad_flags_and_values_fail_clearly() {
    for (args, needle) in [
        (vec!["modes", "--bogus"], "--bogus"),
        (
            vec!["modes", "--max-freq", "-3"],
            "above 0 and at most 40000 Hz",
        ),
        (
            vec!["modes", "--max-freq", "1e9"],
            "above 0 and at most 40000 Hz",
        ),
        (vec!["modes", "--max-freq", "abc"], "not a number"),
        (vec!["modes", "--tol", "0"], "between 0 and 1"),
        (vec!["modes", "--mesh", "tiny"], "coarse"),
        (vec!["reduce", "--mesh", "coarse"], "--out"),
        (vec!["render"], "--out"),
        (vec!["frobnicate"], "unrecognized subcommand"),
    ] {
        let o = erhu(&args);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(
            stderr(&o).contains(needle),
            "{args:?}: stderr lacks `{needle}`:\n{}",
            stderr(&o)
        );
    }
}

#[test]
fn reduce_to_an_unwritable_place_fails_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("no/such/dir/erhu.asset");
    let o = erhu(&[
        "reduce",
        "--mesh",
        "coarse",
        "--max-freq",
        "2000",
        "--validation-freq",
        "500",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("erhu.asset"), "{}", stderr(&o));
    assert!(!out.exists() && !out.with_extension("partial").exists());
}

#[test]
fn reduce_writes_a_loadable_asset() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("coarse.asset");
    let o = erhu(&[
        "reduce",
        "--mesh",
        "coarse",
        "--max-freq",
        "3000",
        "--validation-freq",
        "1000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = erhu::modal::asset::ModalAsset::load(&out).unwrap();
    assert_eq!(a.max_freq_hz, 3000.0);
    assert!(
        a.body
            .omega
            .iter()
            .all(|w| w / std::f64::consts::TAU <= 3000.0)
    );
}

#[test]
fn export_writes_matrix_market_and_a_dof_map() {
    let dir = tempfile::tempdir().unwrap();
    let o = erhu(&[
        "export",
        "--mesh",
        "coarse",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let k = std::fs::read_to_string(dir.path().join("K.mtx")).unwrap();
    assert!(k.starts_with("%%MatrixMarket matrix coordinate real symmetric"));
    let size_line = k.lines().find(|l| !l.starts_with('%')).unwrap();
    let n: usize = size_line
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    for f in ["M.mtx", "C.mtx"] {
        assert!(
            std::fs::read_to_string(dir.path().join(f))
                .unwrap()
                .contains(&format!("{n} {n} "))
        );
    }
    let dofs = std::fs::read_to_string(dir.path().join("dofs.csv")).unwrap();
    assert_eq!(
        dofs.lines().count(),
        n + 1,
        "one row per equation plus the header"
    );
}

#[test]
fn radiate_writes_a_transfer_per_microphone() {
    let dir = tempfile::tempdir().unwrap();
    let o = erhu(&[
        "radiate",
        "--mesh",
        "coarse",
        "--freq-range",
        "200:2000",
        "--points",
        "4",
        "--mic",
        "0,0,1",
        "--mic",
        "0.5,0,0.8",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("transfer.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 2 * 6 + 2, "{header:?}");
    assert!(header.contains(&"mic1_coupled_db") && header.contains(&"receiver_in_vacuo_db"));
    assert!(header.contains(&"mic1_realtime_db"), "{header:?}");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 4);
    assert!((rows[0][0] - 200.0).abs() < 1e-6 && (rows[3][0] - 2000.0).abs() < 1e-3);
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
    let png = std::fs::read(dir.path().join("transfer.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
}

#[test]
fn radiate_refuses_bad_microphones_and_ranges_and_writes_nothing() {
    for (extra, needle) in [
        (vec!["--mic", "0,0,-0.05"], "inside the soundbox"),
        (vec!["--mic", "0.01,0.01,0.001"], "within 5 mm of its skin"),
        (vec!["--mic", "0,0"], "not X,Y,Z"),
        (vec!["--mic", "0,nan,1"], "within 100 m"),
        (vec!["--freq-range", "5000:100"], "out of order"),
        (vec!["--freq-range", "100"], "not LO:HI"),
        (vec!["--freq-range", "0:100"], "positive frequency"),
        (vec!["--points", "1"], "1 is not in 2..=5000"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let mut args = vec![
            "radiate",
            "--mesh",
            "coarse",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra.iter());
        let o = erhu(&args);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(
            stderr(&o).contains(needle),
            "{args:?}: stderr lacks `{needle}`:\n{}",
            stderr(&o)
        );
        assert!(!out.join("transfer.csv").exists() && !out.join("transfer.png").exists());
    }
}

#[test]
fn modes_in_air_list_the_air_s_share_and_each_mode_s_radiation() {
    let o = erhu(&[
        "modes",
        "--mesh",
        "coarse",
        "--max-freq",
        "900",
        "--air",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert!(rows.len() >= 20, "{} modes", rows.len());
    let mut radiating = 0;
    for r in rows {
        let f = r["fractions"].as_object().unwrap();
        assert!(f.contains_key("air"), "{r}");
        let sum: f64 = f.values().map(|v| v.as_f64().unwrap()).sum();
        assert!((sum - 1.0).abs() < 1e-9, "{r}");
        assert!(f.contains_key(r["dominant"].as_str().unwrap()));
        // Passive air: no mode gains energy from it (rounding aside).
        let eta = r["radiation_loss_factor"].as_f64().unwrap();
        assert!(eta > -1e-9, "{r}");
        if eta > 1e-5 {
            radiating += 1;
        }
    }
    // The soundbox modes at 728 and 949 Hz radiate; the strings' barely do.
    assert!(radiating >= 2, "{radiating} radiating modes");
    let freqs: Vec<f64> = rows
        .iter()
        .map(|r| r["freq_hz"].as_f64().unwrap())
        .collect();
    assert!(freqs.windows(2).all(|w| w[0] <= w[1]) && *freqs.last().unwrap() <= 900.0);
    let bad = erhu(&["modes", "--mesh", "coarse", "--air-size", "5"]);
    assert!(
        !bad.status.success() && stderr(&bad).contains("--air"),
        "{}",
        stderr(&bad)
    );
}

#[test]
fn render_in_air_needs_an_asset_with_the_air() {
    let dir = tempfile::tempdir().unwrap();
    let wav = dir.path().join("air.wav");
    let o = erhu(&[
        "render",
        "--string",
        "inner",
        "--duration",
        "0.2",
        "--medium",
        "air",
        "--out",
        wav.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(wav.exists());

    let asset = dir.path().join("vacuum.asset");
    let o = erhu(&[
        "reduce",
        "--mesh",
        "coarse",
        "--max-freq",
        "3000",
        "--validation-freq",
        "200",
        "--no-air",
        "--out",
        asset.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let refused = dir.path().join("refused.wav");
    let o = erhu(&[
        "render",
        "--asset",
        asset.to_str().unwrap(),
        "--medium",
        "air",
        "--duration",
        "0.2",
        "--out",
        refused.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no air"), "{}", stderr(&o));
    assert!(!refused.exists(), "nothing half-written");
}

#[test]
fn render_hears_microphones_one_channel_each() {
    let dir = tempfile::tempdir().unwrap();
    let wav = dir.path().join("mics.wav");
    let probe = dir.path().join("mics.csv");
    let o = erhu(&[
        "render",
        "--string",
        "inner",
        "--duration",
        "0.3",
        "--output",
        "mic",
        "--mic",
        "0,0,1",
        "--mic",
        "0.5,0,0.8",
        "--probe",
        probe.to_str().unwrap(),
        "--out",
        wav.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("Pa"), "{}", stderr(&o));
    let mut reader = hound::WavReader::open(&wav).unwrap();
    assert_eq!(reader.spec().channels, 2);
    let samples: Vec<f32> = reader.samples::<f32>().map(|s| s.unwrap()).collect();
    assert_eq!(samples.len(), 2 * (0.3 * 48_000.0) as usize);
    assert!(samples.iter().all(|s| s.is_finite()));
    // Peak-normalised together: the louder channel reaches -1 dBFS, both sound.
    let peak = |c: usize| {
        samples
            .iter()
            .skip(c)
            .step_by(2)
            .fold(0.0f32, |m, s| m.max(s.abs()))
    };
    let (a, b) = (peak(0), peak(1));
    assert!((a.max(b) - 10f32.powf(-1.0 / 20.0)).abs() < 1e-3, "{a} {b}");
    assert!(a.min(b) > 0.1 * a.max(b), "{a} {b}");
    let text = std::fs::read_to_string(&probe).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.ends_with(",receiver_vel,pressure_0,pressure_1"),
        "{header}"
    );
    let row: Vec<&str> = text.lines().nth(1000).unwrap().split(',').collect();
    assert_eq!(row.len(), header.split(',').count());
}

#[test]
fn render_refuses_microphones_it_cannot_hear_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let wav = dir.path().join("refused.wav");
    for (args, says) in [
        (&["--output", "mic", "--medium", "vacuum"][..], "air"),
        (&["--mic", "0,0,0.01"][..], "inside"),
        (&["--mic", "1,2"][..], "X,Y,Z"),
        (&["--mic", "0,0,nan"][..], "finite"),
        (
            &["--model", "kishi", "--output", "bridge", "--mic", "0,0,1"][..],
            "coupled",
        ),
        (&["--mic", "0,0,100"][..], "beyond"),
    ] {
        let mut all = vec![
            "render",
            "--duration",
            "0.1",
            "--out",
            wav.to_str().unwrap(),
        ];
        all.extend_from_slice(args);
        let o = erhu(&all);
        assert!(!o.status.success(), "{args:?} was accepted");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(!wav.exists(), "{args:?}: nothing half-written");
    }
}
