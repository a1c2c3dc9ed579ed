"""Every command line README.md and docs/*.md show, run as written, with its documented exit code.

The lines are read from the files at collection, so a line written today is tested today. What counts
as a command line:

- in a code block (indented, or fenced and not ``python``): a line that starts with a command
  (``dzsym``, ``.venv/bin/dzsym``, ``dask``, ``/usr/bin/time``, ...); in a block that shows a session
  (``$ dzsym ...`` followed by its output) only the ``$`` lines. A trailing ``# exit N`` documents a
  nonzero exit code; any other trailing ``# ...`` is a comment. A line ending in ``&`` starts a
  service (a Dask scheduler, a worker): it runs in the background before the next line of its block,
  which is its test, and is stopped after it.
- inline, in the text or a table: a code span that starts with ``dzsym <command> <argument>``. A span
  of a command alone (`` `dzsym sweep` ``) names the command: it must be one of ``dzsym --help``'s and
  have a synopsis in README's table of commands, whose lines are tested.
- a synopsis (a span with placeholders, ``[optional]`` groups and ``a|b`` alternatives) is expanded
  (:func:`expand`): the required words on a bundled law (``NAME``) and on the tour's law (``FILE``,
  docs/examples/first_order.py), each alternative of a required word, and each optional group
  added alone on the tour's law (on the first bundled law that has what it needs, a preset, when the
  tour's law has none). Placeholders take values from the law itself (:func:`_law_values`): its first
  claim, a parameter at its value, its first state at its initial value, its first preset.
- a python block preceded by "In a file `F`:" is written to ``F`` before the commands run (the
  README's ``my_law.py``).

Each runs through bash in a fresh temporary folder holding copies of docs/ (and docs/examples/ at its
top, as a user who copied the tour's law has it) and of the law files a line names, with a timeout;
the user's checkout is only read. A command that reads what another one writes (``report --sweep``,
``--resume``, ``generate --check --output``, ``report --out``) gets it made first
(:func:`_prerequisites`). Tiers: ``list``, ``verify`` of one law, ``generate``, ``simulate``, small
sweeps and sweep pages run by default; ``check``, ``mutate``, ``experiment``, ``bench``, ``verify``
of every law or with ``--certify``/``--weakest``, sweeps of more than 20 draws or on Dask, and
non-dzsym lines are ``slow`` (``--thorough``). The lines in :data:`NOT_RUN` are not run, each with its
reason; every other line is, in some tier, and a failure names the file and line.
"""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

REPOSITORY = Path(__file__).resolve().parents[2]
DOCUMENTS = ("README.md", *sorted(f"docs/{p.name}" for p in (REPOSITORY / "docs").glob("*.md")))
TOUR_LAW = "first_order.py"  # docs/examples/first_order.py, copied to the folder's top
BUNDLED_LAW = "wang2004"
VENV_BIN = Path(sys.executable).parent

#: Lines not run, each with the reason (matched on the line as written, or on ``file: line as written``).
NOT_RUN = {
    "dzsym bench --commands":
        "times mutate jasim_t1 and dzsym check of every law, each a fresh process (tens of minutes on 2 cores); "
        "its --quick form runs, and tests/benchmarks/test_bench_smoke.py tests its machinery",
    "docs/TOUR.md: dzsym verify my_law.py":
        "the tour's my_law.py there is a declaration without its source, not shown whole; its one-line "
        "refusal is shown below it and asserted by tests/unit/test_declare.py (the README's my_law.py, "
        "written out whole, runs)",
    'python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/dzsym check':
        "installs dzsym into a fresh virtual environment from the registries: what .ci/run does on a clean "
        "clone (its `dzsym check` runs here as `dzsym check`)",
    'python3 -m venv .venv && .venv/bin/pip install -e ".[dev]" && .venv/bin/python -m pytest':
        "installs the development tools and runs this test suite, which would run itself: .ci/run does it",
    "chromium --headless --no-sandbox --window-size=1200,1050 --screenshot=docs/report.png "
    "dzsym-report/report.html": "rewrites the committed screenshot of the report (not a dzsym command)",
}

