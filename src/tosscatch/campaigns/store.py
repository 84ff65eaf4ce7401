"""The campaign folder: rows streamed to Parquet as runs finish, resumed, finished atomically.

While a campaign runs, its rows live in a hidden sibling of ``--out``,
``.<name>.campaign-partial/``: ``spec.json`` (the spec, to recognise it on ``--resume``)
and ``parts/part-*.parquet``, each a batch of finished rows written to a temporary name
and renamed, so a killed campaign leaves only whole parts. ``--resume`` reads them (and
the table of a finished campaign at ``--out`` of the same spec) and runs only the missing
indices. Every Parquet file records the table's column version
(:data:`~tosscatch.campaigns.runs.SCHEMA_VERSION`); ``--resume`` refuses files of another
version (or other columns) with an error that names the columns that differ.

When every row is in, the finished folder is assembled in another hidden sibling
(``runs.parquet`` sorted by index, ``summary.json`` written last, ``figures/``) and renamed
onto ``--out``. Like a run folder (:mod:`tosscatch.io.run_folder`), an earlier folder there
survives until the new one is whole; unlike it, ``--out`` is replaced only when it is
empty or an earlier campaign folder (its ``summary.json`` says ``"kind":
"tosscatch-campaign"``), never a user's files.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import shutil
import tempfile
import uuid
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from tosscatch.campaigns.runs import METRICS, SCHEMA_VERSION, TIMING_COLUMNS
from tosscatch.campaigns.spec import CampaignSpec
from tosscatch.errors import CampaignError, OutputError
from tosscatch.io.run_folder import check_writable, make_staging_dir, to_jsonable

__all__ = ["KIND", "TABLE", "CampaignFolder", "row_schema"]

#: ``summary.json``'s ``"kind"`` in a campaign folder.
KIND = "tosscatch-campaign"
#: The table's file name in a finished campaign folder.
TABLE = "runs.parquet"

_ARROW = {"float": pa.float64(), "int": pa.int64(), "bool": pa.bool_(), "str": pa.string()}
#: The Parquet metadata key that holds :data:`~tosscatch.campaigns.runs.SCHEMA_VERSION`.
SCHEMA_KEY = b"tosscatch.campaign_schema_version"


def row_schema(spec: CampaignSpec) -> pa.Schema:
    """Columns of the campaign table: index, seed, parameters, status, metrics, timing."""
    fields = [pa.field("index", pa.int64(), nullable=False), pa.field("seed", pa.int64())]
    fields += [pa.field(p.key, _ARROW[p.kind]) for p in spec.parameters]
    fields += [pa.field("status", pa.string()), pa.field("message", pa.string())]
    fields += [pa.field(name, _ARROW[kind]) for name, (kind, _) in METRICS.items()]
    timing = {"wall_s": pa.float64(), "attempts": pa.int64(), "worker": pa.string()}
    fields += [pa.field(name, timing[name]) for name in TIMING_COLUMNS]
    return pa.schema(fields, metadata={SCHEMA_KEY: str(SCHEMA_VERSION).encode()})


def _schema_version(schema: pa.Schema) -> int | None:
    """The version a Parquet file's schema records (None: none, the tables of version 1)."""
    raw = (schema.metadata or {}).get(SCHEMA_KEY)
    try:
        return None if raw is None else int(raw)
    except ValueError:
        return -1


def _check_schema(path: Path, schema: pa.Schema) -> None:
    """Refuse a file written with other columns than ``schema`` (a clear ``--resume`` error)."""
    found = pq.read_schema(path)
    version = _schema_version(found)
    if version == SCHEMA_VERSION and found.remove_metadata().equals(schema.remove_metadata()):
        return
    ours, theirs = set(schema.names), set(found.names)
    diff = [f"+{n}" for n in sorted(ours - theirs)] + [f"-{n}" for n in sorted(theirs - ours)]
    raise CampaignError(
        "--resume",
        f"{path} has campaign table version {version or '1 (none recorded)'}, this tosscatch "
        f"writes version {SCHEMA_VERSION} (columns {', '.join(diff) or 'retyped'}); rows of "
        "two versions cannot share a table: run the campaign again into another --out",
    )


