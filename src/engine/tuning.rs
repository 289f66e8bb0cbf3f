//! Microtuning from Scala files: a scale (`.scl`: its degrees' pitches within a period, as
//! cents or ratios) and a keyboard mapping (`.kbm`: which MIDI key plays which degree, and
//! the reference key's frequency), the formats of the Scala program (Manuel Op de Coul),
//! which most microtonal software reads. Parsed strictly: a count that does not match, a
//! zero or negative ratio, or a line that is not a pitch is refused with its line number.

/// A scale: each degree's pitch above the tonic (cents), the last the period (usually the
/// octave), as `.scl` lists them (degree 0, the tonic, implied).
#[derive(Clone, Debug, PartialEq)]
pub struct Scale {
    pub description: String,
    pub cents: Vec<f64>,
}

/// Which key plays which degree: keys `first..=last` map in `map` (`None`: the key is
/// silent) from `middle` (degree 0), and `reference` sounds `reference_hz`.
#[derive(Clone, Debug, PartialEq)]
pub struct Keymap {
    pub first: u8,
    pub last: u8,
    pub middle: u8,
    pub reference: u8,
    pub reference_hz: f64,
    /// The degree the mapping repeats at (the period's); `map.len()` keys a repetition.
    pub octave_degree: usize,
    pub map: Vec<Option<usize>>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScalaError {
    #[error("line {line}: {what}")]
    Line { line: usize, what: String },
    #[error("{0}")]
    File(String),
}

fn err(line: usize, what: impl Into<String>) -> ScalaError {
    ScalaError::Line {
        line,
        what: what.into(),
    }
}

/// The lines that are not comments (`!`), with their 1-based numbers.
fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim_start().starts_with('!'))
}

/// One pitch of a `.scl`: cents if it has a period, else a ratio `a/b` or a whole number;
/// anything after the first whitespace is a comment.
fn pitch_cents(line: usize, text: &str) -> Result<f64, ScalaError> {
    let word = text
        .split_whitespace()
        .next()
        .ok_or_else(|| err(line, "an empty pitch"))?;
    if word.contains('.') {
        let c: f64 = word
            .parse()
            .map_err(|_| err(line, format!("{word:?} is not a number of cents")))?;
        if !c.is_finite() {
            return Err(err(
                line,
                format!("{word:?} is not a finite number of cents"),
            ));
        }
        return Ok(c);
    }
    let (num, den) = match word.split_once('/') {
        Some((a, b)) => (a, b),
        None => (word, "1"),
    };
    let parse = |s: &str| {
        s.parse::<u64>()
            .map_err(|_| err(line, format!("{word:?} is not a ratio of whole numbers")))
    };
    let (n, d) = (parse(num)?, parse(den)?);
    if n == 0 || d == 0 {
        return Err(err(line, format!("{word:?}: a ratio must be positive")));
    }
    Ok(1200.0 * (n as f64 / d as f64).log2())
}

impl Scale {
    /// Parses a `.scl` file's text.
    pub fn parse(text: &str) -> Result<Self, ScalaError> {
        let mut it = lines(text);
        let (_, description) = it
            .next()
            .ok_or_else(|| ScalaError::File("an empty scale file".into()))?;
        let (line, count) = it
            .next()
            .ok_or_else(|| ScalaError::File("no count of notes".into()))?;
        let count: usize = count
            .split_whitespace()
            .next()
            .and_then(|w| w.parse().ok())
            .ok_or_else(|| err(line, format!("{count:?} is not a count of notes")))?;
        if count == 0 || count > 1024 {
            return Err(err(line, format!("{count} notes: a scale has 1 to 1024")));
        }
        let mut cents = Vec::with_capacity(count);
        for (line, text) in it {
            if text.trim().is_empty() {
                continue;
            }
            if cents.len() == count {
                return Err(err(
                    line,
                    format!("more pitches than the {count} announced"),
                ));
            }
            cents.push(pitch_cents(line, text)?);
        }
        if cents.len() != count {
            return Err(ScalaError::File(format!(
                "{} pitches, {count} announced",
                cents.len()
            )));
        }
        let period = cents[count - 1];
        if period <= 0.0 {
            return Err(ScalaError::File(format!(
                "the period ({period} cents) must be above the tonic"
            )));
        }
        Ok(Self {
            description: description.trim().to_string(),
            cents,
        })
    }

