"""The plugin in real third-party hosts: pedalboard and dawdreamer load the VST3 bundle and
play the phrase of phrase.json; the project's own CLAP host (examples/clap_host.rs) renders
the same phrase from the .clap, and the two must agree.

Usage: python host_tests.py BUNDLE_DIR CLAP_RENDER.wav
Exits non-zero on the first failed check, printing what was measured.
"""

import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
PHRASE = json.load(open(os.path.join(HERE, "phrase.json")))
FS = PHRASE["sample_rate"]
DURATION = PHRASE["duration"]

# Pitch tolerance (cents): 5 cents is about the just-noticeable difference for a sustained
# tone in this register. The engine's ear settles the finger within about
# 0.5 s; the pitch is measured over each note's last 0.5 s.
PITCH_CENTS = 5.0
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def key_hz(key):
    return 440.0 * 2.0 ** ((key - 69) / 12.0)


def pitch(x, near_hz, fs=FS):
    """Fundamental near `near_hz` by autocorrelation with parabolic refinement (+-25%)."""
    x = x - x.mean()
    guess = fs / near_hz
    lo, hi = int(guess * 0.8), int(guess * 1.25)
    r = np.array([np.dot(x[:-lag], x[lag:]) for lag in range(lo - 1, hi + 2)])
    best = int(np.argmax(r[1:-1])) + 1
    a, b, c = r[best - 1], r[best], r[best + 1]
    shift = 0.5 * (a - c) / (a - 2 * b + c)
    return fs / (lo - 1 + best + shift)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else 0.0


def span(x, t0, t1, fs=FS):
    return x[int(t0 * fs) : int(t1 * fs)]


def check_phrase(x, host, fs=FS):
    """The checks every host's render of the phrase must pass."""
    check(bool(np.all(np.isfinite(x))), f"{host}: output finite")
    check(float(np.max(np.abs(x))) < 8.0, f"{host}: output bounded ({np.max(np.abs(x)):.3f})")
    last_end = 0.0
    loud = []
    for n in PHRASE["notes"]:
        f0 = key_hz(n["key"])
        bowing = span(x, n["start"] + 0.1, n["end"], fs)
        level = rms(bowing)
        loud.append(level)
        check(level > 1e-3, f"{host}: key {n['key']} sounds while bowing (rms {level:.4f})")
        f = pitch(span(x, n["end"] - 0.5, n["end"] - 0.02, fs), f0, fs)
        cents = 1200 * np.log2(f / f0)
        check(
            abs(cents) < PITCH_CENTS,
            f"{host}: key {n['key']} pitch {f:.2f} Hz, {cents:+.2f} cents (tolerance {PITCH_CENTS})",
        )
        last_end = max(last_end, n["end"])
    # After the last note-off the strings ring down freely: each 0.25 s quieter than the last.
    # Not faster than the strings' own losses allow: the open strings ring on sympathetically
    # after any note, and at their damping (zeta = 2e-4 + 1e-11 s^2 omega^2) a D4 keeps 0.90
    # of its amplitude over 0.25 s, an A4 0.86; once the release's upper partials have gone
    # the tail may decay that slowly (at 192 kHz the E5 tail measured 0.82). 0.97 still fails
    # any output that sustains itself.
    end = PHRASE["notes"][-1]["end"]
    rings = [rms(span(x, end + 0.05 + 0.25 * i, end + 0.3 + 0.25 * i, fs)) for i in range(3)]
    check(
        rings[0] < loud[-1] and rings[1] < 0.97 * rings[0] and rings[2] < 0.97 * rings[1],
        f"{host}: decays after note-off (rms {loud[-1]:.2e} bowing, then {', '.join(f'{r:.2e}' for r in rings)})",
    )


def midi_messages():
    """(bytes, seconds) pairs for pedalboard."""
    out = []
    for n in PHRASE["notes"]:
        out.append((bytes([0x90, n["key"], int(round(n["velocity"] * 127))]), n["start"]))
        out.append((bytes([0x80, n["key"], 0]), n["end"]))
    return sorted(out, key=lambda m: m[1])


