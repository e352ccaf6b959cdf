"""Lesson text against its mechanics and its numbers (issue 33, item 5: an expert's read).

Each test reads the lesson source it guards: what the prose says about grading must be what the
cell metadata does, and every number the prose states is recomputed with the rlf kernels or read
from the module the prose describes.
"""

from __future__ import annotations

import ast
import contextlib
import io
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from rlf.envs import corridor, tabular_model
from rlf.grading.metadata import exercise_specs
from rlf.tabular import value_iteration

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lessons import load_lesson  # noqa: E402


def _text(stem: str) -> str:
    return (ROOT / "lessons" / f"{stem}.md").read_text(encoding="utf-8")


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text)


def _cells(stem: str) -> list[dict]:
    return load_lesson(ROOT / "lessons" / f"{stem}.md")["cells"]


def _src(cell: dict) -> str:
    return "".join(cell["source"])


def _grade_id(cell: dict) -> str | None:
    return (cell["metadata"].get("nbgrader") or {}).get("grade_id")


def _specs(stem: str) -> dict:
    return {s["id"]: s for _, s in exercise_specs(load_lesson(ROOT / "lessons" / f"{stem}.md"))}


# ── 12: section A is practice (instant, advisory), B–D are graded on submission ─────────────
def test_12_model_answers_ship_only_for_practice_exercises() -> None:
    specs = _specs("12-exercises")
    section_a = {i for i in specs if i.startswith("s12-a")}
    assert section_a == {"s12-a1", "s12-a2", "s12-a3a", "s12-a3b", "s12-a3c", "s12-a4", "s12-a4b", "s12-a5"}
    # the notebook carries model answers (explain) for these: they must be instant, hence advisory
    (cell,) = [c for c in _cells("12-exercises") if "MODEL_ANSWERS = {" in _src(c)]
    tree = ast.parse(_src(cell))
    (assign,) = [n for n in tree.body if isinstance(n, ast.Assign) and n.targets[0].id == "MODEL_ANSWERS"]
    shipped = set(ast.literal_eval(assign.value))
    assert shipped <= section_a
    for ex_id in section_a:
        assert specs[ex_id].get("feedback") == "instant", f"{ex_id} shows its answer in the notebook but counts as graded"
    # everything else that a machine marks is judged on submission, with no key in the notebook
    for ex_id, spec in specs.items():
        if ex_id not in section_a and spec["kind"] != "rubric":
            assert spec.get("feedback", "on-submit") == "on-submit", ex_id
    text = _flat(_text("12-exercises"))
    assert "because nothing in this notebook knows" not in text
    assert "Section A is for practice, sections B to D are graded **on submission**" in text
    assert "the gradebook lists section A's points as *advisory*" in text
    assert "## Section A — conceptual questions (practice)" in text


def test_12_points_summary_separates_practice_from_graded() -> None:
    (cell,) = [c for c in _cells("12-exercises") if "for ex_id in installed():" in _src(c)]
    src = _src(cell)
    assert 'ex.feedback == "instant"' in src and "advisory" in src


# ── 09: graded questions, with their worked solutions after them ─────────────────────────
def _run_09_until(grade_id: str) -> tuple[str, str]:
    """Run lesson 09's code cells before the cell ``grade_id``; return (prose, printed output)."""
    prose, out = [], io.StringIO()
    ns: dict = {}
    for cell in _cells("09-gate-corner"):
        if _grade_id(cell) == grade_id:
            break
        if cell["cell_type"] == "markdown":
            prose.append(_src(cell))
            continue
        with contextlib.redirect_stdout(out):
            exec(compile(_src(cell), f"09:{_grade_id(cell)}", "exec"), ns)  # noqa: S102
    else:
        raise AssertionError(f"no cell {grade_id}")
    return _flat("\n".join(prose)), out.getvalue()


def test_09_no_graded_answer_is_worked_out_before_its_question() -> None:
    specs = _specs("09-gate-corner")
    for ex_id, spec in specs.items():  # graded as an exam would be: nothing ships, nothing is instant
        assert spec.get("feedback", "on-submit") == "on-submit", ex_id
    v3 = value_iteration(tabular_model(corridor(3)), 0.9).v[0]
    assert v3 == pytest.approx(6.2)
    answer = specs["s9-a2"]["options"][specs["s9-a2"]["answer"][0]]
    assert answer.endswith("= 6.2")
    prose, printed = _run_09_until("s9-a2-show")
    assert "6.2" not in prose and "6.2" not in printed, "question 2's answer appears before the question"
    assert "6.20" not in printed
    # and the worked solution does follow it
    prose_after, printed_after = _run_09_until("s9-b1")
    assert "$V^* = -1 - 0.9 + 0.9^2\\cdot 10 = 6.2$" in prose_after
    assert "V*(start) = 6.2000" in printed_after