    /// The period (cents): the scale's last degree.
    pub fn period(&self) -> f64 {
        self.cents[self.cents.len() - 1]
    }

    /// Degree `d` (any integer, 0 the tonic) above the tonic, in cents, periods included.
    pub fn degree_cents(&self, d: i64) -> f64 {
        let n = self.cents.len() as i64;
        let (periods, step) = (d.div_euclid(n), d.rem_euclid(n));
        let within = if step == 0 {
            0.0
        } else {
            self.cents[step as usize - 1]
        };
        periods as f64 * self.period() + within
    }
}

impl Keymap {
    /// The mapping Scala assumes without a `.kbm`: every key, degree 0 on middle C (60), A4
    /// (69) sounding `a4_hz`, the mapping repeating every `degrees` keys.
    pub fn linear(degrees: usize, a4_hz: f64) -> Self {
        Self {
            first: 0,
            last: 127,
            middle: 60,
            reference: 69,
            reference_hz: a4_hz,
            octave_degree: degrees,
            map: (0..degrees).map(Some).collect(),
        }
    }

    /// Parses a `.kbm` file's text.
    pub fn parse(text: &str) -> Result<Self, ScalaError> {
        let mut it = lines(text).filter(|(_, l)| !l.trim().is_empty());
        let mut field = |name: &str| -> Result<(usize, String), ScalaError> {
            let (line, l) = it.next().ok_or_else(|| {
                ScalaError::File(format!("the keyboard map ends before its {name}"))
            })?;
            let word = l.split_whitespace().next().unwrap_or("").to_string();
            Ok((line, word))
        };
        let whole =
            |(line, w): (usize, String), name: &str, max: usize| -> Result<usize, ScalaError> {
                w.parse::<usize>()
                    .ok()
                    .filter(|&v| v <= max)
                    .ok_or_else(|| err(line, format!("{w:?} is not a {name} (0 to {max})")))
            };
        let size = whole(field("map size")?, "map size", 1024)?;
        let first = whole(field("first key")?, "MIDI key", 127)? as u8;
        let last = whole(field("last key")?, "MIDI key", 127)? as u8;
        let middle = whole(field("middle key")?, "MIDI key", 127)? as u8;
        let reference = whole(field("reference key")?, "MIDI key", 127)? as u8;
        let (line, w) = field("reference frequency")?;
        let reference_hz: f64 = w
            .parse()
            .ok()
            .filter(|f: &f64| f.is_finite() && *f > 0.0 && *f <= 40_000.0)
            .ok_or_else(|| {
                err(
                    line,
                    format!("{w:?} is not a frequency (above 0, at most 40 kHz)"),
                )
            })?;
        let octave_degree = whole(field("octave degree")?, "scale degree", 1024)?;
        if first > last {
            return Err(ScalaError::File(format!(
                "the first key {first} is above the last {last}"
            )));
        }
        let mut map = Vec::with_capacity(size);
        for _ in 0..size {
            let (line, w) = field("mapping")?;
            map.push(if w == "x" || w == "X" {
                None
            } else {
                Some(whole((line, w), "scale degree or x", 1024)?)
            });
        }
        if let Some((line, _)) = it.next() {
            return Err(err(
                line,
                format!("more mappings than the {size} announced"),
            ));
        }
        if size > 0 && octave_degree == 0 {
            return Err(ScalaError::File("the octave degree must be above 0".into()));
        }
        Ok(Self {
            first,
            last,
            middle,
            reference,
            reference_hz,
            octave_degree,
            map,
        })
    }

    /// The scale degree `key` plays (periods included), or `None` if it is silent.
    pub fn degree(&self, key: u8) -> Option<i64> {
        if key < self.first || key > self.last {
            return None;
        }
        let offset = i64::from(key) - i64::from(self.middle);
        if self.map.is_empty() {
            // An empty map: every key a degree, linearly.
            return Some(offset);
        }
        let size = self.map.len() as i64;
        let (reps, step) = (offset.div_euclid(size), offset.rem_euclid(size));
        let d = self.map[step as usize]? as i64;
        Some(reps * self.octave_degree as i64 + d)
    }
}

