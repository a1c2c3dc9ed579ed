"""``dzsym report --sweep STORE``: the page of a sweep's store, its content, and rendered in headless Chromium.

Chromium is Debian's ``chromium`` (the approach of ``test_report_browser.py``): the browser test
skips without it, except under ``CI=true``, where a missing browser fails.
"""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path

import pytest

from dzsym.cli import main
from dzsym.sweep.store import read_store

pytestmark = pytest.mark.simulation

FIRST_ORDER = str(Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py")
PROBE = """<script>
window.addEventListener("load", () => {
  const data = document.body.dataset;
  data.decoded = Array.from(document.querySelectorAll("figure img")).filter(i => i.naturalWidth > 100).length;
  data.worstRows = document.querySelectorAll("table.worst tbody tr").length;
  data.worstTables = document.querySelectorAll("table.worst").length;
});
</script>"""


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.body, self.sections, self.images, self.scripts = {}, [], 0, 0

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "body":
            self.body = attrs
        if tag == "section":
            self.sections.append(attrs.get("id"))
        if tag == "img" and (attrs.get("src") or "").startswith("data:image/png;base64,"):
            self.images += 1
        if tag == "script":
            self.scripts += 1


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    store, out = folder / "store", folder / "report"
    assert main(["sweep", FIRST_ORDER, "--samples", "40", "--t-final", "0.01", "--chunk", "16",
                 "--store", str(store)]) == 0
    assert main(["report", "--sweep", str(store), "--out", str(out)]) == 0
    return store, out / "sweep.html"


def test_the_page_has_each_property_its_pictures_and_the_worst_draws_with_replays(page):
    store, html = page
    identity, table = read_store(store)
    parsed = _Page()
    text = html.read_text(encoding="utf-8")
    parsed.feed(text)
    assert parsed.scripts == 0 and "http://" not in text and "https://" not in text  # offline
    assert parsed.sections == [f"property-{name}" for name in identity.properties]
    # A scatter pair and a histogram each, but in_sets: the tour's law has no projected estimates,
    # so nothing to bound and no margin to plot.
    assert parsed.images == 2 * (len(identity.properties) - 1)
    worst = min(table.to_pylist(), key=lambda r: r["margin_bounded"])
    assert f"dzsym simulate {FIRST_ORDER} --set b_r={worst['set_b_r']!r}" in text


def test_a_replay_command_of_the_page_reruns_its_draw(page, capsys):
    store, html = page
    _, table = read_store(store)
    worst = min(table.to_pylist(), key=lambda r: r["margin_bounded"])
    text = html.read_text(encoding="utf-8")
    start = text.index(f"dzsym simulate {FIRST_ORDER} --set b_r={worst['set_b_r']!r}")
    command = text[start:text.index("</code>", start)]
    capsys.readouterr()
    assert main([*command.split()[1:], "--json"]) == 0
    replayed = json.loads(capsys.readouterr().out)["properties"]["bounded"]
    assert replayed["measured"] == pytest.approx(worst["measured_bounded"], rel=1e-9)


def test_report_sweep_on_a_folder_that_is_not_a_store_is_one_line(tmp_path, capsys):
    assert main(["report", "--sweep", str(tmp_path), "--out", str(tmp_path / "out")]) == 64
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "is not a dzsym sweep store" in err


def test_the_sweep_page_renders_in_headless_chromium(chromium, page, tmp_path):
    store, html = page
    identity, table = read_store(store)
    probed = tmp_path / "probed.html"
    probed.write_text(html.read_text(encoding="utf-8").replace("</body>", PROBE + "</body>"), encoding="utf-8")
    result = chromium.run(tmp_path, "--virtual-time-budget=5000", "--dump-dom", probed.as_uri())
    dom = _Page()
    dom.feed(result.stdout)
    plotted = len(identity.properties) - 1  # all but in_sets, which has nothing to bound on this law
    assert dom.body["data-decoded"] == str(2 * plotted)  # every PNG decoded
    assert dom.body["data-worst-tables"] == str(plotted)
    assert dom.body["data-worst-rows"] == str(plotted * min(10, table.num_rows))