def test_09_four_point_five_eight_is_a_convention_not_the_wrong_state() -> None:
    text = _flat(_text("09-gate-corner"))
    assert "describes the wrong state" not in text
    # rewards on moves (the course's corridor): 4.58 is four moves out
    v4 = value_iteration(tabular_model(corridor(4)), 0.9).v[0]
    chapter_b = -1 + 0.9 * (-1 + 0.9 * (-1 + 0.9 * 10))
    assert v4 == pytest.approx(chapter_b) == pytest.approx(4.58)
    # rewards on states, goal state worth 10: the lesson's own backup gives 4.58 three moves out
    _, printed = _run_09_until("s9-b1")
    assert "rewards on states, 3 moves from the goal: V = 4.5800" in printed
    assert "the chapter's option B: 4.5800" in printed
    # by hand, R(s) + gamma R(s1) + gamma^2 R(s2) + gamma^3 V(goal)
    assert -1 - 0.9 - 0.81 + 0.9**3 * 10 == pytest.approx(chapter_b)
    assert "$-1 - 0.9 - 0.81 + 0.9^3\\cdot 10 = 4.58$, exactly three moves away" in text
    assert "in which rewards belong to states" in text
    # the +9 variant stated after the solution
    assert value_iteration(tabular_model(corridor(3, goal_reward=9.0)), 0.9).v[0] == pytest.approx(5.39)
    assert "$-1 - 0.9 + 0.81\\cdot 9 = 5.39$" in text


def test_09_attributions_and_header_say_what_is_true() -> None:
    text = _flat(_text("09-gate-corner"))
    assert "adapted from GATE CS 2020" not in text
    assert "### Question 1 (GATE-style)" in text
    assert "reinforcement learning is not on the GATE Computer Science syllabus" in text
    assert "past questions" not in text
    assert "checked automatically" not in text
    assert "graded when you submit the notebook" in text
    (q1,) = [c for c in _cells("09-gate-corner") if _grade_id(c) == "s9-a1"]
    assert q1["metadata"]["rlf"].get("feedback", "on-submit") == "on-submit"


# ── 06b: what the solving preset changes, listed truly; runs counted once ───────────────────
def _cell_values(stem: str, needle: str) -> dict:
    """The plain assignments (``a, b = 1, 2``) at the top level of the cell containing ``needle``."""
    (cell,) = [c for c in _cells(stem) if c["cell_type"] == "code" and needle in _src(c)]
    out = {}
    for node in ast.parse(_src(cell)).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target, value = node.targets[0], node.value
            names = [target] if isinstance(target, ast.Name) else getattr(target, "elts", [])
            values = [value] if isinstance(target, ast.Name) else getattr(value, "elts", [])
            for n, v in zip(names, values):
                with contextlib.suppress(ValueError):
                    out[n.id] = ast.literal_eval(v)
    return out


def _table(text: str, header: str) -> dict[str, list[str]]:
    lines = text[text.index(header):].splitlines()
    rows = {}
    for line in lines[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0]] = cells[1:]
    return rows