def test_pedalboard(vst3):
    import pedalboard

    plugin = pedalboard.load_plugin(vst3)
    check(plugin.is_instrument, "pedalboard: loads as an instrument")
    audio = plugin(midi_messages(), duration=DURATION, sample_rate=FS, num_channels=2, buffer_size=512)
    x = np.asarray(audio)[0].astype(np.float64)
    check_phrase(x, "pedalboard")
    # Parameters survive a state round trip through a second instance.
    # pedalboard names parameters from their display names and units; MIDI CC proxies of
    # the VST3 wrapper are not ours.
    names = sorted(k for k in plugin.parameters.keys() if not k.startswith("midi_"))
    wanted = {"bow_force_n", "bow_speed_m_s", "bow_angle_deg", "bow_position_m", "string", "model"}
    check(wanted <= set(names), f"pedalboard: parameters {names}")
    plugin.parameters["bow_force_n"].raw_value = 0.3
    plugin.parameters["portamento_ms"].raw_value = 0.3
    # VST3 delivers parameter changes to the processor with the next block: play one before
    # reading the state, as a DAW would have.
    plugin([], duration=0.01, sample_rate=FS)
    state = plugin.raw_state
    other = pedalboard.load_plugin(vst3)
    other.raw_state = state
    a = np.asarray(plugin(midi_messages(), duration=2.0, sample_rate=FS, reset=True))[0]
    b = np.asarray(other(midi_messages(), duration=2.0, sample_rate=FS, reset=True))[0]
    differ = [
        (k, plugin.parameters[k].raw_value, other.parameters[k].raw_value)
        for k in names
        if abs(other.parameters[k].raw_value - plugin.parameters[k].raw_value) > 1e-6
    ]
    check(not differ, f"pedalboard: state round trip restores every parameter {differ}")
    check(
        float(np.max(np.abs(a - b))) < 1e-6,
        f"pedalboard: restored instance renders the same (max diff {np.max(np.abs(a - b)):.2e})",
    )
    return x


def harmonic_levels(x, f0, fs=FS, top=2000.0):
    """Amplitude of each harmonic of f0 below `top` (Hann-windowed projection)."""
    n = len(x)
    t = np.arange(n)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * t / n)
    out = []
    h = 1
    while h * f0 < top:
        e = np.exp(-2j * np.pi * h * f0 * t / fs)
        out.append(abs(np.sum(w * x * e)) * 4.0 / n)
        h += 1
    return np.array(out)


def test_stereo_and_outputs(vst3):
    """The microphone pair is stereo off the body's axis and mono-compatible: the host's
    fold-down L + R is never more than 3 dB below the louder channel at any harmonic of the
    bowed A4 below 2 kHz (within 40 dB of the strongest). The skin-velocity output is one
    signal on both channels, in tune."""
    import pedalboard

    plugin = pedalboard.load_plugin(vst3)
    names = set(plugin.parameters.keys())
    wanted = {"output", "mic_distance_m", "mic_angle_deg", "mic_spread_deg"}
    check(wanted <= names, f"pedalboard: output parameters {sorted(wanted & names)}")
    a4 = PHRASE["notes"][1]
    f0 = key_hz(a4["key"])
    # Turned 45 degrees off the skin's normal (the angle's range is -180..180).
    plugin.parameters["mic_angle_deg"].raw_value = (45.0 + 180.0) / 360.0
    plugin([], duration=0.3, sample_rate=FS, num_channels=2)
    stereo = np.asarray(
        plugin(midi_messages(), duration=DURATION, sample_rate=FS, num_channels=2, buffer_size=512, reset=True)
    ).astype(np.float64)
    left, right = (span(c, a4["end"] - 0.5, a4["end"] - 0.02) for c in stereo[:2])
    ll, rl, ml = (harmonic_levels(c, pitch(left, f0)) for c in (left, right, left + right))
    louder = np.maximum(ll, rl)
    heard = louder >= 0.01 * louder.max()
    mono_db = 20 * np.log10(ml[heard] / louder[heard])
    apart_db = np.abs(20 * np.log10(ll[heard] / rl[heard]))
    check(
        float(mono_db.min()) > -3.0,
        f"pedalboard: mic pair at 45 deg folds to mono without a comb (worst {mono_db.min():+.2f} dB at the A4's harmonics)",
    )
    check(
        float(apart_db.max()) > 1.0,
        f"pedalboard: mic pair at 45 deg is stereo (channels up to {apart_db.max():.2f} dB apart)",
    )
    # The skin's velocity: one signal on both channels.
    plugin.parameters["output"].raw_value = 0.5
    plugin([], duration=0.1, sample_rate=FS, num_channels=2)
    skin = np.asarray(
        plugin(midi_messages(), duration=DURATION, sample_rate=FS, num_channels=2, buffer_size=512, reset=True)
    ).astype(np.float64)
    check(float(np.max(np.abs(skin[0] - skin[1]))) == 0.0, "pedalboard: skin velocity on both channels")
    check_phrase(skin[0], "pedalboard, skin velocity output")