def _is_campaign_folder(path: Path) -> bool:
    try:
        summary = json.loads((path / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(summary, dict) and summary.get("kind") == KIND


def _read_parts(parts: Iterable[Path], schema: pa.Schema) -> list[pa.Table]:
    tables = []
    for part in parts:
        try:
            _check_schema(part, schema)
            tables.append(pq.read_table(part, schema=schema))
        except (OSError, pa.ArrowException) as err:
            raise CampaignError(
                "--resume", f"cannot read {part} ({err}); remove it to run its rows again"
            ) from err
    return tables


class CampaignFolder:
    """The folders of one campaign at ``out`` (module docstring).

    Args:
        out: the finished campaign folder (``--out``).
        spec: the campaign.
        resume: continue an unfinished campaign of the same spec (or extend a finished one).

    Raises:
        OutputError: ``out`` is a file, a folder of other files, or not writable.
        CampaignError: an unfinished campaign is in the way and ``resume`` is false, or
            ``resume`` finds a campaign of another spec.
    """

    def __init__(self, out: str | Path, spec: CampaignSpec, *, resume: bool) -> None:
        self.out = check_writable(out, replaceable=_is_campaign_folder, kind="campaign folder")
        self.spec = spec
        self.schema = row_schema(spec)
        self.partial = self.out.parent / f".{self.out.name}.campaign-partial"
        self.parts = self.partial / "parts"
        self._seq = 0
        self._tag = f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
        if self.out.exists() and any(self.out.iterdir()) and not _is_campaign_folder(self.out):
            raise OutputError(
                "--out", f"{self.out} holds files that are not a tosscatch campaign; choose another"
            )
        self.previous: list[pa.Table] = []
        if self.partial.exists() and not any(self.parts.glob("part-*.parquet")):
            shutil.rmtree(self.partial, ignore_errors=True)  # an earlier session with no rows
        if self.partial.exists():
            if not resume:
                raise CampaignError(
                    "--resume",
                    f"an unfinished campaign is at {self.partial} ({self._count_parts()} rows); "
                    "continue it with --resume or remove that folder",
                )
            self._check_same_spec(self.partial / "spec.json")
        elif resume and _is_campaign_folder(self.out):
            self._check_same_spec(self.out / "spec.json")
            self.previous = _read_parts([self.out / TABLE], self.schema)
        for stale in self.parts.glob(".*.tmp"):  # a part being written when a campaign died
            stale.unlink()

    def _open(self) -> None:
        """Create the partial folder (at the first rows, so a failed start leaves nothing)."""
        if (self.partial / "spec.json").exists():
            return
        try:
            self.parts.mkdir(parents=True, exist_ok=True)
            self._write_json(self.partial / "spec.json", self._spec_record())
        except OSError as err:
            raise OutputError("--out", f"cannot write {self.partial}: {err}") from err

    # -- spec record ----------------------------------------------------------------------

    def _spec_record(self) -> dict[str, Any]:
        return {"fingerprint": self.spec.fingerprint(), "spec": self.spec.as_dict()}

    def _check_same_spec(self, path: Path) -> None:
        try:
            stored = json.loads(path.read_text())["fingerprint"]
        except (OSError, ValueError, KeyError, TypeError) as err:
            raise CampaignError("--resume", f"cannot read {path}: {err}") from err
        if stored != self.spec.fingerprint():
            raise CampaignError(
                "--resume",
                f"the campaign at {path.parent} was run with another spec (scenario, seed, "
                "config or distributions differ); resume it with its own spec or choose "
                "another --out",
            )

    @staticmethod
    def _write_json(path: Path, data: Mapping[str, Any]) -> None:
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text(json.dumps(to_jsonable(data), indent=2) + "\n")
        os.replace(tmp, path)

    # -- rows -----------------------------------------------------------------------------

    def _count_parts(self) -> int:
        if not self.parts.exists():
            return 0
        return sum(pq.read_metadata(p).num_rows for p in sorted(self.parts.glob("part-*.parquet")))

    def done(self) -> pa.Table:
        """Every row recorded so far (earlier finished table, then the parts), by index."""
        parts = sorted(self.parts.glob("part-*.parquet")) if self.parts.exists() else []
        tables = [*self.previous, *_read_parts(parts, self.schema)]
        if not tables:
            return self.schema.empty_table()
        table = pa.concat_tables(tables)
        # a row recorded twice (a part written just before a kill, then run again) is kept once
        seen: set[int] = set()
        keep = []
        for i, index in enumerate(table.column("index").to_pylist()):
            if index not in seen and index < self.spec.runs:
                seen.add(index)
                keep.append(i)
        return table.take(pa.array(keep, pa.int64())).sort_by("index")

    def append(self, rows: list[dict[str, Any]]) -> None:
        """Write ``rows`` as one new part (atomically: a temporary name, then a rename)."""
        if not rows:
            return
        self._open()
        self._seq += 1
        name = f"part-{self._tag}-{self._seq:06d}.parquet"
        tmp = self.parts / f".{name}.tmp"
        try:
            pq.write_table(pa.Table.from_pylist(rows, schema=self.schema), tmp)
            os.replace(tmp, self.parts / name)
        except OSError as err:
            raise OutputError("--out", f"cannot write {self.parts / name}: {err}") from err

    # -- finishing ------------------------------------------------------------------------

    def finish(
        self,
        table: pa.Table,
        summary: Mapping[str, Any],
        figures: Callable[[Path, Mapping[str, Any]], list[str]] | None = None,
    ) -> Path:
        """Write the finished folder atomically onto ``out``, then drop the partial folder.

        Args:
            table: all ``runs`` rows, sorted by index.
            summary: the report; ``kind``, ``package_version``, ``created_utc``, ``table``,
                ``table_schema_version`` and ``figures`` are added.
            figures: writes PNGs into the folder it is given (from the summary), returns
                their names.
        """
        from tosscatch import __version__

        if table.num_rows != self.spec.runs:
            raise CampaignError("runs", f"{table.num_rows} rows recorded, {self.spec.runs} due")
        if not _is_campaign_folder(self.out) and self.out.exists() and any(self.out.iterdir()):
            raise OutputError("--out", f"{self.out} now holds files that are not a campaign")
        tmp = make_staging_dir(self.out.parent, f".{self.out.name}.partial-")
        try:
            pq.write_table(table.replace_schema_metadata(self.schema.metadata), tmp / TABLE)
            self._write_json(tmp / "spec.json", self._spec_record())
            names: list[str] = []
            if figures is not None:
                (tmp / "figures").mkdir()
                names = [f"figures/{n}" for n in figures(tmp / "figures", summary)]
            full = dict(summary)
            full.update(
                kind=KIND,
                table=TABLE,
                table_schema_version=SCHEMA_VERSION,
                figures=names,
                package_version=__version__,
                created_utc=_dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
            )
            self._write_json(tmp / "summary.json", full)
            old = None
            if self.out.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.old-", dir=self.out.parent))
                os.rmdir(old)
                os.replace(self.out, old)
            os.replace(tmp, self.out)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        except OSError as err:
            shutil.rmtree(tmp, ignore_errors=True)
            raise OutputError("--out", f"cannot write {self.out}: {err}") from err
        except BaseException:
            with contextlib.suppress(OSError):
                shutil.rmtree(tmp, ignore_errors=True)
            raise
        shutil.rmtree(self.partial, ignore_errors=True)
        return self.out
