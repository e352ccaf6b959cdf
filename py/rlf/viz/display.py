"""Notebook display: publish payloads as ``application/vnd.rlf.viz+json`` display bundles.

A bundle carries the payload under the custom MIME type (rendered by the course's JS
visualisers), plus ``text/plain`` (:func:`rlf.viz.to_text`) and, unless ``png=False``,
``image/png`` (:func:`rlf.viz.to_png`) so nbconvert and plain Jupyter still show something.
IPython is imported lazily: this module imports fine without it.

>>> b = mime_bundle({"schema": "rlf.viz.learning-curve-delta/1", "window": 5,
...                  "streams": {"return": {"x": [3], "y": [1.0], "running_mean": [0.5]}}})
>>> sorted(b), b["text/plain"]
(['application/vnd.rlf.viz+json', 'text/html', 'text/plain'], 'learning-curve update: return +1')

In JupyterLab/JupyterLite the ``text/html`` member draws the visual: a trusted output (one
produced by running the cell) runs its module script, which imports the course's visualisers
from the site itself (``<site>/viz/rlf-viz.js``, never a CDN) and mounts the payload. Untrusted
or static views (a reopened notebook, nbconvert) show the text or PNG fallback instead.
"""

from __future__ import annotations

import base64
import html
import itertools
import json
import uuid
from typing import Callable

from ._common import MIME_TYPE, schema_kind
from .fallback import to_png, to_text
from .learning_curve import LearningCurveRecorder
from .q_table import q_table_payload

_ids = itertools.count(1)


# Where the notebook page finds the visualisers: the notebook app lives at <site>/lite/<app>/.
# A streamed update may replace this output before the module script runs (module scripts
# are deferred): then the elements are gone and the script does nothing. The classic script
# runs at once and hides the fallback picture while the live visual loads, so the two are
# never seen one over the other; an error shows the fallback again.
_LOADER = """<script>
(function () {{ var el = document.getElementById("{uid}"); if (el && el.firstElementChild) el.firstElementChild.style.visibility = "hidden"; }})();
</script><script type="module">
const el = document.getElementById("{uid}");
const source = document.getElementById("{uid}-data");
if (el && source) {{
  const data = JSON.parse(source.textContent);
  const root = location.href.split("/lite/")[0] + "/";
  import(root + "viz/rlf-viz.js")
    .then((viz) => viz.mount(el, data, {{ displayId: {display_id} }}))
    .catch((err) => {{
      el.dataset.error = String(err);
      if (el.firstElementChild) el.firstElementChild.style.visibility = "";
    }});
}}
</script>"""


def html_output(payload: dict, text: str, png_b64: str | None = None,
                display_id: str | None = None) -> str:
    """The ``text/html`` member: a fallback (PNG or text) replaced by the live visual."""
    uid = f"rlf-viz-{uuid.uuid4().hex[:12]}"
    label = html.escape(text.splitlines()[0] if text else "visual", quote=True)
    if png_b64:
        fallback = f'<img alt="{label}" src="data:image/png;base64,{png_b64}">'
    else:
        fallback = f"<pre>{html.escape(text)}</pre>"
    data = json.dumps(payload, separators=(",", ":")).replace("</", "<\\/")
    return (f'<div class="rlf-viz" id="{uid}" data-schema="{html.escape(payload["schema"])}">{fallback}</div>'
            f'<script type="application/json" id="{uid}-data">{data}</script>'
            + _LOADER.format(uid=uid, display_id=json.dumps(display_id)))


def mime_bundle(payload: dict, png: bool = True, display_id: str | None = None) -> dict:
    """The display bundle for a payload: {MIME_TYPE: payload, "text/plain": ..., "text/html": ...,
    "image/png": ...}.

    Deltas (streaming updates) never carry a PNG.
    """
    kind = schema_kind(payload)
    text = to_text(payload)
    bundle = {MIME_TYPE: payload, "text/plain": text}
    if png and kind != "learning-curve-delta":
        try:
            bundle["image/png"] = base64.b64encode(to_png(payload)).decode("ascii")
        except ImportError:  # no matplotlib: text fallback only
            pass
    bundle["text/html"] = html_output(payload, text, bundle.get("image/png"), display_id)
    return bundle


def _publisher() -> Callable:
    from IPython.display import publish_display_data  # lazy: IPython is optional

    return publish_display_data


