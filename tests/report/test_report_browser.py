"""The HTML report rendered in a real headless Chromium: table, MathML and plots present and drawn.

Chromium is Debian's ``chromium``. The tests never install it: ``.ci/run`` does, so under ``CI=true``
a missing Chromium fails; elsewhere the tests skip with the reason (``apt-get install chromium`` to run them).
"""

from __future__ import annotations

from html.parser import HTMLParser

import pytest

pytestmark = [pytest.mark.browser, pytest.mark.solver, pytest.mark.simulation]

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
    dom = chromium.run(tmp_path, "--virtual-time-budget=5000", "--dump-dom", probed.as_uri()).stdout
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
    chromium.run(tmp_path, "--window-size=1280,1000", f"--screenshot={shot}", report.as_uri())
    pixels = imread(shot)[..., :3]
    assert pixels.shape[:2] == (1000, 1280)
    not_white = (pixels < 0.9).any(axis=-1).mean()
    assert not_white > 0.05, f"only {not_white:.1%} of the screenshot is not white"