def test_06b_lists_every_setting_the_solving_preset_changes() -> None:
    import dataclasses

    from rlf.agents.dqn import DQN_CARTPOLE, DQNConfig

    lesson = _cell_values("06b-dqn-cartpole", "def train_step(batch):")
    src = next(_src(c) for c in _cells("06b-dqn-cartpole") if "def train_step(batch):" in _src(c))
    clip = float(re.search(r"clip_grad_norm\(optimizer\.grads, ([0-9.]+)\)", src).group(1))
    assert "huber_loss(q_sa, y)" in src and "next_q.max(axis=1)" in src
    hidden = tuple(int(h) for h in re.search(r"q_net = mlp\(\[obs_dim, ([0-9, ]+), n_actions\]", src).group(1).split(","))
    p = DQN_CARTPOLE
    k = lambda n: f"{n // 1000}k"  # noqa: E731
    n = lambda v: f"{v:,}"  # noqa: E731
    lr_end = p.learning_rate * p.lr_end_fraction
    expected = {
        "TD target": ["one step, max of the target net",
                      f"{'Double DQN' if p.double else 'DQN'}, {p.n_step}-step returns"],
        "loss": [f"Huber, gradient norm clipped at {clip:g}",
                 f"{p.loss.upper()}, {'no clipping' if p.max_grad_norm is None else p.max_grad_norm}"],
        "learning rate": [f"{_sci(lesson['learning_rate'])}, constant",
                          f"{_sci(p.learning_rate)}, decaying {'tenfold' if math_isclose(lr_end * 10, p.learning_rate) else '?'}"
                          f" over {k(p.lr_anneal_steps)} steps"],
        "replay buffer": [f"{n(lesson['buffer_size'])} transitions", f"{n(p.buffer_size)} transitions"],
        "mini-batch": [str(lesson["batch_size"]), str(p.batch_size)],
        "gradient step": ["every step", f"every {p.train_every} steps"],
        "warm-up before learning": [f"{n(lesson['learning_starts'])} steps", f"{n(p.learning_starts)} steps"],
        "ε": [f"{lesson['eps_start']:g} → {lesson['eps_end']:g} over {n(lesson['eps_decay_steps'])} steps",
              f"{p.start_epsilon:g} → {p.end_epsilon:g} over {n(p.exploration_steps)} steps"],
        "hidden layers": [", ".join(map(str, hidden)), ", ".join(map(str, p.hidden))],
        "target copy": [f"every {lesson['target_every']} steps", f"every {p.target_update_every} steps"],
    }
    rows = _table(_text("06b-dqn-cartpole"), "| setting | the cell above | `DQN_CARTPOLE` |")
    assert rows == expected
    # every field the preset changes from the library defaults, which are the cell's settings
    # (but for the learning rate schedule, which the cell leaves constant), has its row
    covers = {"double": "TD target", "n_step": "TD target", "loss": "loss", "max_grad_norm": "loss",
              "learning_rate": "learning rate", "lr_end_fraction": "learning rate",
              "lr_anneal_steps": "learning rate", "anneal_lr": "learning rate",
              "buffer_size": "replay buffer", "batch_size": "mini-batch", "train_every": "gradient step",
              "learning_starts": "warm-up before learning", "start_epsilon": "ε", "end_epsilon": "ε",
              "exploration_steps": "ε", "hidden": "hidden layers", "target_update_every": "target copy"}
    default = DQNConfig()
    changed = {f.name for f in dataclasses.fields(DQNConfig)
               if getattr(p, f.name) != getattr(default, f.name)} - {"total_steps"}
    assert changed <= set(covers), changed - set(covers)
    for field in changed:
        row = covers[field]
        assert expected[row][0] != expected[row][1], row
    text = _flat(_text("06b-dqn-cartpole"))
    assert "is not a bigger net: Double DQN with 4-step returns" not in text
    assert "We have not measured which of these matter most one at a time" in text


def _sci(v: float) -> str:
    m, e = f"{v:.6e}".split("e")
    return f"{m.rstrip('0').rstrip('.')}e{int(e)}"


