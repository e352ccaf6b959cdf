"""Static fallbacks for outside a browser (CPython tests, nbconvert, plain terminals).

``to_text(payload)`` returns a plain-text summary with the same numbers the JS visual shows;
``to_matplotlib(payload)`` returns a :class:`matplotlib.figure.Figure` (no pyplot, no global
state; matplotlib is imported lazily).

>>> from rlf.viz import q_table_payload
>>> import numpy as np
>>> print(to_text(q_table_payload(np.array([[0, 1, 0, 0], [0, 0, 0, 0.]]), shape=(1, 2),
...                                terminal=[1], cell_labels="SG")))
Q-table (1x2, greedy action and max_a Q)
     S 1.00↓  G terminal
"""

from __future__ import annotations

from ._common import fmt, schema_kind

SPARK = "\u2581\u2582\u2583\u2584\u2585\u2586\u2587\u2588"


def sparkline(ys, width: int = 40) -> str:
    """Unicode sparkline of a sequence, thinned to ``width`` characters.

    >>> sparkline([0, 1, 2, 3, 4, 5, 6, 7])
    '▁▂▃▄▅▆▇█'
    """
    ys = list(ys)
    if not ys:
        return ""
    if len(ys) > width:
        ys = [ys[round(i * (len(ys) - 1) / (width - 1))] for i in range(width)]
    lo, hi = min(ys), max(ys)
    span = (hi - lo) or 1.0
    return "".join(SPARK[min(7, int((y - lo) / span * 7 + 0.5))] for y in ys)


# ----------------------------------------------------------------------------- text


def _cell_word(p: dict, s: int) -> str:
    """"wall" for a GridWorld wall (label "#", kept terminal by the model), else "terminal";
    the same words as the browser's q-table (site/src/viz/q-table/q-table-spec.js)."""
    labels = p["cell_labels"]
    return "wall" if labels and labels[s] == "#" else "terminal"


def _text_q_table(p: dict) -> str:
    rows, cols = p["shape"]
    d = p["digits"]
    lines = [f"{p['title']} ({rows}x{cols}, greedy action and max_a Q)"]
    labels = p["cell_labels"] or [""] * (rows * cols)
    cells = []
    for s in range(rows * cols):
        if p["terminal"][s]:
            cells.append(f"{labels[s]} {_cell_word(p, s)}".strip())
        else:
            arrows = "".join(p["actions"][a]["arrow"] or p["actions"][a]["name"][0]
                             for a in p["greedy"][s])
            cells.append(f"{labels[s]} {p['value'][s]:.{d}f}{arrows}".strip())
    w = max(len(c) for c in cells)
    for r in range(rows):
        lines.append("  " + "  ".join(c.rjust(w) for c in cells[r * cols:(r + 1) * cols]))
    ref = p.get("reference")
    if ref:
        lines.append(f"diff vs reference: max |Q - Q_ref| = {fmt(ref['max_abs_diff'], 4)}, "
                     f"greedy policy differs in {ref['n_policy_disagreements']} state(s)")
        for r in range(rows):
            lines.append("  " + "  ".join(
                f"{ref['value_diff'][s]:+.{d}f}{'' if ref['policy_agrees'][s] else '!'}".rjust(w)
                for s in range(r * cols, (r + 1) * cols)))
    return "\n".join(lines)


def _text_backup(p: dict) -> str:
    out = [p["title"] + f" (gamma={fmt(p['gamma'])}, policy={p['policy']})"]
    modes = [p["mode"]] + [m for m in ("expectation", "optimality") if m != p["mode"]]
    for m in modes:
        var = p["variants"][m]
        out.append(f"[{m}] {var['formula']}")
        out.extend("  " + ln["text"] for ln in var["lines"])
        out.append(f"  result: {fmt(var['result'], 4)} (was {fmt(p['old_value'], 4)})")
    return "\n".join(out)


def _text_sweep(p: dict) -> str:
    out = [f"{p['title']} (gamma={fmt(p['gamma'])}, "
           f"{'in place' if p['in_place'] else 'synchronous'}, {len(p['steps'])} backups, "
           f"delta={fmt(p['delta'], 4)})"]
    for st in p["steps"]:
        out.append(f"  s{st['state']}: {fmt(st['old'], 4)} -> {fmt(st['new'], 4)}")
    if p["shape"]:
        rows, cols = p["shape"]
        out.append("v after sweep:")
        for r in range(rows):
            out.append("  " + " ".join(f"{v:6.3f}" for v in p["v_after"][r * cols:(r + 1) * cols]))
    return "\n".join(out)


