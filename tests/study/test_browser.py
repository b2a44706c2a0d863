"""A whole participation through the real page, in headless Debian chromium driven by
selenium with the system chromedriver, against `sp-drake study serve` on 127.0.0.1."""

import shutil

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.common.exceptions import WebDriverException
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import WebDriverWait

from sp_drake.study.store import Store
from tests.study.conftest import METHODS

CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")
pytestmark = pytest.mark.skipif(
    not (CHROMIUM and CHROMEDRIVER),
    reason="needs Debian's chromium and chromium-driver (scripts/setup installs them)")


@pytest.fixture
def browser(tmp_path):
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run", "--window-size=1280,1000",
                 f"--user-data-dir={tmp_path / 'profile'}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_page_load_timeout(20)
    yield driver
    driver.quit()


def _wait_for_text(driver, element_id: str, text: str):
    """Until the element shows `text`; while a page is replaced, lookups may hit the old
    document, so those errors mean "not yet"."""
    WebDriverWait(driver, 10, ignored_exceptions=(WebDriverException,)).until(
        lambda d: text in d.find_element(By.ID, element_id).text)


def _gone(element):
    """Whether `element` left the document: chromium says so with a stale-element error
    or, while the next page is being built, with an inspector error; both mean gone."""
    def check(_):
        try:
            element.is_enabled()
        except WebDriverException:
            return True
        return False
    return check


def _submitted(driver, send):
    """Send the answer with `send()` and wait until the next page replaced this one."""
    old = driver.find_element(By.ID, "progress-text")
    send()
    WebDriverWait(driver, 10).until(_gone(old))


def test_a_whole_participation_through_the_page(served_url, tiny_study, browser):
    browser.get(served_url + "/")
    assert not any(m in browser.page_source for m in METHODS)
    browser.find_element(By.ID, "start").click()
    total = tiny_study.per_participant
    wanted = [["B", "C", "A"], ["C", "A", "B"], ["A", "B", "C"]]
    for n in range(total):
        _wait_for_text(browser, "progress-text", f"Photo {n + 1} of {total}")
        assert not any(m in browser.page_source for m in METHODS)
        submit = browser.find_element(By.ID, "submit")
        assert not submit.is_enabled()  # nothing ranked yet
        if n == 1:  # keyboard only: letters rank, Backspace takes back, Enter submits
            body = browser.find_element(By.TAG_NAME, "body")
            body.send_keys("c", "b", Keys.BACKSPACE, "a", "b")
            assert browser.find_element(By.ID, "order").text == "C > A > B"
            _submitted(browser, lambda: body.send_keys(Keys.ENTER))
        else:  # clicks; a click on a ranked candidate takes it back
            cands = {c.get_attribute("data-id"): c
                     for c in browser.find_elements(By.CSS_SELECTOR, ".cand")}
            cands[wanted[n][1]].click()
            cands[wanted[n][1]].click()
            for letter in wanted[n]:
                cands[letter].click()
            assert cands[wanted[n][0]].find_element(By.CSS_SELECTOR, ".badge").text == "1"
            assert browser.find_element(By.ID, "order").text == " > ".join(wanted[n])
            _submitted(browser, submit.click)
    _wait_for_text(browser, "done", f"ranked all {total} photos")
    answers = Store(tiny_study).answers()
    assert [a.ranking for a in answers] == [tuple(w) for w in wanted]
    # Back on the start page, the same browser is sent to its finished participation.
    browser.get(served_url + "/")
    assert "ranked all" in browser.find_element(By.ID, "done").text
    assert len(Store(tiny_study).answers()) == total


def test_a_refused_answer_is_shown_and_nothing_is_stored(served_url, tiny_study, browser):
    browser.get(served_url + "/")
    browser.find_element(By.ID, "start").click()
    _wait_for_text(browser, "progress-text", "Photo 1 of")
    # Tamper with the page's state: a candidate ranked twice goes to the server.
    browser.execute_script("order = ['A', 'B', 'A']; draw();")
    browser.find_element(By.ID, "submit").click()
    _wait_for_text(browser, "error", "names a candidate twice")
    assert "Photo 1 of" in browser.find_element(By.ID, "progress-text").text
    assert Store(tiny_study).answers() == []