def test_rates_and_blocks(vst3):
    """Sample rates 44.1 to 192 kHz and block sizes 1 to 8192 in a real host: the phrase
    passes every check at each rate, and blocks of 1 render exactly what blocks of 512 do."""
    import pedalboard

    plugin = pedalboard.load_plugin(vst3)
    for fs, block in [(44100, 8192), (96000, 64), (192000, 1024)]:
        audio = plugin(
            midi_messages(), duration=DURATION, sample_rate=fs, num_channels=2, buffer_size=block, reset=True
        )
        check_phrase(np.asarray(audio)[0].astype(np.float64), f"pedalboard {fs} Hz, blocks of {block}", fs)
    short = 2.8  # the first two notes and A4's release
    a, b = (
        np.asarray(
            plugin(midi_messages(), duration=short, sample_rate=FS, num_channels=2, buffer_size=block, reset=True)
        )[0]
        for block in (512, 1)
    )
    d = float(np.max(np.abs(a - b)))
    check(d < 1e-6, f"pedalboard: blocks of 1 and 512 render the same (max diff {d:.2e})")


def test_dawdreamer(vst3):
    import dawdreamer as daw

    def engine_with(block, force_automation=None):
        engine = daw.RenderEngine(FS, block)
        synth = engine.make_plugin_processor("erhu", vst3)
        for n in PHRASE["notes"]:
            synth.add_midi_note(
                n["key"], int(round(n["velocity"] * 127)), n["start"], n["end"] - n["start"]
            )
        if force_automation is not None:
            index = param_index(synth, "Bow force")
            synth.set_automation(index, force_automation)
        engine.load_graph([(synth, [])])
        engine.render(DURATION)
        return synth, engine.get_audio()[0].astype(np.float64)

    synth, x = engine_with(512)
    check_phrase(x, "dawdreamer")
    _, y = engine_with(64)
    check(
        float(np.max(np.abs(x - y))) < 1e-6,
        f"dawdreamer: blocks of 512 and 64 render the same (max diff {np.max(np.abs(x - y)):.2e})",
    )
    # Louder with more bow force: automate the force from low to high mid-phrase.
    n = int(DURATION * FS)
    low, high = 0.15, 0.45  # normalised: about 0.2 N and 0.6 N on the skewed range
    ramp = np.full(n, low, dtype=np.float32)
    ramp[int(1.5 * FS) :] = high
    _, z = engine_with(512, ramp)
    a4 = PHRASE["notes"][1]
    quiet = rms(span(z, PHRASE["notes"][0]["start"] + 0.5, PHRASE["notes"][0]["end"]))
    loud = rms(span(z, a4["start"] + 0.5, a4["end"]))
    _, ref = engine_with(512, np.full(n, low, dtype=np.float32))
    ref_a4 = rms(span(ref, a4["start"] + 0.5, a4["end"]))
    check(
        loud > 1.5 * ref_a4,
        f"dawdreamer: automated bow force {low}->{high} makes A4 louder ({loud:.4f} vs {ref_a4:.4f}; D4 {quiet:.4f})",
    )
    return x