def _text_bandit(p: dict) -> str:
    out = [f"{p['title']} (t={p['t']})"]
    hdr = ["arm", "N", "Q"]
    if p["ucb_bonus"] is not None:
        hdr.append("UCB bonus")
    if p["posterior"] is not None:
        hdr.append("posterior mean±std")
    if p["true_means"] is not None:
        hdr.append("q*")
    out.append("  " + " | ".join(hdr))
    for a in range(p["n_arms"]):
        row = [p["arm_names"][a], str(p["counts"][a]), fmt(p["estimates"][a])]
        if p["ucb_bonus"] is not None:
            row.append(fmt(p["ucb_bonus"][a]))
        if p["posterior"] is not None:
            row.append(f"{fmt(p['posterior']['mean'][a])}±{fmt(p['posterior']['std'][a])}")
        if p["true_means"] is not None:
            row.append(fmt(p["true_means"][a]) + (" (optimal)" if a == p["optimal_arm"] else ""))
        out.append("  " + " | ".join(row))
    c = p["curves"]
    if c["regret"]:
        out.append(f"  regret: {sparkline(c['regret'])} final {fmt(c['regret'][-1])}")
    if c["pct_optimal"]:
        out.append(f"  % optimal: {sparkline(c['pct_optimal'])} final {fmt(c['pct_optimal'][-1])}%")
    return "\n".join(out)


def _text_learning_curve(p: dict) -> str:
    out = [f"{p['title']} (running mean over {p['window']} {p['x_label']}s)"]
    for s in p["streams"]:
        if not s["y"]:
            out.append(f"  {s['label']}: (no data)")
            continue
        line = (f"  {s['label']}: {sparkline(s['y'])} n={len(s['y'])} last={fmt(s['y'][-1])} "
                f"min={fmt(min(s['y']))} max={fmt(max(s['y']))}")
        if s["running_mean"]:
            line += f" mean{p['window']}={fmt(s['running_mean'][-1])}"
        out.append(line)
    return "\n".join(out)


def _text_delta(p: dict) -> str:
    return "learning-curve update: " + ", ".join(
        f"{k} +{len(v['y'])}" for k, v in p["streams"].items())


_TEXT = {"q-table": _text_q_table, "backup": _text_backup, "value-iteration-sweep": _text_sweep,
         "bandit": _text_bandit, "learning-curve": _text_learning_curve,
         "learning-curve-delta": _text_delta}


def to_text(payload: dict) -> str:
    """Plain-text rendering of any rlf.viz payload."""
    return _TEXT[schema_kind(payload)](payload)


# ----------------------------------------------------------------------- matplotlib

# Okabe-Ito, as in site/src/viz/shared/palette.js
OKABE_ITO = ["#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7",
             "#000000"]


def _figure(w: float, h: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), dpi=100, layout="constrained")


def _mpl_grid(ax, values, shape, terminal, labels, texts, cmap, vmin, vmax, title):
    import numpy as np

    rows, cols = shape
    img = np.asarray(values, dtype=float).reshape(rows, cols)
    masked = np.ma.masked_array(img, mask=np.asarray(terminal).reshape(rows, cols))
    im = ax.imshow(masked, cmap=cmap, vmin=vmin, vmax=vmax)
    for s in range(rows * cols):
        r, c = divmod(s, cols)
        if terminal[s]:
            ax.add_patch(__import__("matplotlib.patches", fromlist=["Rectangle"]).Rectangle(
                (c - 0.5, r - 0.5), 1, 1, facecolor="#dddddd", hatch="//", edgecolor="#777777"))
        ax.text(c, r, (labels[s] + "\n" if labels else "") + texts[s], ha="center",
                va="center", fontsize=9, color="black",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "alpha": 0.7, "lw": 0})
    ax.set_xticks(range(cols))
    ax.set_yticks(range(rows))
    ax.set_title(title)
    return im


