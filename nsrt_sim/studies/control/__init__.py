"""Control with the model (``nsrt-sim control``): feed-forward variants computed from the
motion, the MuJoCo plant tracking under each, the gain of each model term, and the
sensitivity of the tracking error to the servo's settings.

Modules: :mod:`.feedforward` (the variants), :mod:`.metrics` (tracking-error figures of a
run), :mod:`.study` (motions x variants on the executors, the gains), :mod:`.sensitivity`
(the error against one servo setting and the threshold search), :mod:`.report` (table,
JSON, CSV), :mod:`.plots`, :mod:`.docs` (the generated include of docs/guide/control.md).
docs/guide/control.md describes the figures; docs/control-notes.md the theory.
"""
