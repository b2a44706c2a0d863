"""A study folder on disk, split by who may see what.

``items.json`` and ``media/`` are all a participant's page is built from: per item the
object name and opaque candidate letters, images named ``media/<item>/image.jpg`` and
``media/<item>/<letter>.jpg``. Which method each letter stands for lives only in
``key.json``, which the participant pages never read. ``answers.sqlite`` is the store,
``results/`` what `study results` writes.
"""

import json
from dataclasses import dataclass
from pathlib import Path

from sp_drake.errors import ConfigError

FORMAT = "sp-drake-study"
VERSION = 1
ITEMS_FILE = "items.json"
KEY_FILE = "key.json"
MEDIA_DIR = "media"
STORE_FILE = "answers.sqlite"
RESULTS_DIR = "results"
IMAGE_NAME = "image.jpg"


@dataclass(frozen=True)
class Item:
    """One image to rank: the object and the candidates' letters in display order."""

    item_id: str
    object_name: str
    candidates: tuple[str, ...]

    def media_names(self) -> tuple[str, ...]:
        return (IMAGE_NAME,) + tuple(f"{c}.jpg" for c in self.candidates)


@dataclass(frozen=True)
class Study:
    root: Path
    per_participant: int
    seed: int
    items: dict[str, Item]  # in the order they were made

    def media_path(self, item_id: str, name: str) -> Path | None:
        """The file behind a media URL, or None for anything the study did not make
        (so no request can reach a path outside media/)."""
        item = self.items.get(item_id)
        if item is None or name not in item.media_names():
            return None
        return self.root / MEDIA_DIR / item_id / name


def _read_json(path: Path, what: str) -> dict:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise ConfigError(f"{path.parent}: not a study folder (cannot read {what} "
                          f"{path.name}: {e})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ConfigError(f"{path}: not a {FORMAT} file")
    return data


def load_study(root) -> Study:
    """The participant-facing part of the study in `root`; ConfigError when it is not one."""
    root = Path(root)
    data = _read_json(root / ITEMS_FILE, "its items")
    try:
        items = {d["id"]: Item(d["id"], d["object"], tuple(d["candidates"]))
                 for d in data["items"]}
        return Study(root, int(data["per_participant"]), int(data["seed"]), items)
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(f"{root / ITEMS_FILE}: malformed study items ({e})") from None


def load_key(root) -> dict:
    """The unblinding key: ``methods`` (labels), ``sources`` (how each was made) and
    ``items`` (item id -> ``source`` and ``candidates``: letter -> method label)."""
    data = _read_json(Path(root) / KEY_FILE, "its key")
    if not all(isinstance(data.get(k), (dict, list)) for k in ("methods", "sources", "items")):
        raise ConfigError(f"{Path(root) / KEY_FILE}: malformed study key")
    return data
