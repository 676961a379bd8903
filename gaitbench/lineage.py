"""Lineage: every evaluated chromosome, its parents and the operators that made it.

Two halves meet on pymoo's ``Individual`` objects, whose ``data`` dict travels with them:

* the optimiser side labels each child it makes with :func:`label` (data key :data:`KEY`).
  The genetic plugin's mating hands one :class:`MatingRecord` to its selection, crossover and
  mutation through pymoo's ``**kwargs`` (:data:`KWARG`); each operator's ``_do`` says what it
  did (:func:`recorder`), never drawing a random number for it, so asks stay bit-identical;
* the core gives every asked individual its ``chromosome_id`` (:data:`ID_KEY`) before telling
  the optimiser, so parents are named by id in later generations, and collects the labels
  into a :class:`Lineage`, pickled with the checkpoint and written once per run as
  ``lineage.parquet`` (and ``lineage.csv``) by :func:`write`.

An optimiser that labels nothing still gets a row per evaluation, with origin ``unknown``
(generation 1, the shared initial population, is ``initial``). See docs/report.md, "Lineage".
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gaitbench.genome import GeneLayout

#: ``Individual.data`` key of a child's origin (a dict), set by the optimiser, read by the core.
KEY = "lineage"
#: ``Individual.data`` key of the id the core gave an asked individual.
ID_KEY = "chromosome_id"
#: The keyword argument that carries a :class:`MatingRecord` through pymoo's operator calls.
KWARG = "lineage"
FILE = "lineage.parquet"
CSV_FILE = "lineage.csv"
#: Parquet schema metadata key: the gene layout, so a lineage file explains itself.
METADATA_KEY = b"gaitbench.lineage"
FORMAT_VERSION = 1

#: Operator classes of bred children, for operator credit: changed by mutation; made by
#: crossover alone and unlike both parents; equal to a parent (not crossed, identical parents,
#: or a swap of equal genes).
MUTATED, CROSSOVER, CLONE = "mutated", "crossover", "clone"


@dataclass
class MatingRecord:
    """What the operators of one mating did, in the shapes their ``_do`` sees."""

    selection: str | None = None
    crossover: str | None = None
    #: (n_offsprings, n_matings, n_var): the parent (0-based) each child's gene came from.
    donors: np.ndarray | None = None
    mutation: str | None = None
    #: Row of the mutated batch -> indices of the genes redrawn in it.
    mutated: dict[int, list[int]] = field(default_factory=dict)

    def selected(self, kind: str) -> None:
        self.selection = kind

    def crossed(self, kind: str, donors: np.ndarray) -> None:
        self.crossover = kind
        self.donors = np.asarray(donors, dtype=np.int8)

    def mutated_genes(self, kind: str, rows: Sequence[int], genes: Sequence[int]) -> None:
        self.mutation = kind
        for row, gene in zip(rows, genes, strict=True):
            self.mutated.setdefault(int(row), []).append(int(gene))

    def label(self, parents: Any, crossed: np.ndarray, off: Any, first_mating: int) -> None:
        """Label every child of ``off`` (rows flattened offspring-major, as pymoo's Crossover
        does, then truncated): its parents' ids, the operators and the genes each one set.

        ``crossed`` holds the children's genes before mutation. pymoo copies the parents of a
        mating it chose not to cross, whatever ``_do`` returned; such a child is recognised
        by its genes and recorded as crossover ``none``.
        """
        n_matings = len(parents)
        parent_x = np.array([[p.get("X") for p in mating] for mating in parents])
        for row, child in enumerate(off):
            o, m = divmod(row, n_matings)
            donors = None if self.donors is None else self.donors[o, m]
            kind = self.crossover
            if donors is None or not np.array_equal(
                crossed[row], parent_x[m, donors, np.arange(len(donors))]
            ):
                kind, donors = "none", np.full(parent_x.shape[2], o % parent_x.shape[1], np.int8)
            label(
                child,
                "offspring",
                parents=[_id_of(p) for p in parents[m]],
                mating=first_mating + m,
                selection=self.selection,
                crossover=kind,
                donors=donors,
                mutation=self.mutation if row in self.mutated else None,
                mutated=self.mutated.get(row, []),
                clone=bool((parent_x[m] == crossed[row]).all(axis=1).any()),
            )


def recorder(kwargs: Mapping[str, Any]) -> MatingRecord:
    """The record an operator's ``_do`` reports to; a throwaway one when called outside a
    recording mating (tests, pymoo's own Mating)."""
    return kwargs.get(KWARG) or MatingRecord()


def label(individual: Any, origin: str, **details: Any) -> None:
    """Say where an asked individual came from: ``offspring``, ``sampled``, ``de_trial``..."""
    individual.set(KEY, {"origin": origin, **details})


def add_mutations(individual: Any, kind: str, genes: Sequence[int]) -> None:
    """Record more single-gene redraws of a labelled child (duplicate elimination by mutation)."""
    origin = individual.get(KEY)
    if origin is not None:
        origin["mutation"] = kind
        origin["mutated"] = [*origin.get("mutated", []), *map(int, genes)]


def _id_of(individual: Any) -> int:
    value = individual.get(ID_KEY)
    return -1 if value is None else int(value)


def operator_of(origin: Mapping[str, Any]) -> str:
    """``mutated``, ``crossover`` or ``clone`` for a bred child; else its origin."""
    if origin["origin"] != "offspring":
        return origin["origin"]
    if origin.get("mutated"):
        return MUTATED
    return CLONE if origin.get("clone") else CROSSOVER


#: Columns before the evaluation figures and the genes, with their Arrow types.
_ORIGIN_COLUMNS = {
    "chromosome_id": "int64",
    "generation": "int32",
    "origin": "string",
    "operator": "string",
    "parent_1": "int64",
    "parent_2": "int64",
    "mating": "int64",
    "selection": "string",
    "crossover": "string",
    "donors": "string",
    "mutation": "string",
    "mutated_genes": "string",
    "cached": "bool",
    "duplicate_of": "int64",
    "alive_until": "int32",
}


class Lineage:
    """A run's rows so far, one per evaluation in ``chromosome_id`` order; pickled with the
    checkpoint so a resumed run writes the same file as an uninterrupted one."""

    def __init__(self, layout: GeneLayout) -> None:
        self.layout = layout
        #: Distinct genomes (bytes) -> their number: a clone's genes are kept once, which
        #: keeps the checkpoint of a GA that fills with clones small.
        self.genomes: dict[bytes, int] = {}
        self.rows: list[dict[str, Any]] = []
        #: Per row: the number of its genome in ``genomes``.
        self.genome_of: list[int] = []
        #: Per row: the last generation after which it was in the optimiser's population.
        self.alive_until: list[int | None] = []

    def __len__(self) -> int:
        return len(self.rows)

    def add(self, generation: int, population: Any, chromosomes: np.ndarray) -> None:
        """Rows for the individuals just evaluated, taking their labels off them (so labels
        never pile up in later checkpoints)."""
        for individual, x in zip(population, np.asarray(chromosomes, dtype=float), strict=True):
            origin = individual.data.pop(KEY, None)
            if origin is None:
                origin = {"origin": "initial" if generation == 1 else "unknown"}
            self.rows.append(self._row(generation, origin))
            self.alive_until.append(None)
            self.genome_of.append(self.genomes.setdefault(x.tobytes(), len(self.genomes)))

    def _row(self, generation: int, origin: Mapping[str, Any]) -> dict[str, Any]:
        parents = list(origin.get("parents", []))
        donors = origin.get("donors")
        mutated = origin.get("mutated", [])
        return {
            "generation": generation,
            "origin": origin["origin"],
            "operator": operator_of(origin),
            "parent_1": parents[0] if parents else None,
            "parent_2": parents[1] if len(parents) > 1 else None,
            "mating": origin.get("mating"),
            "selection": origin.get("selection"),
            "crossover": origin.get("crossover"),
            "donors": None if donors is None else "".join(str(d + 1) for d in donors),
            "mutation": origin.get("mutation"),
            "mutated_genes": ";".join(self.layout.names[g] for g in mutated) or None,
        }

    def survived(self, ids: Sequence[Any], generation: int) -> None:
        """Mark the members of the optimiser's population after ``generation``'s tell."""
        for chromosome_id in ids:
            if chromosome_id is not None and 0 <= int(chromosome_id) < len(self.rows):
                self.alive_until[int(chromosome_id)] = generation

    def columns(self, evaluations: Sequence[Any]) -> dict[str, list]:
        """Every column, in file order: origin columns, evaluation figures, then the genes."""
        if len(evaluations) != len(self.rows):
            raise ValueError(f"{len(evaluations)} evaluations for {len(self.rows)} lineage rows")
        distinct = np.frombuffer(b"".join(self.genomes), dtype=float)
        genes = distinct.reshape(-1, self.layout.size)[self.genome_of]
        first: dict[int, int] = {}
        duplicate_of = []
        for chromosome_id, genome in enumerate(self.genome_of):
            duplicate_of.append(first.get(genome))
            first.setdefault(genome, chromosome_id)
        figures = [e.as_row() for e in evaluations]
        columns: dict[str, list] = {name: [] for name in _ORIGIN_COLUMNS}
        for chromosome_id, (row, evaluation) in enumerate(zip(self.rows, figures, strict=True)):
            row = {
                **row,
                "chromosome_id": chromosome_id,
                "cached": bool(evaluation["cached"]),
                "duplicate_of": duplicate_of[chromosome_id],
                "alive_until": self.alive_until[chromosome_id],
            }
            for name in _ORIGIN_COLUMNS:
                columns[name].append(row[name])
        skip = {"generation", "chromosome_id", "cached"}
        for name in (k for k in (figures[0] if figures else {}) if k not in skip):
            columns[name] = [row[name] for row in figures]
        clash = set(self.layout.names) & set(columns)
        if clash:
            raise ValueError(f"gene names {sorted(clash)} clash with lineage columns")
        for index, name in enumerate(self.layout.names):
            columns[name] = genes[:, index].tolist()
        return columns


def layout_metadata(layout: GeneLayout) -> dict[bytes, bytes]:
    meta = {
        "version": FORMAT_VERSION,
        "names": list(layout.names),
        "planes": list(layout.planes),
        "kinds": list(layout.kinds),
        "lower": layout.lower.tolist(),
        "upper": layout.upper.tolist(),
    }
    return {METADATA_KEY: json.dumps(meta).encode()}


def write(lineage: Lineage, evaluations: Sequence[Any], folder: Path) -> tuple[Path, Path]:
    """``lineage.parquet`` (the gene layout in its schema metadata) and its CSV view, which
    stays in the run's folder for spreadsheets (at 17 digits a gene it is ~15x the size)."""
    import pyarrow as pa
    import pyarrow.csv as pa_csv
    import pyarrow.parquet as pq

    columns = lineage.columns(evaluations)
    types = {**_ORIGIN_COLUMNS}
    arrays = {
        name: pa.array(values, type=pa.type_for_alias(types[name]) if name in types else None)
        for name, values in columns.items()
    }
    table = pa.table(arrays).replace_schema_metadata(layout_metadata(lineage.layout))
    parquet, csv = Path(folder) / FILE, Path(folder) / CSV_FILE
    # No column statistics: nothing filters a per-run file, and they were a sixth of a small one.
    pq.write_table(table, parquet, compression="zstd", write_statistics=False)
    pa_csv.write_csv(table, csv)
    return parquet, csv


@dataclass
class LineageTable:
    """A lineage file read back: columns as numpy arrays, and the gene layout it was made on."""

    columns: dict[str, np.ndarray]
    layout: GeneLayout

    def __len__(self) -> int:
        return len(self.columns["chromosome_id"])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def genes(self) -> np.ndarray:
        """(rows, genes), in ``chromosome_id`` order."""
        return np.column_stack([self.columns[n] for n in self.layout.names])


def read(path: Path) -> LineageTable:
    """A ``lineage.parquet``; integer columns with nulls come back as floats, NaN for null."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    meta = json.loads(table.schema.metadata[METADATA_KEY])
    layout = GeneLayout(
        tuple(meta["names"]),
        tuple(meta["planes"]),
        tuple(meta["kinds"]),
        np.array(meta["lower"], dtype=float),
        np.array(meta["upper"], dtype=float),
    )
    columns = {
        name: np.asarray(table.column(name).to_numpy(zero_copy_only=False))
        for name in table.column_names
    }
    return LineageTable(columns, layout)
