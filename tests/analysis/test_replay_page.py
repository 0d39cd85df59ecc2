"""The replay page in a real headless browser (Debian's chromium and chromium-driver, via
selenium): it loads with no console error and nothing from the network, and the robot it
draws at frame k is where the simulator put it at step k."""

import shutil

import numpy as np
import pytest

from embevo.analysis import replay as output
from embevo.experiment.config import validate
from embevo.experiment.replay import choose, replay_of
from embevo.experiment.runner import execute, new_experiment
from embevo.experiment.store import Store

webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None or DRIVER is None,
    reason="needs Debian's chromium and chromium-driver (apt-get install chromium chromium-driver)",
)

CONFIG = {
    "name": "page",
    "seed": 4,
    "runs": 1,
    "robots": 3,
    "arena": "field",
    "slots": 8,
    "recovery_steps": 2,
    "evaluation_steps": 5,
    "validation": {"top": 2, "steps": 60},
    "algorithms": {"restart": {"type": "restart", "restart_after": 2}},
}


@pytest.fixture(scope="module")
def browser():
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    yield driver
    driver.quit()


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    folder = tmp_path_factory.mktemp("page") / "x"
    with new_experiment(folder, validate(CONFIG)) as store:
        execute(store)
    with Store(folder) as store:
        replay = replay_of(store, choose(store, run=1))
    return output.write(replay, folder / "replay.html"), replay


def test_the_page_draws_the_simulators_poses(browser, page):
    path, replay = page
    browser.get(path.as_uri())
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors
    assert browser.execute_script("return performance.getEntriesByType('resource').length") == 0
    frames = browser.execute_script("return window.embevoReplay.frames")
    assert frames == replay.poses.shape[1] == 61
    scrub = browser.find_element("id", "scrub")
    for k in (0, 17, 60):
        # move the slider as a person does: its value, then its input event
        browser.execute_script(
            "arguments[0].value = arguments[1];arguments[0].dispatchEvent(new Event('input'));",
            scrub,
            k,
        )
        drawn = browser.execute_script(
            "const r = window.embevoReplay;"
            "return r.state.drawn.map(d => r.toWorld(d.px, d.py).concat([d.heading]));"
        )
        assert browser.execute_script("return window.embevoReplay.state.frame") == k
        np.testing.assert_allclose(np.array(drawn), replay.poses[:, k], rtol=0, atol=1e-9)
        # and the canvas is painted there with each robot's colour (its body at 85%, over
        # white or over its own trail)
        for i, (x, y, _) in enumerate(replay.poses[:, k]):
            pixels = browser.execute_script(
                "const r = window.embevoReplay; const [px, py] = r.toPixel(arguments[0], arguments[1]);"
                "return Array.from(document.getElementById('arena').getContext('2d')"
                ".getImageData(Math.round(px) - 1, Math.round(py) - 1, 3, 3).data);",
                x,
                y,
            )
            rgb = np.array(pixels).reshape(9, 4)[:, :3]
            colour = np.array([int(output._colours(3)[i][j : j + 2], 16) for j in (1, 3, 5)])
            near = [np.abs(rgb - c).max(axis=1).min() for c in (colour, 0.85 * colour + 38.25)]
            assert min(near) < 30, (k, i, rgb)
        text = browser.find_element("id", "fitness").text
        assert f"robot 0: fitness so far {replay.fitness[0, k]:.2f}" in text


def test_play_pause_and_speed(browser, page):
    import time

    from selenium.webdriver.support.select import Select

    path, _ = page
    browser.get(path.as_uri())
    speed = Select(browser.find_element("id", "speed"))
    speed.select_by_value("0.5")  # 5 steps a second (dt 0.1 s): 60 steps take 12 s
    assert browser.execute_script("return window.embevoReplay.state.speed") == 0.5
    button = browser.find_element("id", "play")
    button.click()
    time.sleep(0.4)
    assert button.text == "Pause"
    button.click()
    stopped = browser.execute_script("return window.embevoReplay.state.frame")
    assert 0 < stopped < 60 and button.text == "Play"
    time.sleep(0.2)
    assert browser.execute_script("return window.embevoReplay.state.frame") == stopped
    speed.select_by_value("8")  # 80 steps a second: the rest plays within a second
    button.click()
    for _ in range(50):  # 0.75 s at 8x, however slow the machine is
        time.sleep(0.1)
        if browser.execute_script("return window.embevoReplay.state.frame") == 60:
            break
    assert browser.execute_script("return window.embevoReplay.state.frame") == 60
    assert button.text == "Play"  # it stops at the end
    assert not [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
