"""A sweep's results store: one Parquet file per chunk of draws in a folder, and a small metadata file.

The folder ``STORE/`` holds ``chunk-000000.parquet``, ``chunk-000001.parquet``, ... (chunk ``c``
holds draws ``c K .. (c + 1) K - 1`` of chunk size ``K``, one row per draw) and
``_dzsym_store.json`` (what was swept: the law's name and source hash, the seed, the horizon, the
chunk size, dzsym's version). Every file is written whole under a temporary name and moved into
place (:func:`dzsym.files.atomic_write_bytes`), so a reader, an interrupted sweep or a killed
worker leaves the old file or the new one, never half of one; a chunk written again (a chunk a
lost worker's task reran, a chunk a resumed sweep completed) replaces its file, merged by draw
index, so every draw is in the store exactly once.

Reading the store is reading the folder: ``pyarrow.dataset.dataset(STORE)`` (files starting with
``_`` or ``.`` are not data), or :func:`read_store`.

Columns of a row: ``draw`` (its index), ``seed``, ``chunk``; ``set_<name>`` for every parameter
the draw sets (the dead zone's ``b_r``, ``b_l``, ``m_r``, ``m_l`` and the preset's) and
``init_<state>`` for every initial state it sets; for every claimed property ``p``:
``margin_<p>`` (``allowed - measured``, as every property result's margin; negative: violated), ``measured_<p>``, ``allowed_<p>``,
``holds_<p>`` (null where the property was not checked, as after a blow-up); ``verdict``
(``pass``, ``FAIL``, or ``blow-up``), ``blowup_time``, ``blowup_signal`` and ``error`` (the
blow-up's message), ``wall_seconds`` (the draw's simulation and checks), ``worker``,
``compiled``, ``dzsym_version`` and ``source_hash``.
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import json
import re
from dataclasses import asdict, dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from dzsym.errors import StoreError
from dzsym.files import atomic_write_bytes, atomic_write_text, deferred_interrupt

__all__ = [
    "METADATA_NAME",
    "STORE_SCHEMA",
    "ResultsStore",
    "StoreIdentity",
    "chunk_name",
    "read_store",
    "row_schema",
]

#: The metadata file's name inside the store folder (``_``: pyarrow.dataset skips it).
METADATA_NAME = "_dzsym_store.json"
#: The version of the store's layout.
STORE_SCHEMA = 2  # 2: the blow-up limits are part of the identity
_CHUNK = re.compile(r"^chunk-(\d{6,})\.parquet$")
#: The fields a resumed sweep must share with the store (what makes two draws of one index the same draw).
IDENTITY_FIELDS = ("law", "source_hash", "seed", "dzsym_version", "t_final", "dt", "limits", "preset")


def chunk_name(chunk: int) -> str:
    """The file of chunk ``chunk``: ``chunk-000042.parquet``."""
    return f"chunk-{chunk:06d}.parquet"


@dataclass(frozen=True)
class StoreIdentity:
    """What a store holds draws of; a store is resumed only by a sweep with the same identity.

    ``parameters``, ``initial_state`` and ``properties`` are the names of the columns' subjects, in order;
    ``limits`` the blow-up bounds the draws ran under (``(signal, bound)`` pairs, sorted), since a draw
    that blows up under one bound may pass under another.
    """

    law: str
    target: str
    source_hash: str
    seed: int
    dzsym_version: str
    t_final: float
    dt: float
    limits: tuple
    preset: str | None
    chunk: int
    samples: int
    parameters: tuple
    initial_state: tuple
    properties: tuple

    def to_json(self) -> dict:
        return {"schema": STORE_SCHEMA, **{k: (list(v) if isinstance(v, tuple) else v)
                                           for k, v in asdict(self).items()}}

    @classmethod
    def from_json(cls, data: dict, origin: str) -> StoreIdentity:
        try:
            if data.get("schema") != STORE_SCHEMA:
                raise StoreError(f"{origin}: store schema {data.get('schema')!r} is not {STORE_SCHEMA} (made by "
                                 "another version of dzsym): sweep into a new --store folder")
            fields = {k: data[k] for k in cls.__dataclass_fields__}
        except (AttributeError, KeyError) as missing:
            raise StoreError(f"{origin} is not a dzsym sweep store's metadata (no {missing})") from None
        for key in ("parameters", "initial_state", "properties"):
            fields[key] = tuple(fields[key])
        fields["limits"] = tuple(tuple(pair) for pair in fields["limits"])
        return cls(**fields)


def row_schema(parameters, initial_state, properties) -> pa.Schema:
    """The Arrow schema of one row per draw (see the module's list of columns)."""
    fields = [pa.field("draw", pa.int64(), nullable=False), pa.field("seed", pa.int64(), nullable=False),
              pa.field("chunk", pa.int64(), nullable=False)]
    fields += [pa.field(f"set_{name}", pa.float64()) for name in parameters]
    fields += [pa.field(f"init_{name}", pa.float64()) for name in initial_state]
    for name in properties:
        fields += [pa.field(f"margin_{name}", pa.float64()), pa.field(f"measured_{name}", pa.float64()),
                   pa.field(f"allowed_{name}", pa.float64()), pa.field(f"holds_{name}", pa.bool_())]
    fields += [pa.field("verdict", pa.string()), pa.field("blowup_time", pa.float64()),
               pa.field("blowup_signal", pa.string()), pa.field("error", pa.string()),
               pa.field("wall_seconds", pa.float64()), pa.field("worker", pa.string()),
               pa.field("compiled", pa.bool_()), pa.field("dzsym_version", pa.string()),
               pa.field("source_hash", pa.string())]
    return pa.schema(fields)


class ResultsStore:
    """A store folder opened for one sweep (see the module).

    Use :meth:`open`; it refuses a store of another identity (:data:`IDENTITY_FIELDS`) and a store
    that holds draws when ``resume`` is false, before any work.
    """

    def __init__(self, path: Path, identity: StoreIdentity):
        self.path = Path(path)
        self.identity = identity
        self.schema = row_schema(identity.parameters, identity.initial_state, identity.properties)
        self._lock = None

    # -- opening -------------------------------------------------------------------------------
    @classmethod
    def open(cls, path, identity: StoreIdentity, *, resume: bool, option: str = "--store") -> ResultsStore:
        """Open (or create) the store at ``path`` for a sweep of ``identity``.

        With ``resume`` the store's own chunk size is kept (chunk files are keyed by it) and its
        sample count raised to ``identity.samples`` if that is more.

        Raises
        ------
        StoreError
            ``path`` is a file, its folder is missing, it holds draws and ``resume`` is false, or
            its metadata names another law, source hash, seed, dzsym version, horizon or preset.
        """
        path = Path(path)
        if path.exists() and not path.is_dir():
            raise StoreError(f"{option} {str(path)!r} is a file, not a store folder")
        if not path.parent.is_dir():
            raise StoreError(f"{option} {str(path)!r}: the folder {str(path.parent)!r} does not exist")
        metadata = path / METADATA_NAME
        chunks = _chunk_files(path) if path.is_dir() else {}
        if metadata.exists():
            stored = _read_identity(metadata)
            if not resume:
                raise StoreError(f"{option} {str(path)!r} already holds a sweep of {stored.law!r} (seed "
                                 f"{stored.seed}, {len(chunks)} chunk files): pass --resume to complete it, "
                                 "or name a new folder")
            differ = [f"{k} {getattr(stored, k)!r} (this run: {getattr(identity, k)!r})" for k in IDENTITY_FIELDS
                      if getattr(stored, k) != getattr(identity, k)]
            if differ:
                raise StoreError(f"--resume: {option} {str(path)!r} holds another sweep: its " + ", ".join(differ)
                                 + "; resume with the same law, seed and horizon, or name a new folder")
            identity = StoreIdentity(**{**asdict(stored), "samples": max(stored.samples, identity.samples),
                                        "target": identity.target})
        elif chunks:
            raise StoreError(f"{option} {str(path)!r} holds chunk files but no {METADATA_NAME}: not a store "
                             "dzsym can resume; name a new folder")
        elif path.is_dir() and any(p for p in path.iterdir() if not p.name.startswith(".")):
            raise StoreError(f"{option} {str(path)!r} is a folder with other files in it; name a new or empty folder")
        store = cls(path, identity)
        store._acquire(option)
        try:
            path.mkdir(exist_ok=True)
            atomic_write_text(metadata, json.dumps(identity.to_json(), indent=2) + "\n")
        except BaseException:
            store.close()
            raise
        return store

    def _acquire(self, option: str) -> None:
        self.path.mkdir(exist_ok=True)
        stream = open(self.path / ".lock", "a+")  # noqa: SIM115 (held until close)
        try:
            fcntl.flock(stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            stream.close()
            raise StoreError(f"{option} {str(self.path)!r} is being written by another sweep; wait for it "
                             "or name another folder") from None
        self._lock = stream

    def close(self) -> None:
        """Release the store's lock."""
        if self._lock is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()
            self._lock = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # -- what is there -------------------------------------------------------------------------
    def stored_draws(self) -> dict:
        """``{chunk: set of draw indices}`` of the chunk files present.

        Raises
        ------
        StoreError
            A chunk file that is not this store's: truncated, not Parquet, of another schema, law or
            source, or holding draws of another chunk. The message names the file and what to do.
        """
        found = {}
        size = self.identity.chunk
        for chunk, file in _chunk_files(self.path).items():
            table = self._read_chunk(file)
            draws = table.column("draw").to_pylist()
            stray = [d for d in draws if not chunk * size <= d < (chunk + 1) * size]
            hashes = set(table.column("source_hash").to_pylist()) - {self.identity.source_hash}
            if stray or hashes:
                why = (f"draws {stray[:3]} are not chunk {chunk}'s" if stray
                       else f"its rows are of another law's source (hash {min(hashes)!r})")
                raise self._foreign(file, why)
            found[chunk] = set(draws)
        return found

    def _foreign(self, file: Path, why: str) -> StoreError:
        return StoreError(f"--store {str(self.path)!r}: chunk file {file.name!r} is not this sweep's ({why}); "
                          f"move it out of the store (its draws run again on --resume), or name a new folder")

    def _read_chunk(self, file: Path) -> pa.Table:
        """A chunk file's rows in the store's schema, or a StoreError naming the file."""
        try:
            table = pq.read_table(file)
        except (OSError, pa.ArrowException) as error:
            raise self._foreign(file, f"it cannot be read: {' '.join(str(error).split())[:120]}") from None
        missing = sorted(set(self.schema.names) - set(table.column_names))
        if missing:
            raise self._foreign(file, f"it lacks the columns {', '.join(missing[:3])}")
        try:
            return table.select(self.schema.names).cast(self.schema)
        except (pa.ArrowException, ValueError) as error:
            raise self._foreign(file, f"its columns have other types: {' '.join(str(error).split())[:120]}") from None

    def chunk_table(self, chunk: int) -> pa.Table | None:
        file = self.path / chunk_name(chunk)
        return self._read_chunk(file) if file.exists() else None

    # -- writing -------------------------------------------------------------------------------
    def write_chunk(self, chunk: int, table: pa.Table) -> int:
        """Write ``table``'s rows as chunk ``chunk``, merged with the rows already in its file.

        A draw already stored is replaced by the new row of the same index (never kept twice).
        Returns the number of rows of the chunk's file.
        """
        table = table.cast(self.schema)
        old = self.chunk_table(chunk)
        if old is not None:
            old = old.cast(self.schema)
            keep = pc.invert(pc.is_in(old.column("draw"), value_set=table.column("draw")))
            table = pa.concat_tables([old.filter(keep), table])
        table = table.sort_by("draw")
        buffer = io.BytesIO()
        pq.write_table(table, buffer)
        with deferred_interrupt():
            atomic_write_bytes(self.path / chunk_name(chunk), buffer.getvalue())
        return table.num_rows


def _chunk_files(path: Path) -> dict:
    found = {}
    for file in path.iterdir():
        match = _CHUNK.match(file.name)
        if match:
            found[int(match.group(1))] = file
    return dict(sorted(found.items()))


def _read_identity(metadata: Path) -> StoreIdentity:
    try:
        data = json.loads(metadata.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise StoreError(f"{str(metadata)!r} cannot be read as a store's metadata: {error}") from None
    return StoreIdentity.from_json(data, str(metadata))


def read_store(path, *, columns=None) -> tuple:
    """``(StoreIdentity, pyarrow.Table)`` of a store folder, rows sorted by draw index.

    Raises
    ------
    StoreError
        ``path`` is not a store folder (no metadata) or a chunk file cannot be read.
    """
    path = Path(path)
    metadata = path / METADATA_NAME
    if not metadata.is_file():
        raise StoreError(f"{str(path)!r} is not a dzsym sweep store (no {METADATA_NAME}); write one with "
                         "dzsym sweep NAME --store PATH")
    identity = _read_identity(metadata)
    schema = row_schema(identity.parameters, identity.initial_state, identity.properties)
    files = [str(f) for f in _chunk_files(path).values()]
    try:
        table = ds.dataset(files, format="parquet", schema=schema).to_table(columns=columns) if files \
            else schema.empty_table().select(columns or schema.names)
    except (OSError, pa.ArrowException) as error:
        raise StoreError(f"{str(path)!r}: a chunk file cannot be read: {error}") from None
    return identity, table.sort_by("draw") if "draw" in table.column_names else table

