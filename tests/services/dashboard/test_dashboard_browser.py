"""The dashboard in a real headless browser: Debian's chromium driven by its chromedriver
(selenium, both binaries named: nothing is downloaded). A person signs in through the form,
a primitive learned by ``POST /primitives`` appears, its figure renders, segments load by
htmx, no page logs a console error, and every page fits a 375 x 812 phone screen.

A screenshot of each page, on a desktop and on a phone, goes to ``CPRIM_SCREENSHOT_DIR``
if it is set (else a temporary folder). Without the browser the tests skip, except under
``CI=true``, where they fail (``.ci/run`` installs it).
"""

import base64
import os
from pathlib import Path

import pytest
from dashboard_helpers import ADMIN_TOKEN, learn, unique
from helpers import wait_until
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By

CHROMIUM = Path(os.environ.get("CPRIM_CHROMIUM", "/usr/bin/chromium"))
CHROMEDRIVER = Path(os.environ.get("CPRIM_CHROMEDRIVER", "/usr/bin/chromedriver"))
DESKTOP = {"width": 1280, "height": 900, "deviceScaleFactor": 1, "mobile": False}
PHONE = {"width": 375, "height": 812, "deviceScaleFactor": 2, "mobile": True}
#: Seconds a page, an htmx fragment or an image may take on a loaded machine.
TIMEOUT_S = 60.0


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    folder = os.environ.get("CPRIM_SCREENSHOT_DIR")
    path = Path(folder) if folder else tmp_path_factory.mktemp("screenshots")
    path.mkdir(parents=True, exist_ok=True)
    return path


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not os.access(p, os.X_OK)]
    if missing:
        why = f"no browser: {', '.join(missing)} missing (apt-get install chromium chromium-driver)"
        if os.environ.get("CI") == "true":
            pytest.fail(f"{why}; CI=true: the browser tests must run")
        pytest.skip(why)
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    profile = tmp_path_factory.mktemp("chromium-profile")
    for flag in (
        "--headless=new",
        "--no-sandbox",  # as root (CI), chromium refuses its sandbox
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--no-first-run",
        "--disable-extensions",
        "--disable-background-networking",
        f"--user-data-dir={profile}",
        "--window-size=1280,900",
    ):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    log = tmp_path_factory.mktemp("chromedriver") / "chromedriver.log"
    service = Service(executable_path=str(CHROMEDRIVER), log_output=str(log))
    driver = webdriver.Chrome(options=options, service=service)
    driver.set_page_load_timeout(TIMEOUT_S)
    yield driver
    driver.quit()


def console_errors(driver) -> list[str]:
    """The console's errors since the last call (script errors, CSP refusals, failed loads)."""
    return [entry["message"] for entry in driver.get_log("browser") if entry["level"] == "SEVERE"]


def screen(driver, metrics: dict) -> None:
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", metrics)


def capture(driver, path: Path) -> None:
    """The whole page (beyond the screen's height) as a PNG."""
    shot = driver.execute_cdp_cmd(
        "Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True}
    )
    path.write_bytes(base64.b64decode(shot["data"]))


def settled(driver) -> bool:
    """The document loaded, and htmx holds no request (``htmx-request`` marks one)."""
    return driver.execute_script(
        "return document.readyState === 'complete' && typeof htmx !== 'undefined'"
        " && document.querySelector('.htmx-request') === null"
    )


def open_page(driver, url: str) -> None:
    driver.get(url)
    wait_until(lambda: settled(driver), TIMEOUT_S, f"{url} to load")


def sign_in(driver, server, token: str, page: str) -> None:
    open_page(driver, server.url + page)
    assert driver.current_url.startswith(server.url + "/ui/login?next=")
    driver.find_element(By.ID, "token").send_keys(token)
    driver.find_element(By.CSS_SELECTOR, "form.login button").click()
    wait_until(lambda: driver.current_url == server.url + page, TIMEOUT_S, "the login")
    wait_until(lambda: settled(driver), TIMEOUT_S, f"{page} to load")


def figure_width(driver) -> int:
    return driver.execute_script(
        "const img = document.getElementById('figure');"
        "return img && img.complete ? img.naturalWidth : 0;"
    )


