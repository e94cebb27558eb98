"""Meshcat animations: the HTML file is self-contained and renders the arm in a real browser.

The browser is headless Chromium (Debian package ``chromium``; ``.ci/run``
installs it).  Without it the rendering test is skipped on a developer's
machine and fails in CI.  The screenshot is checked by its pixels: the
links (blue), the obstacle (red) and the end-effector path (green) are each
drawn, the obstacle's centre and the arm's tip at the end of the animation
lie where the re-simulated motion puts them, and the path starts where the
tip starts.
"""

import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake import animation as anim
from resarm_drake.export import sample
from resarm_drake.planning.classes import end_effector

#: Screenshot size [px]; the view (animation.view_box) spans it.
SIZE = 600
#: Largest distance between an expected and a found feature [px]: the links are about 7 px
#: wide, the path 3 px, and Chromium's software renderer antialiases their edges.
PIXEL_TOLERANCE = 8.0


def _chromium():
    exe = anim.chromium_executable()
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("headless Chromium is missing in CI (.ci/run installs it)")
        pytest.skip("headless Chromium is not installed (apt-get install chromium)")
    return exe


def _screenshot(html, png):
    """Chromium's screenshot of ``html`` (:func:`animation.screenshot`: guarded tries, the
    file decides); the test fails with each try's status when none gave one."""
    exe = _chromium()
    try:
        return anim.screenshot(html, png, SIZE, exe=exe)
    except rd.ScreenshotError as exc:
        pytest.fail(str(exc))


def _pixel(x, y, box):
    """Picture coordinates (column, row) of base-frame point (x front, y right) [m]."""
    cx, cy, half = box
    s = SIZE / (2 * half)
    return np.array([SIZE / 2 + (y - cy) * s, SIZE / 2 - (x - cx) * s])


def _mask(img, color, tol=0.2):
    return np.all(np.abs(img - np.asarray(color[:3])) < tol, axis=2)


@pytest.fixture(scope="module")
def ra2_motion(arms, tmp_path_factory):
    arm = arms["ra2"]
    res = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    assert res.success
    html = tmp_path_factory.mktemp("anim") / "ra2.html"
    obstacle = (0.6, 0.1, 0.1)
    anim.animate(res, arm=arm, obstacles=[obstacle], html=html)
    return arm, res, obstacle, html


def test_html_is_one_self_contained_file(ra2_motion):
    _arm, _res, _obs, html = ra2_motion
    text = html.read_text()
    assert "<html" in text.lower()
    # nothing loaded from elsewhere: no script or stylesheet by URL
    assert not re.findall(r'<(?:script|link)[^>]+(?:src|href)="(?:https?:)?//', text)


@pytest.mark.slow  # the browser
def test_animation_renders_the_arm_obstacle_and_path_in_chromium(ra2_motion, tmp_path):
    arm, res, (ox, oy, _r), html = ra2_motion
    img = _screenshot(html, tmp_path / "shot.png")
    blue = _mask(img, anim.ARM_COLOR)
    red = _mask(img, anim.OBSTACLE_COLOR)
    green = _mask(img, anim.PATH_COLOR, tol=0.3)
    # the link pair is ~200 px long and ~5 px wide, the obstacle a disc of ~30 px radius
    assert blue.sum() > 500 and red.sum() > 1500 and green.sum() > 100
    _t, X, _u = sample(arm, res.x_from, res.segments, dt=1 / 60)
    box = anim.view_box(arm, X, [rd.collision.Obstacle(ox, oy, _r)])
    rows, cols = np.nonzero(red)
    centre = _pixel(ox, oy, box)
    assert np.hypot(cols.mean() - centre[0], rows.mean() - centre[1]) < PIXEL_TOLERANCE
    # at the end of the animation the tip is at the re-simulated final state's end effector
    base = _pixel(0.0, 0.0, box)
    rows, cols = np.nonzero(blue)
    far = np.argmax(np.hypot(cols - base[0], rows - base[1]))
    tip = _pixel(*end_effector(arm, X[-1:])[0], box)
    assert np.hypot(cols[far] - tip[0], rows[far] - tip[1]) < PIXEL_TOLERANCE
    # and the green path passes where the tip started
    start = _pixel(*end_effector(arm, X[:1])[0], box)
    rows, cols = np.nonzero(green)
    assert np.min(np.hypot(cols - start[0], rows - start[1])) < PIXEL_TOLERANCE


