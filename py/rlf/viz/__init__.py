"""rlf.viz — payload builders: the only contract between Python and the JS visualisers.

Each builder returns a JSON-able dict with a versioned ``schema`` field (see ``SCHEMAS``);
``site/src/viz`` validates and renders it. ``to_text`` / ``to_matplotlib`` are static
fallbacks; ``show`` / ``LiveView`` publish payloads in a notebook. ``GridWorldWidget``,
``BackupWidget``, ``BanditWidget`` and ``LearningCurveWidget`` are the two-way widgets (:mod:`rlf.viz.widgets`),
imported on first use. Nothing here imports other rlf
sub-packages, IPython, matplotlib or the widget libraries at import time.
"""

from ._common import MIME_TYPE, SCHEMAS, schema_kind, to_json
from .backup import backup_payload, value_iteration_sweep_payload
from .bandit import bandit_payload
from .display import LiveView, mime_bundle, show, show_q_table
from .fallback import to_matplotlib, to_png, to_text
from .learning_curve import (LearningCurveRecorder, learning_curve_delta,
                             learning_curve_payload, running_mean)
from .q_table import q_table_payload

__all__ = [
    "MIME_TYPE", "SCHEMAS", "schema_kind", "to_json",
    "q_table_payload", "backup_payload", "value_iteration_sweep_payload", "bandit_payload",
    "learning_curve_payload", "learning_curve_delta", "LearningCurveRecorder", "running_mean",
    "to_text", "to_matplotlib", "to_png", "mime_bundle", "show", "show_q_table", "LiveView",
    "GridWorldWidget", "BackupWidget", "BanditWidget", "LearningCurveWidget",
]

_WIDGETS = ("GridWorldWidget", "BackupWidget", "BanditWidget", "LearningCurveWidget")


def __getattr__(name):
    # PEP 562: the widget (and anywidget, ipywidgets) load only when a lesson asks for one
    if name in _WIDGETS:
        from . import widgets

        return getattr(widgets, name)
    raise AttributeError(f"module 'rlf.viz' has no attribute {name!r}")
