"""The editor in a real window: the standalone program under Xvfb with Mesa's software
OpenGL, holding A4 from the start (ERHU_AUDITION), built with assert_process_allocs so an
allocation in process() while the editor draws aborts it. Once the window is up and the
note has sounded, a screenshot of the root window is checked: not blank, Schelleng's two
limit lines and the operating point in Helmholtz motion's colour inside the diagram, a
scope trace, and the program still running. Then clicks open the Controllers page (the
routes' curves drawn; the breath profile chosen), the Instrument page (its sliders, the
erhu playing), the Tuning page (the key table) and its file browser, each screenshot
checked. The PNGs are written where the caller says.

usage: editor_test.py STANDALONE OUT.png"""

import os
import subprocess
import sys
import time

import numpy as np

from host_tests import check, failures

DISPLAY = ":97"
SCREEN = (1280, 900)
# The editor's colours (src/plugin/editor.rs).
HELMHOLTZ = (40, 200, 90)
MAX_LINE = (235, 140, 60)
MIN_LINE = (120, 170, 255)
# The Tuning tab's place in the window at its default size.
TUNING_TAB = (229, 80)
SCALE_BUTTON = (27, 191)
# The Instrument tab, its sliders' fill and its "playing" status.
INSTRUMENT_TAB = (390, 80)
SLIDER_FILL = (0, 92, 128)
PLAYING = (90, 190, 110)
# The Controllers tab, and its breath controller profile.
CONTROLLERS_TAB = (306, 80)
BREATH_PROFILE = (273, 112)
CURVE = (230, 200, 70)


def window_up(env):
    tree = subprocess.run(["xwininfo", "-root", "-tree"], env=env, capture_output=True, text=True).stdout
    return '"Erhu"' in tree


def screenshot(env, path):
    subprocess.run(["/usr/bin/import", "-window", "root", path], env=env, check=True)
    ppm = subprocess.run(["/usr/bin/convert", path, "ppm:-"], capture_output=True, check=True).stdout
    # P6 header: magic, width, height, maxval, each followed by whitespace.
    fields, at = [], 0
    while len(fields) < 4:
        while ppm[at : at + 1].isspace():
            at += 1
        end = at
        while not ppm[end : end + 1].isspace():
            end += 1
        fields.append(ppm[at:end])
        at = end
    at += 1
    w, h = int(fields[1]), int(fields[2])
    return np.frombuffer(ppm[at : at + 3 * w * h], dtype=np.uint8).reshape(h, w, 3).astype(int)


def click(env, at):
    subprocess.run(["xdotool", "mousemove", str(at[0]), str(at[1]), "click", "1"], env=env, check=True)
    time.sleep(2)


def near(img, colour, tol=14):
    return np.all(np.abs(img - np.array(colour)) <= tol, axis=2)


