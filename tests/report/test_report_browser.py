"""The HTML report rendered in a real headless Chromium: table, MathML and plots present and drawn.

Chromium is Debian's ``chromium``. The tests never install it: ``.ci/run`` does, so under ``CI=true``
a missing Chromium fails; elsewhere the tests skip with the reason (``apt-get install chromium`` to run them).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from html.parser import HTMLParser

import pytest

pytestmark = [pytest.mark.browser, pytest.mark.solver, pytest.mark.simulation]

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars")

#: Injected into a copy of the report only (the report itself has no scripts): records what Chromium
#: actually laid out, as attributes the dumped DOM carries.
PROBE = """<script>
window.addEventListener("load", () => {
  const data = document.body.dataset;
  const img = document.querySelector("figure img");
  data.imgNaturalWidth = img ? img.naturalWidth : 0;
  const math = document.querySelector("math");
  data.mathIsMathml = math ? String(math instanceof MathMLElement) : "false";
  const frac = document.querySelector("math mfrac");
  const box = frac ? frac.getBoundingClientRect() : {width: 0, height: 0};
  data.fracBox = Math.round(box.width) + "x" + Math.round(box.height);
  data.verdictRows = document.querySelectorAll("table.verdicts tbody tr").length;
});
</script>"""


@pytest.fixture(scope="session")
def chromium():
    """The path of Debian's Chromium binary (skip without it; under CI, fail: ``.ci/run`` installs it)."""
    found = shutil.which("chromium") or (os.path.exists("/usr/bin/chromium") and "/usr/bin/chromium")
    if not found:
        message = "headless Chromium is not installed (Debian: apt-get install chromium)"
        if os.environ.get("CI") == "true":
            pytest.fail(message + "; .ci/run should have installed it")
        pytest.skip(message)
    return found


def _run(chromium, tmp_path, *args):
    profile = tmp_path / "profile"
    command = [chromium, *FLAGS, f"--user-data-dir={profile}", *args]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr[-2000:]
    return result


class _Collector(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.body, self.rows, self._in_verdicts = {}, {}, 0, False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags[tag] = self.tags.get(tag, 0) + 1
        if tag == "body":
            self.body = attrs
        if tag == "table" and "verdicts" in (attrs.get("class") or ""):
            self._in_verdicts = True
        if tag == "tr" and self._in_verdicts:
            self.rows += 1

    def handle_endtag(self, tag):
        if tag == "table":
            self._in_verdicts = False


@pytest.fixture(scope="module")
def report(small_results, tmp_path_factory):
    from dzsym.report.build import write_report

    paths = write_report(small_results, tmp_path_factory.mktemp("report"))
    return paths["html"]


def test_dom_has_the_verdict_table_mathml_and_a_drawn_plot(chromium, report, small_results, tmp_path):
    probed = tmp_path / "probed.html"
    probed.write_text(report.read_text(encoding="utf-8").replace("</body>", PROBE + "</body>"), encoding="utf-8")
    dom = _run(chromium, tmp_path, "--virtual-time-budget=5000", "--dump-dom", probed.as_uri()).stdout
    page = _Collector()
    page.feed(dom)
    claims = small_results["sections"]["verify"]["claims"]
    assert page.rows == len(claims) + 1  # the header row and one per claim
    assert page.tags.get("math", 0) >= 3 * len(claims)
    assert page.tags.get("img", 0) >= 1
    assert page.body["data-verdict-rows"] == str(len(claims))
    assert page.body["data-math-is-mathml"] == "true"  # parsed as MathML, not unknown HTML
    width, height = map(int, page.body["data-frac-box"].split("x"))
    assert width > 0 and height > 0  # a fraction was laid out
    assert int(page.body["data-img-natural-width"]) > 100  # the embedded PNG decoded


def test_screenshot_is_not_blank(chromium, report, tmp_path):
    from matplotlib.image import imread

    shot = tmp_path / "shot.png"
    _run(chromium, tmp_path, "--window-size=1280,1000", f"--screenshot={shot}", report.as_uri())
    pixels = imread(shot)[..., :3]
    assert pixels.shape[:2] == (1000, 1280)
    not_white = (pixels < 0.9).any(axis=-1).mean()
    assert not_white > 0.05, f"only {not_white:.1%} of the screenshot is not white"