def show(payload: dict, png: bool = True, display_id: str | None = None, update: bool = False,
         publish: Callable | None = None) -> str | None:
    """Publish a payload in the notebook; returns the display_id used (if any).

    publish: injectable ``publish_display_data``-like callable (tests, other front ends).
    """
    publish = publish or _publisher()
    kwargs = {}
    if display_id is not None:
        kwargs["transient"] = {"display_id": display_id}
        if update:
            kwargs["update"] = True
    publish(mime_bundle(payload, png=png, display_id=display_id), metadata={MIME_TYPE: {"schema": payload["schema"]}},
            **kwargs)
    return display_id


def show_q_table(q, env_or_shape, terminal=None, cell_labels=None, **kwargs) -> str | None:
    """Build and show a Q-table. env_or_shape: (rows, cols), or an env with ``desc`` (FrozenLake):
    its map gives the shape, the cell letters and the terminal cells (H and G)."""
    show_kw = {k: kwargs.pop(k) for k in ("png", "display_id", "update", "publish") if k in kwargs}
    shape = env_or_shape
    desc = getattr(getattr(env_or_shape, "unwrapped", env_or_shape), "desc", None)
    if desc is not None:
        letters = [c.decode() if isinstance(c, bytes) else str(c) for row in desc for c in row]
        shape = (len(desc), len(desc[0]))
        cell_labels = letters if cell_labels is None else cell_labels
        if terminal is None:
            terminal = [i for i, c in enumerate(letters) if c in ("H", "G")]
    return show(q_table_payload(q, shape=tuple(shape), terminal=terminal,
                                cell_labels=cell_labels, **kwargs), **show_kw)


class LiveView:
    """One notebook output updated in place while training streams.

    For learning curves, ``view.log(return_=..., epsilon=...)`` records values and every
    ``every`` calls pushes a ``learning-curve-delta`` (the JS renderer extends its traces).
    For any other visual, ``view.update(payload)`` replaces the output (at most every
    ``every`` calls unless ``force=True``). The first push is always a full payload; call
    ``view.close()`` after training so the saved notebook keeps a full payload, not a delta.

    >>> sent = []
    >>> view = LiveView(every=2, png=False, publish=lambda b, **kw: sent.append((b, kw)))
    >>> for ep in range(4):
    ...     view.log(**{"return": float(ep), "epsilon": 1.0 / (ep + 1)})
    >>> [b["application/vnd.rlf.viz+json"]["schema"] for b, _ in sent]
    ['rlf.viz.learning-curve/1', 'rlf.viz.learning-curve-delta/1']
    >>> sent[1][1]["update"], sent[1][0]["application/vnd.rlf.viz+json"]["streams"]["return"]["x"]
    (True, [3, 4])
    """

    def __init__(self, every: int = 10, window: int = 20, title: str = "Learning curves",
                 display_id: str | None = None, png: bool = False,
                 publish: Callable | None = None):
        self.every = max(1, int(every))
        self.display_id = display_id or f"rlf-viz-{next(_ids)}"
        self.png = png
        self._publish = publish
        self.recorder = LearningCurveRecorder(window=window, title=title)
        self._calls = 0
        self._shown = False
        self._streams: set[str] = set()

    def _push(self, payload: dict, png: bool) -> None:
        show(payload, png=png, display_id=self.display_id, update=self._shown,
             publish=self._publish or _publisher())
        self._shown = True

    def log(self, x: int | None = None, **values: float) -> None:
        """Record one point per stream (e.g. per episode); push every ``every`` calls."""
        self.recorder.append(x=x, **values)
        self._calls += 1
        if self._calls % self.every == 0:
            self.flush()

    def flush(self) -> None:
        """Push what is pending now: a full payload first (or when a new stream appears),
        then deltas."""
        names = set(self.recorder.streams)
        if not self._shown or names != self._streams:
            self._streams = names
            self._push(self.recorder.payload(), png=self.png)
        else:
            self._push(self.recorder.delta(), png=False)

    def close(self, png: bool = True) -> None:
        """Replace the streamed output with one full payload (and a PNG fallback).

        Call it when training ends: a saved notebook keeps only the last bundle of a display,
        so without this it would hold a bare delta that no renderer can draw on its own.
        """
        if self.recorder.streams:
            self._push(self.recorder.payload(), png=png)

    def update(self, payload: dict, force: bool = False) -> None:
        """Replace the output with another payload (any visual), rate-limited by ``every``."""
        self._calls += 1
        if force or not self._shown or self._calls % self.every == 0:
            self._push(payload, png=self.png)
