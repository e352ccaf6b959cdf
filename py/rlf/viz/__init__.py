"""rlf.viz — payload builders: the only contract between Python and the JS visualisers.

Each builder returns a JSON-able dict with a versioned ``schema`` field (see ``SCHEMAS``);
``site/src/viz`` validates and renders it. ``to_text`` / ``to_matplotlib`` are static
fallbacks; ``show`` / ``LiveView`` publish payloads in a notebook. Nothing here imports other
rlf sub-packages, IPython or matplotlib at import time.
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
]
