"""Reproduction of the paper's experiments (Figs. 1–5) and checks of its claims.

``dmpjoin reproduce -o DIR`` (:mod:`dmpjoin.paper.cli`) runs every experiment with the
project's own code, once with the paper's settings and once with the project's best, and
writes into ``DIR``:

- ``fig1.png`` … ``fig5.png`` and ``fig4_lasa.png`` (matplotlib, Agg, imported lazily);
- ``results.json``: ``{"format": "dmpjoin-paper-results", "version": 1, "runtime_s",
  "timings_s", "parameters", "settings", "experiments", "claims", "notes"}``. For every
  joining experiment (``"couplets/paper"``, ``"couplets/improved"``, ``"lasa/paper"``,
  ``"lasa/improved"``, and the single couplet of Fig. 3, ``"fig3/paper"``,
  ``"fig3/improved"``), ``experiments[name]["methods"][method]`` holds ``"d_pos"`` and
  ``"d_vel"`` as ``{"mean", "ci95": [lo, hi], "values": [...], "n"}`` (methods
  ``simple_steep``, ``simple_shallow``, ``overlap``), and ``experiments[name]["tests"]``
  the paired tests as ``{"a", "b", "metric", "statistic", "p_value", "test", "n"}``.
  ``claims`` lists every claim checked on every experiment with its criteria;
- ``report.md``: each figure beside the paper's caption and the claims it checks, with a
  pass/fail line per criterion and, for a failure, why.

Modules: :mod:`~dmpjoin.paper.methods` (the joining methods and their settings),
:mod:`~dmpjoin.paper.cases` (couplets and LASA shapes), :mod:`~dmpjoin.paper.signals`
(Figs. 1, 2) and :mod:`~dmpjoin.paper.experiments` (the joining study; numbers, no
plotting), :mod:`~dmpjoin.paper.claims`, :mod:`~dmpjoin.paper.words` (Fig. 5),
:mod:`~dmpjoin.paper.figures`, :mod:`~dmpjoin.paper.report` (with the claims' verdicts of
:mod:`~dmpjoin.paper.verdicts`), :mod:`~dmpjoin.paper.reproduce`.
"""

from __future__ import annotations

from .reproduce import Options, reproduce, run

__all__ = ["Options", "reproduce", "run"]