def math_isclose(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-12 * max(abs(a), abs(b))


def test_spread_phrases_count_distinct_runs() -> None:
    import json

    from training_claims import distinct_runs, spread_phrase

    rows = [json.loads(line) for line in (ROOT / "tests" / "fixtures" / "training-spread.jsonl").read_text().splitlines() if line.strip()]
    dqn_rows = [r for r in rows if r["claim"] == "dqn-browser"]
    assert len(dqn_rows) == 30 and len(distinct_runs(rows, "dqn-browser")) == 20
    assert spread_phrase(rows, "dqn-browser").startswith("in 20 measured runs")
    assert "in 20 measured runs it needed" in _flat(_text("06b-dqn-cartpole"))
    assert "in 30 measured runs it needed 84k" not in _flat(_text("06b-dqn-cartpole"))


# ── 04d: the update is a semi-gradient step, in the text as in exercise B6 ──────────────────
def test_04d_calls_the_network_update_a_semi_gradient_step() -> None:
    from rlf.nn import mlp, numerical_gradient  # noqa: F401  (the B6 cell's tools)

    text = _flat(_text("04d-dqn"))
    assert "is a gradient step on the squared TD error" not in text
    assert "That is a **semi-gradient** step on $\\delta^2$" in text
    # the claim itself: with the target built from the same theta, delta * dQ/dtheta is not the
    # gradient of -delta^2 / 2 (a linear Q on one transition, gamma 0.9)
    rng = np.random.default_rng(0)
    phi_s, phi_s2 = rng.normal(size=3), rng.normal(size=3)
    theta, r, gamma = rng.normal(size=3), 1.0, 0.9

    def half_sq(th):
        return 0.5 * (r + gamma * phi_s2 @ th - phi_s @ th) ** 2

    delta = r + gamma * phi_s2 @ theta - phi_s @ theta
    semi = -delta * phi_s  # descent direction's negative: d/dtheta with the target held still
    h = 1e-6
    full = np.array([(half_sq(theta + h * e) - half_sq(theta - h * e)) / (2 * h) for e in np.eye(3)])
    assert np.allclose(full, delta * (gamma * phi_s2 - phi_s), atol=1e-6)
    assert not np.allclose(full, semi, atol=1e-3)


# ── 11: how often to learn, stated as what the settings do ──────────────────────────────────
def test_11_train_every_claims_are_what_the_settings_do() -> None:
    text = _flat(_text("11-lab-lander"))
    assert "roughly a third of the time" not in text
    assert "learned no worse" not in text
    src = next(_src(c) for c in _cells("11-lab-lander") if "SETTINGS = dict(" in _src(c))
    (call,) = [n.value for n in ast.parse(src).body if isinstance(n, ast.Assign) and n.targets[0].id == "SETTINGS"]
    settings = {kw.arg: kw.value for kw in call.keywords}
    train_every = ast.literal_eval(settings["train_every"])
    batch = ast.literal_eval(settings["batch_size"])
    assert f"This page takes one every {train_every} steps (`train_every={train_every}`)" in text
    assert f"replays {batch // train_every} sampled transitions per environment step (a batch of {batch} every {train_every} steps)" in text
    assert {4: "a quarter"}[train_every] + " of the gradient steps" in text
    assert "is not something this course has measured on the lander" in text


# ── nits: 12 B3b, 07's corridor return, 04c's algorithm switch ──────────────────────────────
def test_12_b3b_says_how_each_action_reaches_state_1() -> None:
    import gymnasium as gym

    lake = gym.make("FrozenLake-v1").unwrapped
    LEFT, DOWN, RIGHT, UP = range(4)
    into_1 = {a: [(p, s2) for p, s2, _, _ in lake.P[0][a] if s2 == 1] for a in range(4)}
    assert into_1[LEFT] == []
    for a in (DOWN, RIGHT, UP):
        assert sum(p for p, _ in into_1[a]) == pytest.approx(1 / 3)
    # RIGHT reaches 1 when it goes as pressed; DOWN and UP when they slip to the right (the
    # middle entry of P[s][a] is the intended move, the others the two at right angles)
    assert lake.P[0][RIGHT][1][1] == 1
    assert lake.P[0][DOWN][1][1] == 4 and lake.P[0][UP][1][1] == 0
    text = _flat(_text("12-exercises"))
    assert "DOWN, RIGHT and UP can each slide RIGHT into state 1" not in text
    assert ("Every other action reaches state 1 one time in three: RIGHT when it goes the way it was "
            "pressed, DOWN and UP when they slip to the right") in text


def test_07_corridor_return_climbs_from_the_starting_policys_value() -> None:
    ns: dict = {"np": np}
    for cell in _cells("07-visual-diagrams"):
        if "corridor_P = {" in _src(cell):
            src = _src(cell)
            exec(compile(src[: src.index("grid = np.linspace")], "07:corridor", "exec"), ns)  # noqa: S102
            break
    start = ns["value_of"](0.05)
    assert start == pytest.approx(-82.1, abs=0.01)
    text = _flat(_text("07-visual-diagrams"))
    assert "climbs from tens of steps" not in text
    assert f"climbs from the starting policy's expected ${round(start)}$ ($p = 0.05$, printed above)" in text
    assert "p(right) = 0.05, value {value_of(0.05):.2f}" in src


def test_04c_algorithm_switch_keeps_seed_and_count_not_episodes() -> None:
    from rlf.viz.widgets import GridWorldCore

    core = GridWorldCore(seed=3)
    core.train(1000)
    q_returns, q_steps, q_table = list(core.returns), core.steps, core.q.copy()
    first_goal = q_returns.index(1.0)
    core.configure(algorithm="sarsa")
    assert core.episodes == 1000 and core.chunks == [1000] and core.seed == 3
    # identical up to the first reward (all Q-values 0), different afterwards
    assert core.returns[: first_goal + 1] == q_returns[: first_goal + 1]
    a, b = GridWorldCore(seed=3), GridWorldCore(seed=3, algorithm="sarsa")
    a.train(first_goal + 1)
    b.train(first_goal + 1)
    assert a.steps == b.steps and np.array_equal(a.q, b.q)
    assert core.steps != q_steps and not np.allclose(core.q, q_table)
    text = _flat(_text("04c-q-learning"))
    assert "see how the same episodes fill the table" not in text
    assert ("The widget retrains from the same seed for the same number of episodes. Until the goal is "
            "first reached every Q-value is 0 and both learners make the very same moves") in text