# A phrase of techniques chosen by keyswitches (C2-B2, below the erhu's range): (key,
# start, end) in seconds, keyswitch notes 10 ms long just before the note they choose.
TECHNIQUES = [
    (37, 0.00, 0.01), (69, 0.02, 1.30),  # tremolo A4, 12 strokes/s
    (40, 1.50, 1.51), (69, 1.52, 2.80),  # spiccato A4, 6 strokes/s
    (38, 3.00, 3.01), (71, 3.02, 4.30),  # trill B4 to C#5 (a tone), 12 notes/s
    (41, 4.50, 4.51), (69, 4.52, 4.60),  # pizzicato A4
    (39, 6.00, 6.01), (81, 6.02, 7.30),  # harmonic A5: the outer string touched at its middle
    (36, 7.50, 7.51), (69, 7.52, 8.50),  # back to arco
    (44, 8.70, 8.71), (71, 8.72, 10.20),  # pressing vibrato on B4, the mod wheel up at 9.2 s
    (69, 10.40, 11.50), (73, 11.40, 12.40),  # a legato slide A4 to C#5 (they overlap)
]
# Controllers: (number, value, time).
TECHNIQUE_CCS = [(1, 0, 0.0), (1, 127, 9.2), (1, 0, 10.2)]
TECHNIQUES_DURATION = 12.6


def technique_messages():
    out = []
    for key, start, end in TECHNIQUES:
        out.append((bytes([0x90, key, 100]), start))
        out.append((bytes([0x80, key, 0]), end))
    for number, value, at in TECHNIQUE_CCS:
        out.append((bytes([0xB0, number, value]), at))
    return sorted(out, key=lambda m: m[1])


def write_smf(messages, path, ticks_per_second=960):
    """A format-0 Standard MIDI File of timed (bytes, seconds) messages at 120 bpm (480
    ticks a beat, so 960 a second), for dawdreamer, which takes controllers from a file."""
    def vlq(n):
        out = [n & 0x7F]
        n >>= 7
        while n:
            out.append(0x80 | (n & 0x7F))
            n >>= 7
        return bytes(reversed(out))

    track, last = b"", 0
    for data, at in messages:
        tick = int(round(at * ticks_per_second))
        track += vlq(tick - last) + data
        last = tick
    track += vlq(0) + bytes([0xFF, 0x2F, 0x00])
    header = b"MThd" + (6).to_bytes(4, "big") + (0).to_bytes(2, "big") + (1).to_bytes(2, "big") + (480).to_bytes(2, "big")
    with open(path, "wb") as f:
        f.write(header + b"MTrk" + len(track).to_bytes(4, "big") + track)


def pitch_track(x, near_hz, window=0.05, hop=0.025, fs=FS):
    """Cents from `near_hz` over successive windows."""
    n, h = int(window * fs), int(hop * fs)
    return np.array([1200 * np.log2(pitch(x[i : i + n], near_hz) / near_hz) for i in range(0, len(x) - n, h)])


def reversals_per_second(bridge, fs=FS):
    """The bow's reversals a second from the bridge force: its mean over 10 ms is the bow's
    drag on the string, along the bow's motion; a change of its sign is counted once the drag
    has passed a fifth of its largest on the other side. The rate is the changes between the
    first and the last over the time between them, whatever the window's edges cut."""
    frame = int(0.01 * fs)
    n = len(bridge) // frame
    drag = bridge[: n * frame].reshape(n, frame).mean(axis=1)
    threshold = 0.2 * np.max(np.abs(drag))
    sign, changes = 0.0, []
    for i, d in enumerate(drag):
        if abs(d) > threshold and np.sign(d) != sign:
            if sign != 0.0:
                changes.append(i * frame / fs)
            sign = np.sign(d)
    if len(changes) < 2:
        return 0.0
    return (len(changes) - 1) / (changes[-1] - changes[0])