#: A line of a code block that is a command, and a code span in the text that is one (``dask worker``
#: in a sentence names a program, it is not a command line; a block line starting with it is).
#: Lines of the default tier's shape that take a minute or more, run with --thorough, each with why.
SLOW_LINES = {
    "dzsym verify tests/prove/corpus/textbook.py": "twelve textbook derivations and their 25 mutants",
    "dzsym verify tests/prove/corpus/smooth.py": "44 textbook claims with smooth functions, a branch and bound "
    "among them",
    "dzsym verify docs/examples/raw_coordinates.py --jobs 1": "theorem 1 in raw coordinates for n = 3 and 4, "
    "one process",
    # The same command at longer horizons: `--t-final 20` runs by default on the same path (the adaptive
    # pair, the claims watched in C, memory independent of the horizon).
    "dzsym simulate jasim_t2 --t-final 40": "theorem 2 over 40 s; --t-final 20 runs by default",
    "dzsym simulate jasim_t2 --t-final 200": "theorem 2 over 200 s; --t-final 20 runs by default",
    "dzsym simulate jasim_t2 --t-final 200 --json": "theorem 2 over 200 s; --t-final 20 runs by default",
    "dzsym simulate jasim_t2 --t-final 1000": "theorem 2 over 1,000 s; --t-final 20 runs by default",
}

_COMMAND = re.compile(r"^(?:\.venv/bin/)?dzsym\s|^(?:\.venv/bin/)?dask\s|^/usr/bin/time\s.*\bdzsym\s|"
                      r"^sphinx-build\s|^python3 -m venv\s|^DASK_CONFIG=|^chromium\s")
_SPAN_COMMAND = re.compile(r"^(?:\.venv/bin/)?dzsym\s|^/usr/bin/time\s.*\bdzsym\s|^sphinx-build\s|"
                           r"^python3 -m venv\s|^chromium\s")
#: Fenced blocks of these languages hold commands; a plain fence holds a command's output.
_SHELL = {"sh", "bash", "shell", "console"}
_SPAN = re.compile(r"`([^`\n]+)`")
_PLACEHOLDERS = {"NAME", "FILE", "CLAIM", "ID", "N", "S", "K", "DIR", "PATH", "OP", "ADDR", "P", "R", "A",
                 "k=v", "x=v", "PNG", "JSON", "COMMAND", "DT", "SIGNAL=BOUND", "T"}
_SLOW_COMMANDS = {"check", "mutate", "experiment", "bench"}


@dataclass(frozen=True)
class Documented:
    """One command line as a document shows it."""

    file: str
    line: int
    text: str
    exit_code: int = 0
    background: tuple = ()  # the ``&`` lines of its block before it
    synopsis: bool = False

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}"


@dataclass(frozen=True)
class Run:
    """One command to run, for every documented line it stands for, with what must exist first."""

    sources: tuple  # the Documented lines (the same command, written in several places, runs once)
    command: str
    slow: bool
    prerequisites: tuple = ()
    exit_code: int = 0

    @property
    def documented(self) -> Documented:
        return self.sources[0]

    @property
    def where(self) -> str:
        return ", ".join(d.where for d in self.sources)


# -- reading the documents -------------------------------------------------------------------------
def _strip_comment(text: str) -> tuple[str, int]:
    """The command without its trailing ``# comment``, and the exit code a ``# exit N`` documents."""
    match = re.search(r"\s+#\s*(.*)$", text)
    if not match:
        return text.strip(), 0
    code = re.match(r"exit (\d+)", match.group(1))
    return text[: match.start()].strip(), int(code.group(1)) if code else 0


def _blocks(lines):
    """``(first line number, language, [(number, text)])`` of every code block."""
    i, out = 0, []
    while i < len(lines):
        fence = re.match(r"^\s*```(\w*)", lines[i])
        if fence:
            body, j = [], i + 1
            while j < len(lines) and not lines[j].lstrip().startswith("```"):
                body.append((j + 1, lines[j]))
                j += 1
            out.append((i + 1, fence.group(1) or "output", body))
            i = j + 1
            continue
        if lines[i].startswith("    ") and lines[i].strip() and (i == 0 or not lines[i - 1].strip()):
            body, j = [], i
            while j < len(lines) and (lines[j].startswith("    ") or not lines[j].strip()):
                body.append((j + 1, lines[j][4:]))
                j += 1
            out.append((i + 1, "text", body))
            i = j
            continue
        i += 1
    return out


