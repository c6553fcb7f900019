"""The output folder of a batch: what is done, the manifest, ``labels.jsonl``.

Layout::

    DIR/manifest.json          the sweep (as read), its hash, facer's version, counts, part ids
    DIR/labels.jsonl           one JSON object per item done, in item order
    DIR/images/<id>.png        stills       DIR/clips/<id>.mp4       clips
    DIR/masks/<id>.png         stills       DIR/masks/<id>/<frame>.png  clips
    DIR/labels/<id>.json       each item's label line (written last: the item is done)

Every file is written to a hidden temporary name and renamed (``facer.io.atomic``), so an
interrupted run leaves only whole files under their real names; the temporary leftovers of a
killed run (``.<name>.*.part.<ext>``) are removed by the next run. ``labels.jsonl`` is
assembled from the label files, atomically, at the end of every run (also an interrupted one),
so it never holds a broken line. A second run renders only items without a label file. A
folder made by another sweep (another hash) is refused.
"""

from __future__ import annotations

import json
from pathlib import Path

from facer.batch.items import Item
from facer.batch.sweep import Sweep
from facer.errors import FacerError

__all__ = ["Dataset", "MANIFEST", "LABELS"]

MANIFEST = "manifest.json"
LABELS = "labels.jsonl"
FOLDERS = ("images", "clips", "masks", "labels")


class Dataset:
    """The output folder ``out`` of ``sweep`` (its ``items``)."""

    def __init__(self, out: str | Path, sweep: Sweep, items: list[Item]) -> None:
        self.out = Path(out)
        self.sweep = sweep
        self.items = items

    def label_path(self, item: Item) -> Path:
        return self.out / "labels" / f"{item.id}.json"

    def media_path(self, item: Item) -> Path:
        if self.sweep.kind == "still":
            return self.out / "images" / f"{item.id}.png"
        return self.out / "clips" / f"{item.id}.mp4"

    def check(self) -> None:
        """Refuse a folder that holds another sweep's dataset, or is a file."""
        if self.out.exists() and not self.out.is_dir():
            raise FacerError(f"{self.out}: expected an output folder, got a file")
        m = self.out / MANIFEST
        if not m.is_file():
            return
        try:
            old = json.loads(m.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            raise FacerError(f"{m}: cannot read the manifest of this folder ({err}); remove it "
                             "to start the dataset afresh") from None
        if old.get("sweep_sha256") != self.sweep.sha256:
            raise FacerError(f"{self.out}: holds a dataset of another sweep (hash "
                             f"{str(old.get('sweep_sha256'))[:12]}, this one "
                             f"{self.sweep.sha256[:12]}); use another folder, or remove it")

    def clean_partials(self) -> int:
        """Remove temporary files a killed run left; returns how many."""
        n = 0
        for folder in (self.out, *(self.out / f for f in FOLDERS)):
            if not folder.is_dir():
                continue
            for p in folder.rglob(".*.part*"):
                if p.is_file():
                    p.unlink()
                    n += 1
        return n

    def done(self) -> set[str]:
        """Ids of the items done (label file and picture or clip present)."""
        labels = self.out / "labels"
        if not labels.is_dir():
            return set()
        have = {p.stem for p in labels.glob("*.json") if not p.name.startswith(".")}
        return {it.id for it in self.items if it.id in have and self.media_path(it).is_file()}

    def missing(self) -> list[Item]:
        done = self.done()
        return [it for it in self.items if it.id not in done]

    def finish(self) -> int:
        """Write ``labels.jsonl`` (items done, in order) and the manifest; returns the count
        of items done."""
        from facer.io.atomic import atomic_write_bytes

        done = self.done()
        lines = []
        for it in self.items:
            if it.id in done:
                data = self.label_path(it).read_bytes()
                lines.append(data if data.endswith(b"\n") else data + b"\n")
        self.out.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(self.out / LABELS, b"".join(lines))
        self.write_manifest(len(lines))
        return len(lines)

    def write_manifest(self, done: int) -> None:
        from facer import __version__
        from facer.io.atomic import atomic_write_text
        from facer.render.masks import PALETTE, PART_IDS, UNKNOWN_IDS

        s = self.sweep
        manifest = {
            "name": s.name,
            "facer_version": __version__,
            "sweep_sha256": s.sha256,
            "sweep": s.data,
            "kind": s.kind,
            "count": len(self.items),
            "done": done,
            "complete": done == len(self.items),
            "layout": {
                "labels": LABELS,
                "media": "images/<id>.png" if s.kind == "still" else "clips/<id>.mp4",
                "masks": (None if not s.masks else
                          "masks/<id>.png" if s.kind == "still" else "masks/<id>/<frame>.png"),
            },
            "mask_part_ids": PART_IDS,
            "mask_other_parts": f"ids {UNKNOWN_IDS[0]}..{UNKNOWN_IDS[1] - 1}: "
                                f"{UNKNOWN_IDS[0]} + crc32(name) mod "
                                f"{UNKNOWN_IDS[1] - UNKNOWN_IDS[0]}, next free id on collision",
            "mask_palette": {str(i): PALETTE[i].tolist() for i in sorted(PART_IDS.values())},
        }
        self.out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.out / MANIFEST,
                          json.dumps(manifest, indent=1, sort_keys=False, default=str) + "\n")