def check_techniques(bridge, host):
    """Each technique heard as the Rust tests measure it: tremolo's and spiccato's reversals
    at their rates (within 5%: the reversals' times are found to 10 ms), the trill's upper note as
    loud as the held one (within 10 dB), the pluck sounding after the bow is off and dying
    away, the harmonic at its pitch (within 5 cents) with the open string's fundamental 20 dB
    below it, and every sample finite and bounded."""
    check(bool(np.all(np.isfinite(bridge))), f"{host}: techniques finite")
    check(float(np.max(np.abs(bridge))) < 8.0, f"{host}: techniques bounded ({np.max(np.abs(bridge)):.3f})")
    for (start, end), rate, name in [((0.3, 1.3), 12.0, "tremolo"), ((1.8, 2.8), 6.0, "spiccato")]:
        measured = reversals_per_second(span(bridge, start, end))
        check(abs(measured / rate - 1.0) < 0.05, f"{host}: {name} reverses {measured:.1f} times a second (set {rate})")
    trill = span(bridge, 3.3, 4.3)
    levels = harmonic_levels(trill, key_hz(71), top=1.5 * key_hz(71))
    upper = harmonic_levels(trill, key_hz(73), top=1.5 * key_hz(73))
    ratio_db = 20 * np.log10(upper[0] / levels[0])
    check(abs(ratio_db) < 10.0, f"{host}: the trill's upper note {ratio_db:+.1f} dB against the held one")
    early, late = rms(span(bridge, 4.65, 4.95)), rms(span(bridge, 5.5, 5.8))
    check(early > 1e-4 and late < early, f"{host}: the pluck sounds and dies away (rms {early:.2e}, then {late:.2e})")
    harmonic = span(bridge, 6.5, 7.3)
    f = pitch(harmonic, key_hz(81))
    cents = 1200 * np.log2(f / key_hz(81))
    lines = harmonic_levels(harmonic, key_hz(69), top=1.5 * key_hz(81))
    below = 20 * np.log10(lines[1] / max(lines[0], 1e-300))
    check(abs(cents) < 5.0, f"{host}: the harmonic sounds A5 ({f:.2f} Hz, {cents:+.2f} cents)")
    check(below > 20.0, f"{host}: the harmonic's open A4 is {below:.1f} dB below its A5")
    # Pressing vibrato at full mod wheel, 30 cents deep: the pitch rises from the note and
    # comes back, never below it (the finger's pressure only raises the tension).
    steady = pitch_track(span(bridge, 8.95, 9.2), key_hz(71))
    pressed = pitch_track(span(bridge, 9.5, 10.2), key_hz(71))
    low, high = float(np.min(pressed - np.median(steady))), float(np.max(pressed - np.median(steady)))
    check(low > -4.0 and high > 15.0, f"{host}: pressing vibrato rises from B4 ({low:+.1f} to {high:+.1f} cents)")
    # The slide passes through the pitches between A4 and C#5 (a 120 ms glide): some window
    # of it at least a semitone from both.
    glide = pitch_track(span(bridge, 11.40, 11.60), key_hz(71), window=0.02, hop=0.01)
    between = [c for c in glide if -100.0 <= c <= 100.0]
    check(len(between) >= 2, f"{host}: the slide passes between A4 and C#5 ({len(between)} windows within a semitone of B4)")