def documented_lines(file: str) -> tuple[list, dict]:
    """``(commands, files)``: the command lines of ``file`` and the files its text asks the reader to write."""
    lines = (REPOSITORY / file).read_text(encoding="utf-8").splitlines()
    commands, files, in_block = [], {}, set()
    for start, language, body in _blocks(lines):
        in_block.update(number for number, _ in body)
        if language == "python":
            before = " ".join(lines[max(0, start - 3): start - 1])
            named = re.search(r"[Ii]n a file `([\w.-]+\.py)`:\s*$", before)
            if named:
                files[named.group(1)] = "\n".join(text for _, text in body) + "\n"
            continue
        if language not in _SHELL and language != "text":
            continue
        session = any(text.startswith("$ ") for _, text in body)
        background = []
        for number, text in body:
            if session and not text.startswith("$ "):
                continue
            text = text.removeprefix("$ ")
            if not _COMMAND.match(text.strip()) or re.match(r"\S*dzsym [\w-]+: ", text.strip()):
                continue  # not a command, or dzsym's own message ("dzsym verify: error: ...") shown as output
            command, code = _strip_comment(text)
            if command.endswith("&"):
                background.append(command)
                continue
            commands.append(Documented(file, number, command, code, tuple(background)))
            background = []
    for number, text in enumerate(lines, start=1):
        if number in in_block:
            continue
        for match in _SPAN.finditer(text):
            span = match.group(1).replace("\\|", "|").strip()
            if not _SPAN_COMMAND.match(span):
                continue
            code = re.match(r"[^`]{0,20}?\bexits? (\d+)", text[match.end():])
            code = int(code.group(1)) if code else 0
            words = span.split()
            if len(words) == 2 and words[0].endswith("dzsym") and not words[1].startswith("-") and not code:
                commands.append(Documented(file, number, span, synopsis=None))  # names the command
                continue
            synopsis = any(w.strip("[]|.") in _PLACEHOLDERS or "[" in w or "|" in w.strip("[]")
                           for w in words[2:]) or "..." in words
            commands.append(Documented(file, number, span, code, synopsis=synopsis))
    return commands, files


@cache
def everything():
    commands, files = [], {}
    for file in DOCUMENTS:
        found, written = documented_lines(file)
        commands += found
        files.update(written)
    return commands, files


# -- synopses ----------------------------------------------------------------------------------------
def _tokens(text: str) -> list:
    """Words, ``[``, ``]`` and ``|`` where it separates options (``--workers K|--scheduler ADDR``)."""
    text = text.replace("[", " [ ").replace("]", " ] ")
    text = re.sub(r"\|(?=--)", " | ", text)
    return text.split()


def _parse(tokens, i=0):
    """``(alternatives, next index)``: each alternative a list of words and ``("opt", alternatives)``."""
    alternatives, current = [], []
    while i < len(tokens):
        token = tokens[i]
        if token == "[":
            inner, i = _parse(tokens, i + 1)
            current.append(("opt", inner))
            continue
        if token == "]":
            return [*alternatives, current], i + 1
        if token == "|":
            alternatives.append(current)
            current = []
        else:
            current.append(token)
        i += 1
    return [*alternatives, current], i


def _expansions(tree):
    """Word lists: the required words, each alternative of a required word, each optional group alone."""
    required = [item for item in tree if isinstance(item, str)]

    def with_choice(words, index, value):
        return [*words[:index], value, *words[index + 1:]]

    def first(word):  # the alternative the other words are tried with: the tour's law where it is one
        values = word.split("|")
        return "FILE" if "FILE" in values else values[0]

    base = [first(w) if "|" in w and not w.startswith("-") else w for w in required]
    out = [base]
    for index, word in enumerate(required):
        if "|" in word and not word.startswith("-"):
            out += [with_choice(base, index, value) for value in word.split("|") if value != first(word)]
    for position, item in enumerate(tree):
        if isinstance(item, str):
            continue
        before = sum(isinstance(x, str) for x in tree[:position])
        for alternative in item[1]:
            for inner in _expansions(alternative):
                out.append([*base[:before], *inner, *base[before:]])
    unique = []
    for words in out:
        words = [w for w in words if w != "..."]
        if words not in unique:
            unique.append(words)
    return unique


