"""The shell commands of README.md and docs/*.md, run as written after a small training run.

Each command of a ```bash block (and each `mulvprl-*` line of a plain block) is one test, in the
order of the documents, run by the shell in a scratch folder per document whose `outputs/` is
shared (MULVPRL_ROOT points there, so nothing is written into the checkout). First README's
`mulvprl-train debug=quick` trains a small run, which also stands in for the quickstart's
`default` run (`make train`, minutes), so `head/best.ckpt` exists where the docs say.

Changes to a command, each listed in the test's id or skip reason:
- skipped: commands that need the user's dataset (`/path/to/...`, `/data/...`), a SLURM cluster,
  a W&B account or network, `make` (the quickstart and this suite itself), the paper protocol
  (`make paper`, `mulvprl-paper` other than `--dry-run` and `--report-only`);
- placeholders filled in: `RUN`, `CKPT`, `A.ckpt`, `B.ckpt`, `my_flight.mp4`;
- `debug=smoke` appended to training commands that would train at full length (every
  `mulvprl-train` with overrides but no `debug=`), `limits.max_time_s=20` to the flight sweep and
  `hydra.sweeper.n_trials=2 trainer.limit_val_batches=null` to hyperparameter searches.

The commands that are not run are checked: those in README's prose (`mulvprl-...` in backticks)
and in the config files' header comments (`#   mulvprl-...`) name an entry point and compose with
the app's config; the "Next:" lines of the training run name an entry point and checkpoints that
exist. All of them use the bare names that README's `source .venv/bin/activate` puts on PATH.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path

import pytest
from hydra.core.override_parser.overrides_parser import OverridesParser
from shared import compose_app, compose_config

from mulvprl.apps.cli import quote_path_values

REPO = Path(__file__).resolve().parents[2]
DOCUMENTS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
BLOCK = re.compile(r"```(\w*)\n(.*?)```", re.S)
RUN = "outputs/runs/mulvprl/sim/default"
SKIPS = [
    (re.compile(r"/path/to/|/data/"), "needs the user's dataset"),
    (re.compile(r"launcher=slurm"), "needs a SLURM cluster"),
    (re.compile(r"^wandb "), "needs a W&B account and network"),
    (re.compile(r"^make train"), "the quickstart (minutes); README's debug=quick run stands in"),
    (re.compile(r"^make test"), "runs the test suite this test is part of"),
    (re.compile(r"^source \.venv/bin/activate"), "the test's PATH has the environment first"),
    (
        re.compile(r"^make paper|^mulvprl-paper (?!--dry-run|--report-only)"),
        "the paper protocol (hours); tests/app/test_paper.py runs it at a tiny budget",
    ),
]
QUICK_DATA = Path(compose_config("debug=quick").data.root).name  # debug=quick's dataset
FOOTAGE = f"outputs/datasets/sim/{QUICK_DATA}/testing/steer001/images"
PLACEHOLDERS = {
    "ckpt=RUN/": f"ckpt={RUN}/",
    "ckpt=CKPT": f"ckpt={RUN}/head/best.ckpt",
    "CKPT my_flight.mp4": f"{RUN}/head/best.ckpt {FOOTAGE}",
    # Two checkpoints, one of them by a path with `=` (the run folder of debug=quick).
    "ckpt=A.ckpt,B.ckpt": f"ckpt={RUN}/head/best.ckpt,{RUN[:-7]}debug=quick/head/last.ckpt",
}


@dataclass(frozen=True)
class DocCommand:
    document: str
    line: int
    text: str

    @property
    def id(self) -> str:
        return f"{self.document}:{self.line}"


def doc_commands() -> list[DocCommand]:
    commands = []
    for path in DOCUMENTS:
        text = path.read_text()
        for block in BLOCK.finditer(text):
            language, body = block.group(1), block.group(2)
            if language not in ("bash", "sh", ""):
                continue
            first_line = text.count("\n", 0, block.start(2)) + 1
            pending, start = "", 0
            for offset, raw in enumerate(body.splitlines()):
                line = re.sub(r"\s+#.*$", "", raw).strip()
                if not pending:
                    start = first_line + offset
                if line.endswith("\\"):
                    pending += line[:-1] + " "
                    continue
                line, pending = (pending + line).strip(), ""
                if not line or line.startswith("#"):
                    continue
                if language or line.startswith("mulvprl-"):
                    commands.append(DocCommand(path.name, start, line))
    return commands


def as_run(command: str) -> str:
    """The command as the test runs it (placeholders filled in, long runs shortened)."""
    command = command.removeprefix(".venv/bin/")
    for placeholder, value in PLACEHOLDERS.items():
        command = command.replace(placeholder, value)
    if command.startswith("mulvprl-train ") and "debug=" not in command:
        command += " debug=smoke"
    if command.startswith("mulvprl-fly -m"):
        command += " limits.max_time_s=20"
    if "hparams_search=" in command:
        # two trials; every validation batch, since smoke's first two hold collision frames only
        # and a search may optimise a steering metric
        command += " hydra.sweeper.n_trials=2 trainer.limit_val_batches=null"
    return command


@pytest.fixture(scope="module")
def docs_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("docs")
    (root / "outputs").mkdir()
    return root


def environment(cwd: Path) -> dict[str, str]:
    bin_dir = str(Path(sys.executable).parent)
    return {
        **os.environ,
        "MULVPRL_ROOT": str(cwd),
        "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}",
        "OMP_NUM_THREADS": "1",
        "WANDB_MODE": "offline",
        "WANDB_SILENT": "true",
    }


def document_folder(root: Path, document: str) -> Path:
    """A scratch working folder per document; all of them share one outputs/."""
    folder = root / Path(document).stem
    if not folder.is_dir():
        folder.mkdir()
        (folder / "outputs").symlink_to(root / "outputs")
    return folder


@pytest.fixture(scope="module")
def trained(docs_root: Path) -> Path:
    """README's `mulvprl-train debug=quick`, also linked as the quickstart's `default` run."""
    cwd = document_folder(docs_root, "README.md")
    result = subprocess.run(
        "mulvprl-train debug=quick",
        shell=True,
        cwd=cwd,
        env=environment(cwd),
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    (docs_root / "train.out").write_text(result.stdout)
    runs = docs_root / "outputs" / "runs" / "mulvprl" / "sim"
    (runs / "default").symlink_to(runs / "debug=quick")
    assert (runs / "default" / "head" / "best.ckpt").is_file()
    return docs_root


COMMANDS = doc_commands()


@pytest.mark.slow
@pytest.mark.parametrize("command", COMMANDS, ids=[c.id for c in COMMANDS])
def test_docs_command_runs_as_written(command: DocCommand, trained: Path) -> None:
    for pattern, reason in SKIPS:
        if pattern.search(command.text):
            pytest.skip(f"{command.text!r}: {reason}")
    cwd = document_folder(trained, command.document)
    run = as_run(command.text)
    result = subprocess.run(
        run, shell=True, cwd=cwd, env=environment(cwd), capture_output=True, text=True, timeout=900
    )
    assert result.returncode == 0, f"{run}\n{result.stdout[-1500:]}\n{result.stderr[-3000:]}"
    assert "Traceback" not in result.stderr, result.stderr[-3000:]


def test_commands_are_found_in_every_document() -> None:
    found = {c.document for c in COMMANDS}
    assert {"README.md", "evaluation.md", "flight.md", "compare.md", "simulator.md"} <= found
    assert all(not c.text.endswith("\\") for c in COMMANDS)


SCRIPTS = {e.name for e in entry_points(group="console_scripts") if e.value.startswith("mulvprl.")}
# The apps that are Hydra apps, by their config (conf/<name>.yaml).
HYDRA_APPS = {f"mulvprl-{name}": name for name in ("train", "eval", "fly", "export", "simulate")}
INLINE = re.compile(r"`(mulvprl-[a-z]+(?:\s[^`]*)?)`")
CONFIG_COMMAND = re.compile(r"^#\s{2,}((?:\.venv/bin/)?mulvprl-\S*.*?)(?:\s+#.*)?$")


def inline_commands() -> list[DocCommand]:
    """README's `mulvprl-...` in backticks outside code blocks."""
    text = (REPO / "README.md").read_text()
    prose = BLOCK.sub(lambda block: "\n" * block.group(0).count("\n"), text)
    return [
        DocCommand("README.md", prose.count("\n", 0, m.start()) + 1, " ".join(m.group(1).split()))
        for m in INLINE.finditer(prose)
    ]