def test_techniques(vst3):
    """The keyswitched phrase in pedalboard and dawdreamer, the bridge force heard."""
    import dawdreamer as daw
    import pedalboard

    plugin = pedalboard.load_plugin(vst3)
    plugin.parameters["output"].raw_value = 1.0
    plugin([], duration=0.1, sample_rate=FS, num_channels=2)
    audio = plugin(
        technique_messages(), duration=TECHNIQUES_DURATION, sample_rate=FS, num_channels=2, buffer_size=512, reset=True
    )
    check_techniques(np.asarray(audio)[0].astype(np.float64), "pedalboard")
    engine = daw.RenderEngine(FS, 512)
    synth = engine.make_plugin_processor("erhu", vst3)
    synth.set_parameter(param_index(synth, "Output"), 1.0)
    smf = os.path.join(os.path.dirname(vst3), "techniques.mid")
    write_smf(technique_messages(), smf)
    synth.load_midi(smf, clear_previous=True, beats=False, all_events=True)
    engine.load_graph([(synth, [])])
    engine.render(TECHNIQUES_DURATION)
    check_techniques(engine.get_audio()[0].astype(np.float64), "dawdreamer")


def preset_json(preset):
    """The plugin's own state (JSON) inside a .vstpreset, and the bytes around it."""
    if preset[:4] != b"VST3":
        raise ValueError("not a .vstpreset")
    end = int.from_bytes(preset[40:48], "little")
    return json.loads(preset[48:end])


def preset_with(preset, state):
    """A .vstpreset with the component state `state` (JSON) and an empty controller state,
    as VST3 lays it out: header, the chunks, then the chunk list."""
    comp = json.dumps(state).encode()
    chunks = b"List" + (2).to_bytes(4, "little")
    chunks += b"Comp" + (48).to_bytes(8, "little") + len(comp).to_bytes(8, "little")
    chunks += b"Cont" + (48 + len(comp)).to_bytes(8, "little") + (0).to_bytes(8, "little")
    return preset[:40] + (48 + len(comp)).to_bytes(8, "little") + comp + chunks


def tet31_scl():
    lines = ["! 31-tet.scl", "31-tone equal temperament", "31"]
    lines += [f"{1200.0 * i / 31:.5f}" for i in range(1, 32)]
    return "\n".join(lines) + "\n"


def tuned_notes(plugin, keys, want_hz, host):
    """Plays `keys` one after another (1.25 s each, 1.5 s apart) and checks each sounds
    within 3 cents of `want_hz(key)` over its last 0.4 s (the ear settles within 0.5 s)."""
    msgs = []
    for i, k in enumerate(keys):
        msgs.append((bytes([0x90, k, 90]), 1.5 * i))
        msgs.append((bytes([0x80, k, 0]), 1.5 * i + 1.25))
    audio = plugin(msgs, duration=1.5 * len(keys), sample_rate=FS, num_channels=2,
                   buffer_size=512, reset=True)
    x = np.asarray(audio)[0].astype(np.float64)
    for i, k in enumerate(keys):
        want = want_hz(k)
        f = pitch(span(x, 1.5 * i + 0.85, 1.5 * i + 1.25), want)
        c = 1200.0 * np.log2(f / want)
        check(abs(c) < 3.0, f"{host}: key {k} at {want:.2f} Hz sounds {f:.2f} Hz ({c:+.2f} cents)")