def _required(text: str) -> list[list[str]]:
    """The expansions of a synopsis's required words alone (each alternative of a required word)."""
    (tree,), _ = _parse(_tokens(text))
    return _expansions([item for item in tree if isinstance(item, str)])


def expand(text: str) -> list[list[str]]:
    """The word lists a synopsis stands for (placeholders not yet given values)."""
    (tree,), _ = _parse(_tokens(text))
    return _expansions(tree)


# -- values of placeholders ---------------------------------------------------------------------------
@cache
def _law_values(target: str) -> dict:
    from dzsym.load import load_case

    case = load_case(str(REPOSITORY / "docs" / "examples" / target) if target.endswith(".py") else target)
    claims = [c.id for d in case.derivations for c in d.claims]
    loop = case.loop
    values = {"ID": claims[0], "CLAIM": claims[0], "benchmark": case.benchmark is not None}
    if loop is not None:
        parameter = next(iter(case.preset_values(None).parameters.items()), None)
        if parameter is None:
            parameter = (str(loop.parameters[0]), float(loop.parameter_vector()[0]))
        values["k=v"] = f"{parameter[0]}={parameter[1]!r}"
        values["x=v"] = f"{loop.states[0]}={float(loop.initial_state[0])!r}"
        values["SIGNAL=BOUND"] = f"{loop.states[0]}=1e7"  # wider than the default 1e6: the run is the law's
    if case.horizons is not None:
        values["DT"] = repr(float(case.horizons.dt))
    presets = list(getattr(case, "presets", {}) or {})
    if presets:
        values["P"] = shlex.quote(presets[0])
    return values


@cache
def _subcommands() -> dict:
    from dzsym.cli import build_parser

    parser = build_parser()
    return dict(next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices)


@cache
def _operators() -> list:
    mutate = _subcommands()["mutate"]
    return list(next(a for a in mutate._actions if "--operator" in a.option_strings).choices)


_OPTION_VALUES = {"--samples": "3", "--seed": "1", "--jobs": "2", "--chunk": "2", "--workers": "1",
                  "--store": "store.sweep", "--sweep": "store.sweep", "--out": "out", "--output": "out",
                  "--rtol": "1e-6", "--atol": "1e-8", "--plot": "out.png", "--write": "out.json",
                  "--fmu": "fmu",
                  # a period of the tour's law's check horizon (1 s) below its largest (0.125 s, docs/DEPLOY.md)
                  "--sample-period": "0.01"}


def _instantiate(words, law):
    """The words with every placeholder given a value on ``law``; ``None`` when ``law`` lacks one."""
    values = _law_values(law if {"NAME", "FILE"} & set(words) else BUNDLED_LAW)
    if _times_the_hand_written_c(words) and not values["benchmark"]:
        return None  # `dzsym bench LAW` is for laws that declare a benchmark (the others exit 64, saying so)
    out = []
    for k, word in enumerate(words):
        option = words[k - 1] if k else ""
        if word == "NAME":
            out.append(BUNDLED_LAW if law.endswith(".py") else law)
        elif word == "FILE":
            out.append(law)
        elif word == "CLAIM":
            out.append(_law_values(BUNDLED_LAW)["CLAIM"])
        elif word in ("ID", "k=v", "x=v", "P", "DT", "SIGNAL=BOUND"):
            if word not in values:
                return None
            out.append(values[word])
        elif word == "OP":
            out.append(_operators()[0])
        elif word == "ADDR":
            out.append("$DZSYM_TEST_SCHEDULER")
        elif word == "COMMAND":
            out.append(f"list {BUNDLED_LAW}")
        elif word in _PLACEHOLDERS:
            out.append(_OPTION_VALUES.get(option, "2"))
        else:
            out.append(word)
    return out