def config_commands() -> list[DocCommand]:
    """The example commands of the config files' header comments."""
    commands = []
    for path in sorted((REPO / "conf").rglob("*.yaml")):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if match := CONFIG_COMMAND.match(line):
                name = str(path.relative_to(REPO))
                commands.append(DocCommand(name, number, match.group(1)))
    return commands


def first_choices(overrides: list[str]) -> list[str]:
    """A multirun's overrides with each sweep replaced by its first choice."""
    parsed = OverridesParser.create().parse_overrides(quote_path_values(overrides))
    return [
        f"{o.get_key_element()}={next(o.sweep_string_iterator())}"
        if o.is_sweep_override()
        else o.input_line
        for o in parsed
    ]


def check_command(text: str) -> None:
    """`text` names an entry point by its bare name and, for a Hydra app, composes."""
    app, *args = shlex.split(text)
    assert app in SCRIPTS, f"{text!r}: {app} is not an entry point ({', '.join(sorted(SCRIPTS))})"
    if app in HYDRA_APPS:
        # -m: a multirun; [key=value]: an optional override, as the comment writes it
        overrides = [a for a in args if a not in ("-m", "--multirun") and not a.startswith("[")]
        compose_app(HYDRA_APPS[app], *first_choices(overrides))


WRITTEN = inline_commands() + config_commands()


