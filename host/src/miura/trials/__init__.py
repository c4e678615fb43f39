"""Trials: the paper's experiments on any controller, every sample in the run log (miura.runlog).

Modules
- ``tips``: tip sources for ``--tip`` (``make_tip_source(spec, simulated) -> TipSource``;
  ``source.measure(TipRequest(seg, predicted, index, status, sim)) -> (x, y)`` mm). Sources:
  ``sim``, ``prompt``, ``cmd:PROGRAM``, ``status``. Reuse it anywhere a tip must be measured.
- ``judges``: held/slipped for the load and grasp trials (``make_judge``: sim, prompt, cmd:PROGRAM).
- ``link``: ``open_link(url, design, seed, obj) -> Link(client, url, sim)``; ``sim:RIG`` builds a
  seeded simulated rig in process.
- ``kind``: the ``TrialKind`` base class and the registry (``kinds()``, ``kind(name)``).
- ``runner``: ``begin`` (the run row), ``execute`` (the one sample loop: one committed sample per
  measurement; Ctrl-C or a lost link -> 'aborted'), ``reopen`` (resume), ``summarize`` (the
  statistics recomputed from stored samples: what a trial prints and ``miura log show`` shows).
- ``session``: ``start(kind, params, Setup)`` and ``resume(run_id, Setup)``, the whole thing from a
  URL and a database path (what the CLI and hil_tests call).
- ``stats``: the formulas (positioning, tracking, ladder, success with a Wilson interval).
- one module per kind: ``repeatability``, ``load``, ``grasp``, ``line``; ``plots`` draws them.

Adding a trial kind: a module ``miura/trials/<name>.py`` with a ``TrialKind`` subclass

    class Sweep(TrialKind):
        name = "calibration-sweep"; help = "..."; rig = "continuum"; uses_tip = True
        def add_arguments(self, parser): ...          # its own CLI options
        def params(self, args, design) -> dict: ...   # validated, JSON-able; stored in the run row
        def count(self, params) -> int: ...           # samples in a complete run
        def sample(self, ctx, index) -> SampleResult: # motions + one measurement (ctx.tip / ctx.judge)
        def stats(self, params, samples) -> dict: ...  # from stored samples only
        def text(self, params, stats) -> str: ...
        def plot(self, params, samples, out): ...
    register(Sweep())

and its name in ``kind.KIND_MODULES``; ``miura trial <name>`` and ``miura log`` pick it up. A
sample must be reproducible from (params, index) alone (use ``ctx.rng(index)`` for randomness),
so that a resumed run continues exactly where it stopped.
"""
