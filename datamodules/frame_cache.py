"""Decode and preprocess each frame of a split once, into a uint8 memory map shared by workers."""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import uuid
import warnings
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from mulvprl.errors import DatasetError

from .layout import Trajectory
from .preprocess import Preprocess

log = logging.getLogger(__name__)

FRAMES = "frames.npy"
INDEX = "index.json"
_FORMAT = 1


class FrameCache:
    """A finished cache folder: frames (N, H, W) uint8 and the trajectory offsets into them.

    The memory map is opened lazily in each process (and dropped when pickled), so dataloader
    workers map the same file instead of copying the array.
    """

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        index = _read_index(self.folder)
        if index is None:
            raise DatasetError(f"{self.folder / INDEX}: missing or unreadable frame cache index")
        self.preprocess_key: str = index["preprocess"]
        self.image_size: tuple[int, int] = tuple(index["size"])
        self.names: list[str] = [t["name"] for t in index["trajectories"]]
        self.offsets = np.array([t["offset"] for t in index["trajectories"]], dtype=np.int64)
        self.lengths = np.array([t["length"] for t in index["trajectories"]], dtype=np.int64)
        self._frames: np.ndarray | None = None
        self._pid: int | None = None

    @property
    def frames(self) -> np.ndarray:
        """The read-only (N, H, W) uint8 memory map of this process."""
        if self._frames is None or self._pid != os.getpid():
            self._frames = np.load(self.folder / FRAMES, mmap_mode="r")
            self._pid = os.getpid()
        return self._frames

    def __len__(self) -> int:
        return int(self.lengths.sum())

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_frames": None, "_pid": None}


def open_frame_cache(
    trajectories: Sequence[Trajectory],
    preprocess: Preprocess,
    cache_root: Path,
    source: Path,
    threads: int | None = None,
) -> FrameCache:
    """The cache of `source` (a split folder) for `preprocess`, built first if missing or stale.

    The folder name hashes every frame's path, size and mtime with the preprocessing key, so a
    touched or replaced image gives a new cache; the stale one beside it is rebuilt and removed.
    """
    sources = _sources(trajectories)
    locator = _digest([str(Path(source).resolve()), preprocess.key()])[:10]
    parent = Path(cache_root) / f"{Path(source).parent.name}-{Path(source).name}-{locator}"
    folder = parent / _digest([preprocess.key(), sources])[:16]
    if _matches(folder, preprocess, sources):
        return FrameCache(folder)
    stale = [p for p in parent.glob("*") if p != folder and not p.name.startswith(".")]
    if folder.exists() or stale:
        warnings.warn(
            f"{source}: frame cache {(stale or [folder])[0]} no longer matches its frames; "
            "rebuilding",
            stacklevel=2,
        )
    _build(folder, trajectories, preprocess, sources, threads)
    for old in stale:
        shutil.rmtree(old, ignore_errors=True)
    return FrameCache(folder)


def _sources(trajectories: Sequence[Trajectory]) -> list[list]:
    stats = []
    for trajectory in trajectories:
        for path in trajectory.frames:
            st = path.stat()
            stats.append([str(path.resolve()), st.st_size, st.st_mtime_ns])
    return stats


def _digest(payload: object) -> str:
    return hashlib.sha256(json.dumps(payload).encode()).hexdigest()


def _read_index(folder: Path) -> dict | None:
    try:
        index = json.loads((folder / INDEX).read_text())
    except (OSError, ValueError):
        return None
    return index if isinstance(index, dict) and index.get("format") == _FORMAT else None


def _matches(folder: Path, preprocess: Preprocess, sources: list[list]) -> bool:
    index = _read_index(folder)
    if index is None or index["preprocess"] != preprocess.key() or index["sources"] != sources:
        return False
    try:
        frames = np.load(folder / FRAMES, mmap_mode="r")
    except (OSError, ValueError):
        return False
    return frames.dtype == np.uint8 and frames.shape == (len(sources), *preprocess.output_size)


def _build(
    folder: Path,
    trajectories: Sequence[Trajectory],
    preprocess: Preprocess,
    sources: list[list],
    threads: int | None,
) -> None:
    """Write into a private temporary folder and rename it, so a killed build is never reused."""
    tmp = folder.parent / f".tmp-{folder.name}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    new = _missing_folders(tmp.parent)
    tmp.mkdir(parents=True)
    log.info("building frame cache %s (%d frames)", folder, len(sources))
    try:
        frames = np.lib.format.open_memmap(
            tmp / FRAMES, mode="w+", dtype=np.uint8, shape=(len(sources), *preprocess.output_size)
        )
        entries, offset = [], 0
        with ThreadPoolExecutor(max_workers=threads or min(8, os.cpu_count() or 1)) as pool:
            for trajectory in trajectories:
                start = offset
                for chunk in preprocess.load_experiment(
                    trajectory.frames, trajectory.name, pool.map
                ):
                    frames[offset : offset + len(chunk)] = chunk
                    offset += len(chunk)
                entries.append({"name": trajectory.name, "offset": start, "length": offset - start})
        frames.flush()
        del frames
        index = {
            "format": _FORMAT,
            "preprocess": preprocess.key(),
            "size": list(preprocess.output_size),
            "trajectories": entries,
            "sources": sources,
        }
        (tmp / INDEX).write_text(json.dumps(index))
        if folder.exists() and not _matches(folder, preprocess, sources):
            shutil.rmtree(folder)
        try:
            os.replace(tmp, folder)
        except OSError:
            if not _matches(folder, preprocess, sources):
                raise
            shutil.rmtree(tmp)  # another process finished the same cache first
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        # a failed first build (a corrupt frame) leaves no empty cache folder either
        for created in new:
            try:
                created.rmdir()
            except OSError:  # another build wrote into it meanwhile
                break
        raise


def _missing_folders(folder: Path) -> list[Path]:
    """`folder` and its parents that do not exist yet, the deepest first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing
