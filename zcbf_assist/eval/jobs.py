# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Both campaigns' case runner: batches in this process or on dask, with a resumable journal.

A campaign of 10,000 2-D cases is hours of CPU; a run that is stopped (Ctrl-C, a lost
machine, a session's end) keeps every finished batch in its journal, a JSON-lines file:
the first line names what the rows were computed with (the campaign's key: the seed, the
options, the params file's text and a digest of the package's source code), every further
line is one batch's rows. `--resume` runs only the cases the journal lacks, and refuses a
journal whose key differs (the rows would describe other code or other settings), naming
what differs. A case depends only on (seed, id), so resumed and uninterrupted runs give the
same rows.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Callable

from zcbf_assist.core.errors import ParameterError

#: The environment of LocalCluster workers: dask's own (one BLAS thread) and glibc's mmap
#: threshold fixed at 64 MB. dask sets MALLOC_TRIM_THRESHOLD_, which turns off glibc's
#: adaptive mmap threshold, so every image-sized numpy array (> 128 kB) was mapped and
#: unmapped afresh: the 2-D campaign spent 27 s of system time on 40 cases (4.6 s with this).
WORKER_MMAP_THRESHOLD_BYTES = 64 * 1024 * 1024

Rows = list[dict[str, Any]]
#: The journal's file name in a campaign's output folder.
JOURNAL_NAME = 'journal.jsonl'


def code_digest() -> str:
    """Return the SHA-256 of the zcbf_assist package's Python sources (paths and bytes)."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted(root.rglob('*.py')):
        digest.update(path.relative_to(root).as_posix().encode() + b'\0')
        digest.update(path.read_bytes() + b'\0')
    return digest.hexdigest()


def file_text(path: str | Path | None) -> str | None:
    """Return a params file's text for a journal key (None: no file)."""
    return None if path is None else Path(path).read_text()


class Journal:
    """The JSON-lines record of a campaign's finished batches (module docstring).

    key: what the rows depend on besides the case id (JSON-serialisable; the code digest is
    added). resume: keep the rows of an existing journal with the same key (refused with a
    ParameterError naming the differing entries otherwise); without it the file starts anew.
    """

    def __init__(self, path: Path, key: dict[str, Any], resume: bool) -> None:
        self.path = path
        self.key = {**key, 'code_sha256': code_digest()}
        self.rows: Rows = []
        if resume and path.is_file():
            self.rows = self._read()
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps({'journal': self.key}, sort_keys=True) + '\n')

    def _read(self) -> Rows:
        lines = self.path.read_text().splitlines()
        try:
            header = json.loads(lines[0])['journal'] if lines else None
        except (json.JSONDecodeError, KeyError, TypeError):
            header = None
        if not isinstance(header, dict):
            raise ParameterError('resume', f'{self.path} is not a campaign journal (its first '
                                 'line is not {"journal": ...}): remove it or choose another '
                                 '--out')
        differ = sorted(k for k in set(header) | set(self.key)
                        if header.get(k) != self.key.get(k))
        if differ:
            raise ParameterError('resume', f'{self.path} was written with other '
                                 f'{", ".join(differ)}: its rows would not describe this run; '
                                 'remove it, choose another --out or run without --resume')
        rows: Rows = []
        kept = [lines[0]]
        for number, line in enumerate(lines[1:], start=2):
            try:
                batch = json.loads(line)
            except json.JSONDecodeError:
                if number == len(lines):       # the batch being written when the run stopped
                    break
                raise ParameterError('resume', f'{self.path} line {number} is not JSON') \
                    from None
            rows.extend(batch)
            kept.append(line)
        self.path.write_text('\n'.join(kept) + '\n')     # a torn last line goes
        return rows

    def done(self) -> set[int]:
        """Return the ids of the cases the journal holds."""
        return {int(row['id']) for row in self.rows}

    def add(self, rows: Rows) -> None:
        """Append one batch's rows (one line, flushed to disk)."""
        with self.path.open('a') as stream:
            stream.write(json.dumps(rows, sort_keys=True) + '\n')
            stream.flush()
            os.fsync(stream.fileno())
        self.rows.extend(rows)


def run_jobs(batch: Callable[[list[Any]], Rows], jobs: list[Any], batch_size: int,
             workers: int | None, scheduler: str | None,
             journal: Journal | None = None) -> Rows:
    """Run batch(jobs[k:k + batch_size]) for every batch; return all rows sorted by id.

    A job is a tuple whose first entry is its case id. In this process when workers <= 1 and
    no scheduler; at scheduler (an address) if given; else on a LocalCluster of `workers`
    single-threaded processes (default: one per core). With a journal, the jobs it holds are
    not run, and each batch's rows go into it as the batch finishes; the rows returned are
    those of jobs (the journal's and the new ones).
    """
    wanted = {int(job[0]) for job in jobs}
    done = journal.done() if journal is not None else set()
    todo = [job for job in jobs if int(job[0]) not in done]
    batches = [todo[k:k + batch_size] for k in range(0, len(todo), batch_size)]
    rows: Rows = [row for row in journal.rows if int(row['id']) in wanted] \
        if journal is not None else []

    def finished(part: Rows) -> None:
        rows.extend(part)
        if journal is not None:
            journal.add(part)
    if scheduler is None and (workers or os.cpu_count() or 1) <= 1:
        for part in batches:
            finished(batch(part))
    elif batches:
        import dask
        from distributed import Client, LocalCluster, as_completed

        def gather(client: Any) -> None:
            for future in as_completed(client.map(batch, batches, pure=False)):
                finished(future.result())
        if scheduler is not None:
            with Client(scheduler) as client:
                gather(client)
        else:
            count = max(1, min(workers or os.cpu_count() or 1, len(batches)))
            with dask.config.set({'distributed.nanny.pre-spawn-environ.MALLOC_MMAP_THRESHOLD_':
                                  WORKER_MMAP_THRESHOLD_BYTES}), \
                    LocalCluster(n_workers=count, threads_per_worker=1, processes=True,
                                 dashboard_address=None) as cluster, Client(cluster) as client:
                gather(client)
    return sorted(rows, key=lambda row: row['id'])


__all__ = ['JOURNAL_NAME', 'Journal', 'WORKER_MMAP_THRESHOLD_BYTES', 'code_digest', 'file_text',
           'run_jobs']