/// The pitch of every MIDI key: equal temperament at an A4 reference, or a Scala scale
/// through its keyboard map; and the A4 the open strings are tuned to (outer string A4,
/// inner a fifth below, as table 1 tunes them at 440 Hz).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuning {
    hz: [Option<f64>; 128],
    a4_hz: f64,
    /// Whether the keys move with the A4 reference: equal temperament and a scale on the
    /// linear map do; a keyboard map names its own reference frequency.
    keys_follow_a4: bool,
}

/// The A4 references a player sets (Hz): baroque pitch to the highest modern orchestras.
pub const A4_RANGE: std::ops::RangeInclusive<f64> = 415.0..=466.0;

impl Tuning {
    /// Equal temperament with A4 at `a4_hz`.
    pub fn equal(a4_hz: f64) -> Self {
        Self {
            hz: std::array::from_fn(|k| Some(a4_hz * ((k as f64 - 69.0) / 12.0).exp2())),
            a4_hz,
            keys_follow_a4: true,
        }
    }

    /// `scale` through `keymap` (or the linear map with A4 at `a4_hz`), the strings tuned to
    /// `a4_hz`. An error if the map names a degree the scale lacks or its reference key is
    /// silent.
    pub fn scala(scale: &Scale, keymap: Option<&Keymap>, a4_hz: f64) -> Result<Self, ScalaError> {
        let linear = Keymap::linear(scale.cents.len(), a4_hz);
        let map = keymap.unwrap_or(&linear);
        if let Some(d) = map.map.iter().flatten().find(|&&d| d > scale.cents.len()) {
            return Err(ScalaError::File(format!(
                "the keyboard map plays degree {d}, the scale has {}",
                scale.cents.len()
            )));
        }
        let reference = map.degree(map.reference).ok_or_else(|| {
            ScalaError::File(format!(
                "the reference key {} plays no degree",
                map.reference
            ))
        })?;
        let base = scale.degree_cents(reference);
        let hz = std::array::from_fn(|k| {
            map.degree(k as u8)
                .map(|d| map.reference_hz * ((scale.degree_cents(d) - base) / 1200.0).exp2())
        });
        Ok(Self {
            hz,
            a4_hz,
            keys_follow_a4: keymap.is_none(),
        })
    }

    /// The frequency `key` sounds (Hz), or `None` if the map leaves it silent.
    pub fn hz(&self, key: u8) -> Option<f64> {
        self.hz[usize::from(key & 127)]
    }

    /// The A4 the open strings are tuned to (Hz).
    pub fn a4_hz(&self) -> f64 {
        self.a4_hz
    }

    /// Whether the keys' pitches move with [`Tuning::with_a4`] (not under a keyboard map,
    /// which names its own reference frequency).
    pub fn keys_follow_a4(&self) -> bool {
        self.keys_follow_a4
    }