def _mpl_q_table(p: dict):
    ref = p.get("reference")
    fig = _figure(4.2 * (2 if ref else 1), 4)
    axes = fig.subplots(1, 2 if ref else 1, squeeze=False)[0]
    d = p["digits"]
    texts = []
    for s, v in enumerate(p["value"]):
        arrows = "".join(p["actions"][a]["arrow"] or p["actions"][a]["name"][0]
                         for a in p["greedy"][s])
        texts.append(_cell_word(p, s) if p["terminal"][s] else f"{v:.{d}f} {arrows}")
    lo, hi = p["domain"]
    im = _mpl_grid(axes[0], p["value"], p["shape"], p["terminal"], p["cell_labels"], texts,
                   "cividis", lo, hi if hi > lo else lo + 1, p["title"] + "  (max_a Q)")
    fig.colorbar(im, ax=axes[0], shrink=0.8)
    if ref:
        m = max(abs(x) for x in ref["value_diff"]) or 1.0
        dt = [(_cell_word(p, s) if p["terminal"][s] else f"{x:+.{d}f}" +
               ("" if ref["policy_agrees"][s] else " \u2260"))
              for s, x in enumerate(ref["value_diff"])]
        im2 = _mpl_grid(axes[1], ref["value_diff"], p["shape"], p["terminal"], p["cell_labels"],
                        dt, "PuOr", -m, m, "max_a Q \u2212 max_a Q_ref  (\u2260: policy differs)")
        fig.colorbar(im2, ax=axes[1], shrink=0.8)
    return fig


def _tree_layout(nodes, edges):
    children: dict[str, list[str]] = {}
    for e in edges:
        children.setdefault(e["source"], []).append(e["target"])
    pos, leaf = {}, [0]

    def place(nid, depth):
        kids = children.get(nid, [])
        if not kids:
            x = leaf[0]
            leaf[0] += 1
        else:
            xs = [place(k, depth + 1) for k in kids]
            x = (xs[0] + xs[-1]) / 2
        pos[nid] = (x, -depth)
        return x

    place(nodes[0]["id"], 0)
    return pos, max(leaf[0], 1)


def _mpl_backup(p: dict):
    var = p["variants"][p["mode"]]
    pos, width = _tree_layout(p["nodes"], p["edges"])
    fig = _figure(max(5, 0.7 * width), 5.5)
    ax, tx = fig.subplots(2, 1, height_ratios=[3, 1.4])
    hl = set(var["highlight_edges"])
    for e in p["edges"]:
        (x0, y0), (x1, y1) = pos[e["source"]], pos[e["target"]]
        ax.plot([x0, x1], [y0, y1], color=OKABE_ITO[4] if e["id"] in hl else "#999999",
                lw=2 if e["id"] in hl else 1, zorder=1)
        if e["kind"] == "policy":
            lab = f"\u03c0={fmt(e['pi'])}" if p["mode"] == "expectation" else ""
        else:
            lab = f"p={fmt(e['p'])}\nr={fmt(e['reward'])}"
        ax.text((x0 + x1) / 2, (y0 + y1) / 2, lab, fontsize=7, ha="center", va="center",
                bbox={"fc": "white", "lw": 0, "alpha": 0.8})
    for n in p["nodes"]:
        x, y = pos[n["id"]]
        if n["kind"] == "state":
            ax.scatter([x], [y], s=300, facecolor="white", edgecolor="black", zorder=2,
                       marker="s" if n["terminal"] else "o")
        else:
            ax.scatter([x], [y], s=80, color="black", zorder=2)
        val = var["node_values"].get(n["id"], n["value"])
        lab = n["label"] + ("" if val is None else f"\n{fmt(val)}")
        ax.text(x, y - 0.22, lab, fontsize=7, ha="center", va="top")
    ax.set_title(f"{p['title']} [{p['mode']}]  result = {fmt(var['result'], 4)}")
    ax.axis("off")
    ax.margins(0.08, 0.2)
    tx.axis("off")
    tx.text(0, 1, "\n".join([var["formula"]] + [ln["text"] for ln in var["lines"]][-6:]),
            fontsize=7, va="top", family="monospace")
    return fig