def _fake_chromium(tmp_path, body):
    """A stand-in for the browser (this unit test is of the guard, not of Chromium): a shell
    script that gets Chromium's arguments; ``$SHOT`` is the --screenshot path."""
    exe = tmp_path / "fake_chromium"
    exe.write_text("#!/bin/sh\nfor a in \"$@\"; do case $a in --screenshot=*) "
                   "SHOT=${a#--screenshot=};; esac; done\n" + body + "\n")
    exe.chmod(0o755)
    return str(exe)


def test_screenshot_guard_kills_a_hung_browser_and_says_why(tmp_path):
    # the CI hang: Chromium never exits and writes nothing; its child must die with it
    pidfile = tmp_path / "child.pid"
    exe = _fake_chromium(tmp_path, f"sleep 300 & echo $! > {pidfile}; wait")
    with pytest.raises(rd.ScreenshotError) as err:
        anim.screenshot(tmp_path / "a.html", tmp_path / "shot.png", 50, exe=exe, wall_s=1,
                        attempts=2)
    msg = str(err.value)
    assert msg.count("killed after 1 s") == 2 and "try 2" in msg
    child = int(pidfile.read_text())
    for _ in range(50):  # the whole process group was killed, the browser's child too
        if not _alive(child):
            break
        time.sleep(0.1)
    assert not _alive(child)


def _alive(pid):
    """Whether process ``pid`` runs (a zombie waiting for its reaper does not)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_screenshot_takes_the_written_file_even_if_the_browser_hangs_after(tmp_path):
    # the other CI hang: the picture is written, then Chromium never exits
    import matplotlib.image as mpimg
    ref = np.zeros((50, 50, 3))
    ref[:, :25, 2] = 1.0
    mpimg.imsave(tmp_path / "ref.png", ref)
    exe = _fake_chromium(tmp_path, f'cp {tmp_path / "ref.png"} "$SHOT"; sleep 300')
    img = anim.screenshot(tmp_path / "a.html", tmp_path / "shot.png", 50, exe=exe, wall_s=1)
    assert img.shape == (50, 50, 3) and np.allclose(img, ref)
    # a truncated file is not a picture: the next try is taken, and the error says so
    exe = _fake_chromium(tmp_path, f'head -c 100 {tmp_path / "ref.png"} > "$SHOT"')
    with pytest.raises(rd.ScreenshotError, match="try 3: rc 0"):
        anim.screenshot(tmp_path / "a.html", tmp_path / "shot.png", 50, exe=exe)


def test_animate_takes_a_plan_result_dict_and_refuses_nothing_to_show(arms, tmp_path):
    arm = arms["ra1"]
    res = rd.make_steering(arm)(arm.default_start, arm.default_goal)
    out = {"arm": "ra1", "start": arm.default_start.tolist(), "segments": res.segments_json()}
    anim.animate(out, html=tmp_path / "ra1.html")
    assert (tmp_path / "ra1.html").stat().st_size > 10_000
    with pytest.raises(rd.ParameterError, match="segments"):
        anim.animate({"arm": "ra1", "segments": []})


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "resarm_drake", *args], capture_output=True,
                          text=True, timeout=300, **kw)


def test_cli_html_and_bad_html_path(tmp_path):
    out = tmp_path / "m.html"
    p = _cli("optimal", "--arm", "ra1", "--html", str(out), "--json")
    assert p.returncode == 0, p.stderr
    import json
    assert json.loads(p.stdout)["html"] == str(out) and out.stat().st_size > 10_000
    p = _cli("optimal", "--arm", "ra1", "--html", str(tmp_path / "m.txt"))
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1


def test_cli_meshcat_serves_until_ctrl_c(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "resarm_drake", "optimal", "--arm", "ra1",
                             "--meshcat", "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        for line in proc.stderr:
            lines.append(line)
            if "Meshcat at" in line:
                break
        assert any("Meshcat at http" in ln for ln in lines), "".join(lines)
        assert proc.poll() is None  # still serving
        proc.send_signal(signal.SIGINT)
        stdout, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0
    import json
    assert json.loads(stdout)["meshcat_url"].startswith("http")
