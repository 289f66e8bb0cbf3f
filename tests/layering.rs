//! The rooms' layering as `lib.rs` and `docs/architecture.md` state it: each module imports
//! only the rooms above it. Read from the sources, so a new `use` that breaks the layering
//! fails here rather than in a reviewer's head.

use std::path::Path;

/// Each room and the rooms it must not import.
const FORBIDDEN: [(&str, &[&str]); 8] = [
    (
        "fem",
        &[
            "acoustics",
            "model",
            "modal",
            "engine",
            "offline",
            "validation",
            "figures",
            "plugin",
        ],
    ),
    (
        "acoustics",
        &[
            "model",
            "modal",
            "engine",
            "offline",
            "validation",
            "figures",
            "plugin",
        ],
    ),
    (
        "model",
        &[
            "modal",
            "engine",
            "offline",
            "validation",
            "figures",
            "plugin",
        ],
    ),
    (
        "modal",
        &["engine", "offline", "validation", "figures", "plugin"],
    ),
    (
        "engine",
        &[
            "fem",
            "acoustics",
            "offline",
            "validation",
            "figures",
            "plugin",
        ],
    ),
    ("offline", &["validation", "figures", "plugin"]),
    ("validation", &["offline", "figures", "plugin"]),
    (
        "plugin",
        &["fem", "acoustics", "offline", "validation", "figures"],
    ),
];

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn each_room_imports_only_the_rooms_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut broken = Vec::new();
    for (room, forbidden) in FORBIDDEN {
        let mut files = Vec::new();
        sources(&src.join(room), &mut files);
        assert!(!files.is_empty(), "no sources for {room}");
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            for (n, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                for other in forbidden {
                    if code.contains(&format!("crate::{other}::"))
                        || code.contains(&format!("crate::{other};"))
                        || code.contains(&format!("crate::{other}}}"))
                    {
                        broken.push(format!("{}:{}: {room} uses {other}", file.display(), n + 1));
                    }
                }
            }
        }
    }
    assert!(broken.is_empty(), "{broken:#?}");
}