@pytest.mark.parametrize("command", WRITTEN, ids=[c.id for c in WRITTEN])
def test_written_command_names_an_app_and_composes(command: DocCommand) -> None:
    check_command(command.text)


def test_every_command_uses_the_bare_names_of_the_activated_environment() -> None:
    readme = (REPO / "README.md").read_text()
    activate = readme.index("source .venv/bin/activate")
    first_bare = min(readme.index("\nmulvprl-"), readme.index("`mulvprl-"))
    assert activate < first_bare
    for command in [*COMMANDS, *WRITTEN]:
        assert not command.text.startswith(".venv/bin/"), command.id
    assert {c.document for c in WRITTEN} >= {"README.md", "conf/fly.yaml", "conf/export.yaml"}


def next_lines(output: str) -> list[str]:
    """The commands under a run's "Next:", each without its trailing comment."""
    lines = output[output.index("\nNext:\n") + 7 :].splitlines()
    commands = []
    for line in lines:
        if not line.startswith("  ") or line.startswith("  ("):
            break
        commands.append(line.split("   #")[0].strip())
    return commands


@pytest.mark.slow
def test_the_next_lines_of_a_run_name_apps_and_existing_checkpoints(trained: Path) -> None:
    commands = next_lines((trained / "train.out").read_text())
    assert [c.split()[0] for c in commands] == ["mulvprl-eval", "mulvprl-fly", "mulvprl-compare"]
    cwd = document_folder(trained, "README.md")
    for command in commands:
        app, *args = shlex.split(command)
        assert app in SCRIPTS, command
        for arg in args:
            key, _, value = arg.partition("=")
            if key in ("ckpt", "coll_ckpt"):
                assert (cwd / value).is_file(), command
        if app in HYDRA_APPS:
            compose_app(HYDRA_APPS[app], *quote_path_values(args))