def test_tuning(vst3):
    """A 31-tone Scala scale set through the state, and A4 = 415 Hz through its parameter;
    the state keeps the scale and the editor's size through a save and reload."""
    import pedalboard

    plugin = pedalboard.load_plugin(vst3)
    state = preset_json(bytes(plugin.preset_data))
    check({"tuning", "editor_size"} <= set(state["fields"]), f"pedalboard: state fields {sorted(state['fields'])}")
    scale = {"scale": {"name": "31-tet.scl", "text": tet31_scl()}, "keymap": None}
    state["fields"]["tuning"] = json.dumps(scale)
    state["fields"]["editor_size"] = json.dumps([1111, 777])
    plugin.preset_data = preset_with(bytes(plugin.preset_data), state)
    tuned_notes(plugin, [69, 71, 74, 77, 80, 62, 65], lambda k: 440.0 * 2.0 ** ((k - 69) / 31.0),
                "pedalboard, 31-tone")
    other = pedalboard.load_plugin(vst3)
    other.preset_data = plugin.preset_data
    again = preset_json(bytes(other.preset_data))["fields"]
    check(json.loads(again["tuning"]) == scale, "pedalboard: the scale survives a save and reload")
    check(json.loads(again["editor_size"]) == [1111, 777],
          f"pedalboard: the editor's size survives a save and reload ({again['editor_size']})")
    equal = pedalboard.load_plugin(vst3)
    equal.parameters["a4_hz"].raw_value = 0.0
    check(abs(equal.a4_hz - 415.0) < 1e-3, f"pedalboard: A4 set to {equal.a4_hz}")
    tuned_notes(equal, [72, 76, 79, 66, 69, 62], lambda k: 415.0 * 2.0 ** ((k - 69) / 12.0),
                "pedalboard, A4 = 415 Hz")


def fundamental_amplitude(x, near_hz, fs=FS):
    """The largest amplitude (Hann-windowed) within 3% of `near_hz`, in 0.25 Hz steps: the
    fundamental's, wherever the ear has put it (an autocorrelation's pitch can land a few
    Hz off when the fundamental is weak beside its harmonics, and the window's main lobe
    is only 3 Hz wide)."""
    n = len(x)
    w = np.hanning(n) * x
    t = np.arange(n) / fs
    freqs = np.arange(0.97 * near_hz, 1.03 * near_hz, 0.25)
    return max(2.0 * abs(np.sum(w * np.exp(-2j * np.pi * f * t))) for f in freqs) / np.sum(np.hanning(n))


def test_mapping(vst3):
    """A controller mapping set through the state, as a project reopens: CC21 is the bow
    force (nothing until it sends) and CC22 the bow's distance (half to twice the set one,
    by equal ratios). A note alone is silent; CC21 brings it in; CC22 moving the bow from
    0.71 to 1.41 of its distance (beta 0.09 to 0.18) halves the fundamental, as Raman's law
    of Helmholtz motion says (amplitude over beta) for the force on the bridge, within 10%
    (the law is the ideal string's; the model's corners are rounded). The law holds only
    where both distances are Helmholtz motion, so the set force is 0.7 N, the middle of
    where they are on this string: at the default 0.5 N the bow at beta 0.09 is on
    Schelleng's least force (a second slip comes and goes, and the ratio moves from 0.53 to
    0.66 with a change of the body's radiation damping of a few per cent), and from 0.9 N
    the bow at beta 0.18 presses the pitch 19 cents flat (measured: 0.6-0.8 N give
    0.47-0.54). The mapping survives a save and reload."""
    import pedalboard

    plugin = pedalboard.load_plugin(vst3)
    state = preset_json(bytes(plugin.preset_data))
    check("mapping" in state["fields"], f"pedalboard: state fields {sorted(state['fields'])}")
    check(json.loads(state["fields"]["mapping"])["name"] == "keyboard", "pedalboard: the keyboard profile by default")
    mapping = {
        "name": "custom",
        "bow_force": [{"source": {"cc": 21}, "curve": {"lo": 0.0, "hi": 1.0}, "rest": 0.0}],
        "bow_position": [{"source": {"cc": 22}, "curve": {"lo": 0.5, "hi": 2.0, "geometric": True}, "rest": 0.5}],
    }
    state["fields"]["mapping"] = json.dumps(mapping)
    plugin.preset_data = preset_with(bytes(plugin.preset_data), state)
    # The strings' force on the bridge: Raman's law is the string's (the microphones add
    # the body's response, which the ear's small moves of the pitch shift).
    plugin.parameters["output"].raw_value = 1.0
    plugin.bow_force_n = 0.7
    plugin([], duration=0.1, sample_rate=FS, num_channels=2)
    msgs = [
        (bytes([0x90, 69, 90]), 0.0),
        (bytes([0xB0, 22, 32]), 1.0),
        (bytes([0xB0, 21, 127]), 1.0),
        (bytes([0xB0, 22, 95]), 2.5),
        (bytes([0x80, 69, 0]), 4.0),
    ]
    x = np.asarray(plugin(msgs, duration=4.0, sample_rate=FS, num_channels=2, buffer_size=512, reset=True))[0]
    x = x.astype(np.float64)
    silent = rms(span(x, 0.1, 0.95))
    check(silent == 0.0, f"pedalboard: a note without CC21 is silent (rms {silent:.2e})")
    near, far = span(x, 1.8, 2.45), span(x, 3.3, 3.95)
    f0 = pitch(near, 440.0)
    check(abs(1200 * np.log2(f0 / 440.0)) < 5.0, f"pedalboard: CC21 brings the note in ({f0:.2f} Hz)")
    ratio = fundamental_amplitude(far, 440.0) / fundamental_amplitude(near, 440.0)
    check(abs(ratio / 0.5 - 1.0) < 0.1,
          f"pedalboard: CC22 doubling the bow's distance scales the fundamental by {ratio:.3f} (Raman: 0.5)")
    other = pedalboard.load_plugin(vst3)
    other.preset_data = plugin.preset_data
    again = json.loads(preset_json(bytes(other.preset_data))["fields"]["mapping"])
    def routes(m, control):
        # The plugin writes every field of a curve; the file above leaves the defaults out.
        return [(r["source"], r["curve"]["lo"], r["curve"]["hi"], r["curve"].get("shape", 1.0),
                 r["curve"].get("geometric", False), r["rest"]) for r in m.get(control, [])]

    kept = all(routes(again, c) == routes(mapping, c) for c in ("bow_force", "bow_position", "bow_speed"))
    check(kept and again["name"] == "custom", f"pedalboard: the mapping survives a save and reload ({again})")