def main():
    standalone, out = sys.argv[1], sys.argv[2]
    env = dict(os.environ, DISPLAY=DISPLAY, LIBGL_ALWAYS_SOFTWARE="1", ERHU_AUDITION="69")
    xvfb = subprocess.Popen(["Xvfb", DISPLAY, "-screen", "0", f"{SCREEN[0]}x{SCREEN[1]}x24"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    prog = None
    try:
        time.sleep(2)
        prog = subprocess.Popen([standalone, "--backend", "dummy"], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        # Without a reachable X server the standalone blocks forever: look for the window.
        deadline = time.time() + 120
        while time.time() < deadline and not window_up(env) and prog.poll() is None:
            time.sleep(1)
        check(window_up(env), "the editor's window opens")
        time.sleep(8)  # the held A4 settles into Helmholtz motion, the editor redraws
        img = screenshot(env, out)
        alive = prog.poll() is None
        check(alive, "the standalone still runs with the editor open and a note held "
                     "(no allocation in process)")
        window = img[:740, :1000]
        check(len(np.unique(window.reshape(-1, 3), axis=0)) > 50, "the window is not blank")
        # The diagram: the window's left half below the header rows.
        diagram = window[75:470, :490]
        for name, colour, least in [("maximum-force line", MAX_LINE, 100), ("minimum-force line", MIN_LINE, 100),
                                    ("operating point in Helmholtz motion", HELMHOLTZ, 60)]:
            n = int(near(diagram, colour).sum())
            check(n >= least, f"the diagram shows the {name} ({n} pixels)")
        scope = window[75:270, 495:990]
        n = int(near(scope, HELMHOLTZ).sum())
        check(n >= 200, f"the scope shows the bow point's velocity ({n} pixels)")
        print(f"info screenshot written to {out}")
        # The Controllers page: each of the bow force's sources with its curve drawn.
        click(env, CONTROLLERS_TAB)
        controllers_png = out.replace(".png", "-controllers.png")
        page = screenshot(env, controllers_png)[:740, :1000]
        n = int(near(page[75:470, :490], MAX_LINE).sum())
        check(n < 20, f"a click on the Controllers tab leaves the bow page ({n} pixels of its lines)")
        curves = int(near(page[120:740, 240:1000], CURVE).sum())
        check(curves >= 300, f"the Controllers page draws the routes' curves ({curves} pixels)")
        print(f"info screenshot written to {controllers_png}")
        # The breath profile replaces the keyboard's: the force's second source (expression)
        # gives way to pressure, and its first curve bends (shape 1.5).
        click(env, BREATH_PROFILE)
        breath_png = out.replace(".png", "-breath.png")
        breath = screenshot(env, breath_png)[:740, :1000]
        changed = int(np.any(breath != page, axis=2).sum())
        check(changed > 2_000, f"the breath profile changes the page ({changed} pixels)")
        check(prog.poll() is None, "the standalone still runs after a profile is chosen")
        print(f"info screenshot written to {breath_png}")
        # The Instrument page: eight controls, and the built-in erhu playing.
        click(env, INSTRUMENT_TAB)
        instrument_png = out.replace(".png", "-instrument.png")
        page = screenshot(env, instrument_png)[:740, :1000]
        n = int(near(page[75:470, :490], MAX_LINE).sum())
        check(n < 20, f"a click on the Instrument tab leaves the bow page ({n} pixels of its lines)")
        fill = int(near(page[100:300, :1000], SLIDER_FILL).sum())
        check(fill >= 3_000, f"the Instrument page draws its sliders ({fill} pixels of their fill)")
        status = int(near(page[300:325, :200], PLAYING).sum())
        check(status >= 5, f"the Instrument page says the instrument is playing ({status} pixels)")
        check(prog.poll() is None, "the standalone still runs on the Instrument page")
        print(f"info screenshot written to {instrument_png}")
        # The Tuning page, by a click on its tab: the diagram gives way to the key table.
        click(env, TUNING_TAB)
        tuning_png = out.replace(".png", "-tuning.png")
        page = screenshot(env, tuning_png)[:740, :1000]
        n = int(near(page[75:470, :490], MAX_LINE).sum())
        check(n < 20, f"a click on the Tuning tab leaves the bow page ({n} pixels of its lines)")
        rows = int(np.sum(np.abs(np.diff(page[120:700, 20:300].mean(axis=(1, 2)))) > 2.0))
        check(rows >= 20, f"the Tuning page lists the keys in striped rows ({rows} edges)")
        check(prog.poll() is None, "the standalone still runs on the Tuning page")
        print(f"info screenshot written to {tuning_png}")
        # "Scale..." opens the file browser inside the window (a plugin's window has no
        # native dialog it can count on).
        click(env, SCALE_BUTTON)
        browser_png = out.replace(".png", "-browser.png")
        browser = screenshot(env, browser_png)[:740, :1000]
        changed = int(np.any(browser != page, axis=2).sum())
        check(changed > 40_000, f"the Scale button opens the file browser ({changed} pixels changed)")
        check(prog.poll() is None, "the standalone still runs with the file browser open")
        print(f"info screenshot written to {browser_png}")
    finally:
        if prog is not None and prog.poll() is None:
            prog.terminate()
            try:
                prog.wait(10)
            except subprocess.TimeoutExpired:
                prog.kill()
        if prog is not None and prog.stdout is not None:
            log = prog.stdout.read().decode(errors="replace")
            if failures:
                print(log[-3000:])
        xvfb.terminate()
    if failures:
        print(f"{len(failures)} editor checks failed")
        sys.exit(1)
    print("all editor checks passed")


if __name__ == "__main__":
    main()