def _mpl_sweep(p: dict):
    import numpy as np

    fig = _figure(8, 3.6)
    a1, a2 = fig.subplots(1, 2)
    if p["shape"]:
        rows, cols = p["shape"]
        im = a1.imshow(np.array(p["v_after"]).reshape(rows, cols), cmap="cividis")
        for s, v in enumerate(p["v_after"]):
            a1.text(s % cols, s // cols, fmt(v), ha="center", va="center", fontsize=8,
                    bbox={"fc": "white", "alpha": 0.7, "lw": 0})
        fig.colorbar(im, ax=a1, shrink=0.8)
    else:
        a1.bar(range(len(p["v_after"])), p["v_after"], color=OKABE_ITO[4])
    a1.set_title("v after sweep")
    a2.bar([str(st["state"]) for st in p["steps"]], [st["change"] for st in p["steps"]],
           color=OKABE_ITO[0])
    a2.set_title(f"|change| per backup (delta={fmt(p['delta'], 4)})")
    fig.suptitle(p["title"])
    return fig


def _mpl_bandit(p: dict):
    has_post = p["posterior"] is not None
    has_curves = bool(p["curves"]["x"])
    n = 1 + has_post + has_curves
    fig = _figure(4 * n, 3.6)
    axes = list(fig.subplots(1, n, squeeze=False)[0])
    ax = axes.pop(0)
    xs = range(p["n_arms"])
    bonus = p["ucb_bonus"]
    ax.bar(xs, p["estimates"], color=OKABE_ITO[4], label="estimate Q(a)",
           yerr=None if bonus is None else [[0] * p["n_arms"], bonus], capsize=4)
    for a in xs:
        ax.text(a, p["estimates"][a], f"N={p['counts'][a]}", ha="center", va="bottom",
                fontsize=8)
    if p["true_means"] is not None:
        ax.scatter(list(xs), p["true_means"], marker="D", color=OKABE_ITO[5], zorder=3,
                   label="q*(a)")
    ax.set_xticks(list(xs), p["arm_names"])
    ax.set_title(p["title"] + (" (bars: UCB bonus)" if bonus else ""))
    ax.legend(fontsize=7)
    if has_post:
        ax = axes.pop(0)
        post = p["posterior"]
        for a, dens in enumerate(post["density"]):
            ax.plot(post["x"], dens, color=OKABE_ITO[a % 8], label=p["arm_names"][a],
                    linestyle=["-", "--", ":", "-."][a % 4])
        ax.set_title(f"posterior ({post['family']})")
        ax.legend(fontsize=7)
    if has_curves:
        ax = axes.pop(0)
        c = p["curves"]
        if c["regret"]:
            ax.plot(c["x"], c["regret"], color=OKABE_ITO[5], label="regret")
            ax.set_ylabel("cumulative regret")
        if c["pct_optimal"]:
            ax2 = ax.twinx() if c["regret"] else ax
            ax2.plot(c["x"], c["pct_optimal"], color=OKABE_ITO[4], linestyle="--",
                     label="% optimal")
            ax2.set_ylabel("% optimal action")
            ax2.set_ylim(0, 100)
        ax.set_xlabel("step")
        ax.set_title("regret / % optimal")
    return fig


def _mpl_learning_curve(p: dict):
    panels = [pn["id"] for pn in p["panels"]]
    fig = _figure(7, 2.2 * len(panels))
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for i, s in enumerate(p["streams"]):
        ax = axes[panels.index(s["panel"])]
        ax.plot(s["x"], s["y"], color=OKABE_ITO[i % 8], alpha=0.45 if s["running_mean"] else 1,
                label=s["label"])
        if s["running_mean"]:
            ax.plot(s["x"], s["running_mean"], color=OKABE_ITO[i % 8], lw=2,
                    label=f"running mean ({p['window']})")
        ax.legend(fontsize=7)
    for ax, pn in zip(axes, p["panels"]):
        ax.set_title(pn["title"], fontsize=9)
    axes[-1].set_xlabel(p["x_label"])
    fig.suptitle(p["title"])
    return fig


_MPL = {"q-table": _mpl_q_table, "backup": _mpl_backup, "value-iteration-sweep": _mpl_sweep,
        "bandit": _mpl_bandit, "learning-curve": _mpl_learning_curve}


def to_matplotlib(payload: dict):
    """Matplotlib Figure for any rlf.viz payload (not for learning-curve deltas)."""
    kind = schema_kind(payload)
    if kind not in _MPL:
        raise ValueError(f"no static figure for {payload['schema']!r}")
    return _MPL[kind](payload)


def to_png(payload: dict, dpi: int = 80) -> bytes:
    """PNG bytes of :func:`to_matplotlib` (uses the Agg canvas directly)."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = to_matplotlib(payload)
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