def param_index(synth, name):
    for p in synth.get_parameters_description():
        if p["name"] == name:
            return p["index"]
    raise KeyError(name)


def read_wav(path):
    """A mono 32-bit float WAV (hound writes WAVE_FORMAT_EXTENSIBLE, which `wave` refuses)."""
    data = open(path, "rb").read()
    if data[:4] != b"RIFF" or data[8:12] != b"WAVE":
        raise ValueError(f"{path}: not a WAV file")
    at = 12
    while at + 8 <= len(data):
        tag, size = data[at : at + 4], int.from_bytes(data[at + 4 : at + 8], "little")
        if tag == b"data":
            return np.frombuffer(data[at + 8 : at + 8 + size], dtype="<f4").astype(np.float64)
        at += 8 + size + (size & 1)
    raise ValueError(f"{path}: no data chunk")


def main():
    bundle_dir, clap_wav = sys.argv[1], sys.argv[2]
    vst3 = os.path.join(bundle_dir, "Erhu.vst3")
    x_pb = test_pedalboard(vst3)
    test_stereo_and_outputs(vst3)
    test_rates_and_blocks(vst3)
    x_dd = test_dawdreamer(vst3)
    test_techniques(vst3)
    test_tuning(vst3)
    test_mapping(vst3)
    # pedalboard and dawdreamer place MIDI events on slightly different samples, so their
    # renders differ in detail (measured 2.6e-4); both pass the musical checks above.
    print(f"info pedalboard vs dawdreamer max diff {np.max(np.abs(x_pb - x_dd)):.2e}")
    clap = read_wav(clap_wav)
    check_phrase(clap, "clap_host")
    n = min(len(clap), len(x_dd))
    d = float(np.max(np.abs(clap[:n] - x_dd[:n])))
    check(n == len(x_dd) and d < 1e-6, f"CLAP and VST3 renders agree (max diff {d:.2e})")
    if failures:
        print(f"{len(failures)} host checks failed")
        sys.exit(1)
    print("all host checks passed")


if __name__ == "__main__":
    main()
