"""Headless Chromium under WebDriver for the explorer's tests: Debian's ``chromium`` and
``chromium-driver``, installed with apt where missing and this is root (as the SLURM test
installs its cluster), and the browser's console read back after each step.
"""
import os
import shutil
import subprocess

PACKAGES = ("chromium", "chromium-driver")


class Unavailable(RuntimeError):
    """No browser on this machine and no way to install one."""


def programs():
    return shutil.which("chromium") or shutil.which("chromium-browser"), shutil.which("chromedriver")


def install():
    """Install the browser and its driver with apt-get where missing (root only)."""
    browser, driver = programs()
    if browser and driver:
        return browser, driver
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        raise Unavailable("no chromium/chromedriver, and not root with apt-get to install them")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    subprocess.run(["apt-get", "update", "-qq"], env=env, capture_output=True, timeout=600)
    r = subprocess.run(["apt-get", "install", "-y", "-qq", "--no-install-recommends", *PACKAGES], env=env,
                       capture_output=True, text=True, timeout=900)
    browser, driver = programs()
    if not (browser and driver):
        raise Unavailable(f"apt-get install {' '.join(PACKAGES)} failed: {r.stderr.strip()[-300:]}")
    return browser, driver


def start(width=1500, height=1100):
    """A headless Chromium WebDriver session that keeps the page's console messages."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    browser, driver = install()
    opts = webdriver.ChromeOptions()
    opts.binary_location = browser
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
                f"--window-size={width},{height}", "--no-proxy-server", "--proxy-bypass-list=*"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(driver), options=opts)


def console_errors(driver):
    """The console's messages of level SEVERE since the last call."""
    return [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
