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
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from shared import compose_config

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