def _times_the_hand_written_c(words) -> bool:
    return "bench" in words and bool({"NAME", "FILE"} & set(words)) and "--sweep-scaling" not in words


def _given(words):
    """The words with values: on the tour's law for ``FILE``, else (or where the tour's law lacks what a
    placeholder needs, a preset) on the first bundled law that has it."""
    given = _instantiate(words, TOUR_LAW)
    if given is not None:
        return given
    named = ["NAME" if w == "FILE" else w for w in words]
    for law in (BUNDLED_LAW, "sato2005", "jasim_t1", "jasim_t2"):
        given = _instantiate(named, law)
        if given is not None:
            return given
    raise AssertionError(f"no law gives every placeholder of {words} a value")


def _writes_the_checkout(words) -> bool:
    """``dzsym generate`` of bundled laws without ``--output`` writes the checkout's generated/."""
    if "generate" not in words or "--output" in words or "--check" in words or "--fmu" in words:
        return False  # --fmu writes its DIR, not the checkout
    after = words[words.index("generate") + 1:]
    return not any(w.endswith(".py") for w in after)


def _options(words) -> dict:
    return {w: (words[k + 1] if k + 1 < len(words) else "") for k, w in enumerate(words) if w.startswith("--")}


def _is_slow(words) -> bool:
    words = [w for w in words if not w.startswith("/usr/bin/time") and w not in ("-f",)]
    start = next((k for k, w in enumerate(words) if w.endswith("dzsym")), None)
    if start is None:
        return True  # dask, sphinx-build, ...: services and tools, slow tier
    rest = words[start + 1:]
    if not rest:
        return True
    command, options = rest[0], _options(rest)
    positional = [w for w in rest[1:] if not w.startswith("-") and w not in options.values()]
    if command in _SLOW_COMMANDS or {"--certify", "--weakest", "--certificates"} & set(options):
        return True
    if command == "verify" and not positional and "--claim" not in options:
        return True  # every bundled claim
    if command == "sweep":
        samples = options.get("--samples", "")
        return not samples.isdigit() or int(samples) > 20 or "--workers" in options or "--scheduler" in options
    if command == "report":
        return "--sweep" not in options  # from a check's results: made by a check first
    return False


def _prerequisites(words) -> tuple:
    """The commands that make what ``words`` reads (each a plain command line)."""
    start = next((k for k, w in enumerate(words) if w.endswith("dzsym")), None)
    if start is None or start + 1 >= len(words):
        return ()
    rest, options = words[start + 1:], _options(words[start + 1:])
    command = rest[0]
    first = []
    if command == "report" and "--sweep" in options:
        first.append(f"dzsym sweep {TOUR_LAW} --samples 3 --t-final 0.05 --store {options['--sweep']}")
    elif command == "report" and "--from" not in options:
        first.append(f"dzsym check {TOUR_LAW} --out {options.get('--out') or 'dzsym-report'}")
    if "--resume" in options:
        first.append(" ".join(w for w in words if w != "--resume"))
    if command == "generate" and "--check" in options and "--output" in options:
        first.append(" ".join(w for w in words if w != "--check"))
    if command == "certificate" and len(rest) > 2:  # the certificates it checks, written by verify first
        first.append(f"dzsym verify {options.get('--law') or 'sato2005'} --certificates {rest[2]}")
    return tuple(first)