    /// The same tuning at another A4 reference: the strings retuned, and the keys too
    /// unless a keyboard map fixes them. No allocation: the audio thread calls it when the
    /// reference is moved.
    pub fn with_a4(&self, a4_hz: f64) -> Self {
        let ratio = a4_hz / self.a4_hz;
        let mut t = *self;
        t.a4_hz = a4_hz;
        if self.keys_follow_a4 {
            for hz in t.hz.iter_mut().flatten() {
                *hz *= ratio;
            }
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TET31: &str = "! 31-tet.scl\n!\n31-tone equal temperament\n 31\n!\n";

    fn tet31() -> String {
        let mut s = TET31.to_string();
        for i in 1..=31 {
            s.push_str(&format!(" {:.5}\n", 1200.0 * i as f64 / 31.0));
        }
        s
    }

    #[test]
    fn a_31_tone_scale_maps_key_by_key() {
        let scale = Scale::parse(&tet31()).unwrap();
        assert_eq!(scale.cents.len(), 31);
        let t = Tuning::scala(&scale, None, 440.0).unwrap();
        assert_eq!(t.hz(69), Some(440.0));
        // The file's cents have five decimals: a ratio good to 3e-9.
        let step = (1.0f64 / 31.0).exp2();
        assert!((t.hz(70).unwrap() / 440.0 - step).abs() < 1e-8);
        assert!((t.hz(69 + 31).unwrap() / 880.0 - 1.0).abs() < 1e-8);
    }

    #[test]
    fn ratios_cents_and_a_keyboard_map() {
        let scl = "just major\n7\n9/8\n5/4\n4/3\n3/2\n5/3\n15/8\n2\n";
        let scale = Scale::parse(scl).unwrap();
        assert!((scale.cents[3] - 701.955).abs() < 1e-3);
        // White keys only, from C4 = 261.6256 Hz at the reference key 60.
        let kbm = "12\n0\n127\n60\n60\n261.6256\n7\n0\nx\n1\nx\n2\n3\nx\n4\nx\n5\nx\n6\n";
        let map = Keymap::parse(kbm).unwrap();
        let t = Tuning::scala(&scale, Some(&map), 440.0).unwrap();
        assert!((t.hz(60).unwrap() - 261.6256).abs() < 1e-9);
        assert!((t.hz(67).unwrap() / 261.6256 - 1.5).abs() < 1e-12);
        assert_eq!(t.hz(61), None, "a black key is silent");
        assert!((t.hz(72).unwrap() / 261.6256 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn equal_temperament_at_415() {
        let t = Tuning::equal(415.0);
        assert_eq!(t.hz(69), Some(415.0));
        assert!((t.hz(81).unwrap() - 830.0).abs() < 1e-9);
    }

    #[test]
    fn malformed_files_are_refused_with_their_line() {
        for (text, what) in [
            ("", "empty"),
            ("name\n", "no count"),
            ("name\nthree\n1.0\n", "a count that is text"),
            ("name\n2\n100.0\n", "fewer pitches than the count"),
            ("name\n1\n100.0\n200.0\n", "more pitches"),
            ("name\n1\n0/3\n", "a zero ratio"),
            ("name\n1\n-3/2\n", "a negative ratio"),
            ("name\n1\nhello\n", "text"),
            ("name\n1\n-100.0\n", "a period below the tonic"),
            ("name\n1\nnan.\n", "not a number"),
        ] {
            assert!(Scale::parse(text).is_err(), "{what}: {text:?}");
        }
        let e = Scale::parse("name\n2\n100.0\n3/0\n").unwrap_err();
        assert_eq!(e.to_string(), "line 4: \"3/0\": a ratio must be positive");
        for (text, what) in [
            ("12\n0\n127\n60\n69\n", "truncated"),
            ("1\n0\n127\n60\n69\n-440\n1\n0\n", "a negative frequency"),
            ("1\n0\n200\n60\n69\n440\n1\n0\n", "a key past 127"),
            ("1\n0\n127\n60\n69\n440\n1\n0\n0\n", "more mappings"),
            ("1\n100\n10\n60\n69\n440\n1\n0\n", "first above last"),
        ] {
            assert!(Keymap::parse(text).is_err(), "{what}: {text:?}");
        }
        // A map naming a degree the scale lacks, or a silent reference key.
        let scale = Scale::parse("name\n1\n1200.0\n").unwrap();
        let map = Keymap::parse("1\n0\n127\n60\n69\n440\n1\n3\n").unwrap();
        assert!(Tuning::scala(&scale, Some(&map), 440.0).is_err());
        let map = Keymap::parse("1\n0\n127\n60\n69\n440\n1\nx\n").unwrap();
        assert!(Tuning::scala(&scale, Some(&map), 440.0).is_err());
    }

    #[test]
    fn the_reference_moves_the_keys_unless_a_keyboard_map_fixes_them() {
        let scale = Scale::parse(&tet31()).unwrap();
        let linear = Tuning::scala(&scale, None, 440.0).unwrap().with_a4(415.0);
        assert_eq!(linear.a4_hz(), 415.0);
        assert!((linear.hz(69).unwrap() - 415.0).abs() < 1e-9);
        let kbm = "0\n0\n127\n60\n69\n432.0\n31\n";
        let map = Keymap::parse(kbm).unwrap();
        let mapped = Tuning::scala(&scale, Some(&map), 440.0).unwrap();
        let moved = mapped.with_a4(415.0);
        assert_eq!(moved.a4_hz(), 415.0, "the strings follow the reference");
        assert_eq!(moved.hz(69), Some(432.0), "the map's reference stays");
        let et = Tuning::equal(440.0).with_a4(466.0);
        assert!((et.hz(57).unwrap() - 233.0).abs() < 1e-9);
    }
}
