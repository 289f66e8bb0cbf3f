//! The plugin's tuning as the editor loads it and the state keeps it: Scala files loaded
//! from disk, a malformed one refused with its reason and the tuning unchanged, the files
//! restored from a saved state, and a corrupt saved tuning kept (not lost) while equal
//! temperament plays. The notes' pitches in a real host are `tests/hosts/host_tests.py`'s.

use erhu::plugin::editor::{ScalaKind, load_scala_file};
use erhu::plugin::tuning::{ScalaFile, TuningFiles, TuningStore};
use nice_plug::params::persist::PersistentField;

fn tet31() -> String {
    let mut s = String::from("! 31-tet.scl\n31-tone equal temperament\n31\n");
    for i in 1..=31 {
        s.push_str(&format!("{:.5}\n", 1200.0 * f64::from(i) / 31.0));
    }
    s
}

fn file(name: &str, text: &str) -> ScalaFile {
    ScalaFile {
        name: name.into(),
        text: text.into(),
    }
}

#[test]
fn a_scale_loaded_from_disk_reaches_the_audio_thread() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("31-tet.scl");
    std::fs::write(&path, tet31()).unwrap();
    let store = TuningStore::default();
    load_scala_file(&store, ScalaKind::Scale, &path).unwrap();
    let table = store
        .take_latest()
        .expect("a key table for the audio thread");
    assert!((table.hz(70).unwrap() / 440.0 - (1.0f64 / 31.0).exp2()).abs() < 1e-8);
    assert!(store.take_latest().is_none(), "taken once");
    assert_eq!(store.files().scale.unwrap().name, "31-tet.scl");
    assert_eq!(store.files().describe(), "31-tet.scl");
}

/// Each malformed file is refused with a reason naming it, and the tuning is what it was:
/// the files, and no new table for the audio thread.
#[test]
fn malformed_scala_files_are_refused_and_the_tuning_is_kept() {
    let store = TuningStore::default();
    store
        .load(TuningFiles {
            scale: Some(file("31-tet.scl", &tet31())),
            keymap: None,
        })
        .unwrap();
    store.take_latest();
    let before = store.files();
    let bad_scales = [
        ("count.scl", "too few\n3\n100.0\n200.0\n", "announced"),
        ("zero.scl", "zero ratio\n2\n0/1\n2/1\n", "positive"),
        ("negative.scl", "negative\n2\n-3/2\n2/1\n", "ratio"),
        ("words.scl", "words\n2\nfifth\n2/1\n", "not a ratio"),
        ("empty.scl", "", "empty"),
    ];
    for (name, text, why) in bad_scales {
        let refused = store
            .load(TuningFiles {
                scale: Some(file(name, text)),
                keymap: None,
            })
            .unwrap_err();
        assert!(
            refused.contains(name) && refused.contains(why),
            "{name}: {refused}"
        );
        assert_eq!(store.files(), before, "{name} left the tuning as it was");
        assert!(store.take_latest().is_none(), "{name} sent no table");
    }
    let bad_maps = [
        (
            "short.kbm",
            "12\n0\n127\n60\n69\n440.0\n12\n0\n",
            "ends before",
        ),
        ("freq.kbm", "0\n0\n127\n60\n69\n-440\n12\n", "frequency"),
        (
            "degree.kbm",
            "1\n0\n127\n60\n60\n261.6\n31\n40\n",
            "degree 40",
        ),
    ];
    for (name, text, why) in bad_maps {
        let mut files = before.clone();
        files.keymap = Some(file(name, text));
        let refused = store.load(files).unwrap_err();
        assert!(refused.contains(why), "{name}: {refused}");
        assert_eq!(store.files(), before, "{name} left the tuning as it was");
    }
    let lone_map = TuningFiles {
        scale: None,
        keymap: Some(file("a.kbm", "0\n0\n127\n60\n69\n440.0\n12\n")),
    };
    assert!(store.load(lone_map).unwrap_err().contains("needs a scale"));
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.scl");
    let refused = load_scala_file(&store, ScalaKind::Scale, &missing).unwrap_err();
    assert!(refused.contains("cannot read"), "{refused}");
    assert_eq!(store.files(), before);
}

/// The state keeps the files as text: saved and restored (as a host does through the
/// persistent field), the same tuning plays. A corrupt saved tuning is kept as it was,
/// so saving again loses nothing, and equal temperament plays with the reason shown.
#[test]
fn the_state_round_trips_the_tuning_and_keeps_a_corrupt_one() {
    let saved = TuningStore::default();
    let kbm = "0\n0\n127\n60\n69\n432.0\n31\n";
    saved
        .load(TuningFiles {
            scale: Some(file("31-tet.scl", &tet31())),
            keymap: Some(file("432.kbm", kbm)),
        })
        .unwrap();
    let json = saved.map(serde_json::to_string).unwrap();
    let restored = TuningStore::default();
    restored.set(serde_json::from_str(&json).unwrap());
    assert_eq!(restored.files(), saved.files());
    assert!(restored.problem().is_none());
    let table = restored.take_latest().unwrap();
    assert_eq!(table.hz(69), Some(432.0), "the map's reference");
    assert_eq!(restored.files().describe(), "31-tet.scl mapped by 432.kbm");

    let corrupt = TuningFiles {
        scale: Some(file("hand-edited.scl", "broken\n5\n1.0\n")),
        keymap: None,
    };
    let store = TuningStore::default();
    store.set(corrupt.clone());
    assert_eq!(store.files(), corrupt, "kept as the user had it");
    assert!(store.problem().unwrap().contains("hand-edited.scl"));
    let table = store.take_latest().unwrap();
    assert!(
        (table.hz(81).unwrap() - 880.0).abs() < 1e-9,
        "equal temperament plays"
    );
    let again = store.map(serde_json::to_string).unwrap();
    assert_eq!(
        serde_json::from_str::<TuningFiles>(&again).unwrap(),
        corrupt
    );
}