@cache
def runs() -> list:
    """Every :class:`Run` of every documented line (the lines of :data:`NOT_RUN` left out).

    ``dzsym generate`` of bundled laws without ``--output`` would write the checkout's generated/: it
    runs with ``--output out`` added (the checkout is only read).
    """
    commands, _ = everything()
    # A command whose exit code a document states (`dzsym list` ... exits 1) is held to it wherever
    # a synopsis stands for it too.
    stated = {_plain(d.text): d.exit_code for d in commands if d.synopsis is False and d.exit_code}
    found = {}  # (command, exit code, background) -> [sources], first instances
    for documented in commands:
        if _not_run(documented) or documented.synopsis is None:
            continue
        expansions = expand(documented.text) if documented.synopsis else [documented.text.split()]
        required = len(_required(documented.text)) if documented.synopsis else 1
        for index, words in enumerate(expansions):
            given = _given(words) if documented.synopsis else words
            if _writes_the_checkout(given):
                given = [*given, "--output", "out"]
            command = " ".join(given)
            key = (_plain(command), stated.get(_plain(command), documented.exit_code), documented.background)
            sources, first = found.setdefault(key, ([], []))
            if documented not in sources:
                sources.append(documented)
                first.append(index < required)
    out = []
    for (command, code, _), (sources, first) in found.items():
        words = command.split()
        # The default tier runs the required words of every cheap line; the other expansions of a
        # synopsis (each optional group, each alternative) run with --thorough.
        slow = _is_slow(words) or not any(first) or command in SLOW_LINES
        out.append(Run(tuple(sources), command, slow, _prerequisites(words), code))
    return out


def _not_run(documented: Documented) -> bool:
    return documented.text in NOT_RUN or f"{documented.file}: {documented.text}" in NOT_RUN


def _plain(command: str) -> str:
    """The command with ``.venv/bin/dzsym`` read as ``dzsym`` (the same program, from the folder it runs in)."""
    return re.sub(r"(^|\s)\.venv/bin/dzsym\b", r"\1dzsym", command)


# -- running -------------------------------------------------------------------------------------------
def _folder(tmp_path: Path) -> Path:
    """A fresh working folder: copies of docs/, the tour's examples at its top, the corpus, a .venv link."""
    import shutil

    work = tmp_path / "work"
    shutil.copytree(REPOSITORY / "docs", work / "docs", ignore=shutil.ignore_patterns("*.png", "__pycache__"))
    for example in (REPOSITORY / "docs" / "examples").glob("*.py"):
        shutil.copy(example, work / example.name)
    shutil.copytree(REPOSITORY / "tests" / "prove" / "corpus", work / "tests" / "prove" / "corpus",
                    ignore=shutil.ignore_patterns("__pycache__"))
    (work / ".venv").symlink_to(Path(sys.prefix))
    for name, text in everything()[1].items():
        (work / name).write_text(text)
    return work


def _environment(work: Path) -> dict:
    env = {**os.environ, "PATH": f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}", "PYTHONDONTWRITEBYTECODE": "1"}
    env.pop("CI", None)
    return env


def _tail(text: str, lines: int = 12) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


def _run(command: str, work: Path, env: dict, timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", command], check=False, cwd=work, env=env, capture_output=True, text=True,
                          timeout=timeout)


def _wait_for_scheduler(command: str, *, seconds: float = 120.0) -> None:
    """Until the scheduler a command names (``tcp://HOST:PORT``) accepts connections, then a few seconds
    more for its workers to join."""
    import socket

    found = re.search(r"tcp://([\d.]+):(\d+)", command)
    deadline = time.monotonic() + seconds
    while found and time.monotonic() < deadline:
        try:
            socket.create_connection((found.group(1), int(found.group(2))), timeout=1).close()
            break
        except OSError:
            time.sleep(0.5)
    time.sleep(5)


def _params():
    out = []
    for run in runs():
        marks = [pytest.mark.slow] if run.slow else []
        if re.search(r"\b(simulate|sweep|check|experiment|mutate|bench)\b", run.command):
            marks.append(pytest.mark.simulation)
        if re.search(r"\b(verify|check|mutate)\b", run.command):
            marks.append(pytest.mark.solver)
        out.append(pytest.param(run, marks=marks, id=f"{run.where}: {run.command}"))
    return out


