"""Whole archives on a Dask cluster: ``linkfit fit DIR... --out OUT`` as Dask tasks.

    from dask.distributed import Client, LocalCluster
    import linkfit.dask

    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        records = linkfit.dask.fit_many(["archive/"], model="paper-right-leg",
                                        out="fits/", client=client, frames="cluster")
    failed = [r for r in records if r["status"] == "failed"]

The trials are found, the output folder checked and each trial's folder named on the client,
exactly as the command line does (``linkfit.batch``); then every trial is one task that reads,
fits and writes it on a worker and returns its entry of ``batch.json``. A trial that fails is an
entry with its error message, never a lost batch. The records come back in input order and are
also written to ``OUT/batch.json``, as the command line writes them, with the gait cycles of
each subject folder pooled (``records.subjects``, and each pool's report under ``OUT``). The output folder must be
reachable by the workers under the same path (a shared file system on a multi-machine cluster).

Dask is optional: ``pip install linkfit[dask]`` (or ``pip install .[dask]`` from a clone).
"""

import os
import time
import warnings

from . import _linkfit

_PATH_OPTIONS = ("static", "map", "grf", "grf_setup", "subject")


def _fit_one(input, output, model, options):
    # Runs on a worker: the Rust batch step for one trial (GIL released while it fits). Returns
    # its record and its gait cycles (bytes, or None) for the subjects' pools.
    return _linkfit._batch_trial(input, output, model, options)


class BatchRecords(list):
    """The records of ``batch.json``'s ``trials`` (a list of dicts, in input order), with the
    rest of ``batch.json`` beside them.

    ``subjects``: the gait cycles pooled per subject folder (``folder``, ``trials``, ``report``:
    the pooled report under ``out``, and per side ``cycles`` and the ``mean`` and ``sd`` of each
    spatio-temporal parameter), as ``linkfit fit DIR...`` pools them; ``summary``: the whole
    content of ``batch.json`` (``model``, ``ok``, ``failed``, ``seconds``, ``trials``,
    ``subjects``).
    """

    def __init__(self, summary):
        super().__init__(summary["trials"])
        self.summary = summary
        self.subjects = summary["subjects"]


def fit_many(paths, model, out, client=None, force=False, **fit_options):
    """Fit every trial that ``paths`` names on a Dask cluster; returns ``batch.json``'s records.

    ``paths``: trial files, folders (searched recursively for ``*.c3d`` and ``*.trc``) and
    ``@list`` files (one path per line), or one such path. ``model``: a built-in model's name or
    a model file. ``out``: the output folder; each trial goes into ``out/<file stem>/``
    (``-2``, ``-3``... for repeated stems). ``client``: a ``dask.distributed.Client``; without
    one, a ``LocalCluster`` (one worker process per core) is started for the call and closed
    after. ``force``: replace linkfit's own outputs of an earlier run in ``out`` (anything else
    there is left; a non-empty folder is refused without it). ``fit_options``: the keyword
    options of :func:`linkfit.fit` (``frames``, ``static`` as a path, ``map``, ``fill_gaps``,
    ``lowpass``, ``dynamics``, ``mass``...), applied to every trial.

    Returns one dict per trial, in input order: ``input``, ``output``, ``status`` (``"ok"`` or
    ``"failed"``), ``error`` (failed trials only: the message of ``linkfit fit``), ``frames``
    (0 when failed), ``seconds`` (the trial's wall time on its worker) — a
    :class:`BatchRecords` list, whose ``subjects`` are ``batch.json``'s pooled gait cycles per
    subject folder (each pool's report written to ``out/pooled-<folder>/report.html``) and
    whose ``summary`` is all of ``batch.json``. Paths are absolute (the workers may run in
    other folders, or on other machines), so the records are those of ``linkfit fit`` given
    the same paths absolute. The workers send each trial's gait cycles back with its record;
    the client pools them with the library's pooling.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "linkfit.dask needs Dask's distributed scheduler: pip install 'dask[distributed]'"
        ) from e

    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    paths = [os.fspath(p) for p in paths]
    out = os.fspath(out)
    subject = fit_options.get("subject")
    if isinstance(subject, _linkfit.Subject):
        # The workers read the subject's file (a fit records the file it used).
        if subject.path is None:
            raise ValueError(
                "subject: this Subject has no file yet; write it first with subject.write(PATH)"
                " where the workers can read it"
            )
        fit_options = {**fit_options, "subject": subject.path}
    for key in _PATH_OPTIONS:
        value = fit_options.get(key)
        if value is not None and not isinstance(value, (str, os.PathLike)):
            raise TypeError(f"{key} must be a path for fit_many (the workers read it)")
    # Absolute paths, so that workers with another working directory find the same files.
    options = {
        k: (os.path.abspath(os.fspath(v)) if k in _PATH_OPTIONS and v is not None else v)
        for k, v in fit_options.items()
    }
    if os.path.isfile(model):
        model = os.path.abspath(model)
    # The model and the options are checked here (an unknown model, keyword or value raises
    # before any trial is fitted, as on the command line), not on every worker.
    _linkfit._check_options(model, options)
    extra = [options[k] for k in _PATH_OPTIONS if options.get(k) is not None]
    inputs, folders, repeated = _linkfit._batch_plan(paths, out, force, extra)
    for r in repeated:
        warnings.warn(
            f"{r} is named more than once among the trials; it is fitted once", stacklevel=2
        )
    t0 = time.perf_counter()
    own = None
    if client is None:
        own = LocalCluster(processes=True, threads_per_worker=1)
        client = Client(own)
    try:
        futures = [
            client.submit(
                _fit_one,
                os.path.abspath(i),
                os.path.abspath(f),
                model,
                options,
                key=f"linkfit-fit-{n}-{os.path.basename(i)}",
                pure=False,
            )
            for n, (i, f) in enumerate(zip(inputs, folders))
        ]
        results = client.gather(futures)
    finally:
        if own is not None:
            client.close()
            own.close()
    records = [r for r, _ in results]
    cycles = [c for _, c in results]
    # Pooled on the client, by the library's own pooling, as the command line pools them.
    summary = _linkfit._write_batch_summary(
        out, model, records, cycles, time.perf_counter() - t0
    )
    return BatchRecords(summary)


__all__ = ["BatchRecords", "fit_many"]
