#!/usr/bin/python3
"""The attendants' page in headless Chromium against the simulated printer (attendant_web.test):
what the page shows is checked against what the controller and the simulator publish, and the
actions against the controller's own status."""
import json
import os
import subprocess
import sys
import threading
import time
import unittest
import urllib.error
import urllib.request

import rospkg
import rospy
import rostest
from cdpr_printer.msg import AttendantAction, ControllerStatus
from cdpr_printer.srv import InjectFault
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait
from std_srvs.srv import Trigger

PKG = "cdpr_printer"
USER, PASSWORD = "tester", "a test password"
ACTIVE = (ControllerStatus.PHASE_MOVING_TO_START, ControllerStatus.PHASE_PRINTING,
          ControllerStatus.PHASE_BETWEEN_LAYERS)


class Watch:
    """The controller's phases and the recorded actions, as they arrive (wall clock)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.statuses = []       # (wall_s, phase)
        self.stop_reason = ""
        self.actions = []
        rospy.Subscriber("/cdpr/controller_status", ControllerStatus, self._status, queue_size=50)
        rospy.Subscriber("/cdpr/attendant_actions", AttendantAction, lambda m: self.actions.append(m))

    def _status(self, msg):
        with self.lock:
            self.statuses.append((time.time(), msg.phase))
            self.stop_reason = msg.stop_reason

    def phase(self):
        with self.lock:
            return self.statuses[-1][1] if self.statuses else None

    def phases_since(self, wall_s):
        with self.lock:
            return [p for t, p in self.statuses if t >= wall_s]



def wait_for(condition, timeout_s, poll_s=0.02):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(poll_s)
    return condition()


class AttendantWeb(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # The browser first, while the simulated machine boots: its start-up burst (seconds of
        # CPU on a loaded computer) would otherwise fall on the running machine's 10 ms SYNCs.
        # This process, the browser and its driver then yield to the machine.
        os.nice(10)
        options = webdriver.ChromeOptions()
        options.binary_location = "/usr/bin/chromium"
        for argument in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                         "--window-size=390,844", "--no-first-run", "--disable-extensions",
                         "--disable-background-networking", "--disable-component-update", "--disable-sync",
                         "--renderer-process-limit=1"):
            options.add_argument(argument)
        cls.browser = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
        cls.browser.get("about:blank")
        rospy.init_node("attendant_web_browser")
        cls.watch = Watch()
        cls.url = wait_for(lambda: rospy.get_param("/attendant_web/url", None), 20.0, 0.2)
        assert cls.url, "attendant_web did not say where it serves"
        tool = os.path.join(rospkg.RosPack().get_path(PKG), "tools", "attendant_web")
        users = rospy.get_param("/attendant_web/users_file")
        if os.path.exists(users):
            os.remove(users)  # this test's own file, left by an earlier run
        subprocess.run([tool, "add-user", "--users", users, USER, "--password-stdin", "--iterations", "1000"],
                       input=PASSWORD + "\n", text=True, check=True, capture_output=True)
        printing = lambda: cls.watch.phase() == ControllerStatus.PHASE_PRINTING  # noqa: E731
        latched = lambda: cls.watch.stop_reason == "winch driver stopped"  # noqa: E731
        wait_for(lambda: printing() or latched(), 35.0, 0.1)
        if latched():
            # A loaded computer can latch the simulated drives (a SYNC answered late): the
            # checks below need a printing machine, so it is recovered once, as an attendant would.
            rospy.ServiceProxy("/winch/recover", Trigger)()
            enable = rospy.ServiceProxy("/winch/enable", Trigger)
            wait_for(lambda: enable().success, 10.0, 0.5)  # once the drives have restarted
            rospy.ServiceProxy("/velocity_controller/resume", Trigger)()
            wait_for(printing, 15.0, 0.1)

    @classmethod
    def tearDownClass(cls):
        cls.browser.quit()

    def text(self, element_id):
        return self.browser.find_element(By.ID, element_id).text

    def page_shows(self, element_id, words, timeout_s):
        """True once the element's text contains `words` (polled 5 times a second)."""
        try:
            WebDriverWait(self.browser, timeout_s, poll_frequency=0.2).until(
                lambda b: words.lower() in b.find_element(By.ID, element_id).text.lower())
        except Exception:
            return False
        return True

    def observe(self, element_id):
        """From now on the page notes the wall time (ms) at which the element's text first
        changed to each new text (the text it has now counts only once it comes back)."""
        self.browser.execute_script("""
            var e = document.getElementById(arguments[0]);
            window.seen = window.seen || {};
            var seen = window.seen[arguments[0]] = {};
            var last = e.textContent;
            new MutationObserver(function () {
              if (e.textContent === last) return;
              last = e.textContent;
              if (!(last in seen)) seen[last] = Date.now();
            }).observe(e, {childList: true, characterData: true, subtree: true});""", element_id)

    def shown_at(self, element_id, words, timeout_s):
        """The wall time (s) at which the element's text first contained `words`, None: not within the timeout."""
        def first():
            seen = self.browser.execute_script("return window.seen[arguments[0]]", element_id)
            times = [t for text, t in seen.items() if words.lower() in text.lower()]
            return min(times) / 1000.0 if times else None
        return wait_for(first, timeout_s, 0.2)

    def act(self, action):
        self.browser.find_element(By.CSS_SELECTOR, "[data-action=%s]" % action).click()
        WebDriverWait(self.browser, 5).until(lambda b: b.find_element(By.ID, "confirm").is_displayed())
        self.browser.find_element(By.ID, "confirm-ok").click()
        self.assertTrue(self.page_shows("action-answer", ": done.", 10.0), self.text("action-answer"))

    def post(self, path, cookie=None, csrf=None):
        request = urllib.request.Request(self.url.rstrip("/") + path, data=json.dumps({"confirmed": True}).encode(),
                                         headers={"Content-Type": "application/json"}, method="POST")
        if cookie:
            request.add_header("Cookie", "cdpr_session=" + cookie)
        if csrf:
            request.add_header("X-CSRF-Token", csrf)
        try:
            with urllib.request.urlopen(request, timeout=5) as answer:
                return answer.status
        except urllib.error.HTTPError as error:
            return error.code

    def test_the_page(self):
        b = self.browser
        self.assertEqual(self.watch.phase(), ControllerStatus.PHASE_PRINTING,
                         "the simulated printer does not print 35 s after the start (phase %s)" % self.watch.phase())
        b.get(self.url)
        self.assertTrue(self.page_shows("headline", "printing", 10.0), "page: " + self.text("headline"))
        self.assertEqual(self.watch.phase(), ControllerStatus.PHASE_PRINTING)

        # A person crosses the light barrier: on the page within 1 s of the injection (and so of the topic).
        inject = rospy.ServiceProxy("/sim/inject_fault", InjectFault)
        self.observe("barrier")
        start = time.time()
        self.assertTrue(inject(fault="light_barrier", target="", duration_s=0.0, clear=False).success)
        shown = self.shown_at("barrier", "interrupted", 5.0)
        self.assertIsNotNone(shown, "page: " + self.text("barrier"))
        print("attendant_web: the interrupted barrier on the page %.0f ms after the injection" % (1e3 * (shown - start)))
        self.assertLess(shown - start, 1.0)
        self.assertTrue(self.page_shows("headline", "light barrier", 2.0), "page: " + self.text("headline"))
        start = time.time()
        self.assertTrue(inject(fault="light_barrier", target="", duration_s=0.0, clear=True).success)
        shown = self.shown_at("barrier", "clear", 5.0)
        self.assertIsNotNone(shown, "page: " + self.text("barrier"))
        print("attendant_web: the clear barrier on the page %.0f ms after the injection's end" % (1e3 * (shown - start)))
        self.assertLess(shown - start, 1.0)
        self.assertTrue(self.page_shows("headline", "resumes by itself", 2.0), "page: " + self.text("headline"))
        self.assertTrue(self.page_shows("headline", "printing", 15.0), "page: " + self.text("headline"))

        # A wrong password is refused.
        b.find_element(By.ID, "user").send_keys(USER)
        b.find_element(By.ID, "password").send_keys("not the password")
        b.find_element(By.ID, "login").click()
        self.assertTrue(self.page_shows("login-msg", "wrong user name or password", 10.0), self.text("login-msg"))
        self.assertFalse(b.find_element(By.ID, "action-panel").is_displayed())
        self.assertIsNone(b.get_cookie("cdpr_session"))

        b.find_element(By.ID, "user").clear()
        b.find_element(By.ID, "user").send_keys(USER)
        b.find_element(By.ID, "password").send_keys(PASSWORD)
        b.find_element(By.ID, "login").click()
        self.assertTrue(self.page_shows("who", USER, 10.0))

        # Pause pauses the controller, resume resumes it.
        self.act("pause")
        self.assertTrue(wait_for(lambda: self.watch.phase() == ControllerStatus.PHASE_PAUSED, 5.0),
                        "controller phase %s" % self.watch.phase())
        self.assertTrue(self.page_shows("headline", "paused", 2.0))
        self.act("resume")
        self.assertTrue(wait_for(lambda: self.watch.phase() in ACTIVE, 5.0), "controller phase %s" % self.watch.phase())
        self.assertTrue(self.page_shows("headline", "printing", 5.0) or self.page_shows("headline", "layer", 1.0))

        # Posted without the session, or with it and without the CSRF token: refused, untouched.
        cookie = b.get_cookie("cdpr_session")["value"]
        before = time.time()
        self.assertEqual(self.post("/api/action/pause"), 401)
        self.assertEqual(self.post("/api/action/stop", csrf="guessed"), 401)
        self.assertEqual(self.post("/api/action/pause", cookie=cookie), 403)
        self.assertEqual(self.post("/api/action/stop", cookie=cookie, csrf="guessed"), 403)
        time.sleep(1.5)
        phases = self.watch.phases_since(before)
        self.assertTrue(phases)
        self.assertFalse({ControllerStatus.PHASE_PAUSED, ControllerStatus.PHASE_STOPPED} & set(phases), phases)

        # Recorded on the topic (and, by the same record, in the log file).
        done = [(m.user, m.action, m.success) for m in self.watch.actions]
        self.assertIn((USER, "login", False), done)
        self.assertIn((USER, "pause", True), done)
        self.assertIn((USER, "resume", True), done)
        self.assertFalse([a for a in done if a[1] in ("stop",)])
        log = [json.loads(line) for line in open(rospy.get_param("/attendant_web/action_log"))]
        self.assertIn((USER, "resume", True), [(e["user"], e["action"], e["success"]) for e in log])


if __name__ == "__main__":
    rostest.rosrun(PKG, "attendant_web_browser", AttendantWeb, sys.argv)