def test_every_page_loads_clean_on_a_desktop_and_a_phone(
    browser, dash_server, learned, taught, shots
):
    console_errors(browser)
    for device, metrics in (("phone", PHONE), ("desktop", DESKTOP)):
        screen(browser, metrics)
        open_page(browser, dash_server.url + "/ui/login")
        capture(browser, shots / f"login-{device}.png")
        assert console_errors(browser) == [], (device, "login")
    sign_in(browser, dash_server, ADMIN_TOKEN, "/ui/")
    pages = {
        "home": "/ui/",
        "primitives": "/ui/primitives",
        "primitive": f"/ui/primitives/{learned.name}",
        "version": f"/ui/primitives/{learned.name}/versions/1",
        "robot": f"/ui/robots/{taught.robot}",
        "log": f"/ui/logs/{taught.log_ids[0]}",
    }
    for device, metrics in (("desktop", DESKTOP), ("phone", PHONE)):
        screen(browser, metrics)
        for label, page in pages.items():
            open_page(browser, dash_server.url + page)
            assert browser.title.endswith("- cprim"), (label, browser.title)
            if label == "version":
                wait_until(lambda: figure_width(browser) > 0, TIMEOUT_S, "the figure")
            if label == "log":  # the segments, loaded by htmx after the page
                wait_until(
                    lambda: browser.execute_script(
                        "return document.getElementById('segment-table') !== null"
                    ),
                    TIMEOUT_S,
                    "the segments fragment",
                )
            width = browser.execute_script(
                "return [document.documentElement.scrollWidth, window.innerWidth]"
            )
            # Tables scroll inside their box; the page itself never scrolls sideways.
            assert width[0] <= width[1], (device, label, width)
            assert width[1] == metrics["width"], (device, label, width)
            capture(browser, shots / f"{label}-{device}.png")
            assert console_errors(browser) == [], (device, label)
    screen(browser, DESKTOP)


def test_a_primitive_learned_by_post_appears_with_its_figure(
    browser, dash_server, api, learned, taught
):
    console_errors(browser)
    open_page(browser, dash_server.url + "/ui/primitives")
    if "/ui/login" in browser.current_url:  # run alone: sign in first
        sign_in(browser, dash_server, ADMIN_TOKEN, "/ui/primitives")
    name = unique("funnel-new")
    assert name not in browser.page_source
    learn(api, name, taught.segment_ids)
    open_page(browser, dash_server.url + "/ui/primitives")
    browser.find_element(By.LINK_TEXT, name).click()
    wait_until(lambda: browser.current_url.endswith(f"/ui/primitives/{name}"), TIMEOUT_S, name)
    browser.find_element(By.LINK_TEXT, "v1").click()
    wait_until(lambda: figure_width(browser) > 0, TIMEOUT_S, f"the figure of {name}")
    assert figure_width(browser) > 400  # the figure itself, not a broken-image icon
    assert browser.find_element(By.ID, "axes").text.startswith("2")
    assert console_errors(browser) == []


def test_a_version_2_page_shows_its_rotation_on_a_desktop_and_a_phone(
    browser, dash_server, learned_peg, shots
):
    console_errors(browser)
    page = f"/ui/primitives/{learned_peg.name}/versions/1"
    open_page(browser, dash_server.url + page)
    if "/ui/login" in browser.current_url:  # run alone: sign in first
        sign_in(browser, dash_server, ADMIN_TOKEN, page)
    for device, metrics in (("desktop", DESKTOP), ("phone", PHONE)):
        screen(browser, metrics)
        open_page(browser, dash_server.url + page)
        wait_until(lambda: figure_width(browser) > 0, TIMEOUT_S, "the figure")
        point = browser.find_element(By.ID, "reference-point").text
        assert point.startswith("(0.000, 0.000, -0.060) m"), point
        count = len(learned_peg.record["rotation"]["compliant_axes"])
        assert browser.find_element(By.ID, "rotational-axes").text.startswith(str(count))
        width = browser.execute_script(
            "return [document.documentElement.scrollWidth, window.innerWidth]"
        )
        assert width[0] <= width[1], (device, width)
        capture(browser, shots / f"version-6d-{device}.png")
        assert console_errors(browser) == [], device
    screen(browser, DESKTOP)


def test_logging_out_closes_the_dashboard(browser, dash_server):
    open_page(browser, dash_server.url + "/ui/")
    if "/ui/login" in browser.current_url:
        sign_in(browser, dash_server, ADMIN_TOKEN, "/ui/")
    cookie = browser.get_cookie("cprim_dashboard")
    assert cookie["httpOnly"] is True
    assert cookie["sameSite"] == "Strict"
    assert "cprim_dashboard" not in browser.execute_script("return document.cookie")
    browser.find_element(By.CSS_SELECTOR, "form.inline button").click()
    wait_until(lambda: browser.current_url == dash_server.url + "/ui/login", TIMEOUT_S, "logout")
    open_page(browser, dash_server.url + "/ui/primitives")
    assert browser.current_url.startswith(dash_server.url + "/ui/login?next=")
    assert console_errors(browser) == []