@pytest.mark.parametrize("run", _params())
def test_a_documented_command_runs_as_written(run: Run, tmp_path):
    documented = run.documented
    work = _folder(tmp_path)
    env = _environment(work)
    timeout = 3600 if run.slow else 600
    services = []
    try:
        for line in documented.background:
            services.append(subprocess.Popen(["bash", "-c", line.rstrip("&").strip()], cwd=work, env=env,
                                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                             start_new_session=True))
        if documented.background:
            _wait_for_scheduler(run.command)
        if "$DZSYM_TEST_SCHEDULER" in run.command:
            from distributed import LocalCluster

            cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                   dashboard_address=None)
            services.append(cluster)
            env["DZSYM_TEST_SCHEDULER"] = cluster.scheduler_address
        for first in run.prerequisites:
            made = _run(first, work, env, timeout)
            assert made.returncode == 0, (f"{run.where}: `{first}` (to make what `{run.command}` reads) "
                                          f"exited {made.returncode}\n{_tail(made.stderr)}")
        done = _run(run.command, work, env, timeout)
    finally:
        for service in services:
            if isinstance(service, subprocess.Popen):
                os.killpg(service.pid, signal.SIGTERM)
                service.wait(timeout=30)
            else:
                service.close()
    shown = "; ".join(f"{d.where}: `{d.text}`" for d in run.sources)
    assert done.returncode == run.exit_code, (
        f"{shown}\n  ran as `{run.command}`: exited {done.returncode}, documented {run.exit_code}\n"
        f"stdout: {_tail(done.stdout, 6)}\nstderr: {_tail(done.stderr)}")


# -- the extraction itself ------------------------------------------------------------------------------
def test_every_command_named_in_the_docs_is_a_command_with_a_synopsis_in_the_readme():
    commands, _ = everything()
    table = {d.text.split()[1] for d in commands if d.file == "README.md" and d.synopsis}
    known = _subcommands()
    named = {(d.where, d.text.split()[-1]) for d in commands if d.synopsis is None and len(d.text.split()) == 2}
    unknown = sorted(f"{where}: dzsym {name}" for where, name in named if name not in known)
    assert not unknown, f"not dzsym commands: {unknown}"
    missing = sorted({name for _, name in named} - table)
    assert not missing, f"commands the docs name with no synopsis in README's table of commands: {missing}"


def test_every_documented_line_is_run_in_some_tier_or_listed_with_its_reason():
    commands, _ = everything()
    ran = {d.where for run in runs() for d in run.sources}
    left = [d.where + ": " + d.text for d in commands if d.synopsis is not None and not _not_run(d)
            and d.where not in ran]
    assert not left
    stale = sorted(set(NOT_RUN) - {d.text for d in commands} - {f"{d.file}: {d.text}" for d in commands})
    assert not stale, f"NOT_RUN lists lines no document shows any more: {stale}"


def test_the_extraction_reads_blocks_sessions_spans_and_synopses():
    commands, files = everything()
    texts = {d.text for d in commands}
    assert "dzsym verify first_order.py" in texts  # a session line ($ ...), its output left out
    assert "dzsym sweep wang2004 --samples 2000 --t-final 0.5 --store w.sweep" in texts  # comment stripped
    assert "my_law.py" in files and "Derivation(" in files["my_law.py"]
    assert expand("dzsym generate [NAME|FILE ...] [--output DIR] [--check]") == [
        ["dzsym", "generate"], ["dzsym", "generate", "FILE"], ["dzsym", "generate", "NAME"],
        ["dzsym", "generate", "--output", "DIR"], ["dzsym", "generate", "--check"]]
    sweeps = expand("dzsym sweep NAME|FILE --samples N [--workers K|--scheduler ADDR] [--store PATH [--resume]]")
    assert sweeps[:2] == [["dzsym", "sweep", "FILE", "--samples", "N"], ["dzsym", "sweep", "NAME", "--samples", "N"]]
    assert ["dzsym", "sweep", "FILE", "--samples", "N", "--scheduler", "ADDR"] in sweeps
    assert ["dzsym", "sweep", "FILE", "--samples", "N", "--store", "PATH", "--resume"] in sweeps
    assert _given(["dzsym", "simulate", "FILE", "--preset", "P"])[2] != TOUR_LAW  # the tour's law has no preset
    assert "dzsym generate --output out" in {run.command for run in runs()}  # never the checkout's generated/
    twice = [run for run in runs() if run.command == "dzsym verify first_order.py"]
    assert len(twice) == 1 and {d.file for d in twice[0].sources} >= {"README.md", "docs/TOUR.md"}
